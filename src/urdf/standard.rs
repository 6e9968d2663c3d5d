//! Checks of the standard URDF elements, on the XML tree, before urdf-rs reads them: every
//! number urdf-rs would parse is a finite number of the right count, and every element urdf-rs
//! requires is there. urdf-rs's own errors name neither the element nor the line ("custom:
//! invalid float literal"); these do.
//!
//! Physical ranges (lengths in metres, masses, positive-definite inertias, limits) are checked
//! here too, per element, with the element's line.

use nalgebra::Matrix3;
use roxmltree::Node;

use super::UrdfError;

/// Lengths in a URDF are metres; anything beyond this is taken for a unit error (mm).
pub(crate) const MAX_LENGTH_M: f64 = 10.0;
/// Mass of one link (kg).
pub(crate) const MAX_MASS_KG: f64 = 10_000.0;
/// Largest radius of gyration of a link's inertia about its centre of mass (m).
const MAX_GYRATION_M: f64 = MAX_LENGTH_M;
/// Joint friction or damping (N, N·m; N·s/m).
pub(crate) const MAX_FRICTION: f64 = 10_000.0;

/// The numeric attributes urdf-rs reads, per element name, with how many numbers each holds.
const NUMERIC: &[(&str, &[(&str, usize)])] = &[
    ("origin", &[("xyz", 3), ("rpy", 3)]),
    ("axis", &[("xyz", 3)]),
    (
        "limit",
        &[
            ("lower", 1),
            ("upper", 1),
            ("effort", 1),
            ("velocity", 1),
            ("acceleration", 1),
            ("deceleration", 1),
            ("jerk", 1),
        ],
    ),
    ("mass", &[("value", 1)]),
    (
        "inertia",
        &[
            ("ixx", 1),
            ("ixy", 1),
            ("ixz", 1),
            ("iyy", 1),
            ("iyz", 1),
            ("izz", 1),
        ],
    ),
    ("dynamics", &[("damping", 1), ("friction", 1)]),
    ("box", &[("size", 3)]),
    ("cylinder", &[("radius", 1), ("length", 1)]),
    ("capsule", &[("radius", 1), ("length", 1)]),
    ("sphere", &[("radius", 1)]),
    ("mesh", &[("scale", 3)]),
    ("color", &[("rgba", 4)]),
    ("mimic", &[("multiplier", 1), ("offset", 1)]),
    (
        "safety_controller",
        &[
            ("soft_lower_limit", 1),
            ("soft_upper_limit", 1),
            ("k_position", 1),
            ("k_velocity", 1),
        ],
    ),
    ("calibration", &[("rising", 1), ("falling", 1)]),
];

/// Attributes urdf-rs requires, per element name.
const REQUIRED: &[(&str, &[&str])] = &[
    ("link", &["name"]),
    ("joint", &["name", "type"]),
    ("parent", &["link"]),
    ("child", &["link"]),
    ("mass", &["value"]),
    ("inertia", &["ixx", "ixy", "ixz", "iyy", "iyz", "izz"]),
    ("box", &["size"]),
    ("cylinder", &["radius", "length"]),
    ("capsule", &["radius", "length"]),
    ("sphere", &["radius"]),
    ("mesh", &["filename"]),
    ("color", &["rgba"]),
    ("material", &["name"]),
    ("limit", &["velocity"]),
    ("dynamics", &[]),
];

/// Child elements urdf-rs requires, per element name.
const REQUIRED_CHILDREN: &[(&str, &[&str])] = &[
    ("joint", &["parent", "child"]),
    ("inertial", &["mass", "inertia"]),
    ("visual", &["geometry"]),
    ("collision", &["geometry"]),
];

/// Where a standard element is, for messages: `origin in joint axis_0_guide`.
pub(crate) fn describe(node: Node<'_, '_>) -> String {
    let tag = node.tag_name().name();
    let owner = node.ancestors().skip(1).find(|a| {
        a.is_element()
            && matches!(a.tag_name().name(), "link" | "joint" | "material")
            && a.attribute("name").is_some()
    });
    match owner {
        Some(o) if o != node => format!(
            "{tag} in {} {}",
            o.tag_name().name(),
            o.attribute("name").unwrap_or_default()
        ),
        _ => match node.attribute("name") {
            Some(n) => format!("{tag} {n}"),
            None => tag.to_string(),
        },
    }
}

/// The numbers of attribute `attr`, when it is there: exactly `n` finite numbers.
pub(crate) fn numbers(node: Node<'_, '_>, attr: &str, n: usize) -> Result<Option<Vec<f64>>, String> {
    let Some(s) = node.attribute(attr) else {
        return Ok(None);
    };
    let parsed: Vec<Option<f64>> = s
        .split_whitespace()
        .map(|t| t.parse::<f64>().ok().filter(|v| v.is_finite()))
        .collect();
    if parsed.len() == n && parsed.iter().all(Option::is_some) {
        Ok(Some(parsed.into_iter().flatten().collect()))
    } else {
        let what = match n {
            1 => "a finite number".to_string(),
            2 => "two finite numbers".to_string(),
            3 => "three finite numbers".to_string(),
            4 => "four finite numbers".to_string(),
            _ => format!("{n} finite numbers"),
        };
        Err(format!("attribute `{attr}`: expected {what}, found `{s}`"))
    }
}

/// Check every standard element of the document (numbers, required attributes and children),
/// and the ranges of the values that have one.
pub(crate) fn check(doc: &roxmltree::Document<'_>, file: &str) -> Result<(), UrdfError> {
    let err = |node: Node<'_, '_>, message: String| UrdfError::Element {
        file: file.to_string(),
        line: doc.text_pos_at(node.range().start).row as usize,
        element: describe(node),
        message,
    };
    let root = doc.root_element();
    if let ("robot", Some(ns)) = (root.tag_name().name(), root.tag_name().namespace()) {
        return Err(err(
            root,
            format!(
                "<robot> is in the XML namespace `{ns}` (a default xmlns on it): URDF elements are in no namespace; remove xmlns=\"{ns}\" (the twin's extensions are declared as xmlns:pcmm=\"{}\")",
                super::PCMM_NS
            ),
        ));
    }
    if root.tag_name().name() != "robot" {
        return Err(err(root, "the root element must be <robot>".into()));
    }
    // A `pcmm:` prefix bound to another URI would make every extension element silently
    // foreign (no drives, no play).
    if let Some(n) = root.descendants().find(|n| {
        n.is_element()
            && n.tag_name()
                .namespace()
                .is_some_and(|ns| ns != super::PCMM_NS && n.lookup_prefix(ns) == Some("pcmm"))
    }) {
        return Err(err(
            n,
            format!(
                "the prefix `pcmm` is bound to `{}`, not to the twin's extension namespace `{}`: its elements would be ignored",
                n.tag_name().namespace().unwrap_or_default(),
                super::PCMM_NS
            ),
        ));
    }
    for node in root
        .descendants()
        .filter(|n| n.is_element() && n.tag_name().namespace().is_none())
    {
        let tag = node.tag_name().name();
        if let Some((_, attrs)) = REQUIRED.iter().find(|(t, _)| *t == tag) {
            // `material` inside a visual may refer to a robot-level one by name; both need it.
            for a in *attrs {
                if node.attribute(*a).is_none() {
                    return Err(err(node, format!("missing attribute `{a}`")));
                }
            }
        }
        if let Some((_, children)) = REQUIRED_CHILDREN.iter().find(|(t, _)| *t == tag) {
            for c in *children {
                if !node
                    .children()
                    .any(|k| k.is_element() && k.tag_name().name() == *c)
                {
                    return Err(err(node, format!("missing element <{c}>")));
                }
            }
        }
        if tag == "geometry" {
            let shapes: Vec<Node<'_, '_>> = node.children().filter(Node::is_element).collect();
            match shapes.as_slice() {
                [one] if matches!(one.tag_name().name(), "box" | "cylinder" | "sphere") => {}
                [one] => {
                    return Err(err(
                        *one,
                        format!(
                            "geometry <{}> is not supported (expected <box>, <cylinder> or <sphere>)",
                            one.tag_name().name()
                        ),
                    ));
                }
                _ => {
                    return Err(err(
                        node,
                        format!(
                            "expected exactly one of <box>, <cylinder>, <sphere> inside <geometry>, found {}",
                            shapes.len()
                        ),
                    ));
                }
            }
        }
        if tag == "joint"
            && let Some(t) = node.attribute("type")
            && !matches!(
                t,
                "fixed" | "revolute" | "continuous" | "prismatic" | "floating" | "planar" | "spherical"
            )
        {
            return Err(err(
                node,
                format!(
                    "joint type `{t}` is not a URDF joint type (fixed, revolute, continuous, prismatic, …)"
                ),
            ));
        }
        let mut values: Vec<(&str, Vec<f64>)> = Vec::new();
        if let Some((_, attrs)) = NUMERIC.iter().find(|(t, _)| *t == tag) {
            for &(a, n) in *attrs {
                if let Some(v) = numbers(node, a, n).map_err(|m| err(node, m))? {
                    values.push((a, v));
                }
            }
        }
        ranges(node, tag, &values).map_err(|m| err(node, m))?;
    }
    Ok(())
}

/// The physical range of each value that has one.
fn ranges(node: Node<'_, '_>, tag: &str, values: &[(&str, Vec<f64>)]) -> Result<(), String> {
    let get = |a: &str| values.iter().find(|(k, _)| *k == a).map(|(_, v)| v.as_slice());
    let length = |a: &str, v: f64| {
        if v.abs() <= MAX_LENGTH_M {
            Ok(())
        } else {
            Err(format!(
                "attribute `{a}` = {v}: expected at most {MAX_LENGTH_M} m (URDF lengths are metres; is this mm?)"
            ))
        }
    };
    let positive_length = |a: &str, v: f64| {
        if v > 0.0 {
            length(a, v)
        } else {
            Err(format!("attribute `{a}` = {v}: expected a length > 0 m"))
        }
    };
    let non_negative = |a: &str, v: f64, max: f64, unit: &str| {
        if (0.0..=max).contains(&v) {
            Ok(())
        } else {
            Err(format!(
                "attribute `{a}` = {v}: expected a value in [0, {max}] {unit}"
            ))
        }
    };
    match tag {
        "origin" => {
            for &x in get("xyz").unwrap_or_default() {
                length("xyz", x)?;
            }
        }
        "axis" => {
            if let Some(v) = get("xyz")
                && crate::numerics::unit_direction([v[0], v[1], v[2]]).is_none()
            {
                return Err("attribute `xyz`: the joint axis is the zero vector".into());
            }
        }
        "box" => {
            for &x in get("size").unwrap_or_default() {
                positive_length("size", x)?;
            }
        }
        "cylinder" | "capsule" | "sphere" => {
            for a in ["radius", "length"] {
                if let Some(v) = get(a) {
                    positive_length(a, v[0])?;
                }
            }
        }
        "mass" => {
            if let Some(v) = get("value") {
                non_negative("value", v[0], MAX_MASS_KG, "kg")?;
            }
        }
        "limit" => {
            let kind = node
                .parent_element()
                .and_then(|j| j.attribute("type"))
                .unwrap_or_default();
            let (lower, upper) = (get("lower").map(|v| v[0]), get("upper").map(|v| v[0]));
            if kind == "prismatic" {
                for (a, v) in [("lower", lower), ("upper", upper)] {
                    if let Some(v) = v {
                        length(a, v)?;
                    }
                }
            }
            if let (Some(l), Some(u)) = (lower, upper)
                && l > u
            {
                return Err(format!("lower = {l} > upper = {u}: expected lower ≤ upper"));
            }
            for a in ["effort", "velocity"] {
                if let Some(v) = get(a) {
                    non_negative(a, v[0], f64::MAX, "")?;
                }
            }
        }
        "dynamics" => {
            for a in ["damping", "friction"] {
                if let Some(v) = get(a) {
                    non_negative(a, v[0], MAX_FRICTION, "(N or N·m; N·s/m for damping)")?;
                }
            }
        }
        "inertia" => {
            let mass = node
                .parent_element()
                .and_then(|i| {
                    i.children()
                        .find(|c| c.is_element() && c.tag_name().name() == "mass")
                })
                .and_then(|m| numbers(m, "value", 1).ok().flatten())
                .map_or(0.0, |v| v[0]);
            let v: Vec<f64> = ["ixx", "ixy", "ixz", "iyy", "iyz", "izz"]
                .iter()
                .map(|a| get(a).map_or(0.0, |v| v[0]))
                .collect();
            let inertia = Matrix3::new(v[0], v[1], v[2], v[1], v[3], v[4], v[2], v[4], v[5]);
            inertia_is_physical(&inertia, mass)?;
        }
        _ => {}
    }
    Ok(())
}

/// An inertia tensor about the centre of mass (kg·m²) of a body of `mass` (kg): zero for a
/// massless link; otherwise positive definite, its principal moments obeying the triangle
/// inequality (the second moment `tr(I)/2·1 − I` of a real body is positive semi-definite),
/// and its radius of gyration below [`MAX_GYRATION_M`].
pub(crate) fn inertia_is_physical(inertia: &Matrix3<f64>, mass: f64) -> Result<(), String> {
    let scale = inertia.abs().max();
    if mass == 0.0 {
        return if scale == 0.0 {
            Ok(())
        } else {
            Err("a massless link must have a zero inertia".into())
        };
    }
    // Cholesky is closed-form for 3×3 (no iteration): positive definiteness exactly.
    if inertia.cholesky().is_none() {
        return Err("the inertia is not positive definite (expected a physical rigid body)".into());
    }
    let second_moment = Matrix3::identity() * (inertia.trace() / 2.0) - inertia;
    let tolerance = Matrix3::identity() * (1e-9 * scale);
    if (second_moment + tolerance).cholesky().is_none() {
        return Err(
            "the principal moments of inertia violate the triangle inequality (no rigid body has them)"
                .into(),
        );
    }
    let gyration = (inertia.trace() / (2.0 * mass)).sqrt();
    if gyration > MAX_GYRATION_M {
        return Err(format!(
            "radius of gyration {gyration:.3e} m for a mass of {mass} kg: expected at most {MAX_GYRATION_M} m (inertia in kg·m²?)"
        ));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Vector3;

    #[test]
    fn inertias_of_real_bodies_pass_and_others_fail() {
        // A solid cylinder (the effector): fine.
        let cyl = Matrix3::from_diagonal(&Vector3::new(1.6e-4, 1.6e-4, 3.17e-4));
        assert!(inertia_is_physical(&cyl, 0.15).is_ok());
        // Issue 10: an inertia of 1e5 kg·m² on a 0.3 g tip.
        let huge = Matrix3::from_diagonal(&Vector3::new(1e5, 1e5, 1e5));
        assert!(
            inertia_is_physical(&huge, 0.0003)
                .unwrap_err()
                .contains("gyration")
        );
        // Not positive definite; not a rigid body (1 + 1 < 3); inertia without mass.
        let neg = Matrix3::from_diagonal(&Vector3::new(1e-4, -1e-4, 1e-4));
        assert!(
            inertia_is_physical(&neg, 1.0)
                .unwrap_err()
                .contains("positive definite")
        );
        let bad = Matrix3::from_diagonal(&Vector3::new(1e-4, 1e-4, 3e-4));
        assert!(inertia_is_physical(&bad, 1.0).unwrap_err().contains("triangle"));
        assert!(inertia_is_physical(&cyl, 0.0).unwrap_err().contains("massless"));
        assert!(inertia_is_physical(&Matrix3::zeros(), 0.0).is_ok());
    }
}
