//! Bidirectional plans: every point touched twice, the second time along an approach that
//! reverses the carriages' motions, so that a carriage whose flank follows its motion (guide
//! friction above the gravity preload) bears on the other flank of its nut.

use nalgebra::Vector3;

use super::PlannedPoint;
use crate::kinematics::Params;
use crate::mechanics::AT_REST;

/// A bidirectional plan and what it achieved.
#[derive(Debug, Clone, PartialEq)]
pub struct ReversePlan {
    /// The points: each planned point along `−normal`, then along the reversing approach.
    pub points: Vec<PlannedPoint>,
    /// Per axis, the number of pairs whose second approach moves that carriage the other way.
    pub reversed: [usize; 3],
}

/// Carriage velocity of the nominal machine ([`crate::mechanics::carriage_velocity`]); `None`
/// where the machine has no inverse there.
fn carriage_velocity(params: &Params, tip: &Vector3<f64>, d: &Vector3<f64>) -> Option<Vector3<f64>> {
    crate::mechanics::carriage_velocity(params, tip, d).ok()
}

/// Unit vectors `e1`, `e2` completing `a` (unit) to a right-handed orthonormal frame.
fn frame(a: &Vector3<f64>) -> (Vector3<f64>, Vector3<f64>) {
    let helper = if a.x.abs() < 0.9 {
        Vector3::x()
    } else {
        Vector3::y()
    };
    let e1 = a.cross(&helper).normalize();
    (e1, a.cross(&e1))
}

/// Sign of each carriage's motion, 0 where it is (nearly) at rest ([`AT_REST`]).
fn motion(v: &Vector3<f64>) -> [i8; 3] {
    let speed = v.norm();
    std::array::from_fn(|i| {
        if v[i].abs() < AT_REST * speed {
            0
        } else if v[i] > 0.0 {
            1
        } else {
            -1
        }
    })
}

/// Touch every point of `points` twice: along `−normal`, then along the direction within
/// `max_angle` (rad) of `−normal` that reverses the most carriage motions of the nominal
/// machine `params` (ties: the one whose slowest reversed carriage is fastest). The search is
/// a fixed grid of directions (12 tilts × 72 azimuths), so the plan is deterministic.
#[must_use]
pub fn reverse_approaches(points: &[PlannedPoint], params: &Params, max_angle: f64) -> ReversePlan {
    let mut out = Vec::with_capacity(2 * points.len());
    let mut reversed = [0usize; 3];
    for p in points {
        out.push(*p);
        let into = -p.normal;
        let mut best = (into, 0usize, 0.0f64);
        if let Some(v1) = carriage_velocity(params, &p.tip, &into) {
            let m1 = motion(&v1);
            let (e1, e2) = frame(&into);
            for ia in 1..=12 {
                let alpha = max_angle * f64::from(ia) / 12.0;
                for ip in 0..72 {
                    let phi = std::f64::consts::TAU * f64::from(ip) / 72.0;
                    let d = into * alpha.cos() + (e1 * phi.cos() + e2 * phi.sin()) * alpha.sin();
                    let Some(v) = carriage_velocity(params, &p.tip, &d) else {
                        continue;
                    };
                    let m = motion(&v);
                    let flips: Vec<usize> = (0..3).filter(|&i| m1[i] != 0 && m[i] == -m1[i]).collect();
                    let slowest = flips
                        .iter()
                        .map(|&i| v[i].abs() / v.norm())
                        .fold(f64::INFINITY, f64::min);
                    let score = (flips.len(), if flips.is_empty() { 0.0 } else { slowest });
                    if score.0 > best.1 || (score.0 == best.1 && score.0 > 0 && score.1 > best.2) {
                        best = (d, score.0, score.1);
                    }
                }
            }
            if best.1 > 0 {
                let v = carriage_velocity(params, &p.tip, &best.0).unwrap_or(v1);
                let m = motion(&v);
                for i in 0..3 {
                    if m1[i] != 0 && m[i] == -m1[i] {
                        reversed[i] += 1;
                    }
                }
            }
        }
        out.push(PlannedPoint {
            direction: best.0,
            ..*p
        });
    }
    ReversePlan {
        points: out,
        reversed,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plan::{Layout, plan};

    #[test]
    fn second_approaches_reverse_carriages_and_stay_into_the_surface() {
        let params = Params::nominal();
        let c = Vector3::new(0.0, 0.0, 0.12);
        let base = plan(
            Layout::Cap {
                max_polar: 80f64.to_radians(),
            },
            &[c],
            &[0.0137],
            &[18],
        );
        let max_angle = 60f64.to_radians();
        let r = reverse_approaches(&base, &params, max_angle);
        assert_eq!(r.points.len(), 36);
        for (k, pair) in r.points.chunks(2).enumerate() {
            assert_eq!(pair[0], base[k]);
            assert_eq!(pair[1].tip, base[k].tip);
            let d = pair[1].direction;
            assert!((d.norm() - 1.0).abs() < 1e-12);
            // Into the surface, within the allowed tilt.
            assert!(-d.dot(&base[k].normal) >= max_angle.cos() - 1e-12);
            // Independently of the search: the reversed axes counted are real reversals.
            let v1 = carriage_velocity(&params, &pair[0].tip, &pair[0].direction).unwrap();
            let v2 = carriage_velocity(&params, &pair[1].tip, &d).unwrap();
            assert!((0..3).any(|i| v1[i] * v2[i] < 0.0), "pair {k}: {v1} {v2}");
        }
        // Moving down onto the cap drives every carriage outward; tilted approaches turn at
        // least one carriage inward at every point, and every axis somewhere.
        assert!(r.reversed.iter().all(|&n| n > 0), "{:?}", r.reversed);
        // The normal approach at the pole moves all three carriages outward.
        let pole = base
            .iter()
            .min_by(|a, b| b.normal.z.total_cmp(&a.normal.z))
            .unwrap();
        let v = carriage_velocity(&params, &pole.tip, &pole.direction).unwrap();
        assert!(v.iter().all(|&x| x > 0.0), "{v}");
    }
}
