//! URDF text → [`Mechanism`]: urdf-rs for the standard part, roxmltree for the extensions.

use std::path::Path;

use super::xml::{Ctx, check_extension_places, plain_xml};
use super::{UrdfError, extensions, joints, links, standard};
use crate::mechanism::{Mechanism, tree_order};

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

/// Parse and validate URDF text; `file` names it in messages.
///
/// The standard elements are checked on the XML tree first (with element and line), then read
/// by urdf-rs; links, joints (with their extension children), the tree order, and the
/// extensions of `<robot>` (loop closures, the probe) follow, each refused at its element;
/// last, the closures must coincide at the home pose.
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
    let (mut links, index) = links::links(&robot, file)?;
    let joints = joints::joints(&ctx, root_el, &robot, &index, links.len())?;
    // Exactly one root, every link reachable from it; root first, joints parents first.
    let (joints, _) = tree_order(&mut links, &joints, file)?;
    let (closures, probe) = extensions::robot_extensions(&ctx, root_el, &links)?;
    let m = Mechanism {
        name: robot.name.clone(),
        links,
        joints,
        closures,
        probe,
        source: file.to_string(),
    };
    m.check_closures()?;
    Ok(m)
}
