//! URDF text → [`Mechanism`]: urdf-rs for the standard part, roxmltree for the extensions.

use std::collections::HashMap;
use std::path::Path;

use nalgebra::{Isometry3, Matrix3, Translation3, UnitQuaternion, Vector3};

use super::UrdfError;
use super::standard;
use crate::mechanism::{
    Clearance, ClosureDesc, Drive, JointDesc, JointKind, LinkDesc, Mechanism, ProbeSpec,
    STIFFNESS_RANGE_N_PER_MM, ShapeDesc, ShapeKind, TRIGGER_FORCE_RANGE_N, tree_order,
};

/// Namespace URI of the extension elements (bound to the prefix `pcmm` in our files).
pub const PCMM_NS: &str = "https://example.org/pcmm-twin/urdf-extensions/1";

/// Read and validate a URDF file.
pub fn load_urdf(path: &Path) -> Result<Mechanism, UrdfError> {
    let file = path.display().to_string();
    let text = crate::loader::text::read_utf8(path).map_err(|e| match e {
        crate::loader::text::ReadError::Io(message) => UrdfError::Io {
            file: file.clone(),
            message,
        },
        crate::loader::text::ReadError::NotUtf8 { line, offset } => UrdfError::NotUtf8 {
            file: file.clone(),
            line,
            offset,
        },
    })?;
    parse_urdf(&text, &file)
}

fn iso(p: &urdf_rs::Pose) -> Isometry3<f64> {
    let [x, y, z] = p.xyz.0;
    let [r, pi, ya] = p.rpy.0;
    Isometry3::from_parts(
        Translation3::new(x, y, z),
        UnitQuaternion::from_euler_angles(r, pi, ya),
    )
}

struct Ctx<'a> {
    file: &'a str,
    doc: &'a roxmltree::Document<'a>,
}

impl Ctx<'_> {
    fn line(&self, node: roxmltree::Node<'_, '_>) -> usize {
        self.doc.text_pos_at(node.range().start).row as usize
    }

    fn elem_err(&self, node: roxmltree::Node<'_, '_>, element: String, message: String) -> UrdfError {
        UrdfError::Element {
            file: self.file.to_string(),
            line: self.line(node),
            element,
            message,
        }
    }

    fn ext_name(node: roxmltree::Node<'_, '_>) -> String {
        format!("pcmm:{}", node.tag_name().name())
    }

    /// Check the attributes of `node` against `allowed`.
    fn only_attrs(&self, node: roxmltree::Node<'_, '_>, allowed: &[&str]) -> Result<(), UrdfError> {
        for a in node.attributes() {
            if !allowed.contains(&a.name()) {
                return Err(self.elem_err(
                    node,
                    Self::ext_name(node),
                    format!(
                        "unknown attribute `{}` (expected one of: {})",
                        a.name(),
                        allowed.join(", ")
                    ),
                ));
            }
        }
        Ok(())
    }

    fn num(&self, node: roxmltree::Node<'_, '_>, attr: &str, default: Option<f64>) -> Result<f64, UrdfError> {
        match node.attribute(attr) {
            None => default.ok_or_else(|| {
                self.elem_err(node, Self::ext_name(node), format!("missing attribute `{attr}`"))
            }),
            Some(s) => s
                .trim()
                .parse::<f64>()
                .ok()
                .filter(|v| v.is_finite())
                .ok_or_else(|| {
                    self.elem_err(
                        node,
                        Self::ext_name(node),
                        format!("attribute `{attr}`: expected a number, found `{s}`"),
                    )
                }),
        }
    }

    /// A number in `[min, max]` (`unit` for the message).
    fn ranged(
        &self,
        node: roxmltree::Node<'_, '_>,
        attr: &str,
        default: Option<f64>,
        (min, max): (f64, f64),
        unit: &str,
    ) -> Result<f64, UrdfError> {
        let v = self.num(node, attr, default)?;
        if (min..=max).contains(&v) {
            Ok(v)
        } else {
            Err(self.elem_err(
                node,
                Self::ext_name(node),
                format!(
                    "attribute `{attr}` = {}: expected a value ≥ {min} and ≤ {max} {unit}",
                    crate::loader::text::shown(v)
                ),
            ))
        }
    }

    fn vec3(&self, node: roxmltree::Node<'_, '_>, attr: &str) -> Result<Vector3<f64>, UrdfError> {
        node.attribute(attr).ok_or_else(|| {
            self.elem_err(node, Self::ext_name(node), format!("missing attribute `{attr}`"))
        })?;
        let v = standard::numbers(node, attr, 3)
            .map_err(|m| self.elem_err(node, Self::ext_name(node), m))?
            .unwrap_or_default();
        if let Some(x) = v.iter().find(|x| x.abs() > standard::MAX_LENGTH_M) {
            return Err(self.elem_err(
                node,
                Self::ext_name(node),
                format!(
                    "attribute `{attr}`: {x} is beyond {} m (URDF lengths are metres; is this mm?)",
                    standard::MAX_LENGTH_M
                ),
            ));
        }
        Ok(Vector3::new(v[0], v[1], v[2]))
    }

    fn clearance(&self, node: roxmltree::Node<'_, '_>) -> Result<Clearance, UrdfError> {
        self.only_attrs(node, &["radial_um", "axial_um"])?;
        Ok(Clearance {
            radial: self.ranged(node, "radial_um", Some(0.0), (0.0, MAX_PLAY_UM), "µm")? * 1e-6,
            axial: self.ranged(node, "axial_um", Some(0.0), (0.0, MAX_PLAY_UM), "µm")? * 1e-6,
        })
    }
}

impl Ctx<'_> {
    /// `<pcmm:probe ball=… trigger_force_lateral_n=… …/>`: the touch-trigger probe; every value
    /// positive (or ≥ 0 where zero means none), defaults those of a TP20-class probe.
    fn probe(
        &self,
        e: roxmltree::Node<'_, '_>,
        links: &[LinkDesc],
        find_link: &dyn Fn(&str) -> Option<usize>,
    ) -> Result<ProbeSpec, UrdfError> {
        const ATTRS: [&str; 11] = [
            "ball",
            "trigger_force_lateral_n",
            "trigger_force_axial_n",
            "stiffness_lateral_n_per_mm",
            "stiffness_axial_n_per_mm",
            "lobing_um",
            "lobing_phase_deg",
            "repeatability_sigma_um",
            "latency_us",
            "overtravel_mm",
            "overtravel_stiffness_n_per_mm",
        ];
        self.only_attrs(e, &ATTRS)?;
        let err = |m: String| self.elem_err(e, "pcmm:probe".into(), m);
        let name = e
            .attribute("ball")
            .ok_or_else(|| err("missing attribute `ball` (the link of the stylus ball)".into()))?;
        let ball = find_link(name).ok_or_else(|| err(format!("ball link `{name}` does not exist")))?;
        let radius = links[ball]
            .collisions
            .iter()
            .find_map(|c| match c.kind {
                ShapeKind::Sphere { radius } => Some(radius),
                _ => None,
            })
            .ok_or_else(|| {
                err(format!(
                    "ball link `{name}` has no sphere collision shape (the stylus ball)"
                ))
            })?;
        let d = ProbeSpec::tp20(ball, radius);
        // Each value in its physical range (in the attribute's unit), scaled to SI.
        let get =
            |attr: &str, default: f64, scale: f64, range: (f64, f64), unit: &str| -> Result<f64, UrdfError> {
                Ok(self.ranged(e, attr, Some(default / scale), range, unit)? * scale)
            };
        let pos = |attr: &str, default: f64, scale: f64, max: f64, unit: &str| -> Result<f64, UrdfError> {
            let v = get(attr, default, scale, (0.0, max), unit)?;
            if v > 0.0 {
                Ok(v)
            } else {
                Err(err(format!("attribute `{attr}` = 0: expected a value > 0")))
            }
        };
        // Forces and stiffnesses in the physical ranges of a TP20-class probe (as `[probe]`).
        let (force, stiffness) = (TRIGGER_FORCE_RANGE_N, STIFFNESS_RANGE_N_PER_MM);
        let spec = ProbeSpec {
            ball,
            ball_radius: radius,
            trigger_force_lateral: get(
                "trigger_force_lateral_n",
                d.trigger_force_lateral,
                1.0,
                force,
                "N",
            )?,
            trigger_force_axial: get("trigger_force_axial_n", d.trigger_force_axial, 1.0, force, "N")?,
            stiffness_lateral: get(
                "stiffness_lateral_n_per_mm",
                d.stiffness_lateral,
                1e3,
                stiffness,
                "N/mm",
            )?,
            stiffness_axial: get(
                "stiffness_axial_n_per_mm",
                d.stiffness_axial,
                1e3,
                stiffness,
                "N/mm",
            )?,
            lobing: get("lobing_um", d.lobing, 1e-6, (0.0, 1000.0), "µm")?,
            lobing_phase: get("lobing_phase_deg", 0.0, 1.0, (-360.0, 360.0), "degrees")?.to_radians(),
            repeatability: get(
                "repeatability_sigma_um",
                d.repeatability,
                1e-6,
                (0.0, 1000.0),
                "µm",
            )?,
            latency: get("latency_us", d.latency, 1e-6, (0.0, 1e6), "µs")?,
            overtravel: pos("overtravel_mm", d.overtravel, 1e-3, 100.0, "mm")?,
            // A touch-trigger probe's overtravel spring is soft (~0.1-2 N/mm): one stiffer
            // than the machine would stop the approach at the seat (1e6 N/mm: no trigger).
            overtravel_stiffness: get(
                "overtravel_stiffness_n_per_mm",
                d.overtravel_stiffness,
                1e3,
                (0.0, 100.0),
                "N/mm",
            )?,
            line: self.line(e),
        };
        if !spec.is_valid() {
            return Err(err("the lobing is as large as the smallest pre-travel: the probe would trigger on touch in some direction".into()));
        }
        if let Some(m) = spec.scatter_problem() {
            return Err(err(m));
        }
        Ok(spec)
    }
}

/// Clearance or backlash of one joint, µm (10 mm).
const MAX_PLAY_UM: f64 = 10_000.0;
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

/// Extension elements may only sit in `<robot>`, a `<joint>` or a `<pcmm:loop_closure>`
/// (which of them where is checked where each is read).
fn check_extension_places(ctx: &Ctx<'_>, root: roxmltree::Node<'_, '_>) -> Result<(), UrdfError> {
    for e in root
        .descendants()
        .filter(|n| n.is_element() && n.tag_name().namespace() == Some(PCMM_NS))
    {
        let Some(parent) = e.parent_element() else {
            continue;
        };
        let (pname, pns) = (parent.tag_name().name(), parent.tag_name().namespace());
        let allowed = match pns {
            None => parent == root || pname == "joint",
            Some(ns) => ns == PCMM_NS && pname == "loop_closure",
        };
        if !allowed {
            let place = if pns == Some(PCMM_NS) {
                format!("pcmm:{pname}")
            } else {
                standard::describe(parent)
            };
            return Err(ctx.elem_err(
                e,
                Ctx::ext_name(e),
                format!(
                    "unknown extension element in <{place}> (extension elements go in <robot>, a <joint> or a <pcmm:loop_closure>)"
                ),
            ));
        }
    }
    Ok(())
}

fn ext_children<'a, 'i>(node: roxmltree::Node<'a, 'i>) -> impl Iterator<Item = roxmltree::Node<'a, 'i>> {
    node.children()
        .filter(|c| c.is_element() && c.tag_name().namespace() == Some(PCMM_NS))
}

/// The element `node` and what it holds as XML text, keeping only text (escaped) and the
/// elements in the root's namespace and attributes in none whose names are plain XML names;
/// comments, processing instructions and other namespaces (the `pcmm:` extension, read from the
/// tree directly) are left out.
fn plain_xml(node: roxmltree::Node<'_, '_>) -> String {
    fn plain(name: &str) -> bool {
        let mut chars = name.chars();
        chars.next().is_some_and(|c| c.is_ascii_alphabetic() || c == '_')
            && chars.all(|c| c.is_ascii_alphanumeric() || matches!(c, '_' | '-' | '.'))
    }
    fn escape(s: &str, out: &mut String) {
        for c in s.chars() {
            match c {
                '&' => out.push_str("&amp;"),
                '<' => out.push_str("&lt;"),
                '>' => out.push_str("&gt;"),
                '"' => out.push_str("&quot;"),
                '\'' => out.push_str("&apos;"),
                _ => out.push(c),
            }
        }
    }
    fn write(node: roxmltree::Node<'_, '_>, ns: Option<&str>, out: &mut String) {
        if node.is_text() {
            escape(node.text().unwrap_or(""), out);
            return;
        }
        let name = node.tag_name().name();
        if !node.is_element() || node.tag_name().namespace() != ns || !plain(name) {
            return;
        }
        out.push('<');
        out.push_str(name);
        for a in node
            .attributes()
            .filter(|a| a.namespace().is_none() && plain(a.name()))
        {
            out.push(' ');
            out.push_str(a.name());
            out.push_str("=\"");
            escape(a.value(), out);
            out.push('"');
        }
        out.push('>');
        for c in node.children() {
            write(c, ns, out);
        }
        out.push_str("</");
        out.push_str(name);
        out.push('>');
    }
    let mut out = String::new();
    write(node, node.tag_name().namespace(), &mut out);
    out
}

/// Parse and validate URDF text; `file` names it in messages.
pub fn parse_urdf(text: &str, file: &str) -> Result<Mechanism, UrdfError> {
    let parse_err = |message: String| UrdfError::Parse {
        file: file.to_string(),
        message,
    };
    let doc = roxmltree::Document::parse(text).map_err(|e| parse_err(e.to_string()))?;
    let ctx = Ctx { file, doc: &doc };
    let root_el = doc.root_element();
    // Our checks first, with element and line: what urdf-rs then refuses is rare.
    standard::check(&doc, file)?;
    check_extension_places(&ctx, root_el)?;
    // urdf-rs reads the document as roxmltree understood it, re-written with only the elements
    // and attributes outside any namespace: its own XML reader panics on some inputs that
    // roxmltree reads or refuses cleanly (a fuzzed file with a stray prefix in an attribute name
    // made it panic while formatting its error message).
    let robot = urdf_rs::read_from_string(&plain_xml(root_el))
        .map_err(|e| parse_err(format!("{e} (reported by urdf-rs, which gives no line)")))?;
    let mech_err = |message: String| UrdfError::Mechanism {
        file: file.to_string(),
        message,
    };

    // Links.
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

    // Joint elements by name, for the extension children and line numbers.
    let joint_nodes: HashMap<&str, roxmltree::Node<'_, '_>> = root_el
        .children()
        .filter(|c| c.is_element() && c.tag_name().name() == "joint" && c.tag_name().namespace().is_none())
        .filter_map(|c| c.attribute("name").map(|n| (n, c)))
        .collect();

    let mut joints = Vec::new();
    let mut parent_of: Vec<Option<usize>> = vec![None; links.len()];
    for j in &robot.joints {
        let node = joint_nodes.get(j.name.as_str()).copied().unwrap_or(root_el);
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
            return Err(ctx.elem_err(node, jname, format!("link `{}` already has a parent joint (URDF is a tree; use <pcmm:loop_closure> for loops)", j.child.link)));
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
                    format!("joint type {other:?} is not supported (fixed, revolute, continuous, prismatic, floating)"),
                ));
            }
        };
        let axis = Vector3::from(j.axis.xyz.0);
        if !matches!(kind, JointKind::Fixed | JointKind::Floating)
            && (axis.norm() <= 1e-12 || !axis.norm().is_finite())
        {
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
                axis.normalize()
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
            desc.drive = Some(Drive {
                carriage,
                lead: ctx.ranged(e, "lead_mm", Some(5.0), LEAD_MM, "mm")? * 1e-3,
                counts_per_rev,
                zero_offset_error: ctx.ranged(e, "zero_offset_error_um", Some(0.0), ZERO_OFFSET_UM, "µm")?
                    * 1e-6,
                max_speed: ctx.ranged(e, "max_speed_mm_s", Some(100.0), SPEED_MM_S, "mm/s")? * 1e-3,
                max_accel: ctx.ranged(e, "max_accel_mm_s2", Some(1000.0), ACCEL_MM_S2, "mm/s²")? * 1e-3,
                backlash: backlash.map_or(0.0, |(b, _)| b),
                line: ctx.line(e),
            });
        }
        joints.push(desc);
    }
    // Exactly one root, every link reachable from it; root first, joints parents first.
    let (ordered, _) = tree_order(&mut links, &joints, file)?;
    let find_link = |name: &str| links.iter().position(|l| l.name == name);

    // Robot-level extensions: loop closures and the probe.
    let mut closures = Vec::new();
    let mut probe = None;
    for e in ext_children(root_el) {
        match e.tag_name().name() {
            "loop_closure" => {}
            "probe" => {
                if probe.is_some() {
                    return Err(ctx.elem_err(
                        e,
                        "pcmm:probe".into(),
                        "a second probe element (one is allowed)".into(),
                    ));
                }
                probe = Some(ctx.probe(e, &links, &find_link)?);
                continue;
            }
            _ => {
                return Err(ctx.elem_err(
                    e,
                    Ctx::ext_name(e),
                    "unknown extension element in <robot> (expected pcmm:loop_closure or pcmm:probe)".into(),
                ));
            }
        }
        ctx.only_attrs(e, &["name", "type", "parent", "child", "parent_xyz", "child_xyz"])?;
        let name = e.attribute("name").unwrap_or("").to_string();
        if name.is_empty() {
            return Err(ctx.elem_err(e, "pcmm:loop_closure".into(), "missing attribute `name`".into()));
        }
        let ty = e.attribute("type").unwrap_or("spherical");
        if ty != "spherical" {
            return Err(ctx.elem_err(
                e,
                "pcmm:loop_closure".into(),
                format!("type `{ty}` is not supported (expected spherical)"),
            ));
        }
        let link_attr = |attr: &str| -> Result<usize, UrdfError> {
            let n = e.attribute(attr).ok_or_else(|| {
                ctx.elem_err(
                    e,
                    "pcmm:loop_closure".into(),
                    format!("missing attribute `{attr}`"),
                )
            })?;
            find_link(n).ok_or_else(|| {
                ctx.elem_err(
                    e,
                    "pcmm:loop_closure".into(),
                    format!("{attr} link `{n}` does not exist"),
                )
            })
        };
        let mut clearance = None;
        for c in ext_children(e) {
            if c.tag_name().name() != "clearance" {
                return Err(ctx.elem_err(
                    c,
                    Ctx::ext_name(c),
                    "unknown extension element in pcmm:loop_closure (expected pcmm:clearance)".into(),
                ));
            }
            clearance = Some(ctx.clearance(c)?);
        }
        closures.push(ClosureDesc {
            name,
            parent: link_attr("parent")?,
            child: link_attr("child")?,
            parent_anchor: ctx.vec3(e, "parent_xyz")?,
            child_anchor: ctx.vec3(e, "child_xyz")?,
            clearance,
            line: ctx.line(e),
        });
    }
    let m = Mechanism {
        name: robot.name.clone(),
        links,
        joints: ordered,
        closures,
        probe,
        source: file.to_string(),
    };
    m.check_closures()?;
    Ok(m)
}
