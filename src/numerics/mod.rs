//! Numerics: pure kernels with no domain types, used by the rooms above: the singular value
//! decomposition with a bounded number of iterations ([`svd()`]: every SVD of the crate goes
//! through it), a direction read at any scale as a unit vector ([`unit_direction`]), the seeded random streams ([`rng_for`]), the one nalgebra ↔ glam conversion ([`glam`]), and the run-time choice of an AVX2 build for the few vectorised kernels
//! ([`simd`]).

mod direction;
pub(crate) mod glam;
mod rng;
pub(crate) mod simd;
mod svd;

pub use direction::unit_direction;
pub use rng::rng_for;
pub(crate) use svd::{NotConverged, svd};
