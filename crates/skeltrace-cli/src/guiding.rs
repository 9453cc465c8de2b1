//! The guiding options of `render`: which direction strategy the path tracer uses
//! ([`skeltrace_guide::methods`]), and the skeleton guide's settings.

use anyhow::bail;
use skeltrace_guide::methods::{MethodOptions, VOXELS};
use skeltrace_render::integrators::GuidingSettings;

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
    /// The skeleton guide's settings.
    #[command(flatten)]
    pub skeleton: SkeletonArgs,
}

/// Settings of the skeleton guide (`render --guiding skeleton`, `bench --methods skeleton`).
#[derive(clap::Args, Clone, Copy, Debug)]
pub struct SkeletonArgs {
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
    /// Build the skeleton guide without reading or writing the guide cache
    /// (`$SKELTRACE_CACHE_DIR`, else `$XDG_CACHE_HOME/skeltrace/guide`, else
    /// `~/.cache/skeltrace/guide`). `bench` never uses the cache: it times the whole
    /// preprocessing.
    #[arg(long)]
    pub no_cache: bool,
}

impl GuidingArgs {
    /// The name of the chosen method in [`skeltrace_guide::methods::METHODS`].
    pub fn method(&self) -> &'static str {
        match self.guiding {
            Guiding::None => "none",
            Guiding::Skeleton => "skeleton",
        }
    }
}

impl SkeletonArgs {
    /// Checks the values clap cannot.
    pub fn validate(&self) -> anyhow::Result<()> {
        self.options()
            .guiding
            .validate()
            .map_err(anyhow::Error::msg)?;
        check_voxels(self.voxels)
    }

    /// The settings [`skeltrace_guide::methods::build`] takes.
    pub fn options(&self) -> MethodOptions {
        MethodOptions {
            guiding: GuidingSettings {
                guide_prob: self.guide_prob,
                exponent: self.skeleton_strength,
            },
            voxels: self.voxels,
            use_cache: !self.no_cache,
        }
    }
}

/// `--voxels` must give a grid the skeleton can be computed on.
pub fn check_voxels(voxels: Option<usize>) -> anyhow::Result<()> {
    match voxels {
        Some(n) if !VOXELS.contains(&n) => bail!(
            "--voxels must be between {} and {}, found {n}",
            VOXELS.start(),
            VOXELS.end()
        ),
        _ => Ok(()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_guiding_choice_names_a_method() {
        for g in [Guiding::None, Guiding::Skeleton] {
            let args = GuidingArgs {
                guiding: g,
                skeleton: SkeletonArgs {
                    skeleton_strength: 2.0,
                    guide_prob: 0.5,
                    voxels: None,
                    no_cache: false,
                },
            };
            assert!(skeltrace_guide::methods::METHODS.contains(&args.method()));
        }
    }
}
