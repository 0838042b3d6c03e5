//! The reader behind 'e57' files: every input starts with the format's signature, so the fuzzer
//! spends its time inside that reader. An error is fine, a panic or abort is a bug.
#![no_main]
/// Small enough that a decompression bomb is refused, not allocated.
const BUDGET: tankseg_formats::Budget = tankseg_formats::Budget {
    max_points: 1 << 20,
    hint: "",
};

libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    let mut bytes = b"ASTM-E57".to_vec();
    bytes.extend_from_slice(data);
    let len = bytes.len() as u64;
    let _ = tankseg_formats::read(std::io::Cursor::new(bytes), len, "fuzz.e57", &BUDGET, &mut |_, _| {});
});
