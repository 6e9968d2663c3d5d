//! A direction read from a file as a unit vector, whatever the scale of its components.
//!
//! `v / |v|` fails at both ends of the f64 range: the squares of components near 1e155
//! overflow to infinity (the quotient is then a zero vector), those near 1e-160 underflow to
//! zero. Dividing by the largest magnitude first brings every component into [-1, 1], so the
//! length lies in [1, √3] and the quotient is exact to rounding.

use nalgebra::Vector3;

/// The unit vector along `v`, or `None` when `v` is the zero vector or not finite.
#[must_use]
pub fn unit_direction(v: [f64; 3]) -> Option<Vector3<f64>> {
    if !v.iter().all(|x| x.is_finite()) {
        return None;
    }
    let m = v.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    if m == 0.0 {
        return None;
    }
    let s = Vector3::from(v.map(|x| x / m));
    Some(s / s.norm())
}

#[cfg(test)]
mod tests {
    use super::unit_direction;

    #[test]
    fn every_scale_gives_the_same_unit_vector() {
        for scale in [1e-300, 1e-200, 1e-12, 1.0, 1e12, 1e155, 1e300, f64::MAX / 2.0] {
            let d = unit_direction([0.6 * scale, 0.0, -0.8 * scale]).unwrap_or_else(|| panic!("{scale}"));
            assert!(
                (d.x - 0.6).abs() < 1e-15 && d.y == 0.0 && (d.z + 0.8).abs() < 1e-15,
                "{scale}: {d:?}"
            );
        }
        assert!(
            unit_direction([f64::MAX, f64::MAX, f64::MAX]).is_some_and(|d| (d.norm() - 1.0).abs() < 1e-15)
        );
    }

    #[test]
    fn zero_and_non_finite_have_no_direction() {
        assert!(unit_direction([0.0, -0.0, 0.0]).is_none());
        assert!(unit_direction([f64::INFINITY, 0.0, 0.0]).is_none());
        assert!(unit_direction([f64::NAN, 1.0, 0.0]).is_none());
    }
}
