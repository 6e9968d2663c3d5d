//! Routing of moves: straight when clear, around the sphere in the way, or over the safe
//! height; planned around the stands where the user believes them.

use nalgebra::Vector3;

use super::Cycle;
use crate::probe::Part;
use crate::probe::artifact::first_collision;

/// How far a move around a sphere lifts a leg's middle above the farther end's distance from
/// the sphere's centre (m), tried in turn; when none clears, the move goes over the safe height.
const AROUND_LIFTS: [f64; 4] = [0.5e-3, 1e-3, 2e-3, 4e-3];

/// How many times a move around a sphere may halve its legs.
const AROUND_DEPTH: usize = 3;

/// Length of the straight legs from `from` through `legs` (m).
fn path_length(from: &Vector3<f64>, legs: &[Vector3<f64>]) -> f64 {
    let mut a = from;
    let mut l = 0.0;
    for b in legs {
        l += (b - a).norm();
        a = b;
    }
    l
}

/// How far over the highest sphere (or gauge top) the ball passes on a re-routed move by
/// default (m): the default safe height is this over the highest top, plus the ball's radius.
pub const SAFE_HEIGHT_CLEARANCE: f64 = 0.010;

impl Cycle<'_> {
    /// The height of re-routed moves (m): the settings', else [`SAFE_HEIGHT_CLEARANCE`] over
    /// the highest sphere or gauge top (and the ball's radius).
    pub fn safe_height(&self) -> f64 {
        self.settings.safe_height.unwrap_or_else(|| {
            self.planned_obstacles
                .iter()
                .filter(|o| o.part.is_probed())
                .map(|o| o.shape.compute_aabb(&o.pose).maxs.z)
                .fold(f64::NEG_INFINITY, f64::max)
                + self.probe.spec.ball_radius
                + SAFE_HEIGHT_CLEARANCE
        })
    }

    /// The legs from the commanded position to `to`: straight when clear, else around the
    /// sphere in the way when that is no detour against the safe height ([`Cycle::around`]),
    /// else over the safe height; `Err` names the part and obstacle that block every route.
    pub(super) fn route(&self, to: &Vector3<f64>) -> Result<Vec<Vector3<f64>>, String> {
        let from = self.twin.commanded_tip();
        let m = self.settings.margin;
        let blocked = |a: &Vector3<f64>, b: &Vector3<f64>| {
            first_collision(self.parts, self.planned_obstacles, a, b, m, None)
                .map(|(part, o, _)| format!("the {} would hit {}", part.link, o.name()))
        };
        let Some(why) = blocked(&from, to) else {
            return Ok(vec![*to]);
        };
        // A chord between two pre-hit points on one sphere that cuts too close to it: around
        // the sphere, over points lifted radially above the chords' middles.
        let mut around = self.around(&from, to, AROUND_DEPTH);
        let z = self.safe_height();
        let up = Vector3::new(from.x, from.y, z.max(from.z));
        let over = Vector3::new(to.x, to.y, z.max(to.z));
        let legs = vec![up, over, *to];
        // Around only when that is no detour against going over the safe height: a sphere
        // met between two distant points (another artifact's) is passed far above it, since the
        // lift is taken from the farther end's distance to its centre.
        if let Some(a) = around.take_if(|a| {
            path_length(&from, a) <= path_length(&from, &legs)
                && a.iter().all(|p| p.z <= z.max(from.z).max(to.z))
        }) {
            return Ok(a);
        }
        let mut a = from;
        for b in &legs {
            if let Some(w) = blocked(&a, b) {
                return match around {
                    // The safe height blocked: around, even if longer.
                    Some(a) => Ok(a),
                    None => Err(format!(
                        "{why}, and over the safe height z = {:.1} mm {w}",
                        z * 1e3
                    )),
                };
            }
            a = *b;
        }
        Ok(legs)
    }

    /// Legs from `from` to `to` that keep the move margin from every obstacle, going around
    /// the sphere a straight move would cut: over a point above the chord's middle, lifted
    /// radially by the first of [`AROUND_LIFTS`] that clears, each half again so up to
    /// `depth` times. `None` when the straight move is blocked by something else or nothing
    /// clears.
    pub(super) fn around(
        &self,
        from: &Vector3<f64>,
        to: &Vector3<f64>,
        depth: usize,
    ) -> Option<Vec<Vector3<f64>>> {
        let m = self.settings.margin;
        let Some((_, o, _)) = first_collision(self.parts, self.planned_obstacles, from, to, m, None) else {
            return Some(vec![*to]);
        };
        if depth == 0 || o.part != Part::Sphere {
            return None;
        }
        let c = Vector3::new(o.pose.translation.x, o.pose.translation.y, o.pose.translation.z);
        let mid = (from + to) / 2.0 - c;
        if mid.norm() < 1e-9 {
            return None;
        }
        let r = (from - c).norm().max((to - c).norm());
        AROUND_LIFTS.iter().find_map(|lift| {
            let via = c + mid.normalize() * (r + lift);
            let mut legs = self.around(from, &via, depth - 1)?;
            legs.extend(self.around(&via, to, depth - 1)?);
            Some(legs)
        })
    }
}
