//! The reader behind 'e57' files: every input starts with the format's signature, so the fuzzer
//! spends its time inside that reader. An error is fine, a panic or abort is a bug.
#![no_main]
mod common;

libfuzzer_sys::fuzz_target!(|data: &[u8]| common::read_as(b"ASTM-E57", "fuzz.e57", data));
