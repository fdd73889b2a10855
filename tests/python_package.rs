//! The Python package (`python/`) and the FMUs, as a user gets them: the wheel that
//! `cargo xtask test` builds with maturin and installs into its private venv
//! (`HANDWHEEL_PYTHON_PACKAGE` names that venv's python; without it this test fails and
//! says so), and the FMU library it builds beside the binary. pytest runs `python/tests`,
//! where every result is compared with the real `handwheel` binary's files (runs, sweeps,
//! exports, the parameter table, the error messages), and fmpy imports, validates and
//! simulates the FMUs that the binary's `export-fmu` writes.

use std::path::{Path, PathBuf};
use std::process::Command;

/// The workspace, from the `CARGO_MANIFEST_DIR` that `cargo test` sets now.
fn root() -> PathBuf {
    Path::new(&std::env::var_os("CARGO_MANIFEST_DIR").expect("run by cargo test")).join("..")
}

#[test]
fn the_python_package_passes_its_pytest_suite_against_the_command_line() {
    let python = std::env::var_os("HANDWHEEL_PYTHON_PACKAGE").expect(
        "HANDWHEEL_PYTHON_PACKAGE is not set: `cargo xtask test` builds the wheel, installs it \
         and names the venv's python",
    );
    let out = Command::new(&python)
        .current_dir(root())
        .args(["-m", "pytest", "-q", "-p", "no:cacheprovider", "python/tests"])
        .env("HANDWHEEL_BIN", env!("CARGO_BIN_EXE_handwheel"))
        .env("MPLBACKEND", "Agg")
        .output()
        .expect("the venv's python runs");
    let text = format!(
        "{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    println!("{text}");
    assert!(out.status.success(), "pytest failed:\n{text}");
    // pytest's last line: "N passed in S s"; every test ran, none was skipped.
    let last = text.lines().rev().find(|l| l.contains(" passed")).unwrap_or("");
    assert!(!last.contains("skipped") && !last.contains("failed"), "{last}");
}
