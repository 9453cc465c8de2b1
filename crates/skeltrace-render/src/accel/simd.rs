//! The SIMD level of the hot tracing code, chosen at run time.
//!
//! The default build targets x86-64-v2 (`.cargo/config.toml`), so that a binary runs on any
//! x86-64 CPU of the last fifteen years. The wide BVH's queries (packet setup, traversal,
//! box and triangle tests) are compiled once more per level, each in a function with that
//! level's target features, and an accelerator picks one when it is built ([`Dispatch`]):
//! one predictable branch and one call per query or packet, outside the traversal loop.
//! Embree is asked for kernels of the same level (its `max_isa`). Every level gives the same
//! bits: the lane code uses IEEE operations only, never fused multiply-adds.
//!
//! `SKELTRACE_SIMD=baseline|avx2|avx512` forces a level (for tests of every path, and for
//! timing them); unset, the best level the CPU runs is used. A level the CPU lacks is an
//! error ([`SimdError`]), never an illegal instruction.

use super::wide::lanes::{Isa, Portable};
use std::sync::OnceLock;

/// The environment variable that forces a [`SimdLevel`].
pub const SIMD_ENV: &str = "SKELTRACE_SIMD";

/// An instruction-set level of the hot tracing code.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum SimdLevel {
    /// The build's own target (x86-64-v2: SSE4.2 by default); eight lanes as two SSE
    /// vectors. Runs on every CPU the binary runs on.
    Baseline,
    /// x86-64-v3: AVX2, FMA (never used for arithmetic: results stay bit-identical), BMI1/2,
    /// LZCNT, MOVBE; eight lanes in one AVX register.
    Avx2,
    /// x86-64-v4: AVX2's set plus AVX-512 F, BW, CD, DQ and VL (32 vector registers and
    /// mask registers for the same eight lanes).
    Avx512,
}

impl SimdLevel {
    /// Every level, lowest first.
    pub const ALL: [SimdLevel; 3] = [SimdLevel::Baseline, SimdLevel::Avx2, SimdLevel::Avx512];

    /// The name used by [`SIMD_ENV`].
    pub fn name(self) -> &'static str {
        match self {
            SimdLevel::Baseline => "baseline",
            SimdLevel::Avx2 => "avx2",
            SimdLevel::Avx512 => "avx512",
        }
    }

    /// Whether this CPU (and operating system) runs the level.
    pub fn is_supported(self) -> bool {
        match self {
            SimdLevel::Baseline => true,
            #[cfg(target_arch = "x86_64")]
            SimdLevel::Avx2 => {
                is_x86_feature_detected!("avx2")
                    && is_x86_feature_detected!("fma")
                    && is_x86_feature_detected!("bmi1")
                    && is_x86_feature_detected!("bmi2")
                    && is_x86_feature_detected!("lzcnt")
                    && is_x86_feature_detected!("movbe")
            }
            #[cfg(target_arch = "x86_64")]
            SimdLevel::Avx512 => {
                SimdLevel::Avx2.is_supported()
                    && is_x86_feature_detected!("avx512f")
                    && is_x86_feature_detected!("avx512bw")
                    && is_x86_feature_detected!("avx512cd")
                    && is_x86_feature_detected!("avx512dq")
                    && is_x86_feature_detected!("avx512vl")
            }
            #[cfg(not(target_arch = "x86_64"))]
            _ => false,
        }
    }

    /// The highest level this CPU runs.
    pub fn best() -> SimdLevel {
        let supported = SimdLevel::ALL.into_iter().filter(|l| l.is_supported());
        supported.max().unwrap_or(SimdLevel::Baseline)
    }

    /// The level asked for by [`SIMD_ENV`] (read once per process), else [`SimdLevel::best`].
    pub fn selected() -> Result<SimdLevel, SimdError> {
        static SELECTED: OnceLock<Result<SimdLevel, SimdError>> = OnceLock::new();
        SELECTED
            .get_or_init(|| match std::env::var(SIMD_ENV) {
                Ok(value) if !value.is_empty() => Self::checked(&value),
                _ => Ok(Self::best()),
            })
            .clone()
    }

    /// The level named `value`, if the CPU runs it.
    fn checked(value: &str) -> Result<SimdLevel, SimdError> {
        let level: SimdLevel = value.parse()?;
        if level.is_supported() {
            Ok(level)
        } else {
            Err(SimdError::Unsupported {
                level,
                best: Self::best(),
            })
        }
    }
}

impl std::fmt::Display for SimdLevel {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

impl std::str::FromStr for SimdLevel {
    type Err = SimdError;

    fn from_str(s: &str) -> Result<Self, SimdError> {
        SimdLevel::ALL
            .into_iter()
            .find(|l| l.name() == s)
            .ok_or_else(|| SimdError::Unknown(s.to_string()))
    }
}

/// Why a [`SimdLevel`] cannot be used.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[non_exhaustive]
pub enum SimdError {
    /// [`SIMD_ENV`] names no level.
    #[error("{SIMD_ENV}={0}: unknown SIMD level (expected baseline, avx2 or avx512)")]
    Unknown(String),
    /// The CPU lacks the instructions of the level asked for.
    #[error("{SIMD_ENV}={level}: this CPU does not run {level} code (its best level is {best})")]
    Unsupported {
        /// The level asked for.
        level: SimdLevel,
        /// The best level the CPU runs.
        best: SimdLevel,
    },
}

/// Code generic over the instruction set, run by [`Dispatch::run`] at the chosen level. Its
/// `run` and everything it calls on the hot path must be `#[inline(always)]`: only inlined
/// code is compiled with the level's target features.
pub(crate) trait Kernel {
    /// What the kernel returns.
    type Output;

    /// The work, with the lanes of `isa`.
    fn run<I: Isa>(self, isa: I) -> Self::Output;
}

/// A [`SimdLevel`] that this CPU runs (checked when made): the dispatcher.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct Dispatch(SimdLevel);

impl Dispatch {
    /// The dispatcher for `level`, if the CPU runs it.
    pub fn new(level: SimdLevel) -> Result<Self, SimdError> {
        if level.is_supported() {
            Ok(Self(level))
        } else {
            Err(SimdError::Unsupported {
                level,
                best: SimdLevel::best(),
            })
        }
    }

    /// The dispatcher for [`SimdLevel::selected`].
    #[cfg(test)]
    pub fn selected() -> Result<Self, SimdError> {
        SimdLevel::selected().map(Self)
    }

    /// The level.
    pub fn level(self) -> SimdLevel {
        self.0
    }

    /// `kernel` at this level.
    #[inline(always)]
    pub fn run<K: Kernel>(self, kernel: K) -> K::Output {
        match self.0 {
            SimdLevel::Baseline => kernel.run(Portable),
            // SAFETY: `Dispatch::new` checked that the CPU runs the level.
            #[cfg(target_arch = "x86_64")]
            SimdLevel::Avx2 => unsafe { x86::avx2(kernel) },
            // SAFETY: as above.
            #[cfg(target_arch = "x86_64")]
            SimdLevel::Avx512 => unsafe { x86::avx512(kernel) },
            #[cfg(not(target_arch = "x86_64"))]
            _ => unreachable!("only the baseline level is supported off x86-64"),
        }
    }
}

/// The entry points compiled for each x86-64 level: the kernel is inlined into them.
#[cfg(target_arch = "x86_64")]
mod x86 {
    use super::Kernel;
    use crate::accel::wide::lanes::Avx2;

    /// `kernel` compiled for x86-64-v3.
    ///
    /// # Safety
    /// The CPU must run [`SimdLevel::Avx2`](super::SimdLevel::Avx2).
    #[target_feature(enable = "avx2,fma,bmi1,bmi2,lzcnt,movbe")]
    pub unsafe fn avx2<K: Kernel>(kernel: K) -> K::Output {
        // SAFETY: the caller guarantees AVX2.
        kernel.run(unsafe { Avx2::new_unchecked() })
    }

    /// `kernel` compiled for x86-64-v4.
    ///
    /// # Safety
    /// The CPU must run [`SimdLevel::Avx512`](super::SimdLevel::Avx512).
    #[target_feature(
        enable = "avx2,fma,bmi1,bmi2,lzcnt,movbe,avx512f,avx512bw,avx512cd,avx512dq,avx512vl"
    )]
    pub unsafe fn avx512<K: Kernel>(kernel: K) -> K::Output {
        // SAFETY: the caller guarantees AVX-512, which includes AVX2.
        kernel.run(unsafe { Avx2::new_unchecked() })
    }
}

/// A dispatcher for every level this CPU runs, lowest first (for tests that compare them).
#[cfg(test)]
pub(crate) fn supported_dispatches() -> impl Iterator<Item = Dispatch> {
    SimdLevel::ALL
        .into_iter()
        .filter_map(|l| Dispatch::new(l).ok())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Names round-trip; unknown names and levels the CPU lacks are errors naming the
    /// variable; the baseline always runs, and the best level is supported.
    #[test]
    fn levels_parse_and_check() {
        for level in SimdLevel::ALL {
            assert_eq!(level.name().parse::<SimdLevel>(), Ok(level));
        }
        let unknown = SimdLevel::checked("sse9").unwrap_err();
        assert_eq!(unknown, SimdError::Unknown("sse9".into()));
        assert!(unknown
            .to_string()
            .starts_with("SKELTRACE_SIMD=sse9: unknown"));
        assert!(SimdLevel::Baseline.is_supported() && SimdLevel::best().is_supported());
        for level in SimdLevel::ALL {
            match SimdLevel::checked(level.name()) {
                Ok(l) => assert!(l == level && level <= SimdLevel::best()),
                Err(e) => {
                    assert!(!level.is_supported() && level > SimdLevel::best(), "{e}");
                    assert!(Dispatch::new(level).is_err());
                    assert!(e.to_string().contains("does not run"), "{e}");
                }
            }
        }
        assert_eq!(
            Dispatch::new(SimdLevel::best()).unwrap().level(),
            SimdLevel::best()
        );
    }
}
