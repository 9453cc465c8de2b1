//! Progressive rendering: passes of a few samples per pixel over tiles, in parallel.
//!
//! The image is reproducible: each camera sample draws from its own stream keyed by
//! `(seed, pixel, sample index)` ([`PixelSampling::for_sample`], with the pattern of the
//! camera's `<sampler>`), tiles are splatted
//! into their own [`ImageBlock`]s and merged in a fixed order, so the same seed and sample
//! count give the same bits for any number of threads. Pixels are keyed and tiles cut in
//! the full frame ([`FilmDesc::pixel_index`], [`FilmDesc::sample_tiles`]), so a crop window
//! renders the very samples of the full frame in the same order: with `sample_border` (on
//! both), a crop equals that window of the full render bit for bit; without it, so do the
//! pixels whose filter footprint stays in the window.
//!
//! Within a tile, the camera samples of blocks of 4×4 pixels are handed to the estimator
//! ([`Radiance`]) [`PACKET`] at a time, pixel by pixel, so that the integrator can trace
//! neighbouring, hence similar, rays together.
//!
//! The stratified samplers (`stratified`, `multijitter`, `ldsampler`) spread a pixel's
//! samples over strata made for the whole sample count, so they need it in advance: an spp
//! budget of `n` stratifies over `n` (rounded up as Mitsuba rounds it; the caller should ask
//! for the rounded count, else the last strata are left out), and a time budget, whose count
//! is unknown, falls back to `independent` samples ([`RenderSettings::sampling`]).
//!
//! [`FilmDesc::pixel_index`]: crate::film::FilmDesc::pixel_index
//! [`FilmDesc::sample_tiles`]: crate::film::FilmDesc::sample_tiles

use crate::accel::PACKET;
use crate::film::{Film, ImageBlock, PixelRect};
use crate::integrators::Integrator;
use crate::math::{Ray, Spectrum, Vec2};
use crate::sampler::Sampler;
use crate::samplers::{PixelSampler, PixelSampling, SamplerKind};
use crate::scene::Scene;
use crate::sensors::Camera;
use rayon::prelude::*;
use std::ops::{ControlFlow, Range};
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

/// When to stop rendering.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum RenderBudget {
    /// After this many samples per pixel.
    Spp(u32),
    /// After the first pass that ends past this much time (at least one pass is rendered).
    Time(Duration),
}

/// About how many camera samples a pass of [`RenderSettings::pass_size`] takes: a few
/// seconds of work at most on one core, so that progress is reported often enough.
pub const PASS_SAMPLES: u64 = 1 << 22;

/// How to render.
#[derive(Clone, Copy, Debug)]
pub struct RenderSettings {
    /// When to stop.
    pub budget: RenderBudget,
    /// Samples per pixel of each pass (the last pass of an spp budget may take fewer).
    pub spp_per_pass: u32,
    /// Seed of the sample streams.
    pub seed: u64,
    /// Side of the square tiles rendered in parallel, in pixels.
    pub tile_size: u32,
}

impl RenderSettings {
    /// Settings for `budget` with one sample per pass, seed 0 and 32-pixel tiles.
    pub fn new(budget: RenderBudget) -> Self {
        Self {
            budget,
            spp_per_pass: 1,
            seed: 0,
            tile_size: 32,
        }
    }

    /// Samples per pixel of each pass for a render of `pixels` pixels under this budget,
    /// with a checkpoint image every `checkpoint_every` samples per pixel: under an spp
    /// budget, about [`PASS_SAMPLES`] camera samples per pass (at least 1 spp), fewer when
    /// checkpoints need a divisor of their interval; under a time budget, 1 (the time is
    /// checked after each pass).
    ///
    /// Fewer, larger passes cost less: each pass ends with the threads waiting for the last
    /// tile, then merges the blocks on one thread. A pass's samples of a pixel are also
    /// traced together (see the [module documentation](self)).
    pub fn pass_size(&self, pixels: u64, checkpoint_every: Option<u32>) -> u32 {
        let RenderBudget::Spp(n) = self.budget else {
            return 1;
        };
        let target = (PASS_SAMPLES / pixels.max(1)).clamp(1, u64::from(n)) as u32;
        match checkpoint_every {
            Some(k) => (1..=target.min(k)).rev().find(|d| k % d == 0).unwrap_or(1),
            None => target,
        }
    }

    /// The sample pattern a render of `kind`'s sampler uses under this budget: `kind`
    /// stratified over the spp budget, or `independent` under a time budget (the count that
    /// stratification needs is then unknown).
    pub fn sampling(&self, kind: SamplerKind) -> PixelSampling {
        match self.budget {
            RenderBudget::Spp(n) => PixelSampling::new(kind, n),
            RenderBudget::Time(_) => PixelSampling::independent(),
        }
    }
}

/// The state after a pass, given to the pass callback.
#[derive(Debug)]
pub struct PassReport<'a> {
    /// Everything accumulated so far.
    pub film: &'a Film,
    /// Samples per pixel accumulated so far.
    pub spp: u32,
    /// Time since rendering started.
    pub elapsed: Duration,
}

/// A finished (or interrupted) render.
#[derive(Debug)]
pub struct Rendered {
    /// The accumulated samples of all completed passes.
    pub film: Film,
    /// Samples per pixel in `film`.
    pub spp: u32,
    /// Wall-clock rendering time.
    pub elapsed: Duration,
    /// Whether `cancel` (or the callback) stopped the render before its budget.
    pub cancelled: bool,
}

/// Bytes that [`render`] allocates for `camera`'s image (its crop window), plus the developed image and one
/// encoded copy of it that writing it out needs: the film's `f64` sums (40 B per pixel), one
/// pass of tile blocks with their filter borders ([`ImageBlock::bytes_per_pixel`]), and
/// 12 + 12 B per pixel for the RGB image and its copy. The scene is not counted. Callers compare it
/// with the memory available before rendering, since the allocations happen at once.
pub fn peak_memory_estimate(camera: &Camera, settings: &RenderSettings) -> u64 {
    let (width, height) = camera.film.image_size();
    let border = u64::from(camera.film.filter.border_size());
    let blocks: u64 = camera
        .film
        .sample_tiles(settings.tile_size)
        .iter()
        .map(|r| (u64::from(r.width) + 2 * border) * (u64::from(r.height) + 2 * border))
        .sum();
    let pixels = u64::from(width) * u64::from(height);
    pixels * (40 + 12 + 12) + blocks * ImageBlock::bytes_per_pixel(&camera.film.filter)
}

/// Renders `camera`'s image with `radiance`, the estimate of the radiance arriving along a
/// camera ray (an integrator's `li`), on the current rayon thread pool.
///
/// After each pass, `on_pass` sees the accumulated film (to write checkpoints or show
/// progress) and may stop the render with `ControlFlow::Break`. Setting `cancel` (from a
/// Ctrl-C handler) stops it too: the pass in flight is dropped, so that the film always holds
/// exactly `spp` samples per pixel.
pub fn render<R: Radiance + ?Sized>(
    camera: &Camera,
    radiance: &R,
    settings: &RenderSettings,
    cancel: &AtomicBool,
    on_pass: &mut dyn FnMut(&PassReport) -> ControlFlow<()>,
) -> Rendered {
    let start = Instant::now();
    let mut film = Film::new(camera.film);
    let tiles = camera.film.sample_tiles(settings.tile_size);
    let per_pass = settings.spp_per_pass.max(1);
    let sampling = settings.sampling(camera.sampler.kind);
    let mut spp = 0;
    let mut cancelled = false;
    loop {
        let pass_spp = match settings.budget {
            RenderBudget::Spp(n) if spp >= n => break,
            RenderBudget::Spp(n) => per_pass.min(n - spp),
            RenderBudget::Time(t) if spp > 0 && start.elapsed() >= t => break,
            RenderBudget::Time(_) => per_pass,
        };
        let samples = spp..spp + pass_spp;
        let blocks: Option<Vec<ImageBlock>> = tiles
            .par_iter()
            .map(|&rect| {
                let go = !cancel.load(Ordering::Relaxed);
                go.then(|| {
                    let streams = Streams {
                        sampling,
                        seed: settings.seed,
                        samples: samples.clone(),
                    };
                    render_tile(camera, &film, rect, &streams, radiance)
                })
            })
            .collect();
        let Some(blocks) = blocks else {
            cancelled = true;
            break;
        };
        for block in &blocks {
            film.merge(block);
        }
        spp += pass_spp;
        let report = PassReport {
            film: &film,
            spp,
            elapsed: start.elapsed(),
        };
        if on_pass(&report).is_break() || cancel.load(Ordering::Relaxed) {
            cancelled = !matches!(settings.budget, RenderBudget::Spp(n) if spp >= n);
            break;
        }
    }
    Rendered {
        film,
        spp,
        elapsed: start.elapsed(),
        cancelled,
    }
}

/// Which samples a pass takes, and from which streams.
struct Streams {
    sampling: PixelSampling,
    seed: u64,
    samples: Range<u32>,
}

/// What a render estimates at its camera samples, a packet of them at a time.
pub trait Radiance: Sync {
    /// `out[i]`: an estimate of the radiance arriving along camera ray `rays[i]`, drawing
    /// from `samplers[i]`, for at most [`PACKET`] rays (the three slices are as long).
    fn radiance(&self, rays: &[Ray], samplers: &mut [PixelSampler], out: &mut [Spectrum]);
}

/// A per-ray estimator, applied ray by ray.
impl<F> Radiance for F
where
    F: Fn(&Ray, &mut dyn Sampler) -> Spectrum + Sync,
{
    fn radiance(&self, rays: &[Ray], samplers: &mut [PixelSampler], out: &mut [Spectrum]) {
        for ((ray, sampler), o) in rays.iter().zip(samplers).zip(out) {
            *o = self(ray, sampler);
        }
    }
}

/// An integrator's estimate in a scene, packets traced together
/// ([`Integrator::li_packet`]).
pub struct SceneRadiance<'a> {
    /// The scene.
    pub scene: &'a Scene,
    /// The estimator.
    pub integrator: &'a dyn Integrator,
}

impl Radiance for SceneRadiance<'_> {
    fn radiance(&self, rays: &[Ray], samplers: &mut [PixelSampler], out: &mut [Spectrum]) {
        self.integrator.li_packet(self.scene, rays, samplers, out);
    }
}

/// Side of the square blocks of pixels whose samples are estimated together: packets of
/// neighbouring pixels trace similar rays (Mitsuba's LLVM variant gets the same coherence
/// from its pixel-major sample order).
const PACKET_BLOCK: i32 = 4;

/// Takes the pass's samples of every pixel of `rect` into a new block, [`PACKET`] samples
/// at a time, from blocks of [`PACKET_BLOCK`]² pixels.
fn render_tile<R: Radiance + ?Sized>(
    camera: &Camera,
    film: &Film,
    rect: PixelRect,
    streams: &Streams,
    radiance: &R,
) -> ImageBlock {
    let mut block = film.block(rect);
    let mut packet = CameraSamples::default();
    let (width, height) = (camera.film.width, camera.film.height);
    let inv_size = Vec2::new(1.0 / width as f32, 1.0 / height as f32);
    let lens = camera.sensor.needs_aperture_sample();
    for (x, y) in pixels_by_block(rect) {
        let pixel = camera.film.pixel_index(x, y);
        for s in streams.samples.clone() {
            let mut sampler = streams.sampling.for_sample(streams.seed, pixel, s);
            let p = Vec2::new(x as f32, y as f32) + sampler.next_2d();
            // Mitsuba's aperture sample when the sensor has none to draw.
            let aperture = if lens {
                sampler.next_2d()
            } else {
                Vec2::splat(0.5)
            };
            let ray = camera.sensor.sample_ray(p * inv_size, aperture);
            packet.push(p, ray, sampler);
            if packet.rays.len() == PACKET {
                packet.estimate(radiance, &mut block);
            }
        }
    }
    packet.estimate(radiance, &mut block);
    block
}

/// The pixels of `rect` block by block ([`PACKET_BLOCK`]² pixels, row by row in each).
/// Blocks are aligned in the full frame, so that a crop window's tiles take their pixels'
/// samples in the full frame's order (and give its bits).
fn pixels_by_block(rect: PixelRect) -> impl Iterator<Item = (i32, i32)> {
    let (x_end, y_end) = (rect.x0 + rect.width as i32, rect.y0 + rect.height as i32);
    let aligned = |v: i32| v.div_euclid(PACKET_BLOCK) * PACKET_BLOCK;
    let step = PACKET_BLOCK as usize;
    let blocks = (aligned(rect.y0)..y_end).step_by(step).flat_map(move |by| {
        (aligned(rect.x0)..x_end)
            .step_by(step)
            .map(move |bx| (bx, by))
    });
    blocks.flat_map(move |(bx, by)| {
        (by.max(rect.y0)..(by + PACKET_BLOCK).min(y_end)).flat_map(move |y| {
            (bx.max(rect.x0)..(bx + PACKET_BLOCK).min(x_end)).map(move |x| (x, y))
        })
    })
}

/// Camera samples waiting to be estimated together.
#[derive(Default)]
struct CameraSamples {
    /// Film positions.
    points: Vec<Vec2>,
    rays: Vec<Ray>,
    samplers: Vec<PixelSampler>,
}

impl CameraSamples {
    fn push(&mut self, p: Vec2, ray: Ray, sampler: PixelSampler) {
        self.points.push(p);
        self.rays.push(ray);
        self.samplers.push(sampler);
    }

    /// Estimates the waiting samples, splats them into `block` and empties the list.
    fn estimate<R: Radiance + ?Sized>(&mut self, radiance: &R, block: &mut ImageBlock) {
        let mut out = [Spectrum::ZERO; PACKET];
        let out = &mut out[..self.rays.len()];
        radiance.radiance(&self.rays, &mut self.samplers, out);
        for (p, l) in self.points.iter().zip(out.iter()) {
            block.put(*p, *l);
        }
        self.points.clear();
        self.rays.clear();
        self.samplers.clear();
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::film::{FilmDesc, Filter};
    use crate::math::{Mat4, Vec3};
    use crate::samplers::{Pcg32, SamplerDesc};
    use crate::sensors::{PerspectiveSensor, Sensor, ThinLensSensor};

    fn camera(width: u32, height: u32, filter: Filter) -> Camera {
        let film = FilmDesc::new(width, height, filter);
        Camera {
            sensor: PerspectiveSensor::new(Mat4::IDENTITY, 1.0, film.aspect(), 1e-2, 1e4).into(),
            film,
            sampler: SamplerDesc::default(),
        }
    }

    /// A radiance that depends on the ray and on several sampler draws, so that any change
    /// in the streams or in the ray shows up.
    fn noisy(ray: &Ray, sampler: &mut dyn Sampler) -> Spectrum {
        let a = sampler.next_1d();
        let b = sampler.next_2d();
        Vec3::new(a, b.x * (1.0 + ray.d.x), b.y + ray.d.y.abs())
    }

    fn run(cam: &Camera, settings: &RenderSettings, threads: usize) -> Rendered {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        let cancel = AtomicBool::new(false);
        pool.install(|| {
            render(cam, &noisy, settings, &cancel, &mut |_| {
                ControlFlow::Continue(())
            })
        })
    }

    fn crop(film: FilmDesc, x0: i32, y0: i32, width: u32, height: u32, border: bool) -> Camera {
        let mut cam = camera(film.width, film.height, film.filter);
        cam.film.crop = PixelRect {
            x0,
            y0,
            width,
            height,
        };
        cam.film.sample_border = border;
        cam
    }

    /// A crop window renders that window of the full frame. With `sample_border` (on both
    /// renders), every pixel equals the full render's bit for bit; without it, every pixel
    /// whose filter footprint stays in the window (or runs off the frame) does, while the
    /// pixels along an inner edge of the window miss the samples beyond it, as in Mitsuba.
    /// Random windows, several filters and tile sizes, 1 to 3 threads.
    #[test]
    fn crops_are_windows_of_the_full_render() {
        let mut rng = Pcg32::new(17, 3);
        let filters = [
            (Filter::Gaussian { stddev: 0.5 }, 8),
            (Filter::Tent { radius: 1.0 }, 5),
            (Filter::default_box(), 16),
            (Filter::Tent { radius: 2.6 }, 7),
        ];
        for (filter, tile) in filters {
            let (w, h) = (29, 21);
            let mut settings = RenderSettings::new(RenderBudget::Spp(3));
            settings.spp_per_pass = 2;
            settings.tile_size = tile;
            let full = |border| {
                run(
                    &crop(FilmDesc::new(w, h, filter), 0, 0, w, h, border),
                    &settings,
                    2,
                )
            };
            let full = [false, true].map(|border| full(border).film.develop());
            let b = filter.border_size() as i32;
            let mut edge_differs = false;
            for trial in 0..6 {
                let x0 = (rng.next_f32() * (w - 1) as f32) as i32;
                let y0 = (rng.next_f32() * (h - 1) as f32) as i32;
                let cw = 1 + (rng.next_f32() * (w as i32 - x0) as f32) as u32;
                let ch = 1 + (rng.next_f32() * (h as i32 - y0) as f32) as u32;
                let (cw, ch) = (cw.min(w - x0 as u32), ch.min(h - y0 as u32));
                for border in [false, true] {
                    let cam = crop(FilmDesc::new(w, h, filter), x0, y0, cw, ch, border);
                    let img = run(&cam, &settings, 1 + trial % 3).film.develop();
                    assert_eq!((img.width, img.height), (cw, ch));
                    let reference = &full[usize::from(border)];
                    for (j, i) in (0..ch).flat_map(|j| (0..cw).map(move |i| (j, i))) {
                        let (x, y) = (x0 + i as i32, y0 + j as i32);
                        let inside = |v: i32, lo: i32, n: u32, extent: u32| {
                            (v - b >= lo || lo == 0)
                                && (v + b < lo + n as i32 || lo + n as i32 == extent as i32)
                        };
                        let footprint_in = inside(x, x0, cw, w) && inside(y, y0, ch, h);
                        let same = img.pixel(i, j) == reference.pixel(x as u32, y as u32);
                        if border || footprint_in {
                            assert!(same, "{filter:?} crop ({x0}, {y0}, {cw}, {ch}) border {border}: pixel ({x}, {y})");
                        }
                        edge_differs |= !same;
                    }
                }
            }
            // The default box reaches beyond its pixel only within 1e-5 of the edge.
            if filter != Filter::default_box() {
                assert!(edge_differs, "{filter:?}: no crop edge missed a sample");
            }
        }
    }

    /// A radiance that depends on the ray only, smoothly.
    fn sky(ray: &Ray, _: &mut dyn Sampler) -> Spectrum {
        Vec3::new(ray.d.x.abs(), 0.5 + ray.d.y, 1.0 + 0.1 * ray.o.x)
    }

    /// A thin lens whose aperture shrinks to zero renders the pinhole image (the lens
    /// sample it draws moves the rays by at most the radius); a wide one does not.
    #[test]
    fn a_vanishing_aperture_renders_the_pinhole_image() {
        let pinhole = camera(24, 16, Filter::Gaussian { stddev: 0.5 });
        let Sensor::Perspective(p) = pinhole.sensor else {
            unreachable!()
        };
        let settings = RenderSettings::new(RenderBudget::Spp(4));
        let cancel = AtomicBool::new(false);
        let image = |cam: &Camera| {
            render(cam, &sky, &settings, &cancel, &mut |_| {
                ControlFlow::Continue(())
            })
            .film
            .develop()
        };
        let reference = image(&pinhole);
        let max_diff = |radius: f32| {
            let lens = Camera {
                sensor: Sensor::ThinLens(ThinLensSensor::new(p, radius, 3.0)),
                ..pinhole
            };
            image(&lens)
                .data
                .iter()
                .zip(&reference.data)
                .flat_map(|(a, b)| (0..3).map(move |c| (a[c] - b[c]).abs()))
                .fold(0.0f32, f32::max)
        };
        assert!(max_diff(0.0) < 1e-5 && max_diff(1e-6) < 1e-5);
        assert!(max_diff(0.5) > 1e-2);
    }

    #[test]
    fn same_seed_gives_the_same_bits_for_any_thread_count() {
        let cam = camera(37, 23, Filter::Gaussian { stddev: 0.5 });
        let mut settings = RenderSettings::new(RenderBudget::Spp(5));
        settings.spp_per_pass = 2;
        settings.tile_size = 8;
        settings.seed = 42;
        let one = run(&cam, &settings, 1).film.develop();
        assert_eq!(one, run(&cam, &settings, 3).film.develop());
        settings.seed = 43;
        assert_ne!(one, run(&cam, &settings, 3).film.develop());
    }

    /// Samples are keyed by their index, not by their pass: splitting them differently into
    /// passes or tiles changes only the rounding of the sums.
    #[test]
    fn the_image_does_not_depend_on_passes_or_tiles() {
        let cam = camera(20, 12, Filter::Tent { radius: 1.0 });
        let mut a = RenderSettings::new(RenderBudget::Spp(6));
        a.tile_size = 5;
        let mut b = a;
        b.spp_per_pass = 4;
        b.tile_size = 16;
        let (ia, ib) = (run(&cam, &a, 2), run(&cam, &b, 2));
        assert_eq!((ia.spp, ib.spp), (6, 6));
        for (pa, pb) in ia.film.develop().data.iter().zip(ib.film.develop().data) {
            for c in 0..3 {
                assert!((pa[c] - pb[c]).abs() <= 1e-5 * pb[c].abs().max(1.0));
            }
        }
    }

    /// Block order visits every pixel of a rectangle once, whatever its offset and size.
    #[test]
    fn block_order_visits_each_pixel_once() {
        for (x0, y0, width, height) in [(0, 0, 32, 32), (-3, 5, 7, 1), (13, -2, 1, 9), (2, 3, 0, 4)]
        {
            let rect = PixelRect {
                x0,
                y0,
                width,
                height,
            };
            let mut seen: Vec<(i32, i32)> = pixels_by_block(rect).collect();
            seen.sort_unstable();
            let mut all: Vec<(i32, i32)> = (y0..y0 + height as i32)
                .flat_map(|y| (x0..x0 + width as i32).map(move |x| (x, y)))
                .collect();
            all.sort_unstable();
            assert_eq!(seen, all, "{rect:?}");
        }
    }

    /// Passes take about `PASS_SAMPLES` samples, within the budget, and divide the
    /// checkpoint interval; time budgets render one sample per pass.
    #[test]
    fn pass_sizes_fit_the_budget_and_the_checkpoints() {
        let spp = |n| RenderSettings::new(RenderBudget::Spp(n));
        for (n, pixels, every) in [
            (16, 256 * 256, None),
            (1000, 256 * 256, None),
            (1000, 4096 * 4096, None),
            (7, 1, None),
            (1000, 256 * 256, Some(24)),
            (1000, 256 * 256, Some(7)),
            (64, 100, Some(1)),
        ] {
            let k = spp(n).pass_size(pixels, every);
            assert!(k >= 1 && k <= n, "{k} for {n} spp");
            if let Some(every) = every {
                assert_eq!(every % k, 0, "{k} does not divide {every}");
            }
            let samples = u64::from(k) * pixels;
            assert!(samples <= PASS_SAMPLES.max(pixels), "{samples} samples");
            // As large as allowed: one more sample per pixel would break a bound.
            let bigger_fits = u64::from(k + 1) * pixels <= PASS_SAMPLES
                && k < n
                && every.is_none_or(|e| e % (k + 1) == 0);
            assert!(!bigger_fits, "{k} could be {}", k + 1);
        }
        let timed = RenderSettings::new(RenderBudget::Time(Duration::from_secs(1)));
        assert_eq!(timed.pass_size(16, None), 1);
    }

    /// With a box filter each pixel is the mean of its own uniform draws: the image mean is
    /// ½ and the spread across pixels is that of a mean of `spp` uniforms, 1/(12·spp). Shared
    /// or correlated streams between pixels or samples would shrink or inflate the spread.
    #[test]
    fn pixels_average_independent_samples() {
        let cam = camera(64, 48, Filter::default_box());
        let spp = 16;
        let cancel = AtomicBool::new(false);
        let uniform = |_: &Ray, s: &mut dyn Sampler| Spectrum::splat(s.next_1d());
        let r = render(
            &cam,
            &uniform,
            &RenderSettings::new(RenderBudget::Spp(spp)),
            &cancel,
            &mut |_| ControlFlow::Continue(()),
        );
        let values: Vec<f64> = r
            .film
            .develop()
            .data
            .iter()
            .map(|p| f64::from(p[0]))
            .collect();
        let n = values.len() as f64;
        let mean = values.iter().sum::<f64>() / n;
        let var = values.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1.0);
        let expected_var = 1.0 / (12.0 * f64::from(spp));
        assert!(
            (mean - 0.5).abs() < 4.0 * (expected_var / n).sqrt(),
            "{mean}"
        );
        // The sample variance of n values has relative standard deviation ≈ √(2/n)·(kurtosis).
        assert!(
            (var / expected_var - 1.0).abs() < 0.15,
            "{var} vs {expected_var}"
        );
    }

    /// The stratified samplers' images also depend only on the seed: not on the thread
    /// count (bits), nor on the split into passes and tiles (rounding).
    #[test]
    fn stratified_images_do_not_depend_on_threads_or_passes() {
        let kinds = [
            SamplerKind::Stratified { jitter: true },
            SamplerKind::MultiJitter { jitter: true },
            SamplerKind::LowDiscrepancy,
        ];
        for kind in kinds {
            let mut cam = camera(
                19,
                13,
                Filter::Mitchell {
                    b: 1.0 / 3.0,
                    c: 1.0 / 3.0,
                },
            );
            cam.sampler.kind = kind;
            let mut a = RenderSettings::new(RenderBudget::Spp(16));
            a.tile_size = 5;
            a.seed = 9;
            let mut b = a;
            b.spp_per_pass = 5;
            b.tile_size = 16;
            let one = run(&cam, &a, 1).film.develop();
            assert_eq!(one, run(&cam, &a, 3).film.develop(), "{kind:?}");
            for (pa, pb) in one.data.iter().zip(run(&cam, &b, 2).film.develop().data) {
                for c in 0..3 {
                    assert!(
                        (pa[c] - pb[c]).abs() <= 1e-5 * pb[c].abs().max(1.0),
                        "{kind:?}"
                    );
                }
            }
        }
    }

    /// The camera's sampler reaches the integrator: with a box filter, a pixel's value is the
    /// mean of a smooth function of its second 2D draw, whose spread across pixels a
    /// stratified sampler shrinks far below independent's; a time budget renders
    /// independent samples.
    #[test]
    fn renders_use_the_cameras_sampler() {
        let smooth = |_: &Ray, s: &mut dyn Sampler| {
            let u = s.next_2d();
            Spectrum::splat((u.x + 0.5 * u.y).exp())
        };
        let spread = |kind, budget| {
            let mut cam = camera(32, 24, Filter::default_box());
            cam.sampler.kind = kind;
            let cancel = AtomicBool::new(false);
            let mut settings = RenderSettings::new(budget);
            settings.spp_per_pass = 16;
            let img = render(&cam, &smooth, &settings, &cancel, &mut |_| {
                ControlFlow::Break(())
            })
            .film
            .develop();
            let v: Vec<f64> = img.data.iter().map(|p| f64::from(p[0])).collect();
            let mean = v.iter().sum::<f64>() / v.len() as f64;
            v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / v.len() as f64
        };
        let independent = spread(SamplerKind::Independent, RenderBudget::Spp(16));
        for kind in [
            SamplerKind::Stratified { jitter: true },
            SamplerKind::MultiJitter { jitter: true },
            SamplerKind::LowDiscrepancy,
        ] {
            let v = spread(kind, RenderBudget::Spp(16));
            assert!(v < 0.25 * independent, "{kind:?}: {v} vs {independent}");
            let timed = spread(kind, RenderBudget::Time(Duration::ZERO));
            assert!(
                timed > 0.5 * independent,
                "{kind:?} timed: {timed} vs {independent}"
            );
        }
    }

    #[test]
    fn cancelling_keeps_the_completed_passes() {
        let cam = camera(16, 16, Filter::default_box());
        let mut settings = RenderSettings::new(RenderBudget::Spp(100));
        settings.spp_per_pass = 3;
        let cancel = AtomicBool::new(false);
        let mut passes = 0;
        let r = render(&cam, &noisy, &settings, &cancel, &mut |report| {
            passes += 1;
            if report.spp >= 6 {
                cancel.store(true, Ordering::Relaxed);
            }
            ControlFlow::Continue(())
        });
        assert!(r.cancelled);
        assert_eq!((r.spp, passes), (6, 2));
        let mut six = settings;
        six.budget = RenderBudget::Spp(6);
        assert_eq!(r.film.develop(), run(&cam, &six, 1).film.develop());
    }

    #[test]
    fn a_cancelled_start_renders_nothing() {
        let cam = camera(8, 8, Filter::default_box());
        let cancel = AtomicBool::new(true);
        let settings = RenderSettings::new(RenderBudget::Spp(4));
        let r = render(&cam, &noisy, &settings, &cancel, &mut |_| {
            ControlFlow::Continue(())
        });
        assert!(r.cancelled);
        assert_eq!(r.spp, 0);
        assert!(r.film.develop().data.iter().all(|p| *p == [0.0; 3]));
    }

    #[test]
    fn time_budgets_render_whole_passes_until_the_time_is_up() {
        let cam = camera(8, 8, Filter::default_box());
        let cancel = AtomicBool::new(false);
        let mut settings = RenderSettings::new(RenderBudget::Time(Duration::ZERO));
        settings.spp_per_pass = 2;
        let mut go = |_: &PassReport| ControlFlow::Continue(());
        let r = render(&cam, &noisy, &settings, &cancel, &mut go);
        assert_eq!((r.spp, r.cancelled), (2, false));
        let slow = |ray: &Ray, s: &mut dyn Sampler| {
            std::thread::sleep(Duration::from_micros(200));
            noisy(ray, s)
        };
        settings.budget = RenderBudget::Time(Duration::from_millis(30));
        let r = render(&cam, &slow, &settings, &cancel, &mut go);
        assert!(r.elapsed >= Duration::from_millis(30) && r.spp >= 2 && r.spp % 2 == 0);
    }

    #[test]
    fn the_callback_can_stop_the_render() {
        let cam = camera(8, 8, Filter::default_box());
        let cancel = AtomicBool::new(false);
        let settings = RenderSettings::new(RenderBudget::Spp(10));
        let r = render(&cam, &noisy, &settings, &cancel, &mut |report| {
            if report.spp == 3 {
                ControlFlow::Break(())
            } else {
                ControlFlow::Continue(())
            }
        });
        assert_eq!((r.spp, r.cancelled), (3, true));
    }
}
