use thiserror::Error;

/// The radicand (m²) of an unreachable pose in mm², or what overflowed instead of it.
fn radicand_text(radicand: f64) -> String {
    if radicand.is_finite() {
        format!("radicand {:.3e} mm²", radicand * 1e6)
    } else {
        "so far that the rod equations overflow".to_string()
    }
}

/// A length (m) in mm, to the nm; huge values in exponent form.
fn mm(v: f64) -> String {
    let v = v * 1e3;
    if v.abs() < 1e9 {
        format!("{v:.6}")
    } else {
        format!("{v:.3e}")
    }
}

/// A point (m) in mm, to the nm; huge coordinates in exponent form.
fn point_text(x: f64, y: f64, z: f64) -> String {
    format!("({}, {}, {})", mm(x), mm(y), mm(z))
}

/// Why a kinematic evaluation has no answer. Every value is in metres (the messages in mm).
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum KinematicsError {
    /// The tip position cannot be reached by rod `axis`: `l² − (z+l_p)² − ρ²` is negative.
    #[error("tip {} mm is out of reach of rod {axis} ({})", point_text(*.x, *.y, *.z), radicand_text(*.radicand))]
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
        "carriage positions {} mm admit no tip position ({})", point_text(*.q0, *.q1, *.q2), radicand_text(*.radicand)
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
    #[error("closed-form forward kinematics ill-posed: D = {:.3e} mm² (carriages near the origin)", *.d * 1e6)]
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
    #[error("carriage {axis} at {} mm is outside its stroke [{}, {}] mm", mm(*.q), mm(*.min), mm(*.max))]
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
    /// The tip would put the effector's vertex at or below the carriages' plane (`z + l_p ≤ 0`):
    /// the rod equations there have the carriage positions of the mirror pose above the plane,
    /// so the answer would be wrong, not merely unusual.
    #[error(
        "tip {} mm puts the effector {} mm from the carriages' plane: expected z + l_p > 0 (below it the model returns the mirror pose)",
        point_text(*.x, *.y, *.z), mm(*.height)
    )]
    BelowBase {
        /// Requested tip x in metres.
        x: f64,
        /// Requested tip y in metres.
        y: f64,
        /// Requested tip z in metres.
        z: f64,
        /// `z + l_p` in metres (≤ 0).
        height: f64,
    },
    /// A decomposition of the pose's matrices did not converge.
    #[error("{message}")]
    NotConverged {
        /// What did not converge.
        message: String,
    },
    /// An input was not finite.
    #[error("an input to the kinematics is not finite, or so large that the rod equations overflow")]
    NonFinite,
}
