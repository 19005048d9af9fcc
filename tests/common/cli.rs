//! Running the `burnish` binary as a user would, for the command-line tests.

use std::process::{Command, Output};

/// Runs `burnish` with validation on and a cache directory of its own (so a test never
/// reads a reference some other run left behind).
pub fn burnish(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_burnish"))
        .args(args)
        .env("BURNISH_VALIDATION", "1")
        .env(
            "BURNISH_CACHE_DIR",
            std::env::temp_dir().join(format!("burnish-test-cache-{}", std::process::id())),
        )
        .output()
        .unwrap()
}

/// The command's standard error as text.
pub fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// Fails the test unless the command failed cleanly (non-zero exit, no panic) with a
/// message containing `needle`.
pub fn assert_clean_failure(o: &Output, needle: &str) {
    let err = stderr(o);
    assert!(!o.status.success(), "expected failure; stderr: {err}");
    assert!(!err.contains("panicked"), "must not panic: {err}");
    assert!(
        err.contains(needle),
        "stderr should mention '{needle}': {err}"
    );
}
