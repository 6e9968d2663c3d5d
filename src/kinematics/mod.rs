//! Virtual link model of the 3-DOF linear-delta PCMM (paper §2.3, eq. 1-4).
//!
//! Each parallelogram of rods is replaced by one virtual rod of length `l_i` from the virtual
//! carriage `Q_i = q_i·u_i` (in the base plane `z = 0`) to the upper vertex
//! `P = (x, y, z + l_p)`, where `(x, y, z)` is the centre of the probe ball and `l_p` the probe
//! length. All quantities are SI: metres.
//!
//! The carriage coordinate that enters the model is the *virtual* one, `q_i = q^m_i + Δq_i`,
//! where `q^m_i` is what the encoders report with the nominal zero offset and `Δq_i` the error
//! of that offset (the paper's Δq). [`Params`] holds `l`, `Δq` and `l_p`.
//!
//! The paper's eq. (4) is printed with sign errors in the rod-length terms; [`forward`] uses
//! the corrected closed form (docs/geometry.md), verified by the round trip `forward(inverse(p)) = p`.

mod error;
mod jacobian;
mod model;
mod params;
mod singularity;

pub use error::KinematicsError;
pub use jacobian::{
    ParamJacobian, TipGradient, joint_jacobian, param_jacobian, tip_gradient_row, tip_gradient_row_at,
};
pub use model::{forward, forward_many, forward_virtual, inverse, inverse_virtual};
pub use params::{AXES, Params, Stroke};
pub use singularity::{SingularityLimits, SingularityMeasures, singularity_measures};
