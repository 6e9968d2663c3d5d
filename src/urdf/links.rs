//! `<link>` elements (as urdf-rs read them) into [`LinkDesc`]s: shapes, colours, inertials.

use std::collections::HashMap;

use nalgebra::Matrix3;

use super::UrdfError;
use super::xml::iso;
use crate::mechanism::{LinkDesc, ShapeDesc, ShapeKind};

/// The links of `robot` in its order, and the index of each by name; `file` names the
/// document in messages.
pub(super) fn links<'r>(
    robot: &'r urdf_rs::Robot,
    file: &str,
) -> Result<(Vec<LinkDesc>, HashMap<&'r str, usize>), UrdfError> {
    let mech_err = |message: String| UrdfError::Mechanism {
        file: file.to_string(),
        message,
    };
    let mut index: HashMap<&str, usize> = HashMap::new();
    for (i, l) in robot.links.iter().enumerate() {
        if index.insert(l.name.as_str(), i).is_some() {
            return Err(mech_err(format!("link `{}` is defined twice", l.name)));
        }
    }
    let colours: HashMap<&str, [f64; 4]> = robot
        .materials
        .iter()
        .filter_map(|m| m.color.as_ref().map(|c| (m.name.as_str(), c.rgba.0)))
        .collect();
    let shape = |g: &urdf_rs::Geometry, name: &str| -> Result<ShapeKind, UrdfError> {
        Ok(match g {
            urdf_rs::Geometry::Box { size } => ShapeKind::Box { size: size.0 },
            urdf_rs::Geometry::Cylinder { radius, length } => ShapeKind::Cylinder {
                radius: *radius,
                length: *length,
            },
            urdf_rs::Geometry::Sphere { radius } => ShapeKind::Sphere { radius: *radius },
            other => {
                return Err(mech_err(format!(
                    "link `{name}`: geometry {other:?} is not supported (box, cylinder, sphere)"
                )));
            }
        })
    };
    let mut links = Vec::new();
    for l in &robot.links {
        let i = &l.inertial;
        let t = &i.inertia;
        let mut visuals = Vec::new();
        for v in &l.visual {
            let rgba = v.material.as_ref().and_then(|m| {
                m.color
                    .as_ref()
                    .map(|c| c.rgba.0)
                    .or_else(|| colours.get(m.name.as_str()).copied())
            });
            visuals.push(ShapeDesc {
                kind: shape(&v.geometry, &l.name)?,
                origin: iso(&v.origin),
                rgba,
            });
        }
        let mut collisions = Vec::new();
        for c in &l.collision {
            collisions.push(ShapeDesc {
                kind: shape(&c.geometry, &l.name)?,
                origin: iso(&c.origin),
                rgba: None,
            });
        }
        if !(i.mass.value.is_finite() && i.mass.value >= 0.0) {
            return Err(mech_err(format!(
                "link `{}`: mass {} is not a non-negative number",
                l.name, i.mass.value
            )));
        }
        links.push(LinkDesc {
            name: l.name.clone(),
            mass: i.mass.value,
            inertial_origin: iso(&i.origin),
            inertia: Matrix3::new(t.ixx, t.ixy, t.ixz, t.ixy, t.iyy, t.iyz, t.ixz, t.iyz, t.izz),
            visuals,
            collisions,
        });
    }
    Ok((links, index))
}
