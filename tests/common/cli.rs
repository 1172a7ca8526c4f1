//! Running the `rhyloc` binary from integration tests.

use std::process::{Command, Output};

/// Runs rhyloc in the package folder.
pub fn rhyloc(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_rhyloc"))
        .args(args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .expect("runs rhyloc")
}

/// Runs rhyloc and asserts success, showing its stderr otherwise.
pub fn succeeds(args: &[&str]) -> Output {
    let out = rhyloc(args);
    assert!(
        out.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    out
}

/// Runs rhyloc, asserts a non-zero exit with a one-line message, and returns the line.
pub fn fails(args: &[&str]) -> String {
    let out = rhyloc(args);
    let err = String::from_utf8_lossy(&out.stderr).trim_end().to_string();
    assert!(!out.status.success(), "{args:?} succeeded");
    assert_eq!(err.lines().count(), 1, "not one line: {err}");
    err
}
