//! The reader behind 'pcd' files: every input starts with the format's signature, so the fuzzer
//! spends its time inside that reader. An error is fine, a panic or abort is a bug.
#![no_main]
mod common;

libfuzzer_sys::fuzz_target!(|data: &[u8]| common::read_as(b"VERSION 0.7\n", "fuzz.pcd", data));
