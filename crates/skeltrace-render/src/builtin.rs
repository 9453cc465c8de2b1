//! Built-in scenes, embedded in the binary: `cornell` (Bitterli's Cornell box) and
//! `corridor` (the L-shaped corridor lit around the bend), byte-identical to the shared
//! `scenes/{cornell-box,corridor}`.
//!
//! Meshes are in the returned [`MemorySource`] under their names relative to the scene, so
//! pass the XML to `skeltrace_scene::load_str` with a path that has no directory part (for
//! example [`PATH`]), and the same source to [`crate::scene::Scene::from_object`] with an
//! empty base directory.

use skeltrace_scene::MemorySource;

/// The names [`scene`] knows.
pub const NAMES: &[&str] = &["cornell", "corridor"];

/// A path to load built-in scenes under: relative names resolve against its (empty) folder.
pub const PATH: &str = "builtin.xml";

const CORNELL_XML: &str = include_str!("../scenes/cornell-box/scene.xml");
const CORRIDOR_XML: &str = include_str!("../scenes/corridor/scene.xml");
const CORRIDOR_OBJ: &str = include_str!("../scenes/corridor/corridor.obj");

/// The XML of built-in scene `name` and the files it refers to; `None` for other names.
pub fn scene(name: &str) -> Option<(&'static str, MemorySource)> {
    match name {
        "cornell" => Some((CORNELL_XML, MemorySource::new())),
        "corridor" => Some((
            CORRIDOR_XML,
            MemorySource::new().with("corridor.obj", CORRIDOR_OBJ),
        )),
        _ => None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The embedded copies equal the shared scenes (skipped where the shared data is absent).
    #[test]
    fn embedded_scenes_equal_the_shared_ones() {
        let shared = skeltrace_testdata::require_shared!("scenes");
        for (embedded, file) in [
            (CORNELL_XML, "cornell-box/scene.xml"),
            (CORRIDOR_XML, "corridor/scene.xml"),
            (CORRIDOR_OBJ, "corridor/corridor.obj"),
        ] {
            let on_disk = std::fs::read(shared.join(file)).unwrap();
            assert_eq!(embedded.as_bytes(), on_disk.as_slice(), "{file} differs");
        }
    }

    #[test]
    fn unknown_names_are_none() {
        assert!(scene("teapot").is_none());
        assert!(NAMES.iter().all(|n| scene(n).is_some()));
    }
}
