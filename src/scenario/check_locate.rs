//! The location's points (`[cycle] locate`) against the machine, checked as the plans' points
//! are ([`Scenario::check_against`]), so that a location that cannot work is reported by
//! `check` (and `run` before it runs), not found out on the twin.
//!
//! The location touches each sphere a physics run probes ([`Scenario::plans`]) at five points
//! on its believed centre ([`location_points`]), with the location's pre-hit, search and move
//! margin ([`LocateSettings::cycle`]). Two checks, both pure geometry (no twin is run):
//!
//! - the polar angle of the ring against the largest at which the cycle lets the probe reach
//!   the ring's points at all ([`largest_ring_polar`]: past it the stylus, the probe body or
//!   the effector would be within the location's move margin of the sphere at a pre-hit point,
//!   or come within the approach margin of it before the ball stops, or the contact is one the
//!   probe does not sense): a `locate_polar_deg` beyond it is refused, the valid range named;
//! - each point as the plans' points are checked: in the true machine's stroke and clear of
//!   its singularities (as [`crate::scenario::parse_scenario`] checks the plans' spheres), the
//!   machine's moving parts clear of the stands at the contact and the pre-hit point (as
//!   `check_moving_parts`: refused), the probe at its pre-hit point clear of every stand by
//!   the location's move margin (else no move reaches it) and the approach not refused by the
//!   cycle ([`approach_refusal`]), every stand where it is believed. A sphere of which fewer than
//!   [`LOCATE_MIN_TOUCHES`] points would be touched cannot be located: reported in
//!   [`super::check::MachineCheck::cannot_work`] (`check` refuses the scenario, `run` warns
//!   and runs it, the sphere's plan then from its believed centre).

use nalgebra::{Translation3, Vector3};
use parry3d_f64::query;

use super::check::{MOVING_PART_CLEARANCE, PhysicsMachine, mm};
use super::{Scenario, ScenarioError};
use crate::cycle::{
    CycleSettings, LOCATE_MIN_TOUCHES, LOCATE_POINTS, LocateSettings, approach_refusal, location_points,
};
use crate::kinematics::{inverse, singularity_measures};
use crate::loader::spans::Seg;
use crate::loader::text::shown;
use crate::numerics::glam::to_pose;
use crate::probe::{Obstacle, moving_parts};

/// Step of the scan for the largest polar angle of the ring (degrees); the edge found is then
/// refined by bisection to [`POLAR_TOLERANCE_DEG`]. Coarse: the probe's shapes come nearer
/// the sphere as the ring goes down it (a refusal in between two clear steps would be a
/// probe of odd shape), and `check` must stay cheap.
const POLAR_STEP_DEG: f64 = 5.0;

/// How finely the largest polar angle of the ring is found (degrees).
const POLAR_TOLERANCE_DEG: f64 = 0.01;

/// Why the cycle refuses the location's ring at polar angle `polar` (rad) on the sphere of
/// `target` (its obstacles) with ball-centre radius `radius` centred at `centre`, if it does,
/// for the sphere itself: a part of the probe within the move margin of it at a ring point's
/// pre-hit point (every move there is refused, [`prehit_refusal`]), the approach refused
/// ([`approach_refusal`] on the sphere alone), or the contact not sensed
/// ([`crate::mechanism::ProbeSpec::senses`]).
fn ring_refusal(
    physics: &PhysicsMachine,
    target: &[Obstacle],
    settings: &CycleSettings,
    sphere: usize,
    centre: &Vector3<f64>,
    radius: f64,
    polar: f64,
) -> Option<String> {
    let spec = &physics.probe.spec;
    location_points(sphere, centre, radius, polar)[1..]
        .iter()
        .find_map(|p| {
            let d = p.approach().normalize();
            let prehit = p.tip - d * settings.prehit;
            if let Some(why) = prehit_refusal(physics, target, settings, &prehit) {
                return Some(why);
            }
            if let Some(why) = approach_refusal(&physics.parts, target, settings, spec, p, &prehit, &d) {
                return Some(why.to_string());
            }
            (!spec.senses(&p.normal))
                .then(|| "refused: the probe does not sense a contact from that side".to_string())
        })
}

/// Why every move to the pre-hit point `prehit` is refused, if it is: a part of the probe
/// there within the move margin of one of `obstacles` (the cycle's routing keeps it from
/// every stand on every leg, the last leg's end included).
fn prehit_refusal(
    physics: &PhysicsMachine,
    obstacles: &[Obstacle],
    settings: &CycleSettings,
    prehit: &Vector3<f64>,
) -> Option<String> {
    physics.parts.iter().find_map(|part| {
        let pose = to_pose(&(Translation3::from(*prehit) * part.offset));
        obstacles.iter().find_map(|o| {
            let d = query::distance(&pose, part.shape.as_ref(), &o.pose, o.shape.as_ref())
                .ok()?
                .distance;
            (d < settings.margin).then(|| {
                format!(
                    "refused: the move to the pre-hit point: the {} would be {} mm from {} there, within the move margin of {} mm",
                    part.link,
                    mm(d.max(0.0)),
                    o.name(),
                    mm(settings.margin)
                )
            })
        })
    })
}

/// The largest polar angle (rad) of the location's ring on sphere `sphere` (0-based) of
/// `scenario` at which the cycle does not refuse the ring's approaches for the sphere itself
/// ([`ring_refusal`]: the probe's own shapes against the sphere, not the layout), with the
/// refusal just past it; `None` when no angle up to 180° is refused, or every one is (then
/// not for the angle: the stop after a trigger, say). Scanned from the pole in
/// [`POLAR_STEP_DEG`] steps, the edge refined by bisection.
#[must_use]
pub(crate) fn largest_ring_polar(
    scenario: &Scenario,
    physics: &PhysicsMachine,
    sphere: usize,
) -> Option<(f64, String)> {
    let loc = scenario.locate.unwrap_or_default();
    let settings = loc.cycle(&scenario.cycle);
    let a = &scenario.artifacts[sphere];
    let target: Vec<Obstacle> = physics
        .planned_obstacles
        .iter()
        .filter(|o| o.artifact == sphere && o.part.is_probed())
        .cloned()
        .collect();
    let radius = a.radius + scenario.ball_radius;
    let refused = |deg: f64| {
        ring_refusal(
            physics,
            &target,
            &settings,
            sphere,
            &a.nominal_center,
            radius,
            deg.to_radians(),
        )
    };
    let steps = (180.0 / POLAR_STEP_DEG) as usize;
    let (mut ok, mut bad, mut why) = (0.0, None, String::new());
    for i in 1..=steps {
        let deg = i as f64 * POLAR_STEP_DEG;
        if let Some(w) = refused(deg) {
            (bad, why) = (Some(deg), w);
            break;
        }
        ok = deg;
    }
    let mut bad = bad?;
    if ok == 0.0 {
        // Refused however near the pole: not the angle's doing (the points' own check says
        // why the sphere cannot be located).
        return None;
    }
    while bad - ok > POLAR_TOLERANCE_DEG {
        let mid = 0.5 * (ok + bad);
        match refused(mid) {
            Some(w) => (bad, why) = (mid, w),
            None => ok = mid,
        }
    }
    Some((ok.to_radians(), why))
}

impl Scenario {
    /// The spheres a physics run locates: every sphere of every plan it probes, in the order
    /// the plans first name them.
    pub(crate) fn located_spheres(&self) -> Vec<usize> {
        let mut out: Vec<usize> = Vec::new();
        for p in self.plans().iter().flatten() {
            if !out.contains(&p.sphere) {
                out.push(p.sphere);
            }
        }
        out
    }

    /// The `[cycle]` key of the location a refusal names: `key` when the file sets it, else
    /// `locate` (`None`: `locate`).
    fn locate_key(&self, key: Option<&'static str>) -> Vec<Seg<'static>> {
        let locate = vec![Seg::Key("cycle"), Seg::Key("locate")];
        let Some(key) = key else { return locate };
        let path = [Seg::Key("cycle"), Seg::Key(key)];
        if self.twin.line(&path) == self.twin.line(&path[..1]) {
            locate
        } else {
            path.to_vec()
        }
    }

    /// The key of where sphere `k` is believed: `nominal_center_mm` when its entry has one,
    /// else `center_mm`.
    fn believed_key(&self, k: usize) -> Vec<Seg<'static>> {
        let entry = [Seg::Key("artifact"), Seg::Index(k)];
        let nominal = [entry[0], entry[1], Seg::Key("nominal_center_mm")];
        if self.twin.line(&nominal) == self.twin.line(&entry) {
            vec![entry[0], entry[1], Seg::Key("center_mm")]
        } else {
            nominal.to_vec()
        }
    }

    /// The location's points against the machine (see the module): `Err` for a polar angle
    /// beyond what the probe allows on a located sphere, or a moving part of the machine
    /// through a stand at a location point; `Ok(Some)` for a sphere that cannot be located;
    /// `Ok(None)` without `[cycle] locate`, outside physics, or when every location can work.
    pub(super) fn check_locations(
        &self,
        physics: &PhysicsMachine,
    ) -> Result<Option<ScenarioError>, ScenarioError> {
        let Some(loc) = self.locate.filter(|_| self.uses_physics()) else {
            return Ok(None);
        };
        let spheres = self.located_spheres();
        self.check_location_polar(physics, &loc, &spheres)?;
        for &k in &spheres {
            if let Some(e) = self.check_location_points(physics, &loc, k)? {
                return Ok(Some(e));
            }
        }
        Ok(None)
    }

    /// `locate_polar_deg` against the largest polar angle of the ring on each located sphere
    /// ([`largest_ring_polar`]).
    fn check_location_polar(
        &self,
        physics: &PhysicsMachine,
        loc: &LocateSettings,
        spheres: &[usize],
    ) -> Result<(), ScenarioError> {
        // The probe's shapes against a sphere alone: the same on every sphere of one radius.
        let mut by_radius: Vec<(u64, Option<(f64, String)>)> = Vec::new();
        let mut limits: Vec<(usize, f64, String)> = Vec::new();
        for &k in spheres {
            let r = self.artifacts[k].radius.to_bits();
            let limit = match by_radius.iter().find(|(x, _)| *x == r) {
                Some((_, l)) => l.clone(),
                None => {
                    let l = largest_ring_polar(self, physics, k);
                    by_radius.push((r, l.clone()));
                    l
                }
            };
            limits.extend(limit.map(|(max, why)| (k, max, why)));
        }
        let Some((k, max, why)) = limits.iter().min_by(|a, b| a.1.total_cmp(&b.1)) else {
            return Ok(());
        };
        if loc.polar <= *max {
            return Ok(());
        }
        let max_deg = (max.to_degrees() * 10.0).floor() / 10.0;
        Err(self.twin.invalid(
            &self.locate_key(Some("locate_polar_deg")),
            format!(
                "the location's four touches at {}° from the pole cannot be made on sphere {} (⌀ {} mm) with this probe: past {max_deg}° the cycle refuses them, the probe's own shapes too near the sphere ({why}); expected locate_polar_deg in (0, {max_deg}] degrees, the largest the cycle allows on the located spheres",
                shown((loc.polar.to_degrees() * 1e6).round() / 1e6),
                k + 1,
                mm(self.artifacts[*k].radius * 2.0),
            ),
        ))
    }

    /// The five points of the location of sphere `k` as the plans' points are checked (see
    /// the module): `Err` for a moving part through a stand, `Ok(Some)` when fewer than
    /// [`LOCATE_MIN_TOUCHES`] of them would be touched.
    fn check_location_points(
        &self,
        physics: &PhysicsMachine,
        loc: &LocateSettings,
        k: usize,
    ) -> Result<Option<ScenarioError>, ScenarioError> {
        let a = &self.artifacts[k];
        let settings = loc.cycle(&self.cycle);
        let mech = &physics.machine;
        let vl = mech.virtual_link().ok();
        let parts = vl
            .as_ref()
            .map(|vl| moving_parts(mech, vl.effector))
            .unwrap_or_default();
        let reach = |tip: &Vector3<f64>| -> Result<(), String> {
            let qm = inverse(&self.nominal, tip).map_err(|e| e.to_string())?;
            let q = [
                qm[0] + self.truth.dq[0],
                qm[1] + self.truth.dq[1],
                qm[2] + self.truth.dq[2],
            ];
            self.stroke.check(&q).map_err(|e| e.to_string())?;
            singularity_measures(&self.truth, &qm)
                .and_then(|m| m.check(&self.limits))
                .map_err(|e| e.to_string())
        };
        let points = location_points(k, &a.nominal_center, a.radius + self.ball_radius, loc.polar);
        let mut lost: Vec<String> = Vec::new();
        for (i, p) in points.iter().enumerate() {
            let d = p.approach().normalize();
            let prehit = p.tip - d * settings.prehit;
            let mut why = None;
            for (what, tip) in [("contact", p.tip), ("pre-hit point", prehit)] {
                if let Err(e) = reach(&tip) {
                    why = why.or(Some(format!("its {what} is out of the machine's reach: {e}")));
                    continue;
                }
                if let Some(vl) = &vl
                    && let Some((part, o, dist)) = self.moving_part_near_stand(physics, &parts, vl, &tip)
                {
                    return Err(self.twin.invalid(
                        &self.believed_key(k),
                        format!(
                            "the machine's link `{}` would pass {} mm from {} (a moving part keeps {} mm from every artifact) with the probe at the {what} of location point {} of sphere {} (commanded tip ({}, {}, {}) mm): the twin's rods do not stop at stands, so this sphere cannot be located; move it or that sphere, or lower locate_prehit_mm",
                            part.name,
                            mm(dist.max(0.0)),
                            o.name(),
                            mm(MOVING_PART_CLEARANCE),
                            i + 1,
                            k + 1,
                            mm(tip.x),
                            mm(tip.y),
                            mm(tip.z),
                        ),
                    ));
                }
            }
            let why = why.or_else(|| prehit_refusal(physics, &physics.planned_obstacles, &settings, &prehit));
            let why = why.or_else(|| {
                approach_refusal(
                    &physics.parts,
                    &physics.planned_obstacles,
                    &settings,
                    &physics.probe.spec,
                    p,
                    &prehit,
                    &d,
                )
                .map(|r| r.to_string())
            });
            if let Some(w) = why {
                lost.push(format!(
                    "point {} ({}): {w}",
                    i + 1,
                    if i == 0 { "the pole" } else { "ring" }
                ));
            }
        }
        let made = LOCATE_POINTS - lost.len();
        if made >= LOCATE_MIN_TOUCHES {
            return Ok(None);
        }
        Ok(Some(self.twin.invalid(
            &self.locate_key(None),
            format!(
                "sphere {} cannot be located: {} of its {LOCATE_POINTS} location points (the pole and four at {}° from it, pre-hit {} mm, search {} mm, moves {} mm from every stand) would not be touched, {LOCATE_MIN_TOUCHES} are needed ({}); its plan would run from its believed centre: move the sphere, or change locate_prehit_mm, locate_search_mm or locate_polar_deg",
                k + 1,
                lost.len(),
                shown((loc.polar.to_degrees() * 1e6).round() / 1e6),
                mm(settings.prehit),
                mm(settings.search),
                mm(settings.margin),
                lost.join("; "),
            ),
        )))
    }
}
