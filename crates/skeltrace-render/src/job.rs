//! A render job's setup, shared by the command line and the Python package: reading a scene
//! named on the command line (a Mitsuba 3 XML file, a bare OBJ, or a built-in scene) with
//! its camera and integrator, and settling the samples per pixel with its sampler.

use crate::builtin;
use crate::integrators::{self, PathIntegrator};
use crate::render::RenderBudget;
use crate::samplers::{SamplerKind, MAX_STRATIFIED_COUNT};
use crate::scene::{default_sensor, Scene, SceneOptions};
use crate::sensors::Camera;
use skeltrace_scene::{FileSource, FsSource, SceneError};
use std::path::{Path, PathBuf};

/// A scene ready to render, with its camera and integrator.
pub struct Loaded {
    /// The scene.
    pub scene: Scene,
    /// Its camera (the scene's sensor, or a default one looking at the whole scene).
    pub camera: Camera,
    /// What reading the camera tolerated or changed (lenient sampler, rounded count).
    pub camera_warnings: Vec<String>,
    /// The scene's path integrator (the only integrator plugin), before a direction
    /// strategy is chosen.
    pub path: PathIntegrator,
    /// The integrator's plugin name, for the sidecar.
    pub integrator_name: String,
    /// The integrator's `max_depth` (Mitsuba's meaning; −1 is unbounded), for the sidecar.
    pub max_depth: i64,
}

/// Reads `scene`: a file ending in `.obj` is a bare mesh with a default camera, any other
/// existing file a Mitsuba 3 XML scene, otherwise a built-in scene's name
/// ([`builtin::scene`]). `defines` set the scene's `<default>`s, as Mitsuba's `-D`.
pub fn load(
    scene: &str,
    defines: &[(String, String)],
    options: SceneOptions,
) -> Result<Loaded, SceneError> {
    let path = Path::new(scene);
    let is_obj = path
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("obj"));
    let built = if is_obj {
        if let Some((name, _)) = defines.first() {
            return Err(SceneError::UnusedDefine { name: name.clone() });
        }
        Scene::from_obj_file(path, &FsSource, options)?
    } else if let (false, Some((xml, source))) = (path.exists(), builtin::scene(scene)) {
        let file = PathBuf::from(format!("{scene}.xml"));
        let root = skeltrace_scene::load_str(xml, &file, defines, &source)?;
        from_tree(&root, &file, &source, options)?
    } else {
        let root = skeltrace_scene::load_file(path, defines)?;
        from_tree(&root, path, &FsSource, options)?
    };
    let (camera, camera_warnings) = match &built.sensor {
        Some(sensor) => Camera::read(sensor, options.lenient)?,
        None => Camera::read(&default_sensor(built.bounds(), path), options.lenient)?,
    };
    let (path, integrator_name, max_depth) = match &built.integrator {
        Some(obj) => {
            // Refuses what the renderer does not implement, with the list of what it does.
            integrators::from_object(obj)?;
            (
                PathIntegrator::from_object(obj)?,
                obj.plugin.clone(),
                obj.int_or("max_depth", -1)?,
            )
        }
        None => (PathIntegrator::default(), "path".to_string(), -1),
    };
    Ok(Loaded {
        scene: built,
        camera,
        camera_warnings,
        path,
        integrator_name,
        max_depth,
    })
}

fn from_tree(
    root: &skeltrace_scene::Object,
    file: &Path,
    source: &dyn FileSource,
    options: SceneOptions,
) -> Result<Scene, SceneError> {
    Scene::from_object(root, skeltrace_scene::base_dir(file), source, options)
}

/// The budget a render runs with: `requested`, or the sampler's `sample_count`, with a
/// sample count rounded up as Mitsuba rounds it for `kind`. Warnings (a rounded count, a
/// timed render falling back to independent samples) go to `warn`; an error is a count
/// above what stratified samplers take, as a one-line message.
pub fn settle_budget(
    requested: RenderBudget,
    kind: SamplerKind,
    mut warn: impl FnMut(String),
) -> Result<RenderBudget, String> {
    match requested {
        RenderBudget::Spp(n) if n > MAX_STRATIFIED_COUNT && kind != SamplerKind::Independent => {
            Err(format!(
                "--spp {n}: the {} sampler takes at most {MAX_STRATIFIED_COUNT} samples per pixel",
                kind.name()
            ))
        }
        RenderBudget::Spp(n) => {
            let rounded = kind.round_sample_count(n);
            if rounded != n {
                warn(format!(
                    "the {} sampler rounds {n} samples per pixel up to {rounded}, as Mitsuba does",
                    kind.name()
                ));
            }
            Ok(RenderBudget::Spp(rounded))
        }
        RenderBudget::Time(_) => {
            if kind != SamplerKind::Independent {
                warn(format!(
                    "the {} sampler needs the sample count in advance; --time renders with \
                     independent samples",
                    kind.name()
                ));
            }
            Ok(requested)
        }
    }
}
