//! Rotation-vector kinematics: the rates of the platform's rotation vector `ρ` from the
//! gyroscope's body rate, and back.

use nalgebra::Vector3;

use super::error::{ImuError, finite};
use crate::math::{left_jacobian, sin_cos, sqrt};

/// `c(θ) = 1/θ² − (1 + cos θ)/(2θ sin θ)` of `J_r⁻¹` and its derivative `c′(θ)/θ` (series
/// below `θ² = 1e-6`, where the closed form cancels).
fn c_and_slope(t2: f64) -> (f64, f64) {
    if t2 < 1e-6 {
        // c = 1/12 + θ²/720 + θ⁴/30240, c′/θ = 1/360 + θ²/7560.
        (
            1.0 / 12.0 + t2 / 720.0 + t2 * t2 / 30240.0,
            1.0 / 360.0 + t2 / 7560.0,
        )
    } else {
        let t = sqrt(t2);
        let (s, co) = sin_cos(t);
        let (u, v) = (1.0 + co, 2.0 * t * s);
        let (du, dv) = (-s, 2.0 * s + 2.0 * t * co);
        let c = 1.0 / t2 - u / v;
        let dc = -2.0 / (t2 * t) - (du * v - u * dv) / (v * v);
        (c, dc / t)
    }
}

/// The rotation vector's rate and acceleration `(ρ̇, ρ̈)` (rad/s, rad/s², world frame) of a
/// platform at `ρ` (rad) turning at the body rate `ω_b` (rad/s, platform frame, what a
/// gyroscope fixed to it reads) with body angular acceleration `ω̇_b` (rad/s²):
/// `ρ̇ = J_r(ρ)⁻¹ ω_b` with `J_r⁻¹ = I + ½[ρ]× + c(θ)[ρ]×²`, `θ = |ρ|`, and `ρ̈` its exact time
/// derivative. These are the rate and acceleration readings of
/// [`crate::closed_loop::JointReadings::platform_rotation`]. Errors: a non-finite argument, or
/// `|ρ| ≥ 3` rad (near π the rotation vector is not smooth).
pub fn rotation_vector_rates(
    rho: [f64; 3],
    omega_body: [f64; 3],
    omega_body_rate: [f64; 3],
) -> Result<([f64; 3], [f64; 3]), ImuError> {
    finite(&rho, "rho")?;
    finite(&omega_body, "omega_body")?;
    finite(&omega_body_rate, "omega_body_rate")?;
    let r = Vector3::from(rho);
    let t2 = r.norm_squared();
    // Finite by the checks above, so the comparison is the whole test.
    if t2 >= 9.0 {
        return Err(ImuError::InvalidParameter {
            parameter: "rho (|rho| < 3 rad)",
            value: sqrt(t2),
        });
    }
    let (w, wd) = (Vector3::from(omega_body), Vector3::from(omega_body_rate));
    let (c, slope) = c_and_slope(t2);
    let jinv = |v: &Vector3<f64>| v + r.cross(v) * 0.5 + r.cross(&r.cross(v)) * c;
    let rd = jinv(&w);
    // d/dt (J_r⁻¹ ω) = J_r⁻¹ ω̇ + ½ ρ̇ × ω + ċ ρ × (ρ × ω) + c (ρ̇ × (ρ × ω) + ρ × (ρ̇ × ω)),
    // ċ = c′(θ) θ̇ = (c′/θ) (ρ · ρ̇).
    let cdot = slope * r.dot(&rd);
    let rdd = jinv(&wd)
        + rd.cross(&w) * 0.5
        + r.cross(&r.cross(&w)) * cdot
        + (rd.cross(&r.cross(&w)) + r.cross(&rd.cross(&w))) * c;
    Ok((rd.into(), rdd.into()))
}

/// The body rate `ω_b = J_r(ρ) ρ̇` (rad/s, platform frame) of the rotation vector `ρ` (rad,
/// world frame) changing at `ρ̇` (rad/s): the inverse of [`rotation_vector_rates`]'s rate,
/// `J_r = I − (1 − cos θ)/θ² [ρ]× + (θ − sin θ)/θ³ [ρ]×²`.
pub fn body_rate(rho: [f64; 3], rho_rate: [f64; 3]) -> [f64; 3] {
    // J_r(ρ) = J_l(−ρ).
    (left_jacobian(&-Vector3::from(rho)) * Vector3::from(rho_rate)).into()
}

#[cfg(test)]
mod tests {
    //! Against independent truth: `ω_b = vee(Rᵀ Ṙ)` from central differences of Rodrigues'
    //! matrices along a rotation-vector path, and the acceleration as the difference of rates.
    use super::*;
    use crate::math::rotation;

    fn path(t: f64) -> [f64; 3] {
        // Up to 0.9 rad, through the series branch near t = 0.
        [
            0.3 * t + 0.2 * t * t,
            -0.5 * t * t,
            0.4 * t - 0.1 * t * t * t,
        ]
    }

    #[test]
    fn rates_from_body_rates_match_differences_of_rotations() {
        let h = 1e-5;
        for &t in &[1e-4, 0.01, 0.3, 1.0, 1.3] {
            let d = |f: &dyn Fn(f64) -> [f64; 3], t: f64| {
                let (a, b) = (f(t + h), f(t - h));
                [0, 1, 2].map(|i| (a[i] - b[i]) / (2.0 * h))
            };
            let omega = |t: f64| {
                let r = rotation(&Vector3::from(path(t)));
                let rp = rotation(&Vector3::from(path(t + h)));
                let rm = rotation(&Vector3::from(path(t - h)));
                let m = r.transpose() * (rp - rm) / (2.0 * h);
                [
                    0.5 * (m[(2, 1)] - m[(1, 2)]),
                    0.5 * (m[(0, 2)] - m[(2, 0)]),
                    0.5 * (m[(1, 0)] - m[(0, 1)]),
                ]
            };
            let w = omega(t);
            let wd = d(&omega, t);
            let (rd, rdd) = rotation_vector_rates(path(t), w, wd).unwrap();
            let rd_true = d(&path, t);
            let rdd_true = d(&|s| d(&path, s), t);
            for i in 0..3 {
                assert!(
                    (rd[i] - rd_true[i]).abs() < 1e-7,
                    "t {t}: {rd:?} {rd_true:?}"
                );
                assert!(
                    (rdd[i] - rdd_true[i]).abs() < 1e-4,
                    "t {t}: {rdd:?} {rdd_true:?}"
                );
            }
            let back = body_rate(path(t), rd_true);
            for i in 0..3 {
                assert!((back[i] - w[i]).abs() < 1e-7, "t {t}: {back:?} {w:?}");
            }
        }
        assert!(matches!(
            rotation_vector_rates([f64::NAN, 0.0, 0.0], [0.0; 3], [0.0; 3]),
            Err(ImuError::NonFinite { argument: "rho" })
        ));
        assert!(matches!(
            rotation_vector_rates([3.1, 0.0, 0.0], [0.0; 3], [0.0; 3]),
            Err(ImuError::InvalidParameter { .. })
        ));
    }
}
