//! The platform IMU's rate conversion for the D and E arrangements' readings.

use flexkin::imu::{ImuError, rotation_vector_rates};

use crate::status::{
    FLEXKIN_STATUS_INVALID_ARGUMENT, FLEXKIN_STATUS_NON_FINITE, FLEXKIN_STATUS_NULL_POINTER,
    FLEXKIN_STATUS_OK, FLEXKIN_STATUS_OTHER, FlexkinStatus, fail, guard,
};

/// The rotation vector's rate and acceleration `ρ̇`, `ρ̈` (rad/s, rad/s², world frame) of a
/// platform at `rho` (rad, the IMU attitude as a rotation vector) turning at the body rate
/// `omega_body` (rad/s, platform frame: what a gyroscope fixed to it reads) with body angular
/// acceleration `omega_body_rate` (rad/s²): `ρ̇ = J_r(ρ)⁻¹ ω_b` and its exact time derivative
/// (`flexkin::imu::rotation_vector_rates`). They are the `platform_rotation` fields of the rate
/// and acceleration readings of the D and E arrangements. Writes `rho_dot[3]`, `rho_ddot[3]`.
/// Errors: a null pointer, a non-finite argument, `|ρ| ≥ 3` rad (near π the rotation vector is
/// not smooth). Allocation-free.
///
/// # Safety
/// Each pointer null or valid for 3 doubles (read for the inputs, written for the outputs).
#[unsafe(no_mangle)]
pub unsafe extern "C" fn flexkin_rotation_vector_rates(
    rho: *const [f64; 3],
    omega_body: *const [f64; 3],
    omega_body_rate: *const [f64; 3],
    rho_dot: *mut [f64; 3],
    rho_ddot: *mut [f64; 3],
) -> FlexkinStatus {
    guard("flexkin_rotation_vector_rates", || {
        // SAFETY: each pointer null or valid by the contract.
        let args = unsafe {
            (
                rho.as_ref(),
                omega_body.as_ref(),
                omega_body_rate.as_ref(),
                rho_dot.as_mut(),
                rho_ddot.as_mut(),
            )
        };
        let (Some(r), Some(w), Some(wd), Some(rd), Some(rdd)) = args else {
            let which = [
                ("rho", rho.is_null()),
                ("omega_body", omega_body.is_null()),
                ("omega_body_rate", omega_body_rate.is_null()),
                ("rho_dot", rho_dot.is_null()),
            ]
            .into_iter()
            .find(|(_, null)| *null)
            .map_or("rho_ddot", |(name, _)| name);
            return fail(FLEXKIN_STATUS_NULL_POINTER, which, &"is null");
        };
        match rotation_vector_rates(*r, *w, *wd) {
            Ok((a, b)) => {
                (*rd, *rdd) = (a, b);
                FLEXKIN_STATUS_OK
            }
            Err(e) => {
                let code = match e {
                    ImuError::NonFinite { .. } => FLEXKIN_STATUS_NON_FINITE,
                    ImuError::InvalidParameter { .. } => FLEXKIN_STATUS_INVALID_ARGUMENT,
                    _ => FLEXKIN_STATUS_OTHER,
                };
                fail(code, "flexkin_rotation_vector_rates", &e)
            }
        }
    })
}
