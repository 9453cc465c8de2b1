//! Mitsuba 3 XML scene descriptions and mesh files for skeltrace.
//!
//! A scene file is parsed into a tree of [`Object`]s, each with its plugin kind and name
//! (`bsdf` / `"diffuse"`), its [`Properties`] and the place in the file it came from, after
//! `<default>` and `$name` substitution, `<ref>` resolution and `<include>`. Turning that
//! tree into something renderable is the renderer's job: this crate only reads files.
//!
//! All file access goes through a [`FileSource`] ([`FsSource`] or [`MemorySource`]).
//! Mesh files are parsed by [`obj`], [`mtl`], [`ply`] and [`serialized`] (Mitsuba's own
//! format) into [`TriangleMesh`]es.
//!
//! # Example
//!
//! ```
//! use skeltrace_scene::{load_mesh, load_str, resolve, base_dir, MemorySource, ObjectKind};
//! use std::path::Path;
//!
//! let xml = r#"<scene version="3.0.0">
//!     <default name="spp" value="16"/>
//!     <bsdf type="diffuse" id="white"/>
//!     <shape type="obj">
//!         <string name="filename" value="tri.obj"/>
//!         <ref id="white"/>
//!     </shape>
//! </scene>"#;
//! let source = MemorySource::new().with("scenes/tri.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n");
//! let path = Path::new("scenes/scene.xml");
//! let scene = load_str(xml, path, &[("spp".into(), "4".into())], &source)?;
//! let shape = scene.children_of(ObjectKind::Shape).next().unwrap();
//! let file = resolve(base_dir(&shape.loc.file), shape.string("filename")?.unwrap());
//! let mesh = load_mesh(&file, &source)?;
//! assert_eq!(mesh.len(), 1);
//! # Ok::<(), skeltrace_scene::SceneError>(())
//! ```
#![deny(missing_docs)]

mod desc;
mod mesh;
pub mod mtl;
pub mod obj;
pub mod ply;
pub mod serialized;
mod source;
mod xml;

pub use desc::{Loc, Object, ObjectKind, Properties, SceneError, Value};
pub use mesh::{load_mesh, TriangleMesh};
pub use source::{base_dir, resolve, FileSource, FsSource, MemorySource};
pub use xml::{load_file, load_str};
