//! Mitsuba 3 XML scene descriptions and mesh files for skeltrace.
//!
//! A scene file is parsed into a tree of [`Object`]s, each with its plugin kind and name
//! (`bsdf` / `"diffuse"`), its [`Properties`] and the place in the file it came from, after
//! `<default>` and `$name` substitution, `<ref>` resolution and `<include>`. Turning that
//! tree into something renderable is the renderer's job: this crate only reads files.
//!
//! All file access goes through a [`FileSource`] ([`FsSource`] or [`MemorySource`]).
#![deny(missing_docs)]

mod desc;
mod source;
mod xml;

pub use desc::{Loc, Object, ObjectKind, Properties, SceneError, Value};
pub use source::{base_dir, resolve, FileSource, FsSource, MemorySource};
pub use xml::{load_file, load_str};
