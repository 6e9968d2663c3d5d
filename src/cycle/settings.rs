//! The settings of the probing cycle.

use serde::{Deserialize, Serialize};

/// Probing speeds of a touch-trigger probe (mm/s): TP20-class probes are specified for
/// 0.1 … 50 mm/s or so; above, the stop after a trigger outruns the stylus's overtravel and
/// the pre-travel's speed dependence grows (the `[cycle] probing_speed_mm_s` key's range).
pub const PROBING_SPEED_RANGE_MM_S: (f64, f64) = (0.1, 50.0);

/// Settings of the probing cycle (SI).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct CycleSettings {
    /// Path speed of the approach (m/s).
    pub probing_speed: f64,
    /// Path acceleration to and from the probing speed (m/s²).
    pub probing_accel: f64,
    /// Pre-hit distance before the nominal contact, along the approach (m).
    pub prehit: f64,
    /// How far past the nominal contact the approach searches before a miss (m).
    pub search: f64,
    /// Clearance every move keeps from every obstacle (m); less than `prehit`, so that the
    /// moves between pre-hit points near one sphere stay straight.
    pub margin: f64,
    /// Clearance the stylus, probe body and effector keep from the sphere being probed on its
    /// approach, up to `prehit` past the nominal contact (m).
    pub approach_margin: f64,
    /// Height of the tip for re-routed moves (m); default 10 mm over the highest sphere.
    pub safe_height: Option<f64>,
    /// The fine phase of an approach begins when the ball is this close to an artifact (m);
    /// 100 µm by default. The switch to the fine settings disturbs the machine and must be over
    /// before the contact: how the default was chosen is in docs/probe.md (the fine distance).
    /// Retracts, stops after a trigger and moves run with the transit settings: no reading is
    /// taken on them.
    pub fine_distance: f64,
}

impl CycleSettings {
    /// How far past the contact the ball travels before it stops, at most, for a probe
    /// `spec`: the largest pre-travel over the directions it senses (6σ of repeatability
    /// included), the latency at the probing speed, and the stop at the probing
    /// acceleration, v²/(2a) (m). Beyond the probe's overtravel, every touch is an overtravel
    /// miss. Not in it: the trigger's lateness within a fine step (v·dt, about 1 µm at 5 mm/s)
    /// and the servo's overshoot of the stop (the cycle's overrun adds 50 µm for them). Before
    /// the overtravel is reached the undeflected stylus may meet the sphere: the cycle refuses
    /// such an approach (`approach_blocked`), which `check` does not foresee.
    #[must_use]
    pub fn stop_past_contact(&self, spec: &crate::mechanism::ProbeSpec) -> f64 {
        spec.pretravel_band(6.0).1
            + self.probing_speed * spec.latency
            + self.probing_speed * self.probing_speed / (2.0 * self.probing_accel)
    }
}

impl CycleSettings {
    /// How far past the contact an approach is checked for room: the stop
    /// ([`CycleSettings::stop_past_contact`]) and 50 µm for the trigger's lateness within a
    /// step and the servo's overshoot (m).
    #[must_use]
    pub fn overrun(&self, spec: &crate::mechanism::ProbeSpec) -> f64 {
        self.stop_past_contact(spec) + 50e-6
    }
}

impl Default for CycleSettings {
    fn default() -> Self {
        Self {
            probing_speed: 5e-3,
            probing_accel: 0.5,
            prehit: 0.5e-3,
            search: 1.0e-3,
            margin: 0.2e-3,
            approach_margin: 0.1e-3,
            safe_height: None,
            fine_distance: 100e-6,
        }
    }
}
