//! Samplers: the sample generators named by a scene's `<sampler>` (Mitsuba 3's plugins).
//!
//! The [`Sampler`] trait that integrators draw from is in [`crate::sampler`]; this module
//! holds its implementations and the scene description of which one to use and how many
//! samples per pixel to take.
//!
//! Every camera sample draws from its own [`PixelSampler`], made from `(seed, pixel, sample
//! index)` alone ([`PixelSampling::for_sample`]), so that an image does not depend on the
//! number of threads, the tile order or the split into passes. The stratified samplers
//! (`stratified`, `multijitter`, `ldsampler`) also need the number of samples of the pixel,
//! known in advance: their `k`-th draw of sample `i` comes from a pattern over all the
//! pixel's samples, chosen by `(seed, pixel, k)`.

mod independent;
mod ldsampler;
mod multijitter;
mod stratified;

pub use independent::{IndependentSampler, Pcg32};

use crate::math::Vec2;
use crate::sampler::Sampler;
use independent::mix64;
use skeltrace_scene::{Object, SceneError};

/// The sampler plugins that are implemented.
pub const SUPPORTED_SAMPLERS: &[&str] = &["independent", "stratified", "multijitter", "ldsampler"];

/// The largest sample count of a stratified sampler: its strata must stay wider than the
/// `f32` spacing of numbers near 1 (`2^-24`).
pub const MAX_STRATIFIED_COUNT: u32 = 1 << 24;

/// Which pattern a pixel's samples follow (Mitsuba 3's sampler plugins).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum SamplerKind {
    /// `independent`: uniform, independent numbers.
    #[default]
    Independent,
    /// `stratified`: `r²` samples, jittered strata of `[0, 1)` and of an `r × r` grid.
    Stratified {
        /// Whether samples are jittered in their stratum (else at its centre).
        jitter: bool,
    },
    /// `multijitter`: Kensler's correlated multi-jittered sampling on an `nx × ny` grid.
    MultiJitter {
        /// Whether samples are jittered in their sub-cell (else at its centre).
        jitter: bool,
    },
    /// `ldsampler`: a scrambled (0, 2)-sequence in base 2.
    LowDiscrepancy,
}

impl SamplerKind {
    /// The plugin name.
    pub fn name(self) -> &'static str {
        match self {
            SamplerKind::Independent => "independent",
            SamplerKind::Stratified { .. } => "stratified",
            SamplerKind::MultiJitter { .. } => "multijitter",
            SamplerKind::LowDiscrepancy => "ldsampler",
        }
    }

    /// The sample count Mitsuba uses when `n` are asked for: `n` for `independent`, the next
    /// square for `stratified`, `⌈n / ⌊√n⌋⌉ · ⌊√n⌋` for `multijitter`, the next power of four
    /// (at least 4) for `ldsampler`. `n` is at most [`MAX_STRATIFIED_COUNT`] for the
    /// stratified kinds (the result then stays at most `2^24` too).
    pub fn round_sample_count(self, n: u32) -> u32 {
        match self {
            SamplerKind::Independent => n,
            SamplerKind::Stratified { .. } => stratified::grid_side(n).pow(2),
            SamplerKind::MultiJitter { .. } => {
                let (nx, ny) = multijitter::grid(n);
                nx * ny
            }
            SamplerKind::LowDiscrepancy => ldsampler::round_count(n),
        }
    }
}

/// What a scene's `<sampler>` asks for.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct SamplerDesc {
    /// The sample pattern (the plugin).
    pub kind: SamplerKind,
    /// Samples per pixel (`sample_count`, Mitsuba's default 4), already rounded as Mitsuba
    /// rounds it for `kind` ([`SamplerKind::round_sample_count`]).
    pub sample_count: u32,
    /// Seed of the random streams (`seed`, default 0).
    pub seed: u64,
}

impl Default for SamplerDesc {
    /// Mitsuba's default sampler: `independent` with 4 samples per pixel, seed 0.
    fn default() -> Self {
        Self {
            kind: SamplerKind::Independent,
            sample_count: 4,
            seed: 0,
        }
    }
}

impl SamplerDesc {
    /// Reads a `<sampler>` object: `independent`, `stratified` and `multijitter` (with
    /// `jitter`, default true), `ldsampler`; each with `sample_count` and `seed`. Other
    /// Mitsuba samplers (`orthogonal`, ...) are an error naming the supported ones.
    pub fn from_object(obj: &Object) -> Result<Self, SceneError> {
        Self::read(obj, false).map(|(desc, _)| desc)
    }

    /// [`from_object`](Self::from_object), but with `lenient` an unsupported sampler is
    /// replaced by `independent` (keeping `sample_count` and `seed`) with a warning. The
    /// warnings also say when `sample_count` was rounded, as Mitsuba warns.
    pub fn read(obj: &Object, lenient: bool) -> Result<(Self, Vec<String>), SceneError> {
        let mut warnings = Vec::new();
        let kind = match obj.plugin.as_str() {
            "independent" => SamplerKind::Independent,
            "stratified" => SamplerKind::Stratified {
                jitter: obj.bool_or("jitter", true)?,
            },
            "multijitter" => SamplerKind::MultiJitter {
                jitter: obj.bool_or("jitter", true)?,
            },
            "ldsampler" => SamplerKind::LowDiscrepancy,
            other => {
                let message = format!(
                    "unsupported sampler '{other}' (supported: {})",
                    SUPPORTED_SAMPLERS.join(", ")
                );
                if !lenient {
                    return Err(obj.error(message));
                }
                warnings.push(format!("{}: {message}; using independent", obj.loc));
                SamplerKind::Independent
            }
        };
        let defaults = Self::default();
        let max = match kind {
            SamplerKind::Independent => u32::MAX,
            _ => MAX_STRATIFIED_COUNT,
        };
        let requested = obj.int_or("sample_count", defaults.sample_count.into())?;
        let requested = u32::try_from(requested)
            .ok()
            .filter(|&n| (1..=max).contains(&n))
            .ok_or_else(|| {
                obj.property_error("sample_count", format!("expected an integer in 1..={max}"))
            })?;
        let sample_count = kind.round_sample_count(requested);
        if sample_count != requested {
            warnings.push(format!(
                "{}: {}: sample_count {requested} rounded up to {sample_count}, as Mitsuba does",
                obj.loc,
                kind.name()
            ));
        }
        let seed = obj.int_or("seed", 0)?;
        let seed = u64::try_from(seed)
            .map_err(|_| obj.property_error("seed", "expected a non-negative integer"))?;
        let desc = Self {
            kind,
            sample_count,
            seed,
        };
        Ok((desc, warnings))
    }
}

/// The sample pattern of one render: a kind and the number of samples per pixel its
/// strata are made for.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct PixelSampling {
    kind: SamplerKind,
    count: u32,
}

impl PixelSampling {
    /// The pattern of `kind` for `count` samples per pixel, rounded up as Mitsuba does
    /// ([`SamplerKind::round_sample_count`]; `count` is clamped to
    /// [`MAX_STRATIFIED_COUNT`] for the stratified kinds). A render that takes fewer samples
    /// than the rounded count gets a subset of the strata: still unbiased, since each sample
    /// alone is uniform, but not fully stratified.
    pub fn new(kind: SamplerKind, count: u32) -> Self {
        let count = match kind {
            SamplerKind::Independent => count,
            _ => count.clamp(1, MAX_STRATIFIED_COUNT),
        };
        Self {
            kind,
            count: kind.round_sample_count(count),
        }
    }

    /// Uniform, independent samples: no count needed.
    pub fn independent() -> Self {
        Self::new(SamplerKind::Independent, 1)
    }

    /// The kind of pattern.
    pub fn kind(&self) -> SamplerKind {
        self.kind
    }

    /// The samples per pixel the pattern is stratified over.
    pub fn count(&self) -> u32 {
        self.count
    }

    /// The numbers of sample `sample_index` of pixel `pixel_index` for render seed `seed`.
    /// With `independent`, the stream of [`IndependentSampler::for_sample`].
    pub fn for_sample(&self, seed: u64, pixel_index: u64, sample_index: u32) -> PixelSampler {
        PixelSampler {
            sampling: *self,
            pixel_key: mix64(seed ^ mix64(pixel_index ^ 0x5bd1_e995_0000_0000)),
            index: sample_index,
            dimension: 0,
            rng: IndependentSampler::for_sample(seed, pixel_index, sample_index.into()),
        }
    }
}

/// The numbers of one camera sample: the `k`-th draw is dimension `k` of the pixel's
/// pattern (one dimension per [`next_1d`](Sampler::next_1d) or
/// [`next_2d`](Sampler::next_2d)); jitter comes from the sample's independent stream.
#[derive(Clone, Debug)]
pub struct PixelSampler {
    sampling: PixelSampling,
    /// A hash of `(seed, pixel)` that selects the pixel's patterns.
    pixel_key: u64,
    index: u32,
    dimension: u32,
    rng: IndependentSampler,
}

impl PixelSampler {
    /// Two independent random words that select the next dimension's pattern (permutation
    /// seed, scramble); advances the dimension.
    fn next_pattern(&mut self) -> [u32; 2] {
        let h = mix64(self.pixel_key ^ mix64(u64::from(self.dimension)));
        self.dimension += 1;
        [h as u32, (h >> 32) as u32]
    }

    /// The jitter inside a stratum: uniform, or the centre without jitter.
    fn offset(&mut self, jitter: bool) -> f32 {
        if jitter {
            self.rng.next_1d()
        } else {
            0.5
        }
    }
}

impl Sampler for PixelSampler {
    fn next_1d(&mut self) -> f32 {
        let (index, n) = (self.index, self.sampling.count);
        match self.sampling.kind {
            SamplerKind::Independent => self.rng.next_1d(),
            SamplerKind::Stratified { jitter } | SamplerKind::MultiJitter { jitter } => {
                let [pattern, _] = self.next_pattern();
                stratified::sample_1d(index, n, pattern, self.offset(jitter))
            }
            SamplerKind::LowDiscrepancy => {
                let [pattern, scramble] = self.next_pattern();
                ldsampler::sample_1d(index, n, pattern, scramble)
            }
        }
    }

    fn next_2d(&mut self) -> Vec2 {
        let (index, n) = (self.index, self.sampling.count);
        let [x, y] = match self.sampling.kind {
            SamplerKind::Independent => {
                let x = self.rng.next_1d();
                [x, self.rng.next_1d()]
            }
            SamplerKind::Stratified { jitter } => {
                let [pattern, _] = self.next_pattern();
                let offset = [self.offset(jitter), self.offset(jitter)];
                stratified::sample_2d(index, stratified::grid_side(n), pattern, offset)
            }
            SamplerKind::MultiJitter { jitter } => {
                let [pattern, _] = self.next_pattern();
                let offset = [self.offset(jitter), self.offset(jitter)];
                multijitter::sample_2d(index, multijitter::grid(n), pattern, offset)
            }
            SamplerKind::LowDiscrepancy => {
                let [pattern, scramble_x] = self.next_pattern();
                let scramble_y = mix64(u64::from(pattern) << 32 | u64::from(scramble_x)) as u32;
                ldsampler::sample_2d(index, n, pattern, [scramble_x, scramble_y])
            }
        };
        Vec2::new(x, y)
    }
}

#[cfg(test)]
mod tests;
