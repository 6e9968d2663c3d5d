//! Sphere-artifact identification of the kinematic parameters (paper §3, eq. 5-10).
//!
//! Each touch gives one evaluating equation (eq. 6), `f = ‖x(q; p) − c_k‖² − R²`, with `x`
//! the forward kinematics, `c_k` the centre of the sphere touched and `R` the sphere radius
//! plus the probe-ball radius. Any subset of parameters may be unknown ([`Unknown`]); the rest
//! stay at their known values. [`solve`] runs Gauss-Newton with the pseudo-inverse step of
//! eq. (10), computed by Householder QR (and the SVD of the triangular factor on numerical
//! rank deficiency; never an explicit inverse), with a Levenberg-Marquardt fallback;
//! [`Statistics`] reports what the data can and cannot tell (SVD, standard uncertainties,
//! correlation, identifiability).
//!
//! Why our own solver rather than the `levenberg-marquardt` crate: the paper's method *is* the
//! undamped Gauss-Newton step with `J# = (JᵀJ)⁻¹Jᵀ`; we must run exactly that step, truncate it
//! on rank deficiency, observe every iteration (for rerun) and report why it stopped. These
//! are a few dozen lines over a QR and nalgebra's SVD.

mod lsq;
mod observability;
mod problem;
mod solver;
mod stats;
mod unknown;

pub use observability::{Observability, observability};
pub use problem::{Backlash, Model, Problem, Touch};
pub use solver::{
    Identification, IdentifyObserver, IterState, SolverSettings, StepKind, TerminationReason, solve,
};
pub use stats::{
    NoiseModelCovariance, ReadingNoise, Statistics, predicted_covariance, predicted_covariance_for,
};
pub use unknown::{ParseUnknownError, Unknown};
