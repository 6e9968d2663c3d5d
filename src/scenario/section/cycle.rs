//! `[cycle]`: the probing cycle of physics mode.

use super::Validator;
use crate::cycle::{CycleSettings, LocateSettings, PROBING_SPEED_RANGE_MM_S, SAFE_HEIGHT_CLEARANCE};
use crate::loader::spans::Seg;
use crate::loader::text::shown;
use crate::scenario::Artifact;
use crate::scenario::ScenarioError;
use crate::scenario::file::CycleFile;

const MM: f64 = 1e-3;

/// The largest location pre-hit distance (m) the cycle can work with, and the clearance it
/// comes from: the location's moves keep its pre-hit less the move margin from every stand
/// ([`LocateSettings::cycle`]), and a move the cycle re-routes passes over the safe height,
/// where the ball is the clearance over the highest sphere it believes (by default
/// [`SAFE_HEIGHT_CLEARANCE`]; with `[cycle] safe_height_mm`, that less the ball's radius and
/// the highest believed top of `artifacts`): a margin beyond the clearance blocks every
/// re-routed move. Pure geometry of the cycle's routing; the margin + clearance, 10.2 mm with
/// the defaults.
#[must_use]
pub(crate) fn max_locate_prehit(
    cycle: &CycleSettings,
    artifacts: &[Artifact],
    ball_radius: f64,
) -> (f64, f64) {
    let clearance = cycle.safe_height.map_or(SAFE_HEIGHT_CLEARANCE, |z| {
        let top = artifacts
            .iter()
            .map(|a| a.nominal_center.z + a.radius)
            .fold(f64::NEG_INFINITY, f64::max);
        z - ball_radius - top
    });
    (cycle.margin + clearance, clearance)
}

/// The largest location search past the expected contact (m) on the located spheres
/// `spheres` (0-based) of `artifacts`, probed with a ball of radius `ball_radius`, and the
/// sphere that sets it (`None` when no sphere is located): 2 (R + r) of the smallest, the
/// diameter of its ball-centre sphere. Each location approach runs along a line through the
/// believed centre c, from c + n (R + r) (the expected contact) on along −n; a search of
/// 2 (R + r) ends at c − n (R + r), the far side of where the sphere is believed. Past it, a
/// sphere met is one whose chord on that line lies wholly beyond the believed sphere's: not
/// where it was believed at all (its centre more than R + r from the believed one), not a
/// sphere the location finds. (A sphere within R + r of where it is believed is met within
/// R + r of search on every such line.) Pure geometry, as [`max_locate_prehit`].
#[must_use]
pub(crate) fn max_locate_search(
    artifacts: &[Artifact],
    spheres: &[usize],
    ball_radius: f64,
) -> Option<(f64, usize)> {
    spheres
        .iter()
        .filter_map(|&k| artifacts.get(k).map(|a| (2.0 * (a.radius + ball_radius), k)))
        .min_by(|a, b| a.0.total_cmp(&b.0))
}

impl Validator<'_> {
    /// `locate_search_mm` (`search`, m; `cf` the file's `[cycle]`) against the bound of the
    /// located spheres `spheres` ([`max_locate_search`]): refused beyond it, naming the key
    /// (or `locate` when the default is what is too long), the range and why.
    pub(crate) fn locate_search(
        &self,
        cf: &CycleFile,
        search: f64,
        artifacts: &[Artifact],
        spheres: &[usize],
        ball_radius: f64,
    ) -> Result<(), ScenarioError> {
        let Some((max, k)) = max_locate_search(artifacts, spheres, ball_radius) else {
            return Ok(());
        };
        if search <= max {
            return Ok(());
        }
        let key = if cf.locate_search_mm.is_some() {
            "locate_search_mm"
        } else {
            "locate"
        };
        let found = if cf.locate_search_mm.is_some() {
            shown(search / MM)
        } else {
            format!("the default {}", shown(search / MM))
        };
        let max_mm = shown(((max / MM) * 1e6).round() / 1e6);
        Err(self.err(
            &[Seg::Key("cycle"), Seg::Key(key)],
            format!(
                "expected a location search distance (locate_search_mm) in (0, {max_mm}] mm, found {found}: a search past the expected contact of 2 × (sphere radius + ball radius) = {max_mm} mm on sphere {} (⌀ {} mm, the smallest sphere located, and the ⌀ {} mm ball) takes the ball's centre past the far side of where the sphere is believed, so a sphere met beyond it is not where it was believed at all (more than its radius plus the ball's away), and the ball runs on into what stands behind the sphere (under the pole, its stem)",
                k + 1,
                shown(artifacts[k].radius * 2.0 / MM),
                shown(ball_radius * 2.0 / MM),
            ),
        ))
    }

    pub(crate) fn cycle(&self, cf: &CycleFile) -> Result<CycleSettings, ScenarioError> {
        let v = self;
        let k = Seg::Key;
        let cycle_key = |key: &'static str| [k("cycle"), k(key)];
        let get = |key: &'static str, x: Option<f64>, max: f64, unit: &str, scale: f64, default: f64| {
            x.map_or(Ok(default), |x| {
                v.positive_upto(&cycle_key(key), x, max, unit).map(|x| x * scale)
            })
        };
        let d = CycleSettings::default();
        let cycle = CycleSettings {
            probing_speed: cf.probing_speed_mm_s.map_or(Ok(d.probing_speed), |x| {
                v.within(
                    &cycle_key("probing_speed_mm_s"),
                    x,
                    PROBING_SPEED_RANGE_MM_S,
                    "mm/s",
                )
                .map(|x| x * MM)
            })?,
            probing_accel: get(
                "probing_accel_mm_s2",
                cf.probing_accel_mm_s2,
                1e6,
                "mm/s²",
                MM,
                d.probing_accel,
            )?,
            prehit: get("prehit_mm", cf.prehit_mm, 100.0, "mm", MM, d.prehit)?,
            search: get("search_mm", cf.search_mm, 100.0, "mm", MM, d.search)?,
            margin: get("margin_mm", cf.margin_mm, 100.0, "mm", MM, d.margin)?,
            approach_margin: get(
                "approach_margin_mm",
                cf.approach_margin_mm,
                100.0,
                "mm",
                MM,
                d.approach_margin,
            )?,
            safe_height: cf
                .safe_height_mm
                .map(|x| v.coordinate_mm(&cycle_key("safe_height_mm"), x))
                .transpose()?,
            fine_distance: get(
                "fine_distance_um",
                cf.fine_distance_um,
                10_000.0,
                "µm",
                1e-6,
                d.fine_distance,
            )?,
        };
        if cycle.margin >= cycle.prehit {
            return Err(v.err(
                &cycle_key("margin_mm"),
                format!(
                    "the move margin {:.3} mm must be less than the pre-hit distance {:.3} mm (the moves start and end at pre-hit points)",
                    cycle.margin / MM,
                    cycle.prehit / MM
                ),
            ));
        }
        Ok(cycle)
    }

    /// The location of `[cycle]` (`locate = true` and its `locate_*` keys), on the cycle
    /// `cycle` among `artifacts` probed with a ball of radius `ball_radius` (m): `None` without
    /// `locate = true`; a `locate_*` key without it is refused, as is a polar angle outside
    /// (0°, 180°) and a location pre-hit outside (margin, margin + the safe height's clearance]
    /// ([`max_locate_prehit`]). The largest polar angle the probe allows is the machine's
    /// ([`crate::scenario::Scenario::check_against`]).
    pub(crate) fn locate(
        &self,
        cf: &CycleFile,
        cycle: &CycleSettings,
        artifacts: &[Artifact],
        ball_radius: f64,
    ) -> Result<Option<LocateSettings>, ScenarioError> {
        let v = self;
        let k = Seg::Key;
        let cycle_key = |key: &'static str| [k("cycle"), k(key)];
        if cf.locate != Some(true) {
            let set = [
                ("locate_prehit_mm", cf.locate_prehit_mm.is_some()),
                ("locate_search_mm", cf.locate_search_mm.is_some()),
                ("locate_polar_deg", cf.locate_polar_deg.is_some()),
            ];
            if let Some((key, _)) = set.iter().find(|(_, s)| *s) {
                return Err(v.err(
                    &cycle_key(key),
                    format!("{key} sets the location of each sphere, which runs only with `locate = true` in [cycle]"),
                ));
            }
            return Ok(None);
        }
        let d = LocateSettings::default();
        let mm = |key: &'static str, x: Option<f64>, default: f64| {
            x.map_or(Ok(default), |x| {
                v.positive_upto(&cycle_key(key), x, 100.0, "mm").map(|x| x * MM)
            })
        };
        let locate = LocateSettings {
            prehit: mm("locate_prehit_mm", cf.locate_prehit_mm, d.prehit)?,
            search: mm("locate_search_mm", cf.locate_search_mm, d.search)?,
            polar: cf.locate_polar_deg.map_or(Ok(d.polar), |x| {
                if x.is_finite() && x > 0.0 && x < 180.0 {
                    Ok(x.to_radians())
                } else {
                    Err(v.err(
                        &cycle_key("locate_polar_deg"),
                        format!(
                            "expected a polar angle in (0, 180) degrees from the pole (at 0 and 180 the four ring touches are one point; the largest the probe's stylus and body allow on the located spheres is checked against the machine, `pcmm check`), found {}",
                            shown(x)
                        ),
                    ))
                }
            })?,
        };
        let (max_prehit, clearance) = max_locate_prehit(cycle, artifacts, ball_radius);
        if locate.prehit > max_prehit {
            let height = cycle.safe_height.map_or_else(
                || {
                    format!(
                        "{} mm over the highest sphere, the default",
                        shown(SAFE_HEIGHT_CLEARANCE / MM)
                    )
                },
                |z| format!("[cycle] safe_height_mm = {}", shown(z / MM)),
            );
            return Err(v.err(
                &cycle_key("locate_prehit_mm"),
                format!(
                    "expected a location pre-hit distance in ({}, {}] mm, found {}: the location's moves keep its pre-hit less the move margin ({} mm) from every stand, and a move the cycle re-routes passes the ball {} mm over the highest sphere (the safe height: {height}): with a larger pre-hit no re-routed move could keep that",
                    shown(cycle.margin / MM),
                    shown(((max_prehit / MM) * 1e6).round() / 1e6),
                    shown(locate.prehit / MM),
                    shown(cycle.margin / MM),
                    shown(((clearance / MM) * 1e6).round() / 1e6),
                ),
            ));
        }
        if cycle.margin >= locate.prehit {
            return Err(v.err(
                &cycle_key("locate_prehit_mm"),
                format!(
                    "the location's pre-hit distance {:.3} mm must exceed the move margin {:.3} mm (the moves start and end at pre-hit points)",
                    locate.prehit / MM,
                    cycle.margin / MM
                ),
            ));
        }
        Ok(Some(locate))
    }
}
