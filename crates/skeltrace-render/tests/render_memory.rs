//! [`peak_memory_estimate`] against the bytes [`render`] really allocates, measured by a
//! counting global allocator (this test binary's only test, so nothing else allocates
//! concurrently).

use skeltrace_render::film::{FilmDesc, Filter};
use skeltrace_render::math::{Mat4, Ray, Spectrum};
use skeltrace_render::render::{peak_memory_estimate, render, RenderBudget, RenderSettings};
use skeltrace_render::sampler::Sampler;
use skeltrace_render::samplers::SamplerDesc;
use skeltrace_render::sensors::{Camera, PerspectiveSensor};
use std::alloc::{GlobalAlloc, Layout, System};
use std::ops::ControlFlow;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};

/// The system allocator, counting live bytes and their high-water mark.
struct Counting;

static LIVE: AtomicU64 = AtomicU64::new(0);
static PEAK: AtomicU64 = AtomicU64::new(0);

// SAFETY: every call is forwarded to the system allocator unchanged.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        let live = LIVE.fetch_add(layout.size() as u64, Ordering::Relaxed) + layout.size() as u64;
        PEAK.fetch_max(live, Ordering::Relaxed);
        // SAFETY: the caller's contract is System's.
        unsafe { System.alloc(layout) }
    }

    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        LIVE.fetch_sub(layout.size() as u64, Ordering::Relaxed);
        // SAFETY: as above.
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static ALLOCATOR: Counting = Counting;

fn camera(width: u32, height: u32, filter: Filter) -> Camera {
    let film = FilmDesc::new(width, height, filter);
    Camera {
        sensor: PerspectiveSensor::new(Mat4::IDENTITY, 1.0, film.aspect(), 1e-2, 1e4).into(),
        film,
        sampler: SamplerDesc::default(),
    }
}

#[test]
fn the_estimate_bounds_what_render_allocates() {
    let radiance = |_: &Ray, _: &mut dyn Sampler| Spectrum::ONE;
    let filters = [
        Filter::Box { radius: 0.5 },
        Filter::Tent { radius: 1.0 },
        Filter::Gaussian { stddev: 0.5 },
        Filter::Mitchell {
            b: 1.0 / 3.0,
            c: 1.0 / 3.0,
        },
    ];
    for (&(w, h), filter) in [(300, 200), (64, 513), (1000, 7), (97, 101)]
        .iter()
        .zip(filters)
    {
        let camera = camera(w, h, filter);
        let settings = RenderSettings::new(RenderBudget::Spp(2));
        let estimate = peak_memory_estimate(&camera, &settings);
        let pixels = u64::from(w) * u64::from(h);
        // The developed image and its encoded copy (24 B/px) are not render()'s.
        let render_part = estimate - 24 * pixels;
        let before = LIVE.load(Ordering::Relaxed);
        PEAK.store(before, Ordering::Relaxed);
        let cancel = AtomicBool::new(false);
        let rendered = render(&camera, &radiance, &settings, &cancel, &mut |_| {
            ControlFlow::Continue(())
        });
        let used = PEAK.load(Ordering::Relaxed) - before;
        assert_eq!(rendered.spp, 2);
        // Film and blocks dominate; tile lists, samplers and rayon's bookkeeping add a little.
        assert!(
            used >= render_part && used <= render_part + render_part / 10 + (64 << 10),
            "{w}×{h}: render allocated {used} bytes at peak, estimate {render_part}"
        );
    }
}
