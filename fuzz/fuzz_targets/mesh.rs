#![no_main]
//! `cargo +nightly fuzz run mesh`: [`rhyloc::fuzzing::mesh`].
libfuzzer_sys::fuzz_target!(|data: &[u8]| rhyloc::fuzzing::mesh(data));
