//! The rendering methods, by name: each builds an integrator for a scene from the scene's
//! own path integrator (paper Sec. 5: plain path tracing against skeleton guiding, with the
//! choices of NOTES §7). The command line's `render`, `bench` and `scene-skeleton` and the
//! Python package's `render` are shells over this module.
//!
//! A method's build is its preprocessing (for a guided method: the void's voxelization, its
//! skeleton, the importance points, or their load from the guide cache), so [`build`] times
//! it, for the caller to count in the method's time. Nothing here prints: what a user should
//! hear of (an emitter no node sees, a scene that cannot be guided, a cache that cannot be
//! used) comes back as warnings, and the facts of the preprocessing come back as JSON for
//! the render's record.
//!
//! ```
//! use skeltrace_guide::methods::{check, METHODS};
//!
//! assert_eq!(METHODS, ["none", "skeleton"]);
//! assert!(check("skeleton").is_ok());
//! let err = check("skeletn").unwrap_err();
//! assert_eq!(err.to_string(), "unknown method 'skeletn' (known: none, skeleton)");
//! ```

use crate::cache::{build_cached, CacheUse, GuideCache};
use crate::{GuideError, GuideOptions, SkeletonGuide};
use skeltrace_render::integrators::{GuidedSampling, GuidingSettings, Integrator, PathIntegrator};
use skeltrace_render::scene::Scene;
use skeltrace_render::sensors::{Camera, Sensor};
use std::ops::RangeInclusive;
use std::sync::Arc;
use std::time::{Duration, Instant};

/// The methods [`build`] knows, in the order the help lists them: `none` (plain path
/// tracing, as Mitsuba's `path`) and `skeleton` (paper Sec. 5).
pub const METHODS: &[&str] = &["none", "skeleton"];

/// The voxel counts along the scene's longest side that [`build`] accepts in
/// [`MethodOptions::voxels`] (the command line's `--voxels`, Python's `voxels=`).
pub const VOXELS: RangeInclusive<usize> = 2..=2048;

/// Settings of the methods that have any (`skeleton`'s).
#[derive(Clone, Copy, Debug, Default)]
pub struct MethodOptions {
    /// The guiding lobe's probability and exponent.
    pub guiding: GuidingSettings,
    /// Voxels along the scene's longest side (`None`: automatic, [`GuideOptions::grid`]).
    pub voxels: Option<usize>,
    /// Whether the guide is loaded from (and stored in) the user's guide cache
    /// ([`crate::cache`]).
    pub use_cache: bool,
}

/// Why [`build`] (or [`check`]) refused a method; a scene that cannot be guided is no
/// error (the method falls back to plain path tracing, with a warning).
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum MethodError {
    /// The name is none of [`METHODS`]; the message lists them.
    #[error("unknown method '{0}' (known: {known})", known = METHODS.join(", "))]
    Unknown(String),
    /// Guiding settings that [`GuidingSettings::validate`] refuses (a probability outside
    /// `[0, 1)`, a negative or infinite exponent); the message is its own.
    #[error("{0}")]
    Settings(String),
    /// A grid size outside [`VOXELS`].
    #[error(
        "the guide's grid must have between {lo} and {hi} voxels along the scene's longest \
         side, found {0}",
        lo = VOXELS.start(),
        hi = VOXELS.end()
    )]
    Voxels(usize),
}

/// A method's integrator, ready to render, and what building it took.
pub struct Built {
    /// The integrator.
    pub integrator: Box<dyn Integrator>,
    /// Wall time of the build (the method's preprocessing).
    pub seconds: Duration,
    /// Facts about the preprocessing for the record (grid size, node count, cache hit, ...):
    /// `method` always, and for `skeleton` what [`build`] documents.
    pub facts: serde_json::Map<String, serde_json::Value>,
    /// The skeleton guide the integrator samples toward (`skeleton` when it could be built),
    /// for pictures of it (`render --overlay`).
    pub guide: Option<Arc<SkeletonGuide>>,
    /// What the user should be told, in the order it happened, without a prefix: the
    /// guide cache's troubles, emitters no node sees, the reason for falling back to plain
    /// path tracing.
    pub warnings: Vec<String>,
}

impl std::fmt::Debug for Built {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Built")
            .field("seconds", &self.seconds)
            .field("facts", &self.facts)
            .field("guide", &self.guide)
            .field("warnings", &self.warnings)
            .finish_non_exhaustive()
    }
}

/// Whether `method` is one of [`METHODS`]; the error lists them.
pub fn check(method: &str) -> Result<(), MethodError> {
    if METHODS.contains(&method) {
        Ok(())
    } else {
        Err(MethodError::Unknown(method.to_string()))
    }
}

/// Builds `method`'s integrator for `scene` seen by `camera` from `base`, timing it.
///
/// `none` is `base` itself: BSDF sampling, next-event estimation and MIS. `skeleton` is
/// `base` with [`GuidedSampling`] toward the importance points of the skeleton of the
/// scene's void (paper Sec. 5), built through the guide cache when `opts.use_cache`
/// ([`build_guide`]).
///
/// The facts of `skeleton` are those of the sidecar's `guiding`: `method`, `sampling`
/// (`mixture`, or `bsdf` when no node has an importance point, as in a convex room, where
/// the plain integrator gives the same image without the lookups), the settings
/// (`guide_prob`, `skeleton_strength`), the grid (`voxels`, `grid`, `voxel_size`,
/// `void_voxels`), the skeleton (`nodes`, `edges`, `squares`, `cycles`, `guided_nodes`,
/// `light_nodes`), `preprocessing_s` with `timings_s` per stage, and `cache` (`hit`, `miss`
/// or `off`) with `cache_file`. A scene it cannot guide (no light, a camera shut away from
/// every light, ...) gets `base` after a warning; its facts then say `method: none`,
/// `requested: skeleton` and the `fallback_reason`.
///
/// # Errors
///
/// [`MethodError::Unknown`] for a name not in [`METHODS`], [`MethodError::Settings`] for
/// settings [`GuidingSettings::validate`] refuses and [`MethodError::Voxels`] for a grid
/// size outside [`VOXELS`] (both checked for every method).
pub fn build(
    method: &str,
    scene: &Scene,
    camera: &Camera,
    base: &PathIntegrator,
    opts: &MethodOptions,
) -> Result<Built, MethodError> {
    check(method)?;
    opts.guiding.validate().map_err(MethodError::Settings)?;
    if let Some(n) = opts.voxels.filter(|n| !VOXELS.contains(n)) {
        return Err(MethodError::Voxels(n));
    }
    let start = Instant::now();
    let mut facts = serde_json::Map::new();
    facts.insert("method".into(), method.into());
    let mut warnings = Vec::new();
    let mut built_guide = None;
    let integrator: Box<dyn Integrator> = match method {
        "none" => Box::new(base.clone()),
        "skeleton" => {
            let options = GuideOptions {
                voxels: opts.voxels,
                ..Default::default()
            };
            let (result, cache_warnings) =
                build_guide(scene, &camera.sensor, &options, opts.use_cache);
            warnings.extend(cache_warnings);
            match result {
                Ok((guide, cache)) => {
                    for &e in &guide.report.unseen_emitters {
                        warnings.push(format!(
                            "no node of the void's skeleton sees emitter {e}; paths are not \
                             guided toward it"
                        ));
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
                        let strategy = GuidedSampling::new(guide, opts.guiding)
                            .map_err(MethodError::Settings)?;
                        Box::new(base.clone().with_strategy(strategy))
                    } else {
                        Box::new(base.clone())
                    }
                }
                Err(e) => {
                    warnings.push(format!(
                        "no skeleton guiding: {e}; rendering plain path tracing"
                    ));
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
        warnings,
    })
}

/// The skeleton guide of `scene` seen by `sensor`, through the user's guide cache
/// ([`GuideCache::from_env`]) when `use_cache`, with the warnings to tell the user whether
/// or not the guide could be built.
///
/// The warnings (a missing cache folder, a damaged cache file rebuilt, a guide that could
/// not be stored, ...) never stop the build: the guide is right all the same.
pub fn build_guide(
    scene: &Scene,
    sensor: &Sensor,
    options: &GuideOptions,
    use_cache: bool,
) -> (Result<(SkeletonGuide, CacheUse), GuideError>, Vec<String>) {
    let mut warnings = Vec::new();
    let cache = use_cache.then(GuideCache::from_env).flatten();
    if use_cache && cache.is_none() {
        warnings.push(
            "no folder for the guide cache (set SKELTRACE_CACHE_DIR, XDG_CACHE_HOME or HOME); \
             building the guide without it"
                .to_string(),
        );
    }
    let result = build_cached(scene, sensor, options, cache.as_ref());
    if let Ok((_, used)) = &result {
        warnings.extend(used.warnings.iter().map(|w| format!("guide cache: {w}")));
    }
    (result, warnings)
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

    fn scene(body: &str) -> Scene {
        let xml = format!("<scene version=\"3.0.0\">{body}</scene>");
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

    fn camera(s: &Scene) -> Camera {
        Camera::from_object(&skeltrace_render::scene::default_sensor(
            s.bounds(),
            std::path::Path::new("bench.xml"),
        ))
        .unwrap()
    }

    #[test]
    fn every_listed_method_builds_and_others_are_refused() {
        // An empty scene: `skeleton` cannot be guided and falls back, with a warning.
        let s = scene("");
        let base = PathIntegrator::default();
        let camera = camera(&s);
        let opts = MethodOptions::default();
        for method in METHODS {
            let built = build(method, &s, &camera, &base, &opts).unwrap();
            assert_eq!(built.facts["method"], "none", "{method}");
            assert!(built.guide.is_none(), "{method}");
            if *method == "none" {
                assert!(built.warnings.is_empty(), "{:?}", built.warnings);
            } else {
                assert_eq!(built.facts["requested"], "skeleton");
                assert_eq!(built.warnings.len(), 1, "{:?}", built.warnings);
                let w = &built.warnings[0];
                assert!(w.starts_with("no skeleton guiding: ") && !w.contains("skeltrace:"));
            }
        }
        let err = build("skeletn", &s, &camera, &base, &opts).unwrap_err();
        assert!(matches!(err, MethodError::Unknown(_)), "{err:?}");
        let msg = err.to_string();
        assert!(
            msg.contains("skeletn") && msg.contains("none, skeleton"),
            "{msg}"
        );
    }

    #[test]
    fn skeleton_guides_the_corridor_and_records_its_preprocessing() {
        let defines = [("res".to_string(), "8".to_string())];
        let loaded =
            skeltrace_render::job::load("corridor", &defines, SceneOptions::default()).unwrap();
        let opts = MethodOptions {
            voxels: Some(40),
            ..Default::default()
        };
        let built = build(
            "skeleton",
            &loaded.scene,
            &loaded.camera,
            &loaded.path,
            &opts,
        )
        .unwrap();
        assert!(built.warnings.is_empty(), "{:?}", built.warnings);
        let f = &built.facts;
        assert_eq!(f["method"], "skeleton");
        assert_eq!(f["sampling"], "mixture");
        assert_eq!(f["voxels"], 40);
        assert_eq!(f["cache"], "off");
        assert!(f["cache_file"].is_null());
        assert_eq!(f["guide_prob"], GuidingSettings::default().guide_prob);
        let guide = built.guide.as_ref().unwrap();
        assert_eq!(f["nodes"], guide.report.nodes);
        assert!(guide.report.guided_nodes > 0);
        let pre = f["preprocessing_s"].as_f64().unwrap();
        assert!(pre > 0.0 && pre <= built.seconds.as_secs_f64());
    }

    #[test]
    fn bad_settings_are_refused_for_every_method() {
        let s = scene("");
        let (base, camera) = (PathIntegrator::default(), camera(&s));
        for guiding in [
            GuidingSettings {
                guide_prob: 1.0,
                ..Default::default()
            },
            GuidingSettings {
                exponent: -1.0,
                ..Default::default()
            },
        ] {
            let opts = MethodOptions {
                guiding,
                ..Default::default()
            };
            for method in METHODS {
                let err = build(method, &s, &camera, &base, &opts).unwrap_err();
                assert!(matches!(err, MethodError::Settings(_)), "{method}: {err:?}");
            }
        }
        for voxels in [0, 1, 2049] {
            let opts = MethodOptions {
                voxels: Some(voxels),
                ..Default::default()
            };
            for method in METHODS {
                let err = build(method, &s, &camera, &base, &opts).unwrap_err();
                assert!(
                    matches!(err, MethodError::Voxels(n) if n == voxels),
                    "{err:?}"
                );
                assert!(err.to_string().contains("between 2 and 2048"), "{err}");
            }
        }
    }
}
