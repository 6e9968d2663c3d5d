//! `<joint>` elements (as urdf-rs read them, with their XML nodes for lines and extension
//! children) into [`JointDesc`]s: kind, axis, limits, friction, and the `pcmm:` children
//! `<pcmm:clearance>`, `<pcmm:backlash>` and `<pcmm:drive>`.

use std::collections::HashMap;

use nalgebra::Vector3;

use super::UrdfError;
use super::xml::{Ctx, MAX_PLAY_UM, ext_children, iso};
use crate::mechanism::{Drive, JointDesc, JointKind};

/// Screw lead, mm per revolution.
const LEAD_MM: (f64, f64) = (0.01, 1000.0);
/// Encoder lines per motor revolution.
const ENCODER_LINES: (f64, f64) = (1.0, 10_000_000.0);
/// Profile speed, mm/s: below 1 mm/s a move of the stroke takes longer than a simulation
/// should run.
const SPEED_MM_S: (f64, f64) = (1.0, 10_000.0);
/// Profile acceleration, mm/s².
const ACCEL_MM_S2: (f64, f64) = (10.0, 1_000_000.0);
/// Homing zero-offset error, µm (±100 mm).
const ZERO_OFFSET_UM: (f64, f64) = (-100_000.0, 100_000.0);

/// The joints of `robot` in its order, their links by `index` (the link indices by name) of
/// `n_links` links; `root_el` is the `<robot>` element, whose `<joint>` children give lines
/// and the extension elements. A link with a second parent joint is refused here, on the
/// joint's line.
pub(super) fn joints(
    ctx: &Ctx<'_>,
    root_el: roxmltree::Node<'_, '_>,
    robot: &urdf_rs::Robot,
    index: &HashMap<&str, usize>,
    n_links: usize,
) -> Result<Vec<JointDesc>, UrdfError> {
    // Joint elements by name, for the extension children and line numbers.
    let joint_nodes: HashMap<&str, roxmltree::Node<'_, '_>> = root_el
        .children()
        .filter(|c| c.is_element() && c.tag_name().name() == "joint" && c.tag_name().namespace().is_none())
        .filter_map(|c| c.attribute("name").map(|n| (n, c)))
        .collect();
    let mut joints = Vec::new();
    let mut parent_of: Vec<Option<usize>> = vec![None; n_links];
    for j in &robot.joints {
        let node = joint_nodes.get(j.name.as_str()).copied().unwrap_or(root_el);
        let desc = joint(ctx, node, j, index, &mut parent_of)?;
        joints.push(desc);
    }
    Ok(joints)
}

/// One joint `j` (its element `node`): links, kind, axis, limits and friction, then its
/// extension children.
fn joint(
    ctx: &Ctx<'_>,
    node: roxmltree::Node<'_, '_>,
    j: &urdf_rs::Joint,
    index: &HashMap<&str, usize>,
    parent_of: &mut [Option<usize>],
) -> Result<JointDesc, UrdfError> {
    let jname = format!("joint {}", j.name);
    let find = |name: &str, role: &str| {
        index.get(name).copied().ok_or_else(|| {
            ctx.elem_err(
                node,
                jname.clone(),
                format!("{role} link `{name}` does not exist"),
            )
        })
    };
    let parent = find(&j.parent.link, "parent")?;
    let child = find(&j.child.link, "child")?;
    if parent_of[child].is_some() {
        return Err(ctx.elem_err(
            node,
            jname,
            format!(
                "link `{}` already has a parent joint (URDF is a tree; use <pcmm:loop_closure> for loops)",
                j.child.link
            ),
        ));
    }
    parent_of[child] = Some(parent);
    let kind = match j.joint_type {
        urdf_rs::JointType::Fixed => JointKind::Fixed,
        urdf_rs::JointType::Revolute => JointKind::Revolute,
        urdf_rs::JointType::Continuous => JointKind::Continuous,
        urdf_rs::JointType::Prismatic => JointKind::Prismatic,
        urdf_rs::JointType::Floating => JointKind::Floating,
        ref other => {
            return Err(ctx.elem_err(
                node,
                jname,
                format!(
                    "joint type {other:?} is not supported (fixed, revolute, continuous, prismatic, floating)"
                ),
            ));
        }
    };
    let axis = crate::numerics::unit_direction(j.axis.xyz.0);
    if !matches!(kind, JointKind::Fixed | JointKind::Floating) && axis.is_none() {
        return Err(ctx.elem_err(node, jname, "the joint axis is the zero vector".into()));
    }
    let mut desc = JointDesc {
        name: j.name.clone(),
        kind,
        parent,
        child,
        origin: iso(&j.origin),
        axis: if matches!(kind, JointKind::Fixed | JointKind::Floating) {
            Vector3::x()
        } else {
            axis.unwrap_or_else(Vector3::x)
        },
        lower: j.limit.lower,
        upper: j.limit.upper,
        friction: j.dynamics.as_ref().map_or(0.0, |d| d.friction),
        clearance: None,
        drive: None,
    };
    if !(desc.friction.is_finite() && desc.friction >= 0.0) {
        return Err(ctx.elem_err(
            node,
            jname,
            format!("<dynamics friction> = {}: expected a value ≥ 0", desc.friction),
        ));
    }
    extensions(ctx, node, &jname, index, &mut desc)?;
    Ok(desc)
}

/// The extension children of the joint element `node` (named `jname` in messages): at most
/// one each of `<pcmm:clearance>`, `<pcmm:backlash>` (only beside a drive) and `<pcmm:drive>`,
/// set on `desc`.
fn extensions(
    ctx: &Ctx<'_>,
    node: roxmltree::Node<'_, '_>,
    jname: &str,
    index: &HashMap<&str, usize>,
    desc: &mut JointDesc,
) -> Result<(), UrdfError> {
    let mut backlash = None;
    let mut drive_node = None;
    let mut seen: Vec<&str> = Vec::new();
    for e in ext_children(node) {
        let name = e.tag_name().name();
        if matches!(name, "clearance" | "backlash" | "drive") {
            if seen.contains(&name) {
                return Err(ctx.elem_err(
                    e,
                    format!("pcmm:{name}"),
                    format!("a second <pcmm:{name}> in {jname}: a joint has at most one"),
                ));
            }
            seen.push(name);
        }
        match name {
            "clearance" => desc.clearance = Some(ctx.clearance(e)?),
            "backlash" => {
                ctx.only_attrs(e, &["width_um"])?;
                backlash = Some((
                    ctx.ranged(e, "width_um", None, (0.0, MAX_PLAY_UM), "µm")? * 1e-6,
                    e,
                ));
            }
            "drive" => drive_node = Some(e),
            other => {
                return Err(ctx.elem_err(e, format!("pcmm:{other}"), "unknown extension element in <joint> (expected pcmm:clearance, pcmm:drive or pcmm:backlash)".into()));
            }
        }
    }
    if let Some((_, e)) = backlash
        && drive_node.is_none()
    {
        return Err(ctx.elem_err(
            e,
            "pcmm:backlash".into(),
            "backlash belongs to a ball-screw drive: add <pcmm:drive> to this joint".into(),
        ));
    }
    if let Some(e) = drive_node {
        desc.drive = Some(drive(ctx, e, desc.kind, index, backlash.map_or(0.0, |(b, _)| b))?);
    }
    Ok(())
}

/// `<pcmm:drive carriage lead_mm encoder_lines quadrature zero_offset_error_um max_speed_mm_s
/// max_accel_mm_s2/>` on a joint of `kind`, with the dead band `backlash` (m) of its
/// `<pcmm:backlash>`.
fn drive(
    ctx: &Ctx<'_>,
    e: roxmltree::Node<'_, '_>,
    kind: JointKind,
    index: &HashMap<&str, usize>,
    backlash: f64,
) -> Result<Drive, UrdfError> {
    ctx.only_attrs(
        e,
        &[
            "carriage",
            "lead_mm",
            "encoder_lines",
            "quadrature",
            "zero_offset_error_um",
            "max_speed_mm_s",
            "max_accel_mm_s2",
        ],
    )?;
    if kind != JointKind::Prismatic {
        return Err(ctx.elem_err(
            e,
            "pcmm:drive".into(),
            "a ball-screw drive must sit on a prismatic joint".into(),
        ));
    }
    let cname = e
        .attribute("carriage")
        .ok_or_else(|| ctx.elem_err(e, "pcmm:drive".into(), "missing attribute `carriage`".into()))?;
    let carriage = index.get(cname).copied().ok_or_else(|| {
        ctx.elem_err(
            e,
            "pcmm:drive".into(),
            format!("carriage link `{cname}` does not exist"),
        )
    })?;
    let lines = ctx.ranged(e, "encoder_lines", Some(2000.0), ENCODER_LINES, "")?;
    let quad = ctx.num(e, "quadrature", Some(4.0))?;
    if lines.fract() != 0.0 || ![1.0, 2.0, 4.0].contains(&quad) {
        return Err(ctx.elem_err(
            e,
            "pcmm:drive".into(),
            format!(
                "encoder_lines = {lines}, quadrature = {quad}: expected a whole number of lines and a quadrature of 1, 2 or 4"
            ),
        ));
    }
    // Whole and at most 4·10⁷: the product fits a u32 exactly.
    let counts_per_rev = (lines * quad) as u32;
    Ok(Drive {
        carriage,
        lead: ctx.ranged(e, "lead_mm", Some(5.0), LEAD_MM, "mm")? * 1e-3,
        counts_per_rev,
        zero_offset_error: ctx.ranged(e, "zero_offset_error_um", Some(0.0), ZERO_OFFSET_UM, "µm")? * 1e-6,
        max_speed: ctx.ranged(e, "max_speed_mm_s", Some(100.0), SPEED_MM_S, "mm/s")? * 1e-3,
        max_accel: ctx.ranged(e, "max_accel_mm_s2", Some(1000.0), ACCEL_MM_S2, "mm/s²")? * 1e-3,
        backlash,
        line: ctx.line(e),
    })
}
