//! Where scene and mesh files come from: the file system, or a map held in memory.
//!
//! Every read of the loader goes through a [`FileSource`], so that built-in scenes can carry
//! their meshes in memory ([`MemorySource`]) and tests need no files on disk.

use crate::SceneError;
use std::collections::HashMap;
use std::path::{Path, PathBuf};

/// Something that can return the bytes of a file named by a path.
pub trait FileSource {
    /// The whole content of the file at `path`, or [`SceneError::Io`] naming it.
    fn read(&self, path: &Path) -> Result<Vec<u8>, SceneError>;
}

/// Reads files from the file system.
#[derive(Clone, Copy, Debug, Default)]
pub struct FsSource;

impl FileSource for FsSource {
    fn read(&self, path: &Path) -> Result<Vec<u8>, SceneError> {
        std::fs::read(path).map_err(|error| SceneError::Io {
            path: path.to_path_buf(),
            error,
        })
    }
}

/// Files held in memory, keyed by path (looked up exactly as given, after [`resolve`]).
#[derive(Clone, Debug, Default)]
pub struct MemorySource {
    files: HashMap<PathBuf, Vec<u8>>,
}

impl MemorySource {
    /// An empty set of files.
    pub fn new() -> Self {
        Self::default()
    }

    /// Adds (or replaces) the file at `path`.
    pub fn insert(&mut self, path: impl Into<PathBuf>, bytes: impl Into<Vec<u8>>) {
        self.files.insert(path.into(), bytes.into());
    }

    /// Builder form of [`MemorySource::insert`].
    pub fn with(mut self, path: impl Into<PathBuf>, bytes: impl Into<Vec<u8>>) -> Self {
        self.insert(path, bytes);
        self
    }
}

impl FileSource for MemorySource {
    fn read(&self, path: &Path) -> Result<Vec<u8>, SceneError> {
        self.files.get(path).cloned().ok_or_else(|| SceneError::Io {
            path: path.to_path_buf(),
            error: std::io::Error::new(
                std::io::ErrorKind::NotFound,
                "no such file in the in-memory source",
            ),
        })
    }
}

/// The path of `filename` as written in a scene file whose directory is `base_dir`:
/// absolute names are kept, relative ones are taken relative to `base_dir` (as Mitsuba does
/// for names relative to the scene file's directory).
pub fn resolve(base_dir: &Path, filename: &str) -> PathBuf {
    let name = Path::new(filename);
    if name.is_absolute() {
        name.to_path_buf()
    } else {
        base_dir.join(name)
    }
}

/// The directory that relative names in `file` are resolved against.
pub fn base_dir(file: &Path) -> &Path {
    file.parent().unwrap_or(Path::new(""))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn memory_source_returns_what_was_inserted_and_names_missing_files() {
        let src = MemorySource::new().with("a/b.obj", b"v 0 0 0".to_vec());
        assert_eq!(src.read(Path::new("a/b.obj")).unwrap(), b"v 0 0 0");
        let err = src.read(Path::new("a/c.obj")).unwrap_err().to_string();
        assert!(err.contains("a/c.obj"), "{err}");
    }

    #[test]
    fn resolve_is_relative_to_the_base_dir_unless_absolute() {
        assert_eq!(
            resolve(Path::new("scenes/x"), "models/m.ply"),
            PathBuf::from("scenes/x/models/m.ply")
        );
        assert_eq!(
            resolve(Path::new("scenes"), "/abs/m.ply"),
            PathBuf::from("/abs/m.ply")
        );
        assert_eq!(base_dir(Path::new("scene.xml")), Path::new(""));
    }
}
