//! The orientation error shared by the Cartesian tasks: the rotation vector (log map).

use nalgebra::{UnitQuaternion, Vector3};

/// `log(R_d Rᵀ)`: the rotation vector (axis · angle, angle in `[0, π]`) that turns the actual
/// orientation `actual` into the desired one `desired`, in the axes both are expressed in.
///
/// Computed from the quaternion `δ = Q_d ⊗ Q⁻¹` (taken with `η ≥ 0`, the short way round) as
/// `e = 2 atan2(‖ε‖, η) ε / ‖ε‖`. To first order it is `2 (η ε_d − η_d ε − ε_d × ε)`, twice
/// Siciliano's quaternion error (OpenSoT's), so the same gain gives the same behaviour near the
/// reference; unlike it, `e` grows linearly with the angle and `ė = −ω` exactly at `e = 0`,
/// which is what makes `A = J_ang` the exact derivative of the error there.
pub fn orientation_error(
    desired: &UnitQuaternion<f64>,
    actual: &UnitQuaternion<f64>,
) -> Vector3<f64> {
    let delta = desired * actual.inverse();
    let (mut w, mut v) = (delta.w, delta.imag());
    if w < 0.0 {
        w = -w;
        v = -v;
    }
    let s = v.norm();
    // 2 atan2(s, w) / s → 2 / w as s → 0: no division by a vanishing norm.
    let scale = if s > 1e-9 {
        2.0 * s.atan2(w) / s
    } else {
        2.0 / w
    };
    v * scale
}
