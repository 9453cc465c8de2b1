//! Mitsuba 3 XML scene descriptions and mesh files for skeltrace.
//!
//! A scene file is parsed into a tree of [`Object`]s, each with its plugin kind and name
//! (`bsdf` / `"diffuse"`), its [`Properties`] and the place in the file it came from, after
//! `<default>` and `$name` substitution, `<ref>` resolution and `<include>`. Turning that
//! tree into something renderable is the renderer's job: this crate only reads files.
#![deny(missing_docs)]

mod desc;

pub use desc::{Loc, Object, ObjectKind, Properties, SceneError, Value};
