//! Check (a): with every imperfection at zero the tip agrees with FK of the encoder readings.

#[allow(clippy::wildcard_imports)]
use super::*;

/// Result of check (a).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ZeroCheck {
    /// |tip from the world − FK(q from the encoders)| at each pose (m).
    pub errors: Vec<f64>,
    /// Largest (m); `None` over no pose.
    pub max_error: Option<f64>,
    /// Median (m); `None` over no pose.
    pub median_error: Option<f64>,
    /// The bound (m).
    pub bound: f64,
    /// Simulated steps.
    pub steps: u64,
    /// Every pose within the bound (and at least one pose).
    pub passed: bool,
}

/// Check (a): all imperfections zero; at each pose, after settling, compare the world's tip
/// with the analytic FK of the encoder readings.
pub fn zero_check(
    mech: &Mechanism,
    cfg: TwinConfig,
    poses: &[Vector3<f64>],
    observer: &mut dyn TwinObserver,
) -> Result<ZeroCheck, TwinError> {
    let mut twin = Twin::new(mech.without_imperfections(), cfg)?;
    let params = twin.virtual_link().params;
    let mut errors = Vec::with_capacity(poses.len());
    for p in poses {
        let r = twin.move_to(p, observer)?;
        errors.push(fk_error(&params, &r)?.norm());
    }
    let max_error = errors.iter().copied().reduce(f64::max);
    Ok(ZeroCheck {
        median_error: median(&errors),
        passed: max_error.is_some_and(|m| m <= ZERO_BOUND),
        max_error,
        errors,
        bound: ZERO_BOUND,
        steps: twin.steps(),
    })
}
