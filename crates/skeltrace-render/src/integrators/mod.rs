//! Integrators: estimators of the radiance arriving along a camera ray.
