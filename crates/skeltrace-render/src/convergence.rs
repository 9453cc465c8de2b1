//! Convergence of a progressive render against a reference image: the error at
//! checkpoints, and the time each error threshold is first reached. This is how the paper
//! compares path tracing with skeleton guiding (its Fig. 7; NOTES §8): the time to an 8-bit
//! MSE of 100 and of 40.
//!
//! A method's clock starts before its integrator is built, so that the preprocessing of a
//! guided method (voxelization, skeleton, importance points) counts in its times. Measuring
//! the error is not rendering: the time spent developing the film and comparing it is left
//! out of the clock.

use crate::image_io::RgbImage;
use crate::metrics::{rel_mse, SizeMismatch, Srgb8Reference};
use crate::render::{render, PassReport, Radiance, RenderBudget, RenderSettings};
use crate::sensors::Camera;
use std::ops::ControlFlow;
use std::sync::atomic::AtomicBool;
use std::time::{Duration, Instant};

/// The error of a render at one point of its progress.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Checkpoint {
    /// Seconds since the method started, its preprocessing included.
    pub seconds: f64,
    /// Samples per pixel rendered.
    pub spp: u32,
    /// The paper's 8-bit sRGB MSE against the reference ([`crate::metrics::srgb8_mse`]).
    pub mse8: f64,
    /// Relative MSE of the linear values ([`crate::metrics::rel_mse`]).
    pub relmse: f64,
}

/// A reference image, with its 8-bit codes prepared for repeated measurements.
#[derive(Clone, Debug)]
pub struct Reference {
    image: RgbImage,
    codes: Srgb8Reference,
}

impl Reference {
    /// Prepares `image` as the reference.
    pub fn new(image: RgbImage) -> Self {
        let codes = Srgb8Reference::new(&image.data);
        Self { image, codes }
    }

    /// Width and height of the reference.
    pub fn size(&self) -> (u32, u32) {
        (self.image.width, self.image.height)
    }

    /// The errors of `image`, a render of `spp` samples per pixel at `seconds`.
    pub fn measure(
        &self,
        image: &RgbImage,
        seconds: f64,
        spp: u32,
    ) -> Result<Checkpoint, SizeMismatch> {
        Ok(Checkpoint {
            seconds,
            spp,
            mse8: self.codes.mse(&image.data)?,
            relmse: rel_mse(&image.data, &self.image.data)?,
        })
    }
}

/// The first checkpoint at or below an 8-bit MSE of `threshold`: where a method first
/// reaches it.
pub fn first_reaching(checkpoints: &[Checkpoint], threshold: f64) -> Option<&Checkpoint> {
    checkpoints.iter().find(|c| c.mse8 <= threshold)
}

/// When to measure: after the first pass, then each time the sample count has grown by a
/// factor `growth` (at least one sample per pixel more), so that a curve over thousands of
/// samples per pixel takes a few hundred measurements, each at most `growth` − 1 later (in
/// samples) than the moment a threshold was crossed.
#[derive(Clone, Copy, Debug)]
pub struct Schedule {
    growth: f64,
    next: u32,
}

impl Schedule {
    /// A schedule growing by `growth` (> 1).
    pub fn new(growth: f64) -> Self {
        Self { growth, next: 1 }
    }

    /// Whether a measurement is due at `spp` samples per pixel; if so, the next one is set.
    pub fn due(&mut self, spp: u32) -> bool {
        if spp < self.next {
            return false;
        }
        let grown = (f64::from(spp) * self.growth).ceil();
        self.next = (grown.min(f64::from(u32::MAX)) as u32).max(spp.saturating_add(1));
        true
    }
}

/// How long to render and when to stop.
#[derive(Clone, Copy, Debug)]
pub struct Plan {
    /// Seconds the method spent before its first pass (building its integrator).
    pub start_seconds: f64,
    /// Stop after the first pass that ends past this (measured) time, the start included.
    pub max_time: Duration,
    /// Stop at the first checkpoint at or below this 8-bit MSE (the lowest threshold).
    pub target_mse8: f64,
    /// Growth factor of the checkpoint [`Schedule`].
    pub growth: f64,
    /// Seed of the sample streams.
    pub seed: u64,
}

/// A reference whose size is not that of the image measured against it.
#[derive(Clone, Copy, Debug, PartialEq, Eq, thiserror::Error)]
#[error("the reference is {}x{} pixels, the image {}x{}", reference.0, reference.1, image.0, image.1)]
pub struct ReferenceSize {
    /// Width and height of the rendered image.
    pub image: (u32, u32),
    /// Width and height of the reference.
    pub reference: (u32, u32),
}

/// The result of [`converge`].
#[derive(Clone, Debug)]
pub struct Convergence {
    /// The checkpoints in order; the last one is the state at the end.
    pub checkpoints: Vec<Checkpoint>,
    /// Whether `cancel` stopped the render before the plan did.
    pub cancelled: bool,
}

/// Renders `camera`'s image with `radiance` in passes of one sample per pixel
/// (independent samples, since the final count is unknown), measures it against
/// `reference` on `plan`'s [`Schedule`] and after the last pass, and stops once the target
/// is reached or the time is up. `on_checkpoint` sees each checkpoint as it is measured
/// (for progress). Runs on the current rayon thread pool.
///
/// The reference must be as large as the camera's image (its crop window).
pub fn converge<R: Radiance + ?Sized>(
    camera: &Camera,
    radiance: &R,
    reference: &Reference,
    plan: &Plan,
    cancel: &AtomicBool,
    on_checkpoint: &mut dyn FnMut(&Checkpoint),
) -> Result<Convergence, ReferenceSize> {
    let image = camera.film.image_size();
    if image != reference.size() {
        return Err(ReferenceSize {
            image,
            reference: reference.size(),
        });
    }
    let mut settings = RenderSettings::new(RenderBudget::Time(Duration::MAX));
    settings.seed = plan.seed;
    let mut schedule = Schedule::new(plan.growth);
    let mut checkpoints = Vec::new();
    // Time spent measuring, taken off the render's clock.
    let mut measuring = Duration::ZERO;
    let mut on_pass = |report: &PassReport| {
        let seconds = plan.start_seconds + (report.elapsed - measuring).as_secs_f64();
        let time_up = seconds >= plan.max_time.as_secs_f64();
        if !(schedule.due(report.spp) || time_up) {
            return ControlFlow::Continue(());
        }
        let start = Instant::now();
        let checkpoint = reference
            .measure(&report.film.develop(), seconds, report.spp)
            .expect("the sizes were checked");
        measuring += start.elapsed();
        on_checkpoint(&checkpoint);
        checkpoints.push(checkpoint);
        if time_up || checkpoint.mse8 <= plan.target_mse8 {
            ControlFlow::Break(())
        } else {
            ControlFlow::Continue(())
        }
    };
    let rendered = render(camera, radiance, &settings, cancel, &mut on_pass);
    let cancelled = cancel.load(std::sync::atomic::Ordering::Relaxed);
    Ok(Convergence {
        checkpoints,
        cancelled: rendered.cancelled && cancelled,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::film::{FilmDesc, Filter};
    use crate::math::{Mat4, Ray, Spectrum};
    use crate::sampler::Sampler;
    use crate::samplers::SamplerDesc;
    use crate::sensors::PerspectiveSensor;

    fn camera(width: u32, height: u32) -> Camera {
        let film = FilmDesc::new(width, height, Filter::default_box());
        Camera {
            sensor: PerspectiveSensor::new(Mat4::IDENTITY, 1.0, film.aspect(), 1e-2, 1e4).into(),
            film,
            sampler: SamplerDesc::default(),
        }
    }

    /// A noisy estimate of a constant 0.5: each sample 0 or 1.
    fn coin(_: &Ray, s: &mut dyn Sampler) -> Spectrum {
        Spectrum::splat(if s.next_1d() < 0.5 { 0.0 } else { 1.0 })
    }

    fn grey(width: u32, height: u32) -> Reference {
        let mut image = RgbImage::new(width, height);
        image.data.fill([0.5; 3]);
        Reference::new(image)
    }

    fn plan(max_time: Duration, target_mse8: f64) -> Plan {
        Plan {
            start_seconds: 0.0,
            max_time,
            target_mse8,
            growth: 1.1,
            seed: 3,
        }
    }

    fn run(cam: &Camera, reference: &Reference, plan: &Plan) -> Convergence {
        let cancel = AtomicBool::new(false);
        converge(cam, &coin, reference, plan, &cancel, &mut |_| {}).unwrap()
    }

    /// Measurements come at every sample count up to 1/(growth − 1), then geometrically
    /// spaced, never more than a factor `growth` (rounded up) apart.
    #[test]
    fn the_schedule_grows_geometrically() {
        let mut s = Schedule::new(1.25);
        let due: Vec<u32> = (1..=1000).filter(|&spp| s.due(spp)).collect();
        assert_eq!(&due[..5], &[1, 2, 3, 4, 5]);
        for w in due.windows(2) {
            assert_eq!(w[1], (f64::from(w[0]) * 1.25).ceil() as u32, "{w:?}");
        }
        assert_eq!(due.len(), 27);
        // Counts jumping past several due points take one measurement.
        let mut s = Schedule::new(2.0);
        assert!(s.due(10) && !s.due(19) && s.due(25) && s.due(50));
    }

    #[test]
    fn first_reaching_is_the_first_checkpoint_at_or_below() {
        let c = |spp, mse8| Checkpoint {
            seconds: f64::from(spp),
            spp,
            mse8,
            relmse: 0.0,
        };
        let curve = [
            c(1, 300.0),
            c(2, 120.0),
            c(3, 90.0),
            c(4, 110.0),
            c(5, 40.0),
        ];
        assert_eq!(first_reaching(&curve, 100.0), Some(&curve[2]));
        assert_eq!(first_reaching(&curve, 40.0), Some(&curve[4]));
        assert_eq!(first_reaching(&curve, 39.9), None);
        assert_eq!(first_reaching(&curve, 300.0), Some(&curve[0]));
    }

    /// Against a constant reference, the MSE of a mean of n coin flips falls like 1/n: the
    /// curve falls, and it stops at the first checkpoint under the target.
    #[test]
    fn it_stops_at_the_target_with_a_falling_curve() {
        let cam = camera(24, 16);
        let target = 150.0;
        let result = run(&cam, &grey(24, 16), &plan(Duration::from_secs(60), target));
        let curve = &result.checkpoints;
        assert!(!result.cancelled);
        let last = curve.last().unwrap();
        assert!(last.mse8 <= target);
        assert!(curve[..curve.len() - 1].iter().all(|c| c.mse8 > target));
        assert_eq!(first_reaching(curve, target), Some(last));
        // One coin flip is 0 or 1: codes 0 or 255 against 188 (sRGB of 0.5).
        let first = curve[0];
        assert_eq!(first.spp, 1);
        assert!(first.mse8 > 60.0f64.powi(2), "{first:?}");
        assert!(curve
            .windows(2)
            .all(|w| w[1].spp > w[0].spp && w[1].seconds >= w[0].seconds));
        assert!(last.relmse < first.relmse);
    }

    /// The time is up after the first pass when the preprocessing has used it all; the
    /// final state is measured, with the start counted in.
    #[test]
    fn preprocessing_counts_in_the_time() {
        let cam = camera(8, 8);
        let mut p = plan(Duration::from_secs(5), 0.0);
        p.start_seconds = 7.0;
        let result = run(&cam, &grey(8, 8), &p);
        assert_eq!(result.checkpoints.len(), 1);
        let only = result.checkpoints[0];
        assert_eq!(only.spp, 1);
        assert!(only.seconds >= 7.0 && only.seconds < 8.0, "{only:?}");
    }

    /// A short time budget ends with a checkpoint past it, even between scheduled ones.
    #[test]
    fn the_last_checkpoint_is_the_end_of_the_time() {
        let cam = camera(16, 16);
        let max = Duration::from_millis(150);
        let result = run(&cam, &grey(16, 16), &plan(max, 0.0));
        let last = result.checkpoints.last().unwrap();
        assert!(last.seconds >= max.as_secs_f64(), "{last:?}");
        let before = &result.checkpoints[..result.checkpoints.len() - 1];
        assert!(before.iter().all(|c| c.seconds < max.as_secs_f64()));
    }

    #[test]
    fn a_reference_of_another_size_is_refused() {
        let cancel = AtomicBool::new(false);
        let p = plan(Duration::from_secs(1), 0.0);
        let err = converge(&camera(8, 8), &coin, &grey(8, 9), &p, &cancel, &mut |_| {});
        let expected = ReferenceSize {
            image: (8, 8),
            reference: (8, 9),
        };
        assert_eq!(err.unwrap_err(), expected);
    }
}
