//! The inputs kept from fuzzing (`fuzz/`, `docs/design.md`, "Bad input"), run through the
//! same target bodies ([`rhyloc::fuzzing`]) on stable: each must return without a panic.
//! An input that once crashed a reader stays here, named for what it broke, after the fix;
//! `corpus-*` are the smallest inputs of each target's fuzzed corpus (its error paths).

use std::path::Path;

#[test]
fn every_kept_fuzz_input_is_handled_without_a_panic() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fuzz_inputs");
    for (name, target) in rhyloc::fuzzing::TARGETS {
        let dir = root.join(name);
        let mut inputs: Vec<_> = std::fs::read_dir(&dir)
            .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
            .map(|e| e.unwrap().path())
            .collect();
        inputs.sort();
        assert!(!inputs.is_empty(), "{}: no inputs kept", dir.display());
        for input in inputs {
            let data = std::fs::read(&input).unwrap();
            let outcome = std::panic::catch_unwind(|| target(&data));
            assert!(outcome.is_ok(), "{name}: {} panics", input.display());
        }
    }
}
