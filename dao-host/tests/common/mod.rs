//! Running the `dao-host` binary from the package's integration tests (only a package's own
//! tests can locate its binary, through `CARGO_BIN_EXE_dao-host`).

use std::path::Path;
use std::process::{Command, Output};

/// Runs `dao-host ARGS` in `dir` and returns what it did.
pub fn dao_host(args: &[&str], dir: &Path) -> Output {
    Command::new(env!("CARGO_BIN_EXE_dao-host")).args(args).current_dir(dir).output().expect("run dao-host")
}

/// Runs `dao-host ARGS` in `dir`, asserts success and returns its stdout.
pub fn ok_bytes(args: &[&str], dir: &Path) -> Vec<u8> {
    let out = dao_host(args, dir);
    assert!(out.status.success(), "{args:?}: {}", String::from_utf8_lossy(&out.stderr));
    out.stdout
}

/// [`ok_bytes`] as text.
pub fn ok(args: &[&str], dir: &Path) -> String {
    String::from_utf8(ok_bytes(args, dir)).expect("stdout is UTF-8")
}
