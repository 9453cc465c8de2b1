//! What the end-to-end tests of the `skeltrace` binary share.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// A fresh, empty directory for one test.
pub fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("skeltrace-cli-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// Runs `skeltrace` with `args` in `cwd`, with the guide cache in `cwd/cache` (never the
/// user's).
pub fn skeltrace(args: &[&str], cwd: &Path) -> Output {
    Command::new(env!("CARGO_BIN_EXE_skeltrace"))
        .args(args)
        .current_dir(cwd)
        .env("SKELTRACE_CACHE_DIR", cwd.join("cache"))
        .output()
        .expect("cannot run skeltrace")
}
