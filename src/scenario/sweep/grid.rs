//! The grid of a sweep: its axes, their values, and the grid points they span (pure).

use serde::{Deserialize, Serialize};

use crate::scenario::Mode;

/// The measurement plan of a grid point, on every sphere of a case.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PlanKind {
    /// The upper cap (the scenario's `max_polar_deg`, else 80°), normal approaches.
    Cap,
    /// The whole sphere, normal approaches.
    Full,
    /// ISO 10360-5 style, 25 points per sphere.
    Iso10360,
    /// Half as many cap points, each touched twice: along the normal and along an approach that
    /// reverses the carriages' motions ([`crate::plan::reverse_approaches`]).
    Bidirectional,
    /// The same on the whole sphere.
    BidirectionalFull,
}

impl PlanKind {
    /// Name as written.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Self::Cap => "cap",
            Self::Full => "full",
            Self::Iso10360 => "iso10360",
            Self::Bidirectional => "bidirectional",
            Self::BidirectionalFull => "bidirectional_full",
        }
    }

    pub(crate) const ALL: [Self; 5] = [
        Self::Cap,
        Self::Full,
        Self::Iso10360,
        Self::Bidirectional,
        Self::BidirectionalFull,
    ];
}

/// The axes of a grid (every combination is a grid point) and the repeats.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Axes {
    /// Monte-Carlo repeats per grid point.
    pub repeats: usize,
    /// Touch sources.
    pub mode: Vec<Mode>,
    /// Plans.
    pub plan: Vec<PlanKind>,
    /// Guide friction of the three carriages (N); empty: the URDF's.
    pub friction: Vec<Option<f64>>,
    /// Clearance of every clearance site of the URDF, radial = axial (m).
    pub clearance: Vec<f64>,
    /// Probe repeatability σ (m).
    pub probe_repeatability: Vec<f64>,
    /// Probe lobing amplitude (m).
    pub probe_lobing: Vec<f64>,
    /// Backlash width of each screw (m).
    pub backlash: Vec<[f64; 3]>,
    /// The twin's probe repeatability and lobing (m) that the physics points of a grid mixing
    /// analytic ones take where the grid does not sweep them (the analytic machine has no probe
    /// model, so its points keep the axes' 0): `pcmm sweep` fills in the URDF's.
    #[serde(default, skip_serializing_if = "is_unset")]
    pub physics_probe: [Option<f64>; 2],
}

fn is_unset(p: &[Option<f64>; 2]) -> bool {
    p.iter().all(Option::is_none)
}

/// One point of the grid: a value of every axis. SI units.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct GridPoint {
    /// Position in the grid (its order of enumeration).
    pub index: usize,
    /// Touch source.
    pub mode: Mode,
    /// Plan.
    pub plan: PlanKind,
    /// Guide friction (N); `None`: the URDF's.
    pub friction: Option<f64>,
    /// Clearance (m).
    pub clearance: f64,
    /// Probe repeatability σ (m).
    pub probe_repeatability: f64,
    /// Probe lobing amplitude (m).
    pub probe_lobing: f64,
    /// Backlash width per screw (m).
    pub backlash: [f64; 3],
}

fn um_text(x: f64) -> String {
    format!("{}", (x * 1e6 * 1e6).round() / 1e6)
}

impl GridPoint {
    /// A stable, human-readable identity of the point (units in the names): resumed and merged
    /// sweeps match records by it.
    #[must_use]
    pub fn key(&self) -> String {
        let b = self.backlash.map(um_text);
        let b = if b[0] == b[1] && b[1] == b[2] {
            b[0].clone()
        } else {
            b.join("/")
        };
        format!(
            "mode={} plan={} friction_n={} clearance_um={} probe_repeatability_um={} probe_lobing_um={} backlash_um={}",
            self.mode.name(),
            self.plan.name(),
            self.friction
                .map_or_else(|| "urdf".to_string(), |f| format!("{f}")),
            um_text(self.clearance),
            um_text(self.probe_repeatability),
            um_text(self.probe_lobing),
            b
        )
    }
}

impl Axes {
    /// Every grid point, in a fixed order (the last axis, backlash, varies fastest).
    #[must_use]
    pub fn points(&self) -> Vec<GridPoint> {
        let mut out = Vec::new();
        for &mode in &self.mode {
            for &plan in &self.plan {
                for &friction in &self.friction {
                    for &clearance in &self.clearance {
                        for &probe_repeatability in &self.probe_repeatability {
                            for &probe_lobing in &self.probe_lobing {
                                for &backlash in &self.backlash {
                                    let physics = mode == Mode::Physics;
                                    let [rep, lob] = self.physics_probe.map(|v| v.filter(|_| physics));
                                    out.push(GridPoint {
                                        index: out.len(),
                                        mode,
                                        plan,
                                        friction,
                                        clearance,
                                        probe_repeatability: rep.unwrap_or(probe_repeatability),
                                        probe_lobing: lob.unwrap_or(probe_lobing),
                                        backlash,
                                    });
                                }
                            }
                        }
                    }
                }
            }
        }
        out
    }
}

/// The `--quick` grid when `[sweep.quick]` gives none of an axis: its first and last values,
/// and at most 3 repeats.
pub(crate) fn reduce(a: &Axes) -> Axes {
    fn ends<T: Clone + PartialEq>(v: &[T]) -> Vec<T> {
        let mut out = vec![v[0].clone()];
        if v.len() > 1 && v[v.len() - 1] != v[0] {
            out.push(v[v.len() - 1].clone());
        }
        out
    }
    Axes {
        repeats: a.repeats.min(3),
        mode: ends(&a.mode),
        plan: ends(&a.plan),
        friction: ends(&a.friction),
        clearance: ends(&a.clearance),
        probe_repeatability: ends(&a.probe_repeatability),
        probe_lobing: ends(&a.probe_lobing),
        backlash: ends(&a.backlash),
        physics_probe: a.physics_probe,
    }
}
