//! Test helpers: a fresh folder per test, running the binary, and printing
//! everything (command, status, stdout, stderr) when an expectation fails.
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::Output;

/// The loadercal binary built for these tests.
pub fn bin() -> assert_cmd::Command {
    assert_cmd::Command::cargo_bin("loadercal").expect("the loadercal binary is built")
}

/// Runs loadercal with `args` in `dir`, returning the output (never panics on status).
pub fn run_in(dir: &Path, args: &[&str]) -> Output {
    bin()
        .current_dir(dir)
        .args(args)
        .output()
        .expect("loadercal runs")
}

/// Runs and checks the exit status, printing everything when it differs.
pub fn run_expect(dir: &Path, args: &[&str], status: i32) -> Output {
    let out = run_in(dir, args);
    if out.status.code() != Some(status) {
        panic!(
            "loadercal {}\nexpected status {status}, got {:?}\n--- stdout\n{}\n--- stderr\n{}",
            args.join(" "),
            out.status.code(),
            String::from_utf8_lossy(&out.stdout),
            String::from_utf8_lossy(&out.stderr)
        );
    }
    out
}

/// Parses stdout as JSON.
pub fn json(out: &Output) -> serde_json::Value {
    serde_json::from_slice(&out.stdout).unwrap_or_else(|e| {
        panic!(
            "stdout is not JSON ({e}):\n{}",
            String::from_utf8_lossy(&out.stdout)
        )
    })
}

/// The project's root folder (for tests/data and calibrations).
pub fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// A fresh temporary folder.
pub fn tempdir() -> tempfile::TempDir {
    tempfile::tempdir().expect("a temporary folder")
}
