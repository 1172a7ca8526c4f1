#![no_main]
//! `cargo +nightly fuzz run cli_values`: [`rhyloc::fuzzing::cli_values`].
libfuzzer_sys::fuzz_target!(|data: &[u8]| rhyloc::fuzzing::cli_values(data));
