//! Digests of a scene's and a sensor's content (BLAKE3), for caches of what is computed from
//! them (the skeleton guide's preprocessing): two scenes with the same geometry and emitters
//! have the same digest whatever files they were loaded from, and any change to a vertex, a
//! transform, an analytic shape's parameters or an emitter changes it.
//!
//! Floating-point values enter bit for bit (raw little-endian bytes, or Rust's `Debug` form,
//! which round-trips exactly), so `0.0` and `-0.0` differ, as they may in what is computed.

use crate::scene::Scene;
use crate::sensors::Sensor;
use std::fmt::{self, Debug, Write};

/// A running BLAKE3 digest of content: raw little-endian numbers, and `Debug` forms of
/// small values (a sensor, an analytic shape, a point light).
pub struct ContentHasher(blake3::Hasher);

impl ContentHasher {
    /// A digest that starts with `domain`, which names what is digested (and its layout's
    /// version), so that digests of different kinds never collide.
    pub fn new(domain: &str) -> Self {
        let mut h = Self(blake3::Hasher::new());
        h.str(domain);
        h
    }

    /// Adds raw bytes, length first (so that consecutive fields cannot run into each other).
    pub fn bytes(&mut self, bytes: &[u8]) {
        self.u64(bytes.len() as u64);
        self.0.update(bytes);
    }

    /// Adds a string, length first.
    pub fn str(&mut self, s: &str) {
        self.bytes(s.as_bytes());
    }

    /// Adds an integer (little-endian).
    pub fn u64(&mut self, v: u64) {
        self.0.update(&v.to_le_bytes());
    }

    /// Adds floats bit for bit (little-endian), their count after them (which keeps fields
    /// apart as well as a count before would: the layout is read from the end).
    pub fn f32s(&mut self, values: impl IntoIterator<Item = f32>) {
        let mut buf = [0u8; 4096];
        let (mut fill, mut count) = (0, 0u64);
        for v in values {
            buf[fill..fill + 4].copy_from_slice(&v.to_le_bytes());
            fill += 4;
            count += 1;
            if fill == buf.len() {
                self.0.update(&buf);
                fill = 0;
            }
        }
        self.0.update(&buf[..fill]);
        self.u64(count);
    }

    /// Adds `value`'s `Debug` form, with an end mark: for values whose `Debug` shows all of
    /// their content (derived `Debug` of plain numbers, which prints floats exactly).
    pub fn debug<T: Debug + ?Sized>(&mut self, value: &T) {
        write!(self, "{value:?}").expect("writing to a hasher cannot fail");
        self.0.update(&[0xff]);
    }

    /// The 32-byte digest.
    pub fn finish(self) -> [u8; 32] {
        *self.0.finalize().as_bytes()
    }
}

impl Write for ContentHasher {
    fn write_str(&mut self, s: &str) -> fmt::Result {
        self.0.update(s.as_bytes());
        Ok(())
    }
}

impl Scene {
    /// The digest of the scene's content that decides its geometry and lighting: every
    /// shape's world-space geometry (a mesh's vertices, normals, uvs and triangles; an
    /// analytic shape's parameters and transform) and which emitter it carries, and every
    /// emitter ([`Emitter::hash_content`](crate::emitters::Emitter::hash_content)). BSDFs,
    /// the integrator, the sensor and file names are not part of it.
    pub fn content_digest(&self) -> [u8; 32] {
        let mut h = ContentHasher::new("skeltrace scene content 1");
        h.u64(self.shapes().len() as u64);
        for shape in self.shapes() {
            shape.geometry.hash_content(&mut h);
            h.u64(shape.emitter.map_or(u64::MAX, u64::from));
        }
        h.u64(self.emitters().len() as u64);
        for emitter in self.emitters() {
            emitter.hash_content(&mut h);
        }
        h.finish()
    }
}

impl Sensor {
    /// The digest of the camera model: its kind, pose, field of view, film aspect and
    /// lens, all of which decide the rays [`Sensor::sample_ray`] traces.
    pub fn content_digest(&self) -> [u8; 32] {
        let mut h = ContentHasher::new("skeltrace sensor content 1");
        h.debug(self);
        h.finish()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::Vec3;

    #[test]
    fn fields_cannot_run_into_each_other() {
        let digest = |parts: &[&str]| {
            let mut h = ContentHasher::new("test");
            parts.iter().for_each(|p| h.str(p));
            h.finish()
        };
        assert_ne!(digest(&["ab", "c"]), digest(&["a", "bc"]));
        assert_eq!(digest(&["ab", "c"]), digest(&["ab", "c"]));
        let floats = |v: &[f32]| {
            let mut h = ContentHasher::new("test");
            h.f32s(v.iter().copied());
            h.finish()
        };
        assert_ne!(floats(&[0.0]), floats(&[-0.0]));
        // Past the buffer's length, every value still counts.
        let long: Vec<f32> = (0..3000).map(|i| i as f32).collect();
        let mut changed = long.clone();
        changed[2999] = 0.5;
        assert_ne!(floats(&long), floats(&changed));
    }

    #[test]
    fn debug_forms_print_floats_exactly() {
        let digest = |v: Vec3| {
            let mut h = ContentHasher::new("test");
            h.debug(&v);
            h.finish()
        };
        let x = 0.1f32;
        assert_ne!(
            digest(Vec3::splat(x)),
            digest(Vec3::splat(f32::from_bits(x.to_bits() + 1)))
        );
    }
}
