//! The guiding options shared by `render` (and the commands that render): which direction
//! strategy the path tracer uses, and the skeleton guide's preprocessing.

use anyhow::bail;
use skeltrace_guide::{GuideOptions, SkeletonGuide};
use skeltrace_render::integrators::{GuidedSampling, GuidingSettings, Integrator, PathIntegrator};
use skeltrace_render::scene::Scene;
use skeltrace_render::sensors::Camera;
use std::sync::Arc;
use std::time::Instant;

/// How paths choose their next direction.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Guiding {
    /// BSDF sampling with next-event estimation and MIS (Mitsuba's `path`).
    None,
    /// A mixture of BSDF sampling and a lobe toward the importance point of the skeleton of
    /// the scene's void (paper Sec. 5).
    Skeleton,
}

/// Options of the guided path tracer.
#[derive(clap::Args, Clone, Debug)]
pub struct GuidingArgs {
    /// Direction sampling: none (BSDF sampling, as Mitsuba's path) or skeleton.
    #[arg(long, value_enum, default_value_t = Guiding::None)]
    pub guiding: Guiding,
    /// Exponent s of the guiding lobe (s+1)/2π cos^s: larger is narrower.
    #[arg(long, value_name = "S", default_value_t = GuidingSettings::default().exponent)]
    pub skeleton_strength: f32,
    /// Probability c of sampling the guiding lobe instead of the BSDF, in [0, 1).
    #[arg(long, value_name = "C", default_value_t = GuidingSettings::default().guide_prob)]
    pub guide_prob: f32,
    /// Voxels along the scene's longest side for the void's skeleton (default: 128, fewer
    /// when the grid would exceed 2^19 voxels).
    #[arg(long, value_name = "N")]
    pub voxels: Option<usize>,
}

/// An integrator ready to render, with what preparing it found.
pub struct Prepared {
    /// The integrator.
    pub integrator: Box<dyn Integrator>,
    /// Facts for the sidecar: the method, its settings, the preprocessing's figures.
    pub facts: serde_json::Value,
    /// Seconds spent preparing (the skeleton's preprocessing), to count in a time budget.
    pub seconds: f64,
}

impl GuidingArgs {
    /// Checks the values clap cannot.
    pub fn validate(&self) -> anyhow::Result<()> {
        self.settings().validate().map_err(anyhow::Error::msg)?;
        Self::check_voxels(self.voxels)
    }

    /// `--voxels` must give a grid the skeleton can be computed on.
    pub fn check_voxels(voxels: Option<usize>) -> anyhow::Result<()> {
        match voxels {
            Some(n) if !(2..=2048).contains(&n) => {
                bail!("--voxels must be between 2 and 2048, found {n}")
            }
            _ => Ok(()),
        }
    }

    fn settings(&self) -> GuidingSettings {
        GuidingSettings {
            guide_prob: self.guide_prob,
            exponent: self.skeleton_strength,
        }
    }

    /// The path integrator `base` with the chosen strategy. A scene that cannot be guided
    /// (no light, a camera inside geometry, …) is rendered with plain path tracing after a
    /// warning on stderr, which the facts record.
    pub fn prepare(&self, scene: &Scene, camera: &Camera, base: PathIntegrator) -> Prepared {
        let start = Instant::now();
        let plain = |facts: serde_json::Value| Prepared {
            integrator: Box::new(base.clone()),
            facts,
            seconds: start.elapsed().as_secs_f64(),
        };
        if self.guiding == Guiding::None {
            return plain(serde_json::json!({ "method": "none" }));
        }
        let options = GuideOptions {
            voxels: self.voxels,
            ..Default::default()
        };
        let guide = match SkeletonGuide::build(scene, &camera.sensor, &options) {
            Ok(guide) => guide,
            Err(e) => {
                eprintln!(
                    "skeltrace: warning: no skeleton guiding: {e}; rendering plain path tracing"
                );
                return plain(serde_json::json!({
                    "method": "none",
                    "requested": "skeleton",
                    "fallback_reason": e.to_string(),
                }));
            }
        };
        for &e in &guide.report.unseen_emitters {
            eprintln!("skeltrace: warning: no node of the void's skeleton sees emitter {e}; paths are not guided toward it");
        }
        let facts = self.skeleton_facts(&guide);
        let strategy =
            GuidedSampling::new(Arc::new(guide), self.settings()).expect("settings validated");
        Prepared {
            integrator: Box::new(base.with_strategy(strategy)),
            facts,
            seconds: start.elapsed().as_secs_f64(),
        }
    }

    fn skeleton_facts(&self, guide: &SkeletonGuide) -> serde_json::Value {
        let r = &guide.report;
        serde_json::json!({
            "method": "skeleton",
            "guide_prob": self.guide_prob,
            "skeleton_strength": self.skeleton_strength,
            "voxels": r.grid.iter().max(),
            "grid": r.grid,
            "voxel_size": r.voxel_size,
            "void_voxels": r.void_voxels,
            "nodes": r.nodes,
            "edges": r.edges,
            "cycles": r.cycles,
            "squares": r.squares,
            "guided_nodes": r.guided_nodes,
            "light_nodes": r.light_nodes.iter().map(|&(e, n)| serde_json::json!({"emitter": e, "node": n})).collect::<Vec<_>>(),
            "preprocessing_s": r.seconds(),
            "timings_s": r.timings.iter().map(|(k, v)| ((*k).to_string(), serde_json::json!(v))).collect::<serde_json::Map<_, _>>(),
        })
    }
}
