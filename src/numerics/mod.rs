//! Numerics: pure kernels with no domain types, used by the rooms above: the singular value
//! decomposition with a bounded number of iterations ([`svd()`]: every SVD of the crate goes
//! through it), the one nalgebra ↔ glam conversion ([`glam`]), and the run-time choice of an AVX2 build for the few vectorised kernels
//! ([`simd`]).

pub(crate) mod glam;
pub(crate) mod simd;
mod svd;

pub(crate) use svd::{NotConverged, svd};
