//! The `skeltrace` Python package's native module, `skeltrace._skeltrace`: a thin shell over
//! the skeltrace crates, as the command line is.
//!
//! - `skeleton`: `skeletonize` (CurvilinearSkeleton, paper Alg. 2) and the `Skeleton` it
//!   returns;
//! - `maps`: the maps of Sec. 4.2 (D1, Ω1) and the dates of the collapse (Def. 7-9);
//! - `files`: `read_volume`, for the command line's volume formats;
//! - `image`: `render` (a Mitsuba 3 scene) and `compare` (the paper's error metrics).
//!
//! Long calls run on a worker thread with the GIL released, while the calling thread polls
//! for signals, so that Ctrl-C raises `KeyboardInterrupt` and stops the work
//! (`interruptible`). Errors are Python exceptions carrying the command line's one-line
//! messages (`errors`).

mod errors;
mod files;
mod image;
mod maps;
mod skeleton;
mod volume;

use pyo3::prelude::*;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

/// How often a thread waiting for a long call looks for a pending Ctrl-C.
const SIGNAL_POLL: Duration = Duration::from_millis(20);

/// Runs `job` on a worker thread with the GIL released, polling for signals meanwhile.
///
/// Python runs signal handlers only on the main thread when it holds the GIL, so the
/// calling thread waits in short slices and runs them between slices. When a handler
/// raises (Ctrl-C: `KeyboardInterrupt`), `job`'s `cancel` flag is set, the job is awaited
/// (it must return soon after the flag is set), and the handler's exception is returned.
pub(crate) fn interruptible<T: Send>(
    py: Python<'_>,
    job: impl FnOnce(&AtomicBool) -> T + Send,
) -> PyResult<T> {
    let cancel = AtomicBool::new(false);
    std::thread::scope(|scope| {
        let cancel = &cancel;
        let waiting = std::thread::current();
        let worker = scope.spawn(move || {
            let value = job(cancel);
            waiting.unpark();
            value
        });
        let mut interrupted = None;
        while !worker.is_finished() {
            py.detach(|| std::thread::park_timeout(SIGNAL_POLL));
            if interrupted.is_none() {
                if let Err(error) = py.check_signals() {
                    cancel.store(true, Ordering::Relaxed);
                    interrupted = Some(error);
                }
            }
        }
        let value = py
            .detach(|| worker.join())
            .unwrap_or_else(|panic| std::panic::resume_unwind(panic));
        match interrupted {
            Some(error) => Err(error),
            None => Ok(value),
        }
    })
}

/// The native module; `skeltrace/__init__.py` re-exports it with the pure-Python parts.
#[pymodule]
fn _skeltrace(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add(
        "VARIANTS",
        skeltrace_skel::Variant::ALL.map(|v| v.name()).to_vec(),
    )?;
    m.add("DEFAULT_VARIANT", skeltrace_skel::Variant::default().name())?;
    m.add("INFINITE", maps::INFINITE)?;
    m.add("ABSENT", maps::ABSENT)?;
    m.add_class::<skeleton::Skeleton>()?;
    m.add_function(wrap_pyfunction!(skeleton::skeletonize, m)?)?;
    m.add_function(wrap_pyfunction!(maps::distance_l1, m)?)?;
    m.add_function(wrap_pyfunction!(maps::opening_l1, m)?)?;
    m.add_function(wrap_pyfunction!(maps::collapse_dates, m)?)?;
    m.add_function(wrap_pyfunction!(files::read_volume, m)?)?;
    m.add_function(wrap_pyfunction!(image::render, m)?)?;
    m.add_function(wrap_pyfunction!(image::compare, m)?)?;
    Ok(())
}
