//! The rendering methods that `skeltrace bench` compares, by name: each builds an
//! integrator for a scene from the scene's own path integrator (paper Sec. 5: plain path
//! tracing against skeleton guiding).
//!
//! A method's build is its preprocessing (for a guided method: the void's voxelization, its
//! skeleton, the importance points), so its time is measured here and counted in the
//! method's time by the benchmark.

use anyhow::bail;
use skeltrace_render::integrators::{Integrator, PathIntegrator};
use skeltrace_render::scene::Scene;
use std::time::{Duration, Instant};

/// The methods [`build`] knows, in the order the help lists them.
pub const METHODS: &[&str] = &["none"];

/// Settings of the methods that have any (none so far: `none` is the scene's integrator as
/// it is).
#[derive(Clone, Debug, Default)]
#[non_exhaustive]
pub struct MethodOptions {}

/// A method's integrator, ready to render, and what building it took.
pub struct Built {
    /// The integrator.
    pub integrator: Box<dyn Integrator>,
    /// Wall time of the build (the method's preprocessing).
    pub seconds: Duration,
    /// Facts about the preprocessing for the record (grid size, node count, cache hit, ...);
    /// empty for `none`.
    pub facts: serde_json::Map<String, serde_json::Value>,
}

/// The scene's own `path` integrator (Mitsuba's default one when the file has none): the
/// base every method starts from.
pub fn base_integrator(scene: &Scene) -> anyhow::Result<PathIntegrator> {
    match &scene.integrator {
        None => Ok(PathIntegrator::default()),
        Some(obj) if obj.plugin == "path" => Ok(PathIntegrator::from_object(obj)?),
        Some(obj) => bail!(
            "{}",
            obj.error(format!(
                "the methods start from a 'path' integrator, found '{}'",
                obj.plugin
            ))
        ),
    }
}

/// Whether `method` is one of [`METHODS`]; the error lists them.
pub fn check(method: &str) -> anyhow::Result<()> {
    if !METHODS.contains(&method) {
        bail!("unknown method '{method}' (known: {})", METHODS.join(", "));
    }
    Ok(())
}

/// Builds `method`'s integrator for `scene` from `base`, timing it.
///
/// `none` is `base` itself: BSDF sampling, next-event estimation and MIS, what
/// `skeltrace render` uses.
pub fn build(
    method: &str,
    _scene: &Scene,
    base: &PathIntegrator,
    _opts: &MethodOptions,
) -> anyhow::Result<Built> {
    check(method)?;
    let start = Instant::now();
    let integrator: Box<dyn Integrator> = match method {
        "none" => Box::new(base.clone()),
        _ => unreachable!("checked against METHODS"),
    };
    Ok(Built {
        integrator,
        seconds: start.elapsed(),
        facts: serde_json::Map::new(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use skeltrace_render::scene::SceneOptions;

    fn scene(integrator: &str) -> Scene {
        let xml = format!("<scene version=\"3.0.0\">{integrator}</scene>");
        let file = std::path::Path::new("bench.xml");
        let source = skeltrace_scene::MemorySource::new();
        let root = skeltrace_scene::load_str(&xml, file, &[], &source).unwrap();
        Scene::from_object(
            &root,
            std::path::Path::new(""),
            &source,
            SceneOptions::default(),
        )
        .unwrap()
    }

    #[test]
    fn every_listed_method_builds_and_others_are_refused() {
        let s = scene("");
        let base = PathIntegrator::default();
        for method in METHODS {
            build(method, &s, &base, &MethodOptions::default()).unwrap();
        }
        let err = build("skeletn", &s, &base, &MethodOptions::default()).err();
        let msg = format!("{:#}", err.unwrap());
        assert!(msg.contains("skeletn") && msg.contains("none"), "{msg}");
    }

    #[test]
    fn the_base_is_the_scenes_path_integrator() {
        let s = scene(
            "<integrator type=\"path\"><integer name=\"max_depth\" value=\"7\"/></integrator>",
        );
        assert_eq!(base_integrator(&s).unwrap().max_depth, 7);
        assert_eq!(base_integrator(&scene("")).unwrap().max_depth, u32::MAX);
    }
}
