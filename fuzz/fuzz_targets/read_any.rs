//! The format-detecting reader on arbitrary bytes: an error is fine, a panic or abort is a bug.
#![no_main]
libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    let len = data.len() as u64;
    let _ = tankseg_formats::read(std::io::Cursor::new(data.to_vec()), len, "fuzz", &mut |_, _| {});
});
