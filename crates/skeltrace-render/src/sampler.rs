//! Sources of uniform random numbers for the integrators.

use crate::math::Vec2;

/// A stream of uniform numbers in `[0, 1)`; deterministic for a given seed.
pub trait Sampler {
    /// The next number.
    fn next_1d(&mut self) -> f32;

    /// The next pair of numbers.
    fn next_2d(&mut self) -> Vec2 {
        let x = self.next_1d();
        Vec2::new(x, self.next_1d())
    }
}

/// A borrowed sampler draws from the sampler it borrows.
impl<S: Sampler + ?Sized> Sampler for &mut S {
    #[inline]
    fn next_1d(&mut self) -> f32 {
        (**self).next_1d()
    }

    #[inline]
    fn next_2d(&mut self) -> Vec2 {
        (**self).next_2d()
    }
}
