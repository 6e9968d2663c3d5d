//! The paper's analytic simulation (§5): true parameters → inverse kinematics → encoder
//! readings plus Gaussian noise → identification; then verification of the identified model
//! over random points of the workspace.

mod analytic;

pub use analytic::{
    Miss, Verification, VerificationVolume, rng_for, sample_volume, simulate_flanked_touches,
    simulate_touches, verify,
};
