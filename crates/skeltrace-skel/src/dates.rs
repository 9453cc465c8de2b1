//! Birth, death and lifespan of faces under ParDirCollapse (paper, Def. 7-9; NOTES §3).
//!
//! The dates are recorded by [`par_dir_collapse`](crate::collapse::par_dir_collapse) while
//! it runs, in one pass, instead of rerunning Alg. 1 with ℓ = 1, 2, 3, ... as the definitions
//! read: Alg. 1 with ℓ layers is the prefix of the unbounded run, so a face's death is the
//! layer that removes it and its birth the layer that removes its last coface.
//!
//! Only the dimensions named by a [`DateSelection`] are stored (two `u16` per face), so that
//! the pipeline can keep edges' dates (12 bytes per grid point) and tests can keep all.

use crate::complex::{CubicalComplex, Face};
use rayon::prelude::*;
use std::sync::atomic::{AtomicU16, AtomicU8, Ordering::Relaxed};
use std::sync::OnceLock;

/// The stored value of a date that is +∞ (the face is never removed, or never a facet).
/// Dates are stored complemented (see [`stored`]), so that +∞ is 0 and a fresh zeroed
/// array holds +∞ everywhere without a pass to fill it: its pages are first touched by
/// the collapse, where it records dates, rather than once more beforehand.
const INFINITE: u16 = 0;

/// The largest layer a date can hold; later layers are stored as this value.
pub const MAX_LAYER: u16 = u16::MAX - 1;

/// Which dates are recorded: the face masks (bit `mask` set), and whether deaths are kept
/// besides births.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct DateSelection {
    masks: u8,
    deaths: bool,
}

impl DateSelection {
    /// Births and deaths of every face: vertices, edges, squares and cubes.
    pub const ALL: Self = Self {
        masks: 0xff,
        deaths: true,
    };
    /// Births and deaths of edges (masks 1, 2, 4), what Alg. 2 as printed needs.
    pub const EDGES: Self = Self {
        masks: (1 << 1) | (1 << 2) | (1 << 4),
        deaths: true,
    };
    /// Births of edges only, what the one-pass variant needs (its deaths are the current
    /// layer).
    pub const EDGE_BIRTHS: Self = Self {
        masks: Self::EDGES.masks,
        deaths: false,
    };

    /// Whether faces of `mask` are recorded.
    #[inline]
    pub fn contains(self, mask: u8) -> bool {
        self.masks & (1 << mask) != 0
    }

    /// Whether deaths are recorded.
    #[inline]
    pub fn has_deaths(self) -> bool {
        self.deaths
    }

    /// Dates kept per recorded face.
    fn per_face(self) -> usize {
        1 + self.deaths as usize
    }
}

/// Birth and death dates (Def. 7-8) of the selected faces of a complex, indexed like it.
///
/// Dates take one byte each while the collapse has run at most 254 layers, which covers
/// objects up to about 500 voxels thick (a cube dies in the layer D1 of its voxel): half
/// the memory, and half the cache lines, of two bytes. A collapse that goes on copies them
/// into two bytes each, once, before its 255th layer.
pub struct Dates {
    selection: DateSelection,
    /// Slot of each mask among a grid point's recorded faces (unused for unselected masks).
    slot: [u8; 8],
    per_point: usize,
    points: usize,
    /// Birth then death of each recorded face, side by side (one cache line for both), in
    /// one byte each, until a layer beyond `narrow_max`.
    narrow: Vec<AtomicU8>,
    /// The same in two bytes each, from the first layer beyond `narrow_max` on.
    wide: OnceLock<Vec<AtomicU16>>,
    /// The last layer whose dates `narrow` holds: [`NARROW_MAX`], lower in tests.
    narrow_max: u32,
}

/// The last layer whose dates are kept in one byte.
const NARROW_MAX: u32 = u8::MAX as u32 - 1;

impl Dates {
    /// Dates for the faces of `selection` on the grid of `complex`, all +∞ until recorded.
    pub fn new(complex: &CubicalComplex, selection: DateSelection) -> Self {
        Self::with_narrow_max(complex, selection, NARROW_MAX)
    }

    /// [`Dates::new`], widening after layer `narrow_max` (at most [`NARROW_MAX`]).
    fn with_narrow_max(
        complex: &CubicalComplex,
        selection: DateSelection,
        narrow_max: u32,
    ) -> Self {
        let mut slot = [u8::MAX; 8];
        let mut per_point = 0;
        for mask in 0..8u8 {
            if selection.contains(mask) {
                slot[mask as usize] = per_point as u8;
                per_point += 1;
            }
        }
        let n = selection.per_face() * complex.grid_len() * per_point;
        Self {
            selection,
            slot,
            per_point,
            points: complex.grid_len(),
            // All +∞: INFINITE is 0.
            narrow: crate::memory::zeroed_vec(n),
            wide: OnceLock::new(),
            narrow_max: narrow_max.min(NARROW_MAX),
        }
    }

    /// Makes room for the dates of `layer` before it runs: past the layers that one byte
    /// holds, copies the dates into two bytes each (once). Call while no other thread
    /// reads or records dates.
    pub(crate) fn prepare_layer(&self, layer: u32) {
        if layer > self.narrow_max && self.wide.get().is_none() {
            let wide: Vec<AtomicU16> = crate::memory::zeroed_vec(self.narrow.len());
            wide.par_iter()
                .zip(self.narrow.par_iter())
                .with_min_len(1 << 16)
                .for_each(|(w, n)| {
                    if let Some(date) = finite_narrow(n.load(Relaxed)) {
                        w.store(stored(date.into()), Relaxed);
                    }
                });
            // No other thread touches the dates now, so the cell is still empty.
            let _ = self.wide.set(wide);
        }
    }

    /// The recorded face masks.
    pub fn selection(&self) -> DateSelection {
        self.selection
    }

    /// Number of grid points of the complex the dates belong to.
    pub fn len_points(&self) -> usize {
        self.points
    }

    /// Bytes held by the date arrays.
    pub fn heap_bytes(&self) -> usize {
        self.narrow.len()
            + self
                .wide
                .get()
                .map_or(0, |w| w.len() * std::mem::size_of::<u16>())
    }

    /// The date stored at `i`, `None` for +∞.
    #[inline]
    fn load(&self, i: usize) -> Option<u16> {
        match self.wide.get() {
            Some(wide) => finite(wide[i].load(Relaxed)),
            None => finite_narrow(self.narrow[i].load(Relaxed)).map(u16::from),
        }
    }

    /// Stores the date `layer` at `i` (see [`Dates::prepare_layer`]).
    #[inline]
    fn store(&self, i: usize, layer: u32) {
        match self.wide.get() {
            Some(wide) => wide[i].store(stored(layer), Relaxed),
            None => {
                debug_assert!(layer <= self.narrow_max, "layer {layer} was not prepared");
                self.narrow[i].store(stored_narrow(layer), Relaxed);
            }
        }
    }

    /// Birth_X(f) (Def. 8): the number of layers after which `face` is a facet or gone;
    /// `None` for +∞ (it stays in X without ever being a facet). Faces that are facets of X
    /// have birth 0. Panics if the face's mask is not recorded (a programming error).
    pub fn birth(&self, face: Face) -> Option<u16> {
        self.load(self.index(face))
    }

    /// Death_X(f) (Def. 7): the 1-based layer that removes `face`; `None` for +∞ (never
    /// removed). Panics if the face's mask or deaths are not recorded (a programming error).
    pub fn death(&self, face: Face) -> Option<u16> {
        assert!(self.selection.deaths, "deaths are not recorded");
        self.load(self.index(face) + 1)
    }

    /// Lifespan_X(f) (Def. 9): Death − Birth, `None` for +∞ (Death is +∞).
    pub fn lifespan(&self, face: Face) -> Option<u16> {
        let death = self.death(face)?;
        // A face that dies is gone after its death layer, so Birth ≤ Death.
        Some(death - self.birth(face).unwrap_or(death))
    }

    /// Records that `face` is a facet (or gone) after `layer` layers. Safe to call
    /// concurrently with the same layer.
    ///
    /// The collapse calls it when a face is a facet at the start or loses its last coface,
    /// which happens in one sub-step only (cofaces are never added back), so a birth is
    /// never overwritten by another layer (checked in debug builds). That allows a plain
    /// store: the date is usually far in memory, and a store does not wait for its cache
    /// line as a locked compare-exchange would.
    #[inline]
    pub(crate) fn record_birth(&self, face: Face, layer: u32) {
        if self.selection.contains(face.mask) {
            let i = self.index(face);
            debug_assert!(
                [None, Some(clamp(layer))].contains(&self.load(i)),
                "birth of {face:?} recorded in two layers"
            );
            self.store(i, layer);
        }
    }

    /// Records that `layer` removes `face`. Safe to call concurrently on distinct faces.
    #[inline]
    pub(crate) fn record_death(&self, face: Face, layer: u32) {
        if self.selection.deaths && self.selection.contains(face.mask) {
            self.store(self.index(face) + 1, layer);
        }
    }

    /// Starts loading the dates of `face` (a hint; no effect for unrecorded masks).
    #[inline]
    pub(crate) fn prefetch(&self, face: Face) {
        if self.selection.contains(face.mask) {
            let i = self.index(face);
            match self.wide.get() {
                Some(wide) => crate::memory::prefetch(wide.as_ptr().wrapping_add(i)),
                None => crate::memory::prefetch(self.narrow.as_ptr().wrapping_add(i)),
            }
        }
    }

    /// Index of the birth of `face` in the date arrays; its death, if recorded, follows.
    #[inline]
    fn index(&self, face: Face) -> usize {
        assert!(
            self.selection.contains(face.mask),
            "dates of mask {} are not recorded",
            face.mask
        );
        self.selection.per_face()
            * (face.anchor * self.per_point + self.slot[face.mask as usize] as usize)
    }
}

impl std::fmt::Debug for Dates {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "Dates({:?}, {} bytes)",
            self.selection,
            self.heap_bytes()
        )
    }
}

/// The date of a stored value, `None` for +∞.
#[inline]
fn finite(value: u16) -> Option<u16> {
    (value != INFINITE).then_some(!value)
}

/// The date `layer` clamped at [`MAX_LAYER`].
#[inline]
fn clamp(layer: u32) -> u16 {
    layer.min(MAX_LAYER as u32) as u16
}

/// The stored value of the date `layer`, clamped at [`MAX_LAYER`]: its complement, never
/// [`INFINITE`].
#[inline]
fn stored(layer: u32) -> u16 {
    !clamp(layer)
}

/// The date of a stored byte, `None` for +∞ (0, as in two bytes).
#[inline]
fn finite_narrow(value: u8) -> Option<u8> {
    (value != 0).then_some(!value)
}

/// The stored byte of a date `layer` ≤ [`NARROW_MAX`]: its complement, never 0.
#[inline]
fn stored_narrow(layer: u32) -> u8 {
    !(layer as u8)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::collapse::{par_dir_collapse, CollapseOptions};
    use crate::shapes;

    /// Dates widened to two bytes after a few layers equal those kept in one byte (which
    /// the crate's tests check against the literal definitions), for every face.
    #[test]
    fn widened_dates_equal_narrow_dates() {
        let v = shapes::smooth_noise([20, 18, 16], 5, 0.6);
        let x0 = CubicalComplex::from_volume(&v);
        let run = |dates: &Dates| {
            let (mut x, mut w) = (x0.clone(), CubicalComplex::empty(v.shape()));
            let options = CollapseOptions {
                dates: Some(dates),
                ..Default::default()
            };
            par_dir_collapse(&mut x, &mut w, &options).layers
        };
        let narrow = Dates::new(&x0, DateSelection::ALL);
        let layers = run(&narrow);
        assert!(narrow.wide.get().is_none());
        for narrow_max in [0, 1, 2, layers - 1] {
            let widened = Dates::with_narrow_max(&x0, DateSelection::ALL, narrow_max);
            assert_eq!(run(&widened), layers);
            assert!(widened.wide.get().is_some(), "{layers} layers");
            assert_eq!(widened.heap_bytes(), 3 * narrow.heap_bytes());
            for face in x0.faces() {
                assert_eq!(
                    (widened.birth(face), widened.death(face)),
                    (narrow.birth(face), narrow.death(face)),
                    "{face:?}, widened after layer {narrow_max}"
                );
            }
        }
    }

    /// Both encodings give back every date they can hold, and +∞.
    #[test]
    fn stored_dates_read_back() {
        for layer in 0..=NARROW_MAX {
            assert_eq!(finite_narrow(stored_narrow(layer)), Some(layer as u8));
        }
        assert_eq!(finite_narrow(0), None);
        for layer in [0, 1, 254, 255, 256, u32::from(MAX_LAYER), u32::MAX] {
            assert_eq!(finite(stored(layer)), Some(clamp(layer)));
        }
        assert_eq!(finite(INFINITE), None);
    }
}
