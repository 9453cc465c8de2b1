//! The rendering methods that `skeltrace bench` compares, by name: each builds an
//! integrator for a scene from the scene's own path integrator (paper Sec. 5: plain path
//! tracing against skeleton guiding).
//!
//! A method's build is its preprocessing (for a guided method: the void's voxelization, its
//! skeleton, the importance points), so its time is measured here and counted in the
//! method's time by the benchmark.

use anyhow::bail;
use skeltrace_guide::cache::{build_cached, CacheUse, GuideCache};
use skeltrace_guide::{GuideError, GuideOptions, SkeletonGuide};
use skeltrace_render::integrators::{GuidedSampling, GuidingSettings, Integrator, PathIntegrator};
use skeltrace_render::scene::Scene;
use skeltrace_render::sensors::{Camera, Sensor};
use std::sync::Arc;
use std::time::{Duration, Instant};

/// The methods [`build`] knows, in the order the help lists them.
pub const METHODS: &[&str] = &["none", "skeleton"];

/// Settings of the methods that have any (`skeleton`'s).
#[derive(Clone, Copy, Debug, Default)]
pub struct MethodOptions {
    /// The guiding lobe's probability and exponent.
    pub guiding: GuidingSettings,
    /// Voxels along the scene's longest side (`None`: automatic).
    pub voxels: Option<usize>,
    /// Whether the guide is loaded from (and stored in) the user's guide cache
    /// ([`skeltrace_guide::cache`]).
    pub use_cache: bool,
}

/// A method's integrator, ready to render, and what building it took.
pub struct Built {
    /// The integrator.
    pub integrator: Box<dyn Integrator>,
    /// Wall time of the build (the method's preprocessing).
    pub seconds: Duration,
    /// Facts about the preprocessing for the record (grid size, node count, cache hit, ...);
    /// empty for `none`.
    pub facts: serde_json::Map<String, serde_json::Value>,
    /// The skeleton guide the integrator samples toward (`skeleton` when it could be built),
    /// for pictures of it (`render --overlay`).
    pub guide: Option<Arc<SkeletonGuide>>,
}

/// Whether `method` is one of [`METHODS`]; the error lists them.
pub fn check(method: &str) -> anyhow::Result<()> {
    if !METHODS.contains(&method) {
        bail!("unknown method '{method}' (known: {})", METHODS.join(", "));
    }
    Ok(())
}

/// Builds `method`'s integrator for `scene` seen by `camera` from `base`, timing it.
///
/// `none` is `base` itself: BSDF sampling, next-event estimation and MIS. `skeleton` is
/// `base` with [`GuidedSampling`] toward the importance points of the skeleton of the
/// scene's void (paper Sec. 5); a scene it cannot guide (no light, a camera shut away from
/// every light, …) gets `base` after a warning on stderr, and the facts say why.
pub fn build(
    method: &str,
    scene: &Scene,
    camera: &Camera,
    base: &PathIntegrator,
    opts: &MethodOptions,
) -> anyhow::Result<Built> {
    check(method)?;
    opts.guiding.validate().map_err(anyhow::Error::msg)?;
    let start = Instant::now();
    let mut facts = serde_json::Map::new();
    facts.insert("method".into(), method.into());
    let mut built_guide = None;
    let integrator: Box<dyn Integrator> = match method {
        "none" => Box::new(base.clone()),
        "skeleton" => {
            let options = GuideOptions {
                voxels: opts.voxels,
                ..Default::default()
            };
            match build_guide(scene, &camera.sensor, &options, opts.use_cache) {
                Ok((guide, cache)) => {
                    for &e in &guide.report.unseen_emitters {
                        eprintln!(
                            "skeltrace: warning: no node of the void's skeleton sees emitter \
                             {e}; paths are not guided toward it"
                        );
                    }
                    skeleton_facts(&guide, &cache, &opts.guiding, &mut facts);
                    let guide = Arc::new(guide);
                    built_guide = Some(Arc::clone(&guide));
                    // With no importance point anywhere (every node sees a light, as in the
                    // Cornell box), the mixture is BSDF sampling: the plain integrator draws
                    // the same numbers and gives the same image without the lookups.
                    let guided = guide.report.guided_nodes > 0;
                    facts.insert(
                        "sampling".into(),
                        if guided { "mixture" } else { "bsdf" }.into(),
                    );
                    if guided {
                        let strategy =
                            GuidedSampling::new(guide, opts.guiding).map_err(anyhow::Error::msg)?;
                        Box::new(base.clone().with_strategy(strategy))
                    } else {
                        Box::new(base.clone())
                    }
                }
                Err(e) => {
                    eprintln!(
                        "skeltrace: warning: no skeleton guiding: {e}; rendering plain path \
                         tracing"
                    );
                    facts.insert("method".into(), "none".into());
                    facts.insert("requested".into(), "skeleton".into());
                    facts.insert("fallback_reason".into(), e.to_string().into());
                    Box::new(base.clone())
                }
            }
        }
        _ => unreachable!("checked against METHODS"),
    };
    Ok(Built {
        integrator,
        seconds: start.elapsed(),
        facts,
        guide: built_guide,
    })
}

/// The skeleton guide of `scene` seen by `sensor`, through the user's guide cache when
/// `use_cache` (warnings about the cache, which never stop the build, go to stderr).
pub fn build_guide(
    scene: &Scene,
    sensor: &Sensor,
    options: &GuideOptions,
    use_cache: bool,
) -> Result<(SkeletonGuide, CacheUse), GuideError> {
    let cache = use_cache.then(GuideCache::from_env).flatten();
    if use_cache && cache.is_none() {
        eprintln!(
            "skeltrace: warning: no folder for the guide cache (set SKELTRACE_CACHE_DIR, \
             XDG_CACHE_HOME or HOME); building the guide without it"
        );
    }
    let (guide, used) = build_cached(scene, sensor, options, cache.as_ref())?;
    for warning in &used.warnings {
        eprintln!("skeltrace: warning: guide cache: {warning}");
    }
    Ok((guide, used))
}

/// What the skeleton guide's preprocessing found, for the sidecar and the benchmark.
fn skeleton_facts(
    guide: &SkeletonGuide,
    cache: &CacheUse,
    settings: &GuidingSettings,
    facts: &mut serde_json::Map<String, serde_json::Value>,
) {
    let r = &guide.report;
    let light_nodes: Vec<_> = r
        .light_nodes
        .iter()
        .map(|&(e, n)| serde_json::json!({"emitter": e, "node": n}))
        .collect();
    let timings: serde_json::Map<_, _> = r
        .timings
        .iter()
        .map(|(k, v)| ((*k).to_string(), serde_json::json!(v)))
        .collect();
    let json = serde_json::json!({
        "guide_prob": settings.guide_prob,
        "skeleton_strength": settings.exponent,
        "voxels": r.grid.iter().max(),
        "grid": r.grid,
        "voxel_size": r.voxel_size,
        "void_voxels": r.void_voxels,
        "nodes": r.nodes,
        "edges": r.edges,
        "squares": r.squares,
        "cycles": r.cycles,
        "guided_nodes": r.guided_nodes,
        "light_nodes": light_nodes,
        "preprocessing_s": r.seconds(),
        "cache": cache.state.name(),
        "cache_file": cache.path,
        "timings_s": timings,
    });
    if let serde_json::Value::Object(map) = json {
        facts.extend(map);
    }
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
        let camera = Camera::from_object(&skeltrace_render::scene::default_sensor(
            s.bounds(),
            std::path::Path::new("bench.xml"),
        ))
        .unwrap();
        let opts = MethodOptions::default();
        for method in METHODS {
            build(method, &s, &camera, &base, &opts).unwrap();
        }
        let err = build("skeletn", &s, &camera, &base, &opts).err();
        let msg = format!("{:#}", err.unwrap());
        assert!(msg.contains("skeletn") && msg.contains("none"), "{msg}");
    }
}
