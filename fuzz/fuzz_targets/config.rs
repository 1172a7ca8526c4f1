#![no_main]
//! `cargo +nightly fuzz run config`: [`rhyloc::fuzzing::config`].
libfuzzer_sys::fuzz_target!(|data: &[u8]| rhyloc::fuzzing::config(data));
