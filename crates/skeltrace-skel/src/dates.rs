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
use std::sync::atomic::{AtomicU16, Ordering::Relaxed};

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

    /// `u16` values kept per recorded face.
    fn per_face(self) -> usize {
        1 + self.deaths as usize
    }
}

/// Birth and death dates (Def. 7-8) of the selected faces of a complex, indexed like it.
pub struct Dates {
    selection: DateSelection,
    /// Slot of each mask among a grid point's recorded faces (unused for unselected masks).
    slot: [u8; 8],
    per_point: usize,
    points: usize,
    /// Birth then death of each recorded face, side by side: one cache line for both.
    dates: Vec<AtomicU16>,
}

impl Dates {
    /// Dates for the faces of `selection` on the grid of `complex`, all +∞ until recorded.
    pub fn new(complex: &CubicalComplex, selection: DateSelection) -> Self {
        let mut slot = [u8::MAX; 8];
        let mut per_point = 0;
        for mask in 0..8u8 {
            if selection.contains(mask) {
                slot[mask as usize] = per_point as u8;
                per_point += 1;
            }
        }
        let n = selection.per_face() * complex.grid_len() * per_point;
        // All +∞: INFINITE is 0.
        let dates: Vec<AtomicU16> = crate::memory::zeroed_vec(n);
        Self {
            selection,
            slot,
            per_point,
            points: complex.grid_len(),
            dates,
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

    /// Bytes held by the two date arrays.
    pub fn heap_bytes(&self) -> usize {
        self.dates.len() * std::mem::size_of::<u16>()
    }

    /// Birth_X(f) (Def. 8): the number of layers after which `face` is a facet or gone;
    /// `None` for +∞ (it stays in X without ever being a facet). Faces that are facets of X
    /// have birth 0. Panics if the face's mask is not recorded (a programming error).
    pub fn birth(&self, face: Face) -> Option<u16> {
        finite(self.dates[self.index(face)].load(Relaxed))
    }

    /// Death_X(f) (Def. 7): the 1-based layer that removes `face`; `None` for +∞ (never
    /// removed). Panics if the face's mask or deaths are not recorded (a programming error).
    pub fn death(&self, face: Face) -> Option<u16> {
        assert!(self.selection.deaths, "deaths are not recorded");
        finite(self.dates[self.index(face) + 1].load(Relaxed))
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
            let date = &self.dates[self.index(face)];
            debug_assert!(
                [INFINITE, stored(layer)].contains(&date.load(Relaxed)),
                "birth of {face:?} recorded in two layers"
            );
            date.store(stored(layer), Relaxed);
        }
    }

    /// Records that `layer` removes `face`. Safe to call concurrently on distinct faces.
    #[inline]
    pub(crate) fn record_death(&self, face: Face, layer: u32) {
        if self.selection.deaths && self.selection.contains(face.mask) {
            self.dates[self.index(face) + 1].store(stored(layer), Relaxed);
        }
    }

    /// Starts loading the dates of `face` (a hint; no effect for unrecorded masks).
    #[inline]
    pub(crate) fn prefetch(&self, face: Face) {
        if self.selection.contains(face.mask) {
            crate::memory::prefetch(self.dates.as_ptr().wrapping_add(self.index(face)));
        }
    }

    /// Index of the birth of `face` in `dates`; its death, if recorded, follows.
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

/// The stored value of the date `layer`, clamped at [`MAX_LAYER`]: its complement, never
/// [`INFINITE`].
#[inline]
fn stored(layer: u32) -> u16 {
    !(layer.min(MAX_LAYER as u32) as u16)
}
