//! The .tankseg bundle reader on arbitrary bytes (after the magic and version): a bundle is someone
//! else's file. An error is fine, a panic, an abort or a huge allocation is a bug.
#![no_main]
libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    let mut bytes = b"TANKSEG\0\x01\x00\x00\x00".to_vec();
    bytes.extend_from_slice(data);
    let _ = tankseg_formats::bundle::read(&bytes);
});
