use thiserror::Error;

/// Why a kinematic evaluation has no answer. Every value is in metres.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum KinematicsError {
    /// The tip position cannot be reached by rod `axis`: `l² − (z+l_p)² − ρ²` is negative.
    #[error("tip ({x:.6}, {y:.6}, {z:.6}) m is out of reach of rod {axis} (radicand {radicand:.3e} m²)")]
    Unreachable {
        /// Index of the rod that is too short.
        axis: usize,
        /// Requested tip x in metres.
        x: f64,
        /// Requested tip y in metres.
        y: f64,
        /// Requested tip z in metres.
        z: f64,
        /// The negative radicand in m².
        radicand: f64,
    },
    /// The carriages do not close the virtual pyramid: `l_0² − x² − (y−q_0)²` is negative.
    #[error(
        "carriage positions ({q0:.6}, {q1:.6}, {q2:.6}) m admit no tip position (radicand {radicand:.3e} m²)"
    )]
    NoAssembly {
        /// Carriage 0 in metres.
        q0: f64,
        /// Carriage 1 in metres.
        q1: f64,
        /// Carriage 2 in metres.
        q2: f64,
        /// The negative radicand in m².
        radicand: f64,
    },
    /// `D = q0·q1 + q1·q2 + q2·q0` vanishes: the closed form of eq. (4) is ill-posed.
    #[error("closed-form forward kinematics ill-posed: D = {d:.3e} m² (carriages near the origin)")]
    IllPosed {
        /// The value of D in m².
        d: f64,
    },
    /// The pose is too close to a singularity of §2.4 (see [`crate::kinematics::SingularityMeasures`]).
    #[error("pose too close to a singularity: {what} = {value:.3e} (limit {limit:.3e})")]
    Singular {
        /// Which measure failed.
        what: &'static str,
        /// Its value.
        value: f64,
        /// The limit it fell below.
        limit: f64,
    },
    /// A carriage would leave its stroke.
    #[error("carriage {axis} at {q:.6} m is outside its stroke [{min:.6}, {max:.6}] m")]
    OutOfStroke {
        /// Axis index.
        axis: usize,
        /// Requested carriage position in metres.
        q: f64,
        /// Lower stroke limit in metres.
        min: f64,
        /// Upper stroke limit in metres.
        max: f64,
    },
    /// An input was not finite.
    #[error("non-finite input to the kinematics")]
    NonFinite,
}
