//! The paper's analytic simulation (§5): true parameters → inverse kinematics → encoder
//! readings plus Gaussian noise → identification; then verification of the identified model
//! over random points of the workspace.

mod analytic;

pub use analytic::{
    AnalyticMiss, AnalyticMissReason, VERIFICATION_STREAM, Verification, rng_for, simulate_flanked_touches,
    simulate_touches, verify,
};
