//! Measurement plans: where on each sphere artifact the probe touches (geometry only); and the
//! verification volume, where the identified model is checked ([`VerificationVolume`]).
//!
//! A plan gives, per point, the sphere, the outward surface normal `n` and the probe-ball
//! centre at contact `c + R n` (R = sphere radius + ball radius). The probe approaches along
//! `−n`. Point sets are deterministic (no random draw), so a plan is reproducible by its
//! parameters alone.

use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

use crate::mechanics::Contact;

mod reverse;
mod volume;

pub use reverse::{ReversePlan, reverse_approaches};
pub use volume::{VerificationVolume, sample_volume};

/// The point layout on one sphere.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum Layout {
    /// Whole sphere, area-uniform (Fibonacci spiral).
    Full,
    /// Upper cap with polar angle ≤ `max_polar` (rad), area-uniform (Fibonacci spiral).
    Cap {
        /// Largest polar angle from +z (rad).
        max_polar: f64,
    },
    /// The 25 points of ISO 10360-5 style probing: 1 at the pole, 4 at 22.5° below the pole,
    /// 8 at 45°, 4 at 67.5°, 8 on the equator; rings alternately rotated.
    Iso10360,
}

/// One planned touch.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlannedPoint {
    /// Sphere index (0-based).
    pub sphere: usize,
    /// Outward unit normal at the contact point.
    pub normal: Vector3<f64>,
    /// Probe-ball centre at contact (m).
    pub tip: Vector3<f64>,
    /// Unit direction of the probe's motion at contact, into the surface (`d·normal < 0`):
    /// `−normal` unless the plan chooses another ([`reverse_approaches`]). A ball moving along
    /// any such `d` first meets the sphere exactly at `tip`, so the touch is the same point.
    pub direction: Vector3<f64>,
}

impl PlannedPoint {
    /// Direction of the probe's motion into the surface ([`PlannedPoint::direction`]).
    #[must_use]
    pub fn approach(&self) -> Vector3<f64> {
        self.direction
    }

    /// The touch as the mechanics sees it: the tip, the direction of motion, the normal.
    #[must_use]
    pub fn contact(&self) -> Contact {
        Contact {
            tip: self.tip,
            direction: self.direction,
            normal: self.normal,
        }
    }
}

const GOLDEN_ANGLE: f64 = 2.399_963_229_728_653;

/// `n` unit normals of `layout` (for [`Layout::Iso10360`], `n` is ignored: always 25).
#[must_use]
pub fn normals(layout: Layout, n: usize) -> Vec<Vector3<f64>> {
    let spiral = |cos_min: f64| {
        (0..n)
            .map(|i| {
                // Area-uniform in cos θ over [cos_min, 1], midpoint rule: the pole region is
                // sampled as densely as the rim.
                let c = 1.0 - (1.0 - cos_min) * (i as f64 + 0.5) / n as f64;
                let s = (1.0 - c * c).max(0.0).sqrt();
                let phi = GOLDEN_ANGLE * i as f64;
                Vector3::new(s * phi.cos(), s * phi.sin(), c)
            })
            .collect()
    };
    match layout {
        Layout::Full => spiral(-1.0),
        Layout::Cap { max_polar } => spiral(max_polar.cos()),
        Layout::Iso10360 => {
            let mut v = vec![Vector3::z()];
            for (count, polar_deg, offset_deg) in
                [(4, 22.5, 0.0), (8, 45.0, 22.5), (4, 67.5, 45.0), (8, 90.0, 0.0)]
            {
                let t = f64::to_radians(polar_deg);
                for j in 0..count {
                    let phi = f64::to_radians(offset_deg + 360.0 * j as f64 / count as f64);
                    v.push(Vector3::new(t.sin() * phi.cos(), t.sin() * phi.sin(), t.cos()));
                }
            }
            v
        }
    }
}

/// Plan `counts[k]` points on sphere `k` with centre `centers[k]` and effective radius
/// `radii[k]` (m). Points come sphere by sphere.
#[must_use]
pub fn plan(layout: Layout, centers: &[Vector3<f64>], radii: &[f64], counts: &[usize]) -> Vec<PlannedPoint> {
    let mut out = Vec::new();
    for (k, ((c, r), &count)) in centers.iter().zip(radii).zip(counts).enumerate() {
        for normal in normals(layout, count) {
            out.push(PlannedPoint {
                sphere: k,
                normal,
                tip: c + normal * *r,
                direction: -normal,
            });
        }
    }
    out
}

/// Split `total` points over `spheres` spheres as evenly as possible, the first ones taking
/// the remainder.
#[must_use]
pub fn split_evenly(total: usize, spheres: usize) -> Vec<usize> {
    (0..spheres)
        .map(|k| total / spheres + usize::from(k < total % spheres))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn layouts_are_unit_and_respect_the_cap() {
        for layout in [
            Layout::Full,
            Layout::Cap {
                max_polar: 80f64.to_radians(),
            },
            Layout::Iso10360,
        ] {
            let v = normals(layout, 36);
            assert_eq!(v.len(), if layout == Layout::Iso10360 { 25 } else { 36 });
            for n in &v {
                assert!((n.norm() - 1.0).abs() < 1e-14);
            }
            if let Layout::Cap { max_polar } = layout {
                // Within the cap, and filling it: the rim and the pole are reached to within
                // the spacing of the points (area 2π(1 − cos θ_max) shared by 36).
                let rim = max_polar.cos();
                assert!(v.iter().all(|n| n.z >= rim));
                let band = (1.0 - rim) / 36.0;
                let lowest = v.iter().map(|n| n.z).fold(f64::INFINITY, f64::min);
                let highest = v.iter().map(|n| n.z).fold(f64::NEG_INFINITY, f64::max);
                assert!(lowest - rim <= band, "lowest z {lowest}, rim {rim}");
                assert!(1.0 - highest <= band, "highest z {highest}");
            }
        }
        // Area-uniform full sphere: centroid near the origin.
        let c: Vector3<f64> = normals(Layout::Full, 400).iter().sum::<Vector3<f64>>() / 400.0;
        assert!(c.norm() < 1e-2);
        // ISO layout: 8 points on the equator.
        assert_eq!(
            normals(Layout::Iso10360, 0)
                .iter()
                .filter(|n| n.z.abs() < 1e-12)
                .count(),
            8
        );
    }

    #[test]
    fn split_keeps_the_total() {
        assert_eq!(split_evenly(36, 4), vec![9, 9, 9, 9]);
        assert_eq!(split_evenly(36, 5), vec![8, 7, 7, 7, 7]);
        let tips = plan(Layout::Full, &[Vector3::new(0.0, 0.0, 0.1)], &[0.0137], &[10]);
        assert!(
            tips.iter()
                .all(|p| ((p.tip - Vector3::new(0.0, 0.0, 0.1)).norm() - 0.0137).abs() < 1e-15)
        );
    }
}
