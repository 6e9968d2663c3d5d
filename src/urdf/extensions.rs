//! The extension elements of `<robot>`, in document order: `<pcmm:loop_closure>` (each into
//! a [`ClosureDesc`], with its `<pcmm:clearance>`) and at most one `<pcmm:probe>`.

use super::UrdfError;
use super::xml::{Ctx, ext_children};
use crate::mechanism::{ClosureDesc, LinkDesc, ProbeSpec};

/// The loop closures and the probe of the `<robot>` element `root_el`, on `links` (in tree
/// order: the closures name links by name).
pub(super) fn robot_extensions(
    ctx: &Ctx<'_>,
    root_el: roxmltree::Node<'_, '_>,
    links: &[LinkDesc],
) -> Result<(Vec<ClosureDesc>, Option<ProbeSpec>), UrdfError> {
    let find_link = |name: &str| links.iter().position(|l| l.name == name);
    let mut closures = Vec::new();
    let mut probe = None;
    for e in ext_children(root_el) {
        match e.tag_name().name() {
            "loop_closure" => closures.push(closure(ctx, e, &find_link)?),
            "probe" => {
                if probe.is_some() {
                    return Err(ctx.elem_err(
                        e,
                        "pcmm:probe".into(),
                        "a second probe element (one is allowed)".into(),
                    ));
                }
                probe = Some(ctx.probe(e, links, &find_link)?);
            }
            _ => {
                return Err(ctx.elem_err(
                    e,
                    Ctx::ext_name(e),
                    "unknown extension element in <robot> (expected pcmm:loop_closure or pcmm:probe)".into(),
                ));
            }
        }
    }
    Ok((closures, probe))
}

/// `<pcmm:loop_closure name type="spherical" parent child parent_xyz child_xyz>` with an
/// optional `<pcmm:clearance>` inside.
fn closure(
    ctx: &Ctx<'_>,
    e: roxmltree::Node<'_, '_>,
    find_link: &dyn Fn(&str) -> Option<usize>,
) -> Result<ClosureDesc, UrdfError> {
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
    Ok(ClosureDesc {
        name,
        parent: link_attr("parent")?,
        child: link_attr("child")?,
        parent_anchor: ctx.vec3(e, "parent_xyz")?,
        child_anchor: ctx.vec3(e, "child_xyz")?,
        clearance,
        line: ctx.line(e),
    })
}
