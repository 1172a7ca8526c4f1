#![no_main]
//! `cargo +nightly fuzz run policy`: [`rhyloc::fuzzing::policy`].
libfuzzer_sys::fuzz_target!(|data: &[u8]| rhyloc::fuzzing::policy(data));
