//! Why the probing cycle made no touch at a planned point: refused before moving, or a miss.
//! The texts are the ones `touches.csv` and `results.json` carry.

use std::fmt;

use serde::{Deserialize, Serialize};

use crate::twin::TwinError;

/// A planned point without a touch, with why (refused before moving, or a miss).
#[derive(Debug, Clone, PartialEq)]
pub struct CycleMiss {
    /// Index in the plan.
    pub index: usize,
    /// Sphere (0-based).
    pub sphere: usize,
    /// What happened.
    pub reason: CycleMissReason,
}

/// A contact the probe would not sense: it pulls the stylus out of its seat too close to
/// straight down for the seat to open.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Unsensed {
    /// Angle of the contact normal from straight down (rad).
    pub angle: f64,
    /// Half angle of the cone around straight down that the probe does not sense (rad).
    pub half_angle: f64,
    /// The larger of the probe's trigger forces (N).
    pub force: f64,
}

impl fmt::Display for Unsensed {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "the contact would pull the stylus out of its seat {:.1}° from straight down (the probe senses no pull within {:.1}° of it: its seat would take more than {} N to open, if at all)",
            self.angle.to_degrees(),
            self.half_angle.to_degrees(),
            self.force
        )
    }
}

/// What makes the stop after a trigger run past the pre-hit distance: the cycle's settings.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct StopRun {
    /// How far past the contact the probe runs before it stops (m).
    pub run: f64,
    /// Probing speed (m/s).
    pub speed: f64,
    /// The probe's latency (s).
    pub latency: f64,
    /// Deceleration of the stop (m/s²).
    pub accel: f64,
}

/// Why a planned point got no touch.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub enum CycleMissReason {
    /// Refused: on the approach a part of the probe would come closer to a stand than the
    /// margin allows.
    ApproachBlocked {
        /// The probe's part (its link).
        part: String,
        /// The obstacle it would meet.
        obstacle: String,
        /// The margin it must keep (m).
        margin: f64,
        /// When the stop after a trigger runs past the pre-hit distance: why.
        stop: Option<StopRun>,
    },
    /// Refused: the planned contact's normal would not be sensed.
    Unsensed(Unsensed),
    /// Refused: every route to the pre-hit point is blocked (what blocks it).
    RouteBlocked(String),
    /// Refused: the pre-hit point is out of reach.
    PrehitOutOfReach(TwinError),
    /// Refused: a point the route goes over (around a sphere or at the safe height) is out of
    /// reach.
    RouteOutOfReach {
        /// The point (m).
        at: [f64; 3],
        /// Why.
        error: TwinError,
    },
    /// The ball met a sphere during a move.
    UnexpectedTrigger {
        /// Sphere (0-based).
        sphere: usize,
        /// Largest stylus deflection in the stop (m).
        deflection: f64,
        /// The probe's overtravel allowance (m).
        allowance: f64,
    },
    /// Refused: the end of the approach is out of reach.
    ApproachOutOfReach(TwinError),
    /// Miss: no trigger within the search distance.
    NoTrigger {
        /// The search distance past the nominal contact (m).
        search: f64,
        /// The sphere probed (0-based).
        sphere: usize,
    },
    /// Miss: the contact met was one the probe does not sense.
    UnsensedContact(Unsensed),
    /// Miss: the ball touched another sphere (0-based).
    OtherSphere(usize),
    /// Stopped from outside (the observer's abort hook): the machine stands where it stopped.
    Aborted,
    /// The stop after the trigger deflected the stylus past its allowance.
    Overtravel {
        /// Largest deflection (m).
        max: f64,
        /// The allowance (m).
        allowance: f64,
    },
}

/// Why a routed move ([`super::Cycle::move_to`]) was not made or did not arrive.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub enum MoveRefusal {
    /// Every route is blocked (what blocks it); nothing moved.
    Blocked(String),
    /// The target is out of reach; nothing moved.
    TargetOutOfReach(TwinError),
    /// A point the route goes over is out of reach.
    RouteOutOfReach {
        /// The point (m).
        at: [f64; 3],
        /// Why.
        error: TwinError,
    },
    /// The ball met a sphere on the way: the machine stopped and backed off upwards.
    UnexpectedTrigger {
        /// Sphere (0-based).
        sphere: usize,
        /// Largest stylus deflection in the stop (m).
        deflection: f64,
        /// The probe's overtravel allowance (m).
        allowance: f64,
    },
    /// Stopped from outside (the observer's abort hook) on the way.
    Aborted,
}

impl CycleMissReason {
    /// Whether the cycle refused the point before its approach (the text starts `refused:`).
    #[must_use]
    pub fn is_refusal(&self) -> bool {
        matches!(
            self,
            Self::ApproachBlocked { .. }
                | Self::Unsensed(_)
                | Self::RouteBlocked(_)
                | Self::PrehitOutOfReach(_)
                | Self::RouteOutOfReach { .. }
                | Self::ApproachOutOfReach(_)
        )
    }
}

impl fmt::Display for CycleMissReason {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::ApproachBlocked {
                part,
                obstacle,
                margin,
                stop,
            } => {
                write!(
                    f,
                    "refused: on the approach the {part} would come within {:.1} mm of {obstacle}",
                    margin * 1e3
                )?;
                if let Some(s) = stop {
                    write!(
                        f,
                        " (the stop after a trigger runs {:.3} mm past the contact: pre-travel, {:.1} mm/s × {:.0} µs of latency and v²/2a = {:.3} mm at {:.0} mm/s²)",
                        s.run * 1e3,
                        s.speed * 1e3,
                        s.latency * 1e6,
                        s.speed * s.speed / (2.0 * s.accel) * 1e3,
                        s.accel * 1e3
                    )?;
                }
                Ok(())
            }
            Self::Unsensed(u) => write!(f, "refused: {u}"),
            Self::RouteBlocked(why) => write!(f, "refused: the move to the pre-hit point: {why}"),
            Self::PrehitOutOfReach(e) => write!(f, "refused: the pre-hit point is out of reach: {e}"),
            Self::RouteOutOfReach { at, error } => write!(
                f,
                "refused: the route to the pre-hit point goes out of reach at ({:.3}, {:.3}, {:.3}) mm: {error}",
                at[0] * 1e3,
                at[1] * 1e3,
                at[2] * 1e3
            ),
            Self::UnexpectedTrigger {
                sphere,
                deflection,
                allowance,
            } => {
                write!(
                    f,
                    "unexpected trigger on sphere {} during the move (stylus deflection up to {:.3} mm in the stop",
                    sphere + 1,
                    deflection * 1e3
                )?;
                if deflection > allowance {
                    write!(f, ", beyond the {:.3} mm allowance", allowance * 1e3)?;
                }
                write!(f, ")")
            }
            Self::ApproachOutOfReach(e) => write!(f, "refused: the approach is out of reach: {e}"),
            Self::NoTrigger { search, sphere } => write!(
                f,
                "miss: no trigger within {:.2} mm past the nominal contact (is sphere {} where the scenario says?)",
                search * 1e3,
                sphere + 1
            ),
            Self::UnsensedContact(u) => write!(f, "miss: {u}"),
            Self::OtherSphere(s) => write!(f, "miss: the ball touched sphere {} instead", s + 1),
            Self::Aborted => write!(f, "aborted: stopped from outside"),
            Self::Overtravel { max, allowance } => write!(
                f,
                "stylus overtravel {:.3} mm exceeds the allowance {:.3} mm",
                max * 1e3,
                allowance * 1e3
            ),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn refusals_say_refused_and_misses_do_not() {
        let u = Unsensed {
            angle: 0.1,
            half_angle: 0.2,
            force: 0.5,
        };
        let all = [
            CycleMissReason::RouteBlocked("x".into()),
            CycleMissReason::Unsensed(u),
            CycleMissReason::UnsensedContact(u),
            CycleMissReason::OtherSphere(1),
            CycleMissReason::NoTrigger {
                search: 1e-3,
                sphere: 0,
            },
            CycleMissReason::UnexpectedTrigger {
                sphere: 0,
                deflection: 2e-3,
                allowance: 1e-3,
            },
        ];
        for r in &all {
            assert_eq!(r.is_refusal(), r.to_string().starts_with("refused:"), "{r}");
        }
        assert_eq!(
            all[5].to_string(),
            "unexpected trigger on sphere 1 during the move (stylus deflection up to 2.000 mm in the stop, beyond the 1.000 mm allowance)"
        );
    }
}
