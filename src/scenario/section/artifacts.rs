//! `[[artifact]]`: the spheres, their stands, and that they stand apart.

use super::Validator;
use crate::loader::spans::Seg;
use crate::numerics::unit_direction;
use crate::scenario::ScenarioError;
use nalgebra::Vector3;

use crate::probe::{ArtifactStand, Obstacle, obstacles, obstacles_meet};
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
            // No part of an artifact (sphere, stem, base) may be inside a part of another, where
            // they really are: a sphere inside another's base has half its points missed, two
            // bases cannot stand in one place.
            let mine = obstacles(std::slice::from_ref(&stand));
            let others: Vec<ArtifactStand> = artifacts.iter().map(|b: &Artifact| b.stand).collect();
            let theirs = obstacles(&others);
            let meeting = obstacles_meet(&mine, &theirs);
            if let Some((m, o)) = meeting {
                // `mine` was made alone: its part is artifact i.
                let mine = Obstacle {
                    artifact: i,
                    ..m.clone()
                }
                .name();
                return Err(v.err(
                    &at("center_mm"),
                    format!(
                        "{mine} would intersect {}: expected artifacts apart, their stands too (the default stand is an 8 mm stem of 80 mm on a 50 x 60 x 55 mm base; stem_length_mm, stem_direction and base_size_mm move it)",
                        o.name()
                    ),
                ));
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
