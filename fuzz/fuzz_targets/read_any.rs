//! The format-detecting reader on arbitrary bytes: an error is fine, a panic or abort is a bug.
#![no_main]
/// Small enough that a decompression bomb is refused, not allocated.
const BUDGET: tankseg_formats::Budget = tankseg_formats::Budget {
    max_points: 1 << 20,
    hint: "",
};

libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    let len = data.len() as u64;
    let _ = tankseg_formats::read(std::io::Cursor::new(data.to_vec()), len, "fuzz", &BUDGET, &mut |_, _| {});
});
