//! The scenario file as written: serde types with units in the key names.

use serde::{Deserialize, Serialize};

/// The elements of each fixed-size array key of the scenario and parameter files (this file's
/// and [`super::lab_sections`]'s), for the message of an array of the wrong length (a unit
/// test keeps the list whole).
pub(crate) const ARRAY_ELEMENTS: [(&str, &str); 9] = [
    ("stroke_mm", "[min, max]"),
    ("rod_length_mm", "[l0, l1, l2]"),
    ("carriage_offset_error_mm", "[Δq0, Δq1, Δq2]"),
    ("center_mm", "[x, y, z]"),
    ("nominal_center_mm", "[x, y, z]"),
    ("stem_direction", "[x, y, z]"),
    ("base_size_mm", "[across, across, along the stem]"),
    ("paper_rod_length_mm", "[l0, l1, l2]"),
    ("mpe_e_um", "[A_um, K]"),
];

/// A whole scenario file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ScenarioFile {
    /// Scenario name (used for the default output folder).
    pub name: String,
    /// Free text shown with the results.
    #[serde(default)]
    pub description: String,
    /// Seed of every random draw.
    pub seed: u64,
    /// Monte-Carlo repeats with independent noise (default 1).
    #[serde(default = "one")]
    pub repeats: usize,
    /// The machine: nominal (believed) and true parameters.
    pub machine: MachineFile,
    /// The touch-trigger probe.
    pub probe: ProbeFile,
    /// Sphere artifacts, numbered from 1 in the order given.
    #[serde(rename = "artifact")]
    pub artifacts: Vec<ArtifactFile>,
    /// Measurement plan.
    pub plan: PlanFile,
    /// Encoder noise.
    #[serde(default)]
    pub noise: NoiseFile,
    /// Verification of the identified model.
    #[serde(default)]
    pub verification: VerificationFile,
    /// Identification cases (unknown sets).
    #[serde(rename = "case")]
    pub cases: Vec<CaseFile>,
    /// The physics twin: its URDF and per-joint overrides of the imperfections.
    #[serde(default)]
    pub twin: Option<TwinFile>,
    /// Where the touches come from (default "analytic").
    #[serde(default)]
    pub mode: super::Mode,
    /// The probing cycle of physics mode.
    #[serde(default)]
    pub cycle: CycleFile,
    /// Also run the plan with each imperfection alone and all together, and print which
    /// produces what (physics mode).
    #[serde(default)]
    pub attribution: bool,
    /// Probe qualification on a reference sphere, before the calibration.
    #[serde(default)]
    pub qualification: Option<super::lab_sections::QualificationFile>,
    /// Acceptance tests after the calibration (ISO 10360-5, -2) and the MPEs.
    #[serde(default)]
    pub acceptance: Option<super::lab_sections::AcceptanceFile>,
    /// A grid of scenario values for `pcmm sweep`; its keys read here, its values validated
    /// with the rest of the file by [`crate::scenario::sweep`] (which names each key and its
    /// line, and reads the axes by their own rules).
    #[serde(default)]
    pub sweep: Option<super::sweep::SweepFile>,
}

/// The `[twin]` section.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct TwinFile {
    /// URDF of the machine, relative to the scenario file's folder (default: the built-in
    /// machine, the shipped `urdf/pcmm.urdf`).
    #[serde(default)]
    pub urdf: Option<String>,
    /// Backlash width per drive joint, µm.
    #[serde(default)]
    pub backlash_um: std::collections::BTreeMap<String, f64>,
    /// Clearance per joint or loop closure, µm.
    #[serde(default)]
    pub clearance_um: std::collections::BTreeMap<String, ClearanceFile>,
    /// Guide friction per joint, N.
    #[serde(default)]
    pub friction_n: std::collections::BTreeMap<String, f64>,
    /// Homing zero-offset error per drive joint (the paper's Δq), µm.
    #[serde(default)]
    pub zero_offset_error_um: std::collections::BTreeMap<String, f64>,
}

/// A clearance override.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ClearanceFile {
    /// Radial clearance (µm).
    pub radial: f64,
    /// Axial clearance (µm).
    pub axial: f64,
    /// Coefficient of friction of the ball on its socket (dimensionless; default: the URDF's).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub friction: Option<f64>,
}

fn one() -> usize {
    1
}

/// The machine section.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MachineFile {
    /// Virtual carriage stroke `[min, max]` in mm (default `[0, 360]`).
    #[serde(default = "default_stroke")]
    pub stroke_mm: [f64; 2],
    /// What the user believes before calibration; the identification starts here and holds
    /// the known parameters at these values.
    pub nominal: ParamsFile,
    /// The machine as it really is (used to simulate touches and to verify).
    #[serde(rename = "true")]
    pub truth: ParamsFile,
}

fn default_stroke() -> [f64; 2] {
    [0.0, 360.0]
}

/// Virtual-link parameters in mm.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ParamsFile {
    /// Virtual rod lengths l0, l1, l2 in mm.
    pub rod_length_mm: [f64; 3],
    /// Carriage zero-offset errors Δq0, Δq1, Δq2 in mm (default 0).
    #[serde(default)]
    pub carriage_offset_error_mm: [f64; 3],
    /// Probe length l_p in mm.
    pub probe_length_mm: f64,
}

/// The probe section. Besides the ball, every key overrides the URDF's `<pcmm:probe>` (used in
/// physics mode).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ProbeFile {
    /// Probe-ball diameter in mm.
    pub ball_diameter_mm: f64,
    /// Force that triggers for a contact across the stylus (N).
    #[serde(default)]
    pub trigger_force_lateral_n: Option<f64>,
    /// The same along the stylus (N).
    #[serde(default)]
    pub trigger_force_axial_n: Option<f64>,
    /// Stylus stiffness across its axis (N/mm).
    #[serde(default)]
    pub stiffness_lateral_n_per_mm: Option<f64>,
    /// Stylus stiffness along its axis (N/mm).
    #[serde(default)]
    pub stiffness_axial_n_per_mm: Option<f64>,
    /// Amplitude of the three-lobed pre-travel variation (µm).
    #[serde(default)]
    pub lobing_um: Option<f64>,
    /// Azimuth of the first lobe (degrees).
    #[serde(default)]
    pub lobing_phase_deg: Option<f64>,
    /// Standard deviation of the trigger point (µm).
    #[serde(default)]
    pub repeatability_sigma_um: Option<f64>,
    /// Trigger-to-latch latency (µs).
    #[serde(default)]
    pub latency_us: Option<f64>,
    /// Largest stylus deflection after the trigger (mm).
    #[serde(default)]
    pub overtravel_mm: Option<f64>,
}

/// The probing cycle (physics mode).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct CycleFile {
    /// Approach speed (mm/s, default 5).
    #[serde(default)]
    pub probing_speed_mm_s: Option<f64>,
    /// Acceleration to and from the approach speed (mm/s², default 500).
    #[serde(default)]
    pub probing_accel_mm_s2: Option<f64>,
    /// Pre-hit distance (mm, default 0.5).
    #[serde(default)]
    pub prehit_mm: Option<f64>,
    /// Search past the nominal contact before a miss (mm, default 1).
    #[serde(default)]
    pub search_mm: Option<f64>,
    /// Clearance every move keeps from every stand (mm, default 0.2; less than `prehit_mm`).
    #[serde(default)]
    pub margin_mm: Option<f64>,
    /// Clearance of the stylus and probe body from the probed sphere (mm, default 0.1).
    #[serde(default)]
    pub approach_margin_mm: Option<f64>,
    /// Tip height of re-routed moves (mm; default 10 mm over the highest sphere).
    #[serde(default)]
    pub safe_height_mm: Option<f64>,
    /// Distance from an artifact where the fine stepping begins (µm, default 100).
    #[serde(default)]
    pub fine_distance_um: Option<f64>,
    /// Locate each sphere a plan touches before its points (5 touches), and run the points
    /// from the located centre (default false).
    #[serde(default)]
    pub locate: Option<bool>,
    /// Pre-hit distance of the location's touches (mm, default 3).
    #[serde(default)]
    pub locate_prehit_mm: Option<f64>,
    /// Search past the nominal contact of the location's touches (mm, default 3).
    #[serde(default)]
    pub locate_search_mm: Option<f64>,
    /// Polar angle of the location's four touches around the pole (degrees, default 45).
    #[serde(default)]
    pub locate_polar_deg: Option<f64>,
}

/// One sphere artifact.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ArtifactFile {
    /// True centre in mm.
    pub center_mm: [f64; 3],
    /// Centre as known before calibration (starting value, or the fixed value when the centre
    /// is not an unknown); default: the true centre.
    #[serde(default)]
    pub nominal_center_mm: Option<[f64; 3]>,
    /// Sphere diameter in mm.
    pub diameter_mm: f64,
    /// Stem diameter in mm (default 8, or half the sphere's diameter when that is less).
    #[serde(default)]
    pub stem_diameter_mm: Option<f64>,
    /// Stem length from the sphere's surface to the base, in mm (default 80).
    #[serde(default)]
    pub stem_length_mm: Option<f64>,
    /// Direction of the stem from the sphere's centre (default straight down, [0, 0, -1]).
    #[serde(default)]
    pub stem_direction: Option<[f64; 3]>,
    /// Base box: across, across, along the stem, in mm (default [50, 60, 55]).
    #[serde(default)]
    pub base_size_mm: Option<[f64; 3]>,
}

/// Layout name in the plan.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum LayoutName {
    /// Whole sphere.
    Full,
    /// Upper cap (needs `max_polar_deg`).
    Cap,
    /// ISO 10360-5 style 25 points.
    Iso10360,
}

/// The plan section.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlanFile {
    /// Point layout on each sphere.
    pub layout: LayoutName,
    /// Largest polar angle from the pole in degrees (cap layout).
    #[serde(default)]
    pub max_polar_deg: Option<f64>,
    /// Points per case, split evenly over the case's spheres.
    #[serde(default)]
    pub points_total: Option<usize>,
    /// Points on every sphere (alternative to `points_total`).
    #[serde(default)]
    pub points_per_sphere: Option<usize>,
}

/// The noise section.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct NoiseFile {
    /// Standard deviation of the encoder-derived carriage positions in µm.
    #[serde(default)]
    pub q_sigma_um: f64,
}

/// The verification section.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct VerificationFile {
    /// Number of random points.
    pub points: usize,
    /// Cylinder radius in mm.
    pub radius_mm: f64,
    /// Lowest tip z in mm.
    pub z_min_mm: f64,
    /// Highest tip z in mm.
    pub z_max_mm: f64,
}

impl Default for VerificationFile {
    fn default() -> Self {
        Self {
            points: 1000,
            radius_mm: 100.0,
            z_min_mm: 120.0,
            z_max_mm: 240.0,
        }
    }
}

/// One identification case.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CaseFile {
    /// Column title.
    pub name: String,
    /// Names of the unknowns (`l0 … dq2 lp R sphere<k>.x|y|z`).
    pub unknowns: Vec<String>,
    /// Spheres touched in this case, numbered from 1 (default: all).
    #[serde(default)]
    pub spheres: Option<Vec<usize>>,
    /// The rod lengths a publication identified for this case (mm), to compare with.
    #[serde(default)]
    pub paper_rod_length_mm: Option<[f64; 3]>,
}

#[cfg(test)]
mod tests {
    use super::ARRAY_ELEMENTS;

    /// Every `[f64; N]` field of the file types has its elements named in [`ARRAY_ELEMENTS`].
    #[test]
    fn every_fixed_size_array_key_has_its_elements_named() {
        let mut fields = Vec::new();
        for text in [include_str!("file.rs"), include_str!("lab_sections.rs")] {
            for line in text.lines().map(str::trim) {
                if let Some(rest) = line.strip_prefix("pub ")
                    && let Some((name, ty)) = rest.split_once(':')
                    && ty.contains("[f64; ")
                {
                    fields.push(name.trim().to_string());
                }
            }
        }
        assert!(fields.len() >= 9, "{fields:?}");
        for f in &fields {
            assert!(
                ARRAY_ELEMENTS.iter().any(|(k, _)| k == f),
                "`{f}` is not in ARRAY_ELEMENTS"
            );
        }
        for (k, _) in ARRAY_ELEMENTS {
            assert!(fields.iter().any(|f| f == k), "`{k}` is no field");
        }
    }
}
