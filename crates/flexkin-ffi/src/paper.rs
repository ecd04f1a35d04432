//! The paper's sensor (a constant tip gain per link, eq. 3–4) and its flexible direct
//! kinematics (eq. 42 with the TCP velocity) behind an opaque handle.

use flexkin::delta::DeltaGeometry;
use flexkin::estimator::TipSensor;

use crate::params::{FlexkinDeltaParams, geometry};
use crate::status::{
    FLEXKIN_STATUS_INVALID_ARGUMENT, FLEXKIN_STATUS_NON_FINITE, FLEXKIN_STATUS_NULL_POINTER,
    FLEXKIN_STATUS_OK, FlexkinStatus, delta_code, fail, guard,
};

/// An opaque paper sensor: the robot's kinematics and the tip gain of the link model.
pub struct FlexkinPaperSensor {
    geometry: DeltaGeometry,
    tip: TipSensor,
}

/// What one cycle of the paper's sensor estimates.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct FlexkinPaperOutput {
    /// Tip deflection `δ_i = g θ_i` per link, m (root-tangent frame, +z).
    pub deflection: [f64; 3],
    /// `δ̇_i = g θ̇_i`, m/s.
    pub deflection_rate: [f64; 3],
    /// TCP from eq. 42, m, world frame.
    pub tcp: [f64; 3],
    /// TCP velocity, m/s, world frame.
    pub tcp_rate: [f64; 3],
}

/// Creates the paper's sensor for `params` with the tip gain `tip_gain` (m/rad, the
/// model's `X̃[tip deflection] / X̃[tip slope]`, e.g. from `flexkin modal`) and stores its handle
/// in `*out` (null on failure).
///
/// # Safety
/// `params` null or valid; `out` null or writable for one pointer.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn flexkin_paper_sensor_new(
    params: *const FlexkinDeltaParams,
    tip_gain: f64,
    out: *mut *mut FlexkinPaperSensor,
) -> FlexkinStatus {
    guard("flexkin_paper_sensor_new", || {
        if out.is_null() {
            return fail(FLEXKIN_STATUS_NULL_POINTER, "out", &"is null");
        }
        // SAFETY: checked non-null.
        unsafe { *out = core::ptr::null_mut() };
        // SAFETY: null or valid by the contract.
        let Some(p) = (unsafe { params.as_ref() }) else {
            return fail(FLEXKIN_STATUS_NULL_POINTER, "params", &"is null");
        };
        let geometry = match geometry(p) {
            Ok(g) => g,
            Err(code) => return code,
        };
        let tip = match TipSensor::new(tip_gain) {
            Ok(t) => t,
            Err(e) => return fail(FLEXKIN_STATUS_INVALID_ARGUMENT, "tip_gain", &e),
        };
        // SAFETY: checked non-null.
        unsafe { *out = Box::into_raw(Box::new(FlexkinPaperSensor { geometry, tip })) };
        FLEXKIN_STATUS_OK
    })
}

/// One cycle: motor angles `q[3]` and rates `q_rate[3]` (rad, rad/s), tip slopes `slope[3]`
/// and their rates `slope_rate[3]` (rad, rad/s) in, deflections and the TCP out into `*out`.
/// Allocation-free.
///
/// # Safety
/// `sensor` a live handle or null; every array null or 3 readable doubles; `out` null or valid.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn flexkin_paper_sensor_cycle(
    sensor: *const FlexkinPaperSensor,
    q: *const [f64; 3],
    q_rate: *const [f64; 3],
    slope: *const [f64; 3],
    slope_rate: *const [f64; 3],
    out: *mut FlexkinPaperOutput,
) -> FlexkinStatus {
    guard("flexkin_paper_sensor_cycle", || {
        // SAFETY: null or valid by the contract.
        let args = unsafe {
            (
                sensor.as_ref(),
                q.as_ref(),
                q_rate.as_ref(),
                slope.as_ref(),
                slope_rate.as_ref(),
                out.as_mut(),
            )
        };
        let (Some(s), Some(q), Some(qd), Some(th), Some(thd), Some(o)) = args else {
            return fail(
                FLEXKIN_STATUS_NULL_POINTER,
                "sensor, q, q_rate, slope, slope_rate or out",
                &"is null",
            );
        };
        if th.iter().chain(thd).any(|x| !x.is_finite()) {
            return fail(
                FLEXKIN_STATUS_NON_FINITE,
                "slope or slope_rate",
                &"is not finite",
            );
        }
        let g = s.tip.gain();
        let (d, dd) = (th.map(|t| g * t), thd.map(|t| g * t));
        match s.geometry.forward_flex_velocity(*q, d, *qd, dd) {
            Ok((pose, v)) => {
                *o = FlexkinPaperOutput {
                    deflection: d,
                    deflection_rate: dd,
                    tcp: [pose.p[0], pose.p[1], pose.p[2]],
                    tcp_rate: [v[0], v[1], v[2]],
                };
                FLEXKIN_STATUS_OK
            }
            Err(e) => fail(delta_code(&e), "flexkin_paper_sensor_cycle", &e),
        }
    })
}

/// Frees a handle from `flexkin_paper_sensor_new` (null is ignored).
///
/// # Safety
/// `sensor` null or a live handle, not used afterwards.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn flexkin_paper_sensor_free(sensor: *mut FlexkinPaperSensor) {
    if !sensor.is_null() {
        // SAFETY: a live handle from Box::into_raw, freed once by the contract.
        drop(unsafe { Box::from_raw(sensor) });
    }
}
