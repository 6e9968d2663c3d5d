//! Drawing helpers: conversions to rerun types, colours, the stands' shapes, the magnification
//! of error vectors.

use nalgebra::{Isometry3, UnitQuaternion, Vector3};

/// Error vectors in the verification view are drawn magnified by a power of ten chosen so that
/// the largest is at most this long (m); the factor is in the entity name (`errors_x1000`).
pub const ERROR_ARROW_MAX: f64 = 0.02;

/// The magnification for errors up to `max_error` (m): a power of ten, at least 1.
#[must_use]
pub fn magnification(max_error: f64) -> f64 {
    if max_error <= 0.0 || !max_error.is_finite() {
        return 1000.0;
    }
    10f64.powf((ERROR_ARROW_MAX / max_error).log10().floor()).max(1.0)
}

pub(super) fn v3(v: &Vector3<f64>) -> [f32; 3] {
    [v.x as f32, v.y as f32, v.z as f32]
}

pub(super) fn transform(p: &Isometry3<f64>) -> rerun::Transform3D {
    let q = p.rotation.quaternion();
    rerun::Transform3D::from_translation_rotation(
        v3(&p.translation.vector),
        rerun::Quaternion::from_xyzw([q.i as f32, q.j as f32, q.k as f32, q.w as f32]),
    )
}

pub(super) fn quat(r: &UnitQuaternion<f64>) -> rerun::Quaternion {
    let q = r.quaternion();
    rerun::Quaternion::from_xyzw([q.i as f32, q.j as f32, q.k as f32, q.w as f32])
}

/// A stand's stem and base as rerun draws them: the stem from half the sphere's radius inside
/// it to the base, along the stem direction; the base beyond it (as the twin's obstacles).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StandShapes {
    /// Centre of the stem (m).
    pub stem_center: Vector3<f64>,
    /// Length of the drawn stem (m).
    pub stem_length: f64,
    /// Its radius (m).
    pub stem_radius: f64,
    /// From rerun's cylinder axis (z) to the stem direction.
    pub stem_rotation: UnitQuaternion<f64>,
    /// Centre of the base box (m).
    pub base_center: Vector3<f64>,
    /// Its half sizes (m).
    pub base_half: Vector3<f64>,
    /// From the box's z to the direction away from the sphere.
    pub base_rotation: UnitQuaternion<f64>,
}

pub(super) fn rotation_z_to(axis: &Vector3<f64>) -> UnitQuaternion<f64> {
    UnitQuaternion::rotation_between(&Vector3::z(), axis)
        .unwrap_or_else(|| UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI))
}

/// The drawn shapes of `stand`.
#[must_use]
pub fn stand_shapes(stand: &crate::probe::ArtifactStand) -> StandShapes {
    let d = stand.stem_direction.normalize();
    let start = stand.center + d * (0.5 * stand.radius);
    let end = stand.center + d * (stand.radius + stand.stem_length);
    let [bx, by, bz] = stand.base_size;
    StandShapes {
        stem_center: (start + end) / 2.0,
        stem_length: (end - start).norm(),
        stem_radius: stand.stem_diameter / 2.0,
        stem_rotation: rotation_z_to(&d),
        base_center: end + d * (bz / 2.0),
        base_half: Vector3::new(bx / 2.0, by / 2.0, bz / 2.0),
        base_rotation: rotation_z_to(&(-d)),
    }
}

pub(super) fn color(rgba: Option<[f64; 4]>) -> rerun::Color {
    let c = rgba.unwrap_or([0.6, 0.6, 0.6, 1.0]);
    rerun::Color::from_unmultiplied_rgba(
        (c[0] * 255.0) as u8,
        (c[1] * 255.0) as u8,
        (c[2] * 255.0) as u8,
        (c[3] * 255.0) as u8,
    )
}

/// Map 0…1 to a blue → green → red ramp.
pub(super) fn ramp(t: f64) -> rerun::Color {
    let t = t.clamp(0.0, 1.0);
    let (r, g, b) = if t < 0.5 {
        (0.0, 2.0 * t, 1.0 - 2.0 * t)
    } else {
        (2.0 * t - 1.0, 2.0 - 2.0 * t, 0.0)
    };
    rerun::Color::from_rgb((r * 255.0) as u8, (g * 255.0) as u8, (b * 255.0) as u8)
}

pub(super) fn slug(s: &str) -> String {
    s.chars()
        .map(|c| if c.is_ascii_alphanumeric() { c } else { '_' })
        .collect()
}
