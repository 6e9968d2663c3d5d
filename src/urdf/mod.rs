//! The URDF loader: URDF (urdf-rs 0.10) plus the `pcmm` extension elements, validated into
//! an owned [`Mechanism`](crate::mechanism::Mechanism) ("describe, then insert"), the machine
//! description of [`crate::mechanism`].
//!
//! Only this module reads XML. Extension elements (namespace [`PCMM_NS`]) carry what URDF
//! cannot say, so that standard tools (`check_urdf`) still read the file:
//! - `<pcmm:loop_closure name type="spherical" parent child parent_xyz child_xyz>` in `<robot>`:
//!   a joint the tree cannot hold (the far rod ends); may contain `<pcmm:clearance>`;
//! - `<pcmm:clearance radial_um axial_um/>` in a `<joint>` or a closure: bearing free play;
//! - `<pcmm:drive carriage lead_mm encoder_lines quadrature zero_offset_error_um max_speed_mm_s
//!   max_accel_mm_s2/>` in a prismatic `<joint>`: that joint's child is a ball-screw nut moved
//!   by a servo, coupled to `carriage`;
//! - `<pcmm:backlash width_um/>` beside a drive: the nut–carriage dead band.
//!
//! Standard `<dynamics friction>` on a prismatic joint is its guide friction (N).

mod error;
mod extensions;
mod joints;
mod links;
mod parse;
mod probe;
mod source;
mod standard;
mod xml;

pub use error::UrdfError;
pub use parse::{load_urdf, parse_urdf};
pub use source::{BUILT_IN_NAME, BUILT_IN_URDF, UrdfSource};
pub use xml::PCMM_NS;
