//! Locating a sphere before measuring it, as an operator does: five touches planned on where
//! the sphere is believed to stand (the pole and four at [`LocateSettings::polar`] from it),
//! made with a generous pre-hit and search, and a fit of the ball centres the controller reads
//! (its own model's forward kinematics of the latched encoders) to a sphere of the calibrated
//! radius plus the ball's ([`Cycle::locate`]). The plan then runs from the located centre.
//!
//! The radius is held fixed: it is known (the sphere's calibration and the stylus), and five
//! points on a 45° cap fit a free radius poorly — the radius and the centre's height trade
//! against each other: for this pattern the free fit's centre height is 6.6 times as
//! uncertain as the fixed-radius fit's (σ from (JᵀJ)⁻¹: 14.6 against 1/3), with one degree of
//! freedom left instead of two. The centre is in the controller's frame (where it will command the
//! plan's points): on an uncalibrated machine that is not where the sphere truly is, and it
//! need not be.

use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

use super::Cycle;
use super::CycleSettings;
use super::miss::CycleMiss;
use super::observer::CycleObserver;
use super::point::Probed;
use crate::kinematics::{Params, forward};
use crate::metrology::sphere_fit::{SphereFitSettings, fit_sphere_with_radius};
use crate::plan::PlannedPoint;
use crate::twin::TwinError;

/// Touches of a location.
pub const LOCATE_POINTS: usize = 5;

/// Fewest touches a location fits (a fixed-radius fit has 3 unknowns; four points in a plane,
/// the ring without its pole, are refused by the fit: two mirror spheres hold them).
pub const LOCATE_MIN_TOUCHES: usize = 4;

/// Largest radial residual of a location's touches about the fitted sphere (m): more, and the
/// touches are not all on the sphere (a stem, another sphere, a sphere of another size).
pub const LOCATE_RESIDUAL_LIMIT: f64 = 0.2e-3;

/// Settings of the location cycle (SI).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct LocateSettings {
    /// Pre-hit distance of the location's approaches (m).
    pub prehit: f64,
    /// Search past the nominal contact of the location's approaches (m).
    pub search: f64,
    /// Polar angle of the four touches around the pole (rad).
    pub polar: f64,
}

impl Default for LocateSettings {
    /// 3 mm pre-hit and search (a sphere placed to a millimetre or so, on a machine whose
    /// uncalibrated zero offsets misplace the tip by a millimetre or two), 45° around the pole
    /// (clear of a downward stem, in reach wherever the pole is).
    fn default() -> Self {
        Self {
            prehit: 3e-3,
            search: 3e-3,
            polar: 45f64.to_radians(),
        }
    }
}

impl LocateSettings {
    /// The cycle of the location's touches on `base`: the location's pre-hit and search, and
    /// moves that keep the location's pre-hit less `base`'s move margin from the stands where
    /// they are believed (at least `base`'s margin): a sphere that far from where it is
    /// believed is not met on the way between the location's points, as it would be with the
    /// plan's 0.2 mm margin.
    #[must_use]
    pub fn cycle(&self, base: &CycleSettings) -> CycleSettings {
        CycleSettings {
            prehit: self.prehit,
            search: self.search,
            margin: (self.prehit - base.margin).max(base.margin),
            ..*base
        }
    }
}

/// The location's planned points on sphere `sphere` believed at `centre`, with the radius
/// `radius` of the ball centre at contact (sphere plus ball, m): the pole, then four at
/// `polar` from it at azimuths 0°, 90°, 180°, 270°.
#[must_use]
pub fn location_points(sphere: usize, centre: &Vector3<f64>, radius: f64, polar: f64) -> Vec<PlannedPoint> {
    let mut normals = vec![Vector3::z()];
    normals.extend((0..LOCATE_POINTS - 1).map(|j| {
        let phi = std::f64::consts::FRAC_PI_2 * j as f64;
        Vector3::new(polar.sin() * phi.cos(), polar.sin() * phi.sin(), polar.cos())
    }));
    normals
        .into_iter()
        .map(|n| PlannedPoint {
            sphere,
            normal: n,
            tip: centre + n * radius,
            direction: -n,
        })
        .collect()
}

/// One touch of a location, as the controller read it.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct LocationTouch {
    /// Index among the location's points (0 the pole).
    pub index: usize,
    /// Encoder-derived carriage positions at the latch (m).
    pub q: [f64; 3],
    /// The ball centre the controller's model reads there (m).
    pub tip: [f64; 3],
    /// Radial residual about the fitted sphere (m); 0 when no fit was made.
    pub residual: f64,
}

/// What locating one sphere found.
#[derive(Debug, Clone, PartialEq)]
pub struct SphereLocation {
    /// Sphere (0-based).
    pub sphere: usize,
    /// Where it was believed (m, the controller's frame).
    pub nominal: Vector3<f64>,
    /// Where the fit puts it (m); `None` when the location failed.
    pub located: Option<Vector3<f64>>,
    /// The touches made.
    pub touches: Vec<LocationTouch>,
    /// The location's points without a touch, with why.
    pub misses: Vec<CycleMiss>,
    /// Why the location failed, when it did.
    pub failure: Option<String>,
}

impl SphereLocation {
    /// Located − believed centre (m), when located.
    #[must_use]
    pub fn shift(&self) -> Option<Vector3<f64>> {
        self.located.map(|c| c - self.nominal)
    }

    /// Largest |radial residual| of the touches about the fitted sphere (m).
    #[must_use]
    pub fn max_residual(&self) -> f64 {
        self.touches.iter().map(|t| t.residual.abs()).fold(0.0, f64::max)
    }
}

impl Cycle<'_> {
    /// Locate sphere `sphere`, believed at `nominal` with ball-centre radius `radius` (m), with
    /// this cycle's settings (the location's pre-hit and search) and points at `polar` from
    /// the pole ([`location_points`]): touch each, latch it at the cycle's draw of its index,
    /// read the ball centre through the controller's model `controller`, fit a sphere of
    /// `radius`. A location with fewer than [`LOCATE_MIN_TOUCHES`] touches, a fit that fails
    /// or residuals beyond [`LOCATE_RESIDUAL_LIMIT`] is returned with its failure and no
    /// centre. `Err` only when the twin itself fails.
    #[allow(clippy::too_many_arguments)]
    pub fn locate(
        &mut self,
        sphere: usize,
        nominal: &Vector3<f64>,
        radius: f64,
        polar: f64,
        controller: &Params,
        observer: &mut dyn CycleObserver,
    ) -> Result<SphereLocation, TwinError> {
        let mut touches = Vec::new();
        let mut misses = Vec::new();
        let mut failure = None;
        for (index, p) in location_points(sphere, nominal, radius, polar).iter().enumerate() {
            match self.touch(index, p, observer)? {
                Probed::Touch(trace) => {
                    let z = self.draws.get(index).copied().unwrap_or(0.0);
                    let read = trace
                        .latch(&self.probe, z)
                        .map_err(|e| format!("touch {}: the latch failed: {e}", index + 1))
                        .and_then(|l| {
                            forward(controller, &l.q)
                                .map(|tip| (l.q, tip))
                                .map_err(|e| format!("touch {}: no tip for its readings: {e}", index + 1))
                        });
                    match read {
                        Ok((q, tip)) => touches.push(LocationTouch {
                            index,
                            q,
                            tip: tip.into(),
                            residual: 0.0,
                        }),
                        Err(why) => failure = failure.or(Some(why)),
                    }
                }
                Probed::Miss(m) => misses.push(m),
            }
        }
        let mut located = None;
        if failure.is_none() {
            if touches.len() < LOCATE_MIN_TOUCHES {
                failure = Some(format!(
                    "{} of {LOCATE_POINTS} touches made, {LOCATE_MIN_TOUCHES} needed",
                    touches.len()
                ));
            } else {
                let points: Vec<Vector3<f64>> = touches.iter().map(|t| Vector3::from(t.tip)).collect();
                match fit_sphere_with_radius(&points, radius, &SphereFitSettings::default()) {
                    Err(e) => failure = Some(format!("the sphere fit failed: {e}")),
                    Ok(fit) => {
                        for (t, r) in touches.iter_mut().zip(&fit.residuals) {
                            t.residual = *r;
                        }
                        let worst = fit.residuals.iter().map(|r| r.abs()).fold(0.0, f64::max);
                        if worst > LOCATE_RESIDUAL_LIMIT {
                            failure = Some(format!(
                                "a touch lies {:.3} mm off the fitted sphere (at most {:.3} mm): not every touch is on the sphere",
                                worst * 1e3,
                                LOCATE_RESIDUAL_LIMIT * 1e3
                            ));
                        } else {
                            located = Some(fit.centre);
                        }
                    }
                }
            }
        }
        Ok(SphereLocation {
            sphere,
            nominal: *nominal,
            located,
            touches,
            misses,
            failure,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_points_are_the_pole_and_four_at_the_polar_angle() {
        let c = Vector3::new(0.01, -0.02, 0.1);
        let pts = location_points(2, &c, 0.0137, 45f64.to_radians());
        assert_eq!(pts.len(), LOCATE_POINTS);
        assert!((pts[0].tip - (c + Vector3::z() * 0.0137)).norm() < 1e-15);
        for p in &pts {
            assert_eq!(p.sphere, 2);
            assert!(((p.tip - c).norm() - 0.0137).abs() < 1e-15);
            assert!((p.direction + p.normal).norm() < 1e-15);
        }
        for p in &pts[1..] {
            assert!((p.normal.z - 45f64.to_radians().cos()).abs() < 1e-15);
        }
    }
}
