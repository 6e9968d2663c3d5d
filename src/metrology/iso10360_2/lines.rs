//! The seven measuring lines of the length test in the cylindrical verification volume.

use std::fmt;

use nalgebra::Vector3;

use crate::plan::VerificationVolume;

/// Which of the seven positions a measuring line is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum LineKind {
    /// Space diagonal `index` (1…4): from the bottom rim at azimuth 45° + (index − 1)·90° to
    /// the top rim diametrically opposite, through the volume's centre.
    SpaceDiagonal {
        /// 1…4.
        index: u8,
    },
    /// Along x through the axis at mid-height, rim to rim.
    AlongX,
    /// Along y through the axis at mid-height, rim to rim.
    AlongY,
    /// Along the cylinder's axis, bottom to top.
    Vertical,
}

impl LineKind {
    /// The seven positions, in the order [`measuring_lines`] gives them.
    pub const ALL: [Self; 7] = [
        Self::SpaceDiagonal { index: 1 },
        Self::SpaceDiagonal { index: 2 },
        Self::SpaceDiagonal { index: 3 },
        Self::SpaceDiagonal { index: 4 },
        Self::AlongX,
        Self::AlongY,
        Self::Vertical,
    ];
}

impl fmt::Display for LineKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::SpaceDiagonal { index } => {
                let a = 45 + 90 * (u32::from(*index) - 1);
                write!(
                    f,
                    "space diagonal {index} (bottom {a}° to top {}°)",
                    (a + 180) % 360
                )
            }
            Self::AlongX => f.write_str("along x"),
            Self::AlongY => f.write_str("along y"),
            Self::Vertical => f.write_str("vertical"),
        }
    }
}

/// A measuring line: a segment of the verification volume along which lengths are measured.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MeasuringLine {
    /// Which position.
    pub kind: LineKind,
    /// Start point, probe-tip coordinates (m).
    pub start_m: Vector3<f64>,
    /// End point (m).
    pub end_m: Vector3<f64>,
}

impl MeasuringLine {
    /// Length of the segment (m).
    #[must_use]
    pub fn length_m(&self) -> f64 {
        (self.end_m - self.start_m).norm()
    }

    /// Unit direction from start to end.
    #[must_use]
    pub fn direction(&self) -> Vector3<f64> {
        (self.end_m - self.start_m).normalize()
    }

    /// Midpoint (m).
    #[must_use]
    pub fn midpoint_m(&self) -> Vector3<f64> {
        (self.start_m + self.end_m) / 2.0
    }
}

/// Whether `p` (m) lies in the volume, its boundary and `tol_m` (m) beyond it included.
#[must_use]
pub fn volume_contains(volume: &VerificationVolume, p: &Vector3<f64>, tol_m: f64) -> bool {
    p.x.hypot(p.y) <= volume.radius + tol_m && p.z >= volume.z_min - tol_m && p.z <= volume.z_max + tol_m
}

/// The longest segment in the volume (m): a diameter of the bottom circle to the opposite
/// point of the top one, `sqrt((2r)² + h²)`.
#[must_use]
pub fn longest_space_diagonal_m(volume: &VerificationVolume) -> f64 {
    (2.0 * volume.radius).hypot(volume.z_max - volume.z_min)
}

/// Whether the volume is a proper cylinder (finite, positive radius and height).
#[must_use]
pub fn volume_is_valid(volume: &VerificationVolume) -> bool {
    let v = [volume.radius, volume.z_min, volume.z_max];
    v.iter().all(|x| x.is_finite()) && volume.radius > 0.0 && volume.z_max > volume.z_min
}

/// The seven measuring lines of the adapted ISO 10360-2 test in `volume` (valid: see
/// [`volume_is_valid`]), endpoints on its boundary: the four space diagonals of the square
/// prism inscribed in the cylinder (each a longest segment of the cylinder too), then x, y
/// and the axis (docs/metrology.md).
#[must_use]
pub fn measuring_lines(volume: &VerificationVolume) -> Vec<MeasuringLine> {
    let (r, z0, z1) = (volume.radius, volume.z_min, volume.z_max);
    let zm = (z0 + z1) / 2.0;
    LineKind::ALL
        .iter()
        .map(|&kind| {
            let (start_m, end_m) = match kind {
                LineKind::SpaceDiagonal { index } => {
                    let a = (45.0 + 90.0 * f64::from(index - 1)).to_radians();
                    let (c, s) = (r * a.cos(), r * a.sin());
                    (Vector3::new(c, s, z0), Vector3::new(-c, -s, z1))
                }
                LineKind::AlongX => (Vector3::new(-r, 0.0, zm), Vector3::new(r, 0.0, zm)),
                LineKind::AlongY => (Vector3::new(0.0, -r, zm), Vector3::new(0.0, r, zm)),
                LineKind::Vertical => (Vector3::new(0.0, 0.0, z0), Vector3::new(0.0, 0.0, z1)),
            };
            MeasuringLine { kind, start_m, end_m }
        })
        .collect()
}
