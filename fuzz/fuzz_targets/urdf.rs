#![no_main]
//! `cargo +nightly fuzz run urdf`: [`rhyloc::fuzzing::urdf`].
libfuzzer_sys::fuzz_target!(|data: &[u8]| rhyloc::fuzzing::urdf(data));
