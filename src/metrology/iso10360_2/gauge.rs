//! Material standards of size and how a length is measured on them: a gauge (block or step
//! gauge: two plane faces) probed bidirectionally, and a ball bar (two spheres).

use nalgebra::Vector3;
use thiserror::Error;

use crate::metrology::pretravel_map::unit;
use crate::metrology::qualification::QualifiedProbe;
use crate::metrology::sphere_fit::{SphereFit, SphereFitError, SphereFitSettings, fit_sphere};
use crate::metrology::touch::{ProbeTouch, TouchError, check_into_surface, checked};

/// One plane face of a gauge.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GaugeFace {
    /// The face's centre, where it is probed (m).
    pub centre_m: Vector3<f64>,
    /// Its outward unit normal (out of the material).
    pub normal: Vector3<f64>,
}

impl GaugeFace {
    /// The touch planned on this face with a ball of radius `ball_radius_m` (m): the ball
    /// centre at contact `centre + r·n`, approached from outside along `−n`.
    #[must_use]
    pub fn planned_touch(&self, ball_radius_m: f64) -> ProbeTouch {
        ProbeTouch::new(self.centre_m + self.normal * ball_radius_m, -self.normal)
    }
}

/// A calibrated length between two parallel faces of a gauge (a gauge block, or two faces of
/// a step gauge).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LengthGauge {
    /// The first face (length measured from it).
    pub face_a: GaugeFace,
    /// The second face.
    pub face_b: GaugeFace,
    /// Calibrated distance between the faces along the gauge's axis (m).
    pub calibrated_length_m: f64,
}

impl LengthGauge {
    /// A gauge block of length `length_m` (m) centred at `midpoint_m` (m) along `axis`
    /// (normalised here): face A at `midpoint − L/2·u` facing −u, face B at `midpoint + L/2·u`
    /// facing +u; probed from outside, the two touches approach in opposite directions.
    #[must_use]
    pub fn block(midpoint_m: &Vector3<f64>, axis: &Vector3<f64>, length_m: f64) -> Self {
        let u = axis.normalize();
        Self {
            face_a: GaugeFace {
                centre_m: midpoint_m - u * (length_m / 2.0),
                normal: -u,
            },
            face_b: GaugeFace {
                centre_m: midpoint_m + u * (length_m / 2.0),
                normal: u,
            },
            calibrated_length_m: length_m,
        }
    }

    /// A step gauge's two faces `length_m` (m) apart along `axis` (normalised), centred at
    /// `midpoint_m` (m), both facing `facing` (normalised): probed in the same direction, so
    /// that the probe's size and reversal errors cancel (unidirectional).
    #[must_use]
    pub fn unidirectional(
        midpoint_m: &Vector3<f64>,
        axis: &Vector3<f64>,
        length_m: f64,
        facing: &Vector3<f64>,
    ) -> Self {
        let (u, n) = (axis.normalize(), facing.normalize());
        Self {
            face_a: GaugeFace {
                centre_m: midpoint_m - u * (length_m / 2.0),
                normal: n,
            },
            face_b: GaugeFace {
                centre_m: midpoint_m + u * (length_m / 2.0),
                normal: n,
            },
            calibrated_length_m: length_m,
        }
    }

    /// The unit axis from face A's centre to face B's.
    #[must_use]
    pub fn axis(&self) -> Vector3<f64> {
        (self.face_b.centre_m - self.face_a.centre_m).normalize()
    }

    /// Whether the faces are probed in opposite directions (outward normals opposed), so that
    /// the probe's size and the machine's reversal errors enter the length.
    #[must_use]
    pub fn is_bidirectional(&self) -> bool {
        self.face_a.normal.dot(&self.face_b.normal) < 0.0
    }

    /// The two planned touches (face A, face B) with a ball of radius `ball_radius_m` (m).
    #[must_use]
    pub fn planned_touches(&self, ball_radius_m: f64) -> [ProbeTouch; 2] {
        [
            self.face_a.planned_touch(ball_radius_m),
            self.face_b.planned_touch(ball_radius_m),
        ]
    }
}

/// A ball bar: two spheres whose centre distance is calibrated.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BallBar {
    /// Centre of ball A (m).
    pub centre_a_m: Vector3<f64>,
    /// Centre of ball B (m).
    pub centre_b_m: Vector3<f64>,
    /// Diameter of each ball (m).
    pub ball_diameter_m: f64,
    /// Calibrated centre-to-centre distance (m).
    pub calibrated_length_m: f64,
}

impl BallBar {
    /// A bar of length `length_m` (m) centred at `midpoint_m` along `axis` (normalised).
    #[must_use]
    pub fn centred(
        midpoint_m: &Vector3<f64>,
        axis: &Vector3<f64>,
        length_m: f64,
        ball_diameter_m: f64,
    ) -> Self {
        let u = axis.normalize();
        Self {
            centre_a_m: midpoint_m - u * (length_m / 2.0),
            centre_b_m: midpoint_m + u * (length_m / 2.0),
            ball_diameter_m,
            calibrated_length_m: length_m,
        }
    }

    /// Planned touches on ball A and on ball B with a ball of radius `ball_radius_m` (m): the
    /// ISO 10360-5 directions (the upper hemisphere, the stylus hanging down) more than
    /// `stem_clearance_rad` from the direction t towards the other ball, where the bar's stem
    /// meets the ball (35° keeps 20 of the 25 on a vertical bar's lower ball).
    #[must_use]
    pub fn planned_touches(&self, ball_radius_m: f64, stem_clearance_rad: f64) -> [Vec<ProbeTouch>; 2] {
        let limit = stem_clearance_rad.cos();
        let r = self.ball_diameter_m / 2.0 + ball_radius_m;
        let t = (self.centre_b_m - self.centre_a_m).normalize();
        let on = |c: Vector3<f64>, towards: Vector3<f64>| {
            crate::metrology::iso10360_5::iso10360_5_normals()
                .into_iter()
                .filter(|n| n.dot(&towards) < limit)
                .map(|n| ProbeTouch::new(c + n * r, -n))
                .collect()
        };
        [on(self.centre_a_m, t), on(self.centre_b_m, -t)]
    }
}

/// Why a length could not be measured.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum LengthError {
    /// A gauge's touch is unusable (index 0 = face A, 1 = face B).
    #[error("gauge: {0}")]
    Touch(#[from] TouchError),
    /// A ball bar's touch is unusable (index within that ball's touches).
    #[error("ball {ball}: {source}")]
    BallTouch {
        /// `A` or `B`.
        ball: char,
        /// What is wrong with the touch.
        source: TouchError,
    },
    /// A face normal is not a direction, or the faces coincide.
    #[error("the gauge is degenerate: {0}")]
    Gauge(&'static str),
    /// A ball's sphere fit failed.
    #[error("ball {ball}: {source}")]
    Fit {
        /// `A` or `B`.
        ball: char,
        /// The fit's error.
        source: SphereFitError,
    },
}

/// The length of `gauge` measured by one touch on each face with the qualified `probe` (m):
/// each face's surface point is `x − r_eff(n)·n` (n its outward normal as placed) and the
/// length is their distance along the gauge's axis u. For a block (n_A = −u, n_B = +u) this is
/// `(x_B − x_A)·u − r_eff(n_A) − r_eff(n_B)`.
pub fn measure_gauge(
    gauge: &LengthGauge,
    touch_a: &ProbeTouch,
    touch_b: &ProbeTouch,
    probe: &QualifiedProbe,
) -> Result<f64, LengthError> {
    let (centres, directions) = checked(&[*touch_a, *touch_b])?;
    let (Some(na), Some(nb)) = (unit(&gauge.face_a.normal), unit(&gauge.face_b.normal)) else {
        return Err(LengthError::Gauge("a face normal is zero or not finite"));
    };
    let span = gauge.face_b.centre_m - gauge.face_a.centre_m;
    let Some(u) = unit(&span) else {
        return Err(LengthError::Gauge("the two faces' centres coincide"));
    };
    check_into_surface(&directions, &[na, nb])?;
    let sa = probe.surface_point(&centres[0], &na);
    let sb = probe.surface_point(&centres[1], &nb);
    Ok((sb - sa).dot(&u))
}

/// A ball bar's measured length: the distance between the centres of free-radius sphere fits
/// of the ball centres on each ball (the probe's size cancels in each fit).
#[derive(Debug, Clone, PartialEq)]
pub struct BallBarLength {
    /// Centre-to-centre distance (m).
    pub length_m: f64,
    /// The fit of ball A.
    pub fit_a: SphereFit,
    /// The fit of ball B.
    pub fit_b: SphereFit,
}

/// Measure a ball bar from the touches on its two balls.
pub fn measure_ball_bar(
    touches_a: &[ProbeTouch],
    touches_b: &[ProbeTouch],
    settings: &SphereFitSettings,
) -> Result<BallBarLength, LengthError> {
    let fit = |touches: &[ProbeTouch], ball: char| -> Result<SphereFit, LengthError> {
        let touch = |source| LengthError::BallTouch { ball, source };
        let (centres, directions) = checked(touches).map_err(touch)?;
        let fit = fit_sphere(&centres, settings).map_err(|source| LengthError::Fit { ball, source })?;
        let normals: Vec<Vector3<f64>> = centres.iter().map(|m| (m - fit.centre).normalize()).collect();
        check_into_surface(&directions, &normals).map_err(touch)?;
        Ok(fit)
    };
    let fit_a = fit(touches_a, 'A')?;
    let fit_b = fit(touches_b, 'B')?;
    Ok(BallBarLength {
        length_m: (fit_b.centre - fit_a.centre).norm(),
        fit_a,
        fit_b,
    })
}
