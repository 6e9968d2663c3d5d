//! The lab-day sections of a scenario: `[qualification]` (the certified reference sphere the
//! stylus is qualified on before the calibration) and `[acceptance]` (the ISO 10360-5 probing
//! test after it, and the maximum permissible errors the machine is judged against).

use serde::{Deserialize, Serialize};

use crate::loader::spans::Seg;
use crate::metrology::iso10360_2::Mpe;
use crate::metrology::pretravel_map::PretravelBasis;
use crate::metrology::qualification::ReferenceSphere;

use super::ScenarioError;

/// The `[qualification]` section as written.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct QualificationFile {
    /// The `[[artifact]]` (numbered from 1) that is the reference sphere, on its stand.
    pub artifact: usize,
    /// Its certified diameter (mm); default: the artifact's `diameter_mm`.
    #[serde(default)]
    pub calibrated_diameter_mm: Option<f64>,
    /// Standard uncertainty of the certified diameter (µm); default 0.05.
    #[serde(default)]
    pub u_diameter_um: Option<f64>,
    /// Points: 25 (default) is the ISO 10360-5 pattern; another count spreads that many over
    /// the cap down to `max_polar_deg`.
    #[serde(default)]
    pub points: Option<usize>,
    /// The cap of a count other than 25 (degrees from the pole; default 90).
    #[serde(default)]
    pub max_polar_deg: Option<f64>,
    /// A direction-dependent pre-travel map to qualify too: "none" (default), "seat" (the
    /// kinematic seat's law and the three-lobe terms) or "harmonics" (`map_degree`).
    #[serde(default)]
    pub map: Option<MapName>,
    /// Highest spherical-harmonic degree of a "harmonics" map (2-4; default 2).
    #[serde(default)]
    pub map_degree: Option<u8>,
    /// Times to qualify again through each case's calibrated model and calibrate again with
    /// that radius (default 0: the radius qualified on the uncalibrated machine is used).
    #[serde(default)]
    pub requalify: Option<usize>,
}

/// Names of the pre-travel map models.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum MapName {
    /// One effective radius for every direction.
    None,
    /// The kinematic seat's law (lateral/axial trigger forces) and the three-lobe terms.
    Seat,
    /// Real spherical harmonics of degree 2 up to `map_degree`.
    Harmonics,
}

/// The `[acceptance]` section as written.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AcceptanceFile {
    /// The `[[artifact]]` (numbered from 1) of the ISO 10360-5 test; default the
    /// qualification's reference sphere.
    #[serde(default)]
    pub probing_sphere: Option<usize>,
    /// MPE of the probing form error P_Form (µm).
    #[serde(default)]
    pub mpe_p_form_um: Option<f64>,
    /// MPE of the probing size error P_Size (µm).
    #[serde(default)]
    pub mpe_p_size_um: Option<f64>,
    /// MPE of the length measurement error, `[A, K]`: MPE_E = A + L/K (A in µm, L in mm).
    #[serde(default)]
    pub mpe_e_um: Option<[f64; 2]>,
}

/// The qualification, validated (SI).
#[derive(Debug, Clone, PartialEq)]
pub struct QualificationSpec {
    /// The reference sphere's artifact (0-based).
    pub artifact: usize,
    /// Its certificate.
    pub reference: ReferenceSphere,
    /// Number of points (25: the ISO 10360-5 pattern).
    pub points: usize,
    /// The cap of a count other than 25 (rad from the pole).
    pub max_polar: f64,
    /// The map's basis, if a map is qualified.
    pub map: Option<PretravelBasis>,
    /// The map as named in the file ("none", "seat", "harmonics<degree>").
    pub map_name: String,
    /// Requalify-and-recalibrate rounds after the first calibration.
    pub requalify: usize,
}

/// The acceptance tests, validated (SI).
#[derive(Debug, Clone, PartialEq)]
pub struct AcceptanceSpec {
    /// The ISO 10360-5 test sphere's artifact (0-based).
    pub probing_sphere: usize,
    /// Its certified diameter (m): the qualification's when it is the reference sphere, else
    /// the artifact's.
    pub probing_diameter: f64,
    /// MPE of P_Form (m).
    pub mpe_p_form: Option<f64>,
    /// MPE of P_Size (m).
    pub mpe_p_size: Option<f64>,
    /// MPE of the length measurement error.
    pub mpe_e: Option<Mpe>,
}

/// Largest number of qualification points.
pub const MAX_QUALIFICATION_POINTS: usize = 1000;
/// Most requalify-and-recalibrate rounds.
pub const MAX_REQUALIFY: usize = 10;
/// Largest MPE accepted (µm): a value above is a unit slip.
pub const MAX_MPE_UM: f64 = 10_000.0;

/// Validate `[qualification]` against the scenario's artifacts (diameters in m, 0-based).
pub(super) fn qualification(
    q: &QualificationFile,
    diameters: &[f64],
    err: &dyn Fn(&[Seg<'_>], String) -> ScenarioError,
) -> Result<QualificationSpec, ScenarioError> {
    let key = |k: &'static str| [Seg::Key("qualification"), Seg::Key(k)];
    let artifact = artifact_index(q.artifact, diameters.len(), &key("artifact"), err)?;
    let diameter = match q.calibrated_diameter_mm {
        None => diameters[artifact],
        Some(d) if d.is_finite() && d > 0.0 && d <= 200.0 => {
            let given = diameters[artifact];
            if (d * 1e-3 - given).abs() > 0.01 * given {
                return Err(err(
                    &key("calibrated_diameter_mm"),
                    format!(
                        "{d} mm is more than 1 % from artifact {}'s diameter_mm ({} mm): the certificate belongs to another sphere",
                        q.artifact,
                        given * 1e3
                    ),
                ));
            }
            d * 1e-3
        }
        Some(d) => {
            return Err(err(
                &key("calibrated_diameter_mm"),
                format!("expected a positive diameter in mm, at most 200, found {d}"),
            ));
        }
    };
    let u = q.u_diameter_um.unwrap_or(0.05);
    if !(u.is_finite() && (0.0..=100.0).contains(&u)) {
        return Err(err(
            &key("u_diameter_um"),
            format!("expected a standard uncertainty in µm in [0, 100], found {u}"),
        ));
    }
    let points = q.points.unwrap_or(25);
    if !(5..=MAX_QUALIFICATION_POINTS).contains(&points) {
        return Err(err(
            &key("points"),
            format!(
                "expected 5 to {MAX_QUALIFICATION_POINTS} points (25: the ISO 10360-5 pattern), found {points}"
            ),
        ));
    }
    let polar = q.max_polar_deg.unwrap_or(90.0);
    if !(polar.is_finite() && polar > 0.0 && polar <= 120.0) {
        return Err(err(
            &key("max_polar_deg"),
            format!("expected an angle in (0, 120] degrees from the pole, found {polar}"),
        ));
    }
    if q.max_polar_deg.is_some() && points == 25 {
        return Err(err(
            &key("max_polar_deg"),
            "25 points are the ISO 10360-5 pattern, which has its own rings: give another count or drop max_polar_deg".into(),
        ));
    }
    let name = q.map.unwrap_or(MapName::None);
    if q.map_degree.is_some() && name != MapName::Harmonics {
        return Err(err(
            &key("map_degree"),
            "only a map = \"harmonics\" has a degree".into(),
        ));
    }
    let (map, map_name) = match name {
        MapName::None => (None, "none".to_string()),
        MapName::Seat => (Some(PretravelBasis::default()), "seat".to_string()),
        MapName::Harmonics => {
            let d = q.map_degree.unwrap_or(2);
            if !(2..=4).contains(&d) {
                return Err(err(
                    &key("map_degree"),
                    format!("expected a degree of 2 to 4, found {d}"),
                ));
            }
            let basis = PretravelBasis::harmonics(d).map_err(|e| err(&key("map_degree"), e.to_string()))?;
            (Some(basis), format!("harmonics{d}"))
        }
    };
    if let Some(b) = map.as_ref().filter(|b| b.len() + 4 > points) {
        return Err(err(
            &key("points"),
            format!(
                "a {map_name} map has {} terms besides the sphere's 4 unknowns: {points} points cannot fit it",
                b.len()
            ),
        ));
    }
    let requalify = q.requalify.unwrap_or(0);
    if requalify > MAX_REQUALIFY {
        return Err(err(
            &key("requalify"),
            format!("expected 0 to {MAX_REQUALIFY} rounds, found {requalify}"),
        ));
    }
    Ok(QualificationSpec {
        requalify,
        artifact,
        reference: ReferenceSphere {
            diameter_m: diameter,
            u_diameter_m: u * 1e-6,
        },
        points,
        max_polar: polar.to_radians(),
        map,
        map_name,
    })
}

/// Validate `[acceptance]` (after `[qualification]`, whose reference sphere is the default).
pub(super) fn acceptance(
    a: &AcceptanceFile,
    diameters: &[f64],
    qualification: Option<&QualificationSpec>,
    err: &dyn Fn(&[Seg<'_>], String) -> ScenarioError,
) -> Result<AcceptanceSpec, ScenarioError> {
    let key = |k: &'static str| [Seg::Key("acceptance"), Seg::Key(k)];
    let probing_sphere = match (a.probing_sphere, qualification) {
        (Some(n), _) => artifact_index(n, diameters.len(), &key("probing_sphere"), err)?,
        (None, Some(q)) => q.artifact,
        (None, None) => {
            return Err(err(
                &key("probing_sphere"),
                "expected the number of the [[artifact]] to run ISO 10360-5 on (there is no [qualification] whose reference sphere it could default to)".into(),
            ));
        }
    };
    let probing_diameter = match qualification {
        Some(q) if q.artifact == probing_sphere => q.reference.diameter_m,
        _ => diameters[probing_sphere],
    };
    let mpe = |k: &'static str, v: Option<f64>| -> Result<Option<f64>, ScenarioError> {
        match v {
            None => Ok(None),
            Some(x) if x.is_finite() && x > 0.0 && x <= MAX_MPE_UM => Ok(Some(x * 1e-6)),
            Some(x) => Err(err(
                &key(k),
                format!("expected a positive MPE in µm, at most {MAX_MPE_UM}, found {x}"),
            )),
        }
    };
    let mpe_e = match a.mpe_e_um {
        None => None,
        Some([aa, k]) if aa.is_finite() && aa > 0.0 && aa <= MAX_MPE_UM && k.is_finite() && k > 0.0 => {
            Some(Mpe::new(aa, k))
        }
        Some([aa, k]) => {
            return Err(err(
                &key("mpe_e_um"),
                format!(
                    "expected [A, K] with A a positive number of µm (at most {MAX_MPE_UM}) and K positive (MPE_E = A + L/K, L in mm), found [{aa}, {k}]"
                ),
            ));
        }
    };
    Ok(AcceptanceSpec {
        probing_sphere,
        probing_diameter,
        mpe_p_form: mpe("mpe_p_form_um", a.mpe_p_form_um)?,
        mpe_p_size: mpe("mpe_p_size_um", a.mpe_p_size_um)?,
        mpe_e,
    })
}

fn artifact_index(
    n: usize,
    count: usize,
    path: &[Seg<'_>],
    err: &dyn Fn(&[Seg<'_>], String) -> ScenarioError,
) -> Result<usize, ScenarioError> {
    if (1..=count).contains(&n) {
        Ok(n - 1)
    } else {
        Err(err(
            path,
            format!("expected an [[artifact]] number from 1 to {count}, found {n}"),
        ))
    }
}
