//! `[[artifact]]`: the spheres, their stands, and that they stand apart.

use super::Validator;
use crate::loader::spans::Seg;
use crate::numerics::unit_direction;
use crate::scenario::ScenarioError;
use nalgebra::Vector3;

use crate::probe::ArtifactStand;
use crate::scenario::Artifact;
use crate::scenario::file::ArtifactFile;
use crate::scenario::limits::MAX_ARTIFACTS;

const MM: f64 = 1e-3;

impl Validator<'_> {
    pub(crate) fn artifacts(&self, list: &[ArtifactFile]) -> Result<Vec<Artifact>, ScenarioError> {
        let v = self;
        let k = Seg::Key;
        if list.is_empty() {
            return Err(v.err(&[k("artifact")], "expected at least one [[artifact]]"));
        }
        if list.len() > MAX_ARTIFACTS {
            return Err(v.err(
                &[k("artifact"), Seg::Index(MAX_ARTIFACTS)],
                format!("expected at most {MAX_ARTIFACTS} artifacts, found {}", list.len()),
            ));
        }
        let mut artifacts = Vec::new();
        for (i, a) in list.iter().enumerate() {
            let at = |key| [k("artifact"), Seg::Index(i), k(key)];
            let radius = v.positive_mm(&at("diameter_mm"), a.diameter_mm)? / 2.0;
            let mut center = Vector3::zeros();
            let mut nominal_center = Vector3::zeros();
            for c in 0..3 {
                center[c] =
                    v.coordinate_mm(&[&at("center_mm")[..], &[Seg::Index(c)]].concat(), a.center_mm[c])?;
                let nc = a.nominal_center_mm.map_or(a.center_mm[c], |n| n[c]);
                nominal_center[c] =
                    v.coordinate_mm(&[&at("nominal_center_mm")[..], &[Seg::Index(c)]].concat(), nc)?;
            }
            let mut stand = ArtifactStand::new(center, radius);
            match a.stem_diameter_mm {
                Some(d) => stand.stem_diameter = v.positive_mm(&at("stem_diameter_mm"), d)?,
                // The default stem (8 mm), no thicker than half the sphere's diameter: a file
                // that names no stem is not refused over one.
                None => stand.stem_diameter = stand.stem_diameter.min(radius),
            }
            if let Some(l) = a.stem_length_mm {
                stand.stem_length = v.positive_mm(&at("stem_length_mm"), l)?;
            }
            if let Some(d) = a.stem_direction {
                // Scaled before normalising: 1e155 and 1e-200 are directions too.
                stand.stem_direction = unit_direction(d).ok_or_else(|| {
                    v.err(
                        &at("stem_direction"),
                        format!("expected a non-zero direction, found {d:?}"),
                    )
                })?;
            }
            if let Some(b) = a.base_size_mm {
                for (c, x) in b.iter().enumerate() {
                    v.positive_mm(&[&at("base_size_mm")[..], &[Seg::Index(c)]].concat(), *x)?;
                }
                stand.base_size = b.map(|x| x * MM);
            }
            if stand.stem_diameter >= 2.0 * radius {
                return Err(v.err(
                    &at("stem_diameter_mm"),
                    format!(
                        "expected a stem thinner than its sphere ({} mm), found {} mm",
                        2.0 * radius / MM,
                        stand.stem_diameter / MM
                    ),
                ));
            }
            // A sphere may not stand inside another one or its stem (where they really are).
            for (j, b) in artifacts.iter().enumerate() {
                let b: &Artifact = b;
                let gap = (center - b.center).norm() - radius - b.radius;
                let near_stem = |from: &ArtifactStand, c: &Vector3<f64>, r: f64| {
                    let d = from.stem_direction;
                    let t = (c - from.center).dot(&d).clamp(0.0, from.stem_length);
                    (c - (from.center + d * t)).norm() - r - from.stem_diameter / 2.0
                };
                let what = if gap < 0.0 {
                    Some(format!("sphere {}", j + 1))
                } else if near_stem(&b.stand, &center, radius) < 0.0 {
                    Some(format!("the stem of sphere {}", j + 1))
                } else if near_stem(&stand, &b.center, b.radius) < 0.0 {
                    Some(format!("sphere {}, which its stem passes through", j + 1))
                } else {
                    None
                };
                if let Some(w) = what {
                    return Err(v.err(
                        &at("center_mm"),
                        format!("sphere {} would intersect {w}: expected artifacts apart", i + 1),
                    ));
                }
            }
            artifacts.push(Artifact {
                center,
                nominal_center,
                radius,
                stand,
            });
        }
        Ok(artifacts)
    }
}
