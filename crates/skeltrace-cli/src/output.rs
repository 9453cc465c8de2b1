//! What the subcommands share about their outputs: checks on output paths, and printing
//! to standard output.

use anyhow::bail;
use std::io::Write;
use std::path::Path;

/// The extension of `path`, lowercased: output formats go by it, whatever its case.
pub fn extension(path: &Path) -> Option<String> {
    path.extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase)
}

/// Tells the user of something that does not stop the command, on standard error, as
/// `skeltrace: warning: {message}`.
pub fn warn(message: impl std::fmt::Display) {
    eprintln!("skeltrace: warning: {message}");
}

/// Prints `line` and a newline on standard output. Unlike `println!`, a closed pipe
/// (`skeltrace compare a b | head -1`) is an error the caller can pass up, not a panic;
/// [`is_broken_pipe`] tells `main` to end quietly then, as other Unix tools do.
pub fn print_line(line: &str) -> std::io::Result<()> {
    let mut out = std::io::stdout().lock();
    writeln!(out, "{line}")?;
    out.flush()
}

/// Whether `err` comes from writing to a pipe whose reader has gone.
pub fn is_broken_pipe(err: &anyhow::Error) -> bool {
    err.chain().any(|cause| {
        cause
            .downcast_ref::<std::io::Error>()
            .is_some_and(|e| e.kind() == std::io::ErrorKind::BrokenPipe)
    })
}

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

/// Writes `path` through a temporary file beside it, renamed into place once `write` has
/// succeeded: an error never leaves a partial file behind.
pub fn write_atomically(
    path: &Path,
    write: impl FnOnce(&mut dyn Write) -> std::io::Result<()>,
) -> anyhow::Result<()> {
    let mut tmp = path.as_os_str().to_owned();
    tmp.push(".tmp");
    let tmp = std::path::PathBuf::from(tmp);
    let result = std::fs::File::create(&tmp).and_then(|file| {
        let mut out = std::io::BufWriter::new(file);
        write(&mut out)?;
        out.flush()?;
        std::fs::rename(&tmp, path)
    });
    result.map_err(|e| {
        let _ = std::fs::remove_file(&tmp);
        anyhow::anyhow!("cannot write {}: {e}", path.display())
    })
}
