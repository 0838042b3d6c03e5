//! The format-detecting reader on arbitrary bytes: an error is fine, a panic or abort is a bug.
#![no_main]
mod common;

libfuzzer_sys::fuzz_target!(|data: &[u8]| common::read_as(b"", "fuzz", data));
