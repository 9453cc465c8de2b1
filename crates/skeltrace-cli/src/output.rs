//! Checks on output paths shared by the subcommands.

use anyhow::bail;
use std::path::Path;

/// The output's directory must exist: checked before computing, the write checks the rest.
pub fn check_output_dir(output: &Path) -> anyhow::Result<()> {
    let dir = match output.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    if !dir.is_dir() {
        bail!(
            "{}: cannot write: directory {} does not exist",
            output.display(),
            dir.display()
        );
    }
    Ok(())
}
