//! For tests: where the project's shared test data lives, corruptions of valid files
//! ([`corrupt`]), and the statistics of the agreement tests with Mitsuba ([`agreement`]).
//!
//! The shared folder (scenes, volumes) sits beside the repository (`../shared`), or wherever
//! `SKELTRACE_SHARED` points. Tests that need it call [`require_shared!`], which skips the
//! test with a notice on stderr when the folder is absent, so that a checkout without the
//! data still runs every other test.
#![deny(missing_docs)]

pub mod agreement;
pub mod corrupt;

use std::path::PathBuf;

/// The shared data folder, if present.
pub fn shared_dir() -> Option<PathBuf> {
    let dir = match std::env::var_os("SKELTRACE_SHARED") {
        Some(d) => PathBuf::from(d),
        None => PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../../shared"),
    };
    dir.is_dir().then_some(dir)
}

/// The path of `rel` inside the shared data folder, if the folder and the file exist.
pub fn shared_path(rel: &str) -> Option<PathBuf> {
    let path = shared_dir()?.join(rel);
    path.exists().then_some(path)
}

/// `require_shared!("scenes/corridor/scene.xml")` evaluates to the file's path, or returns
/// from the calling test with a notice when the shared data is not available.
#[macro_export]
macro_rules! require_shared {
    ($rel:expr) => {
        match $crate::shared_path($rel) {
            Some(path) => path,
            None => {
                eprintln!(
                    "skipped: shared test data '{}' not found (set SKELTRACE_SHARED)",
                    $rel
                );
                return;
            }
        }
    };
}
