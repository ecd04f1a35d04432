//! The closed-loop sensor (`flexkin::closed_loop::LoopSensor`) behind an opaque handle: create
//! once, optionally put the observer in the loop (`flexkin::closed_loop::LoopObserver`), one
//! allocation-free cycle per sample, free.

use flexkin::closed_loop::{
    LinkShape, LoopEstimate, LoopObserver, LoopSensor, SampleStatus, amplitude_variances,
};
use flexkin::encoder::ModeObserver;

use crate::params::{FlexkinDeltaParams, FlexkinReadings, arrangement, geometry};
use crate::status::{
    FLEXKIN_STATUS_INVALID_ARGUMENT, FLEXKIN_STATUS_NULL_POINTER, FLEXKIN_STATUS_OK, FlexkinStatus,
    fail, guard, loop_code,
};

/// An opaque closed-loop sensor (one or two pinned-pinned modes per link).
pub struct FlexkinLoopSensor {
    inner: Inner,
}

// The handle is boxed once at creation; the variants' sizes do not matter.
#[allow(clippy::large_enum_variant)]
enum Inner {
    One(LoopSensor<1>),
    Two(LoopSensor<2>),
    ObservedOne(LoopObserver<1>),
    ObservedTwo(LoopObserver<2>),
}

/// What one cycle estimates (frames and signs of `flexkin::closed_loop::LoopEstimate`).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct FlexkinLoopOutput {
    /// Tip deflection `δ_i` per link, m (root-tangent frame, +z).
    pub deflection: [f64; 3],
    /// `δ̇_i`, m/s.
    pub deflection_rate: [f64; 3],
    /// `δ̈_i`, m/s².
    pub deflection_acc: [f64; 3],
    /// Tip slope `θ_i` relative to the root tangent, rad.
    pub tip_slope: [f64; 3],
    /// TCP (platform centre), m, world frame.
    pub tcp: [f64; 3],
    /// TCP velocity, m/s, world frame.
    pub tcp_rate: [f64; 3],
    /// TCP acceleration, m/s², world frame.
    pub tcp_acc: [f64; 3],
    /// Platform rotation vector, rad, world frame.
    pub platform_rotation: [f64; 3],
    /// Newton iterations of this cycle (of the held estimate's cycle for a held sample).
    pub iterations: u32,
    /// Max-norm of the loop-closure residual at the solution, position rows divided by the
    /// link length `l_T`, orientation rows in rad (the held estimate's for a held sample).
    pub residual: f64,
    /// Condition estimate of the loop Jacobian (large: poorly observed; the held estimate's for
    /// a held sample).
    pub condition: f64,
    /// `FLEXKIN_SAMPLE_*`: ok, unchecked, ill-conditioned, or held (the last good estimate).
    pub sample_status: i32,
    /// For a held sample, the `FLEXKIN_STATUS_*` code of the cycle's failure; else 0.
    pub held_error: i32,
}

fn fill<const K: usize>(e: &LoopEstimate<K>, status: &SampleStatus, out: &mut FlexkinLoopOutput) {
    let v = |x: &nalgebra::Vector3<f64>| [x[0], x[1], x[2]];
    *out = FlexkinLoopOutput {
        deflection: e.deflection,
        deflection_rate: e.deflection_rate,
        deflection_acc: e.deflection_acc,
        tip_slope: e.tip_slope,
        tcp: v(&e.tcp),
        tcp_rate: v(&e.tcp_rate),
        tcp_acc: v(&e.tcp_acc),
        platform_rotation: v(&e.platform_rotation),
        iterations: e.iterations as u32,
        residual: e.residual,
        condition: e.quality.condition,
        sample_status: i32::from(status.code()),
        held_error: match status {
            SampleStatus::Held(err) => loop_code(err),
            _ => 0,
        },
    };
}

/// Creates a closed-loop sensor for the robot `params` with `arrangement`
/// (`FLEXKIN_ARRANGEMENT_*`) and `modes` (1 or 2) pinned-pinned modes per link, and stores its
/// handle in `*out` (free it with `flexkin_loop_sensor_free`). On failure `*out` is set to null
/// and the code says why (`flexkin_last_error_message` has the details).
///
/// # Safety
/// `params` must be null or point to a valid `FlexkinDeltaParams`; `out` must be null or point
/// to writable storage for one pointer.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn flexkin_loop_sensor_new(
    params: *const FlexkinDeltaParams,
    arrangement_code: u32,
    modes: u32,
    out: *mut *mut FlexkinLoopSensor,
) -> FlexkinStatus {
    guard("flexkin_loop_sensor_new", || {
        if out.is_null() {
            return fail(FLEXKIN_STATUS_NULL_POINTER, "out", &"is null");
        }
        // SAFETY: checked non-null; the caller provides storage for one pointer.
        unsafe { *out = core::ptr::null_mut() };
        // SAFETY: null or valid by the contract.
        let Some(p) = (unsafe { params.as_ref() }) else {
            return fail(FLEXKIN_STATUS_NULL_POINTER, "params", &"is null");
        };
        let g = match geometry(p) {
            Ok(g) => g,
            Err(code) => return code,
        };
        let arr = match arrangement(arrangement_code) {
            Ok(a) => a,
            Err(code) => return code,
        };
        let l = g.lower_arm();
        let inner = match modes {
            1 => LinkShape::<1>::pinned_pinned(l)
                .and_then(|s| LoopSensor::new(g, s, arr))
                .map(Inner::One),
            2 => LinkShape::<2>::pinned_pinned(l)
                .and_then(|s| LoopSensor::new(g, s, arr))
                .map(Inner::Two),
            _ => {
                return fail(
                    FLEXKIN_STATUS_INVALID_ARGUMENT,
                    "modes",
                    &format_args!("must be 1 or 2, got {modes}"),
                );
            }
        };
        match inner {
            Ok(inner) => {
                // SAFETY: checked non-null above.
                unsafe { *out = Box::into_raw(Box::new(FlexkinLoopSensor { inner })) };
                FLEXKIN_STATUS_OK
            }
            Err(e) => fail(loop_code(&e), "flexkin_loop_sensor_new", &e),
        }
    })
}

/// Puts the observer in the loop of `sensor` (`flexkin::closed_loop::LoopObserver`): from the
/// next cycle on, the deflection rates and accelerations come from one forced-mode observer
/// per link and mode (`flexkin::encoder::ModeObserver`) fed the sensor's mode amplitudes at
/// each sample, not from the reading rates (pass zeros for them when no TCP rates are wanted).
/// Per mode `k` (as many values as the sensor's modes): `omega[k]` the mode's circular
/// frequency (rad/s), `zeta[k]` its damping ratio, `measurement_variance[k]` the solved
/// amplitude's noise variance (m², e.g. from `flexkin_loop_sensor_amplitude_variances`),
/// `forcing_noise[k]` the force's random-walk intensity (m²/s⁷); `sample_rate` in Hz. The
/// same observer design serves the three links. Errors: a null pointer, a sensor that already
/// has an observer, an observer parameter out of range (named).
///
/// # Safety
/// `sensor` null or a live handle used by one thread; each array null or with as many
/// readable `f64` as the sensor has modes.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn flexkin_loop_sensor_observe(
    sensor: *mut FlexkinLoopSensor,
    sample_rate: f64,
    omega: *const f64,
    zeta: *const f64,
    measurement_variance: *const f64,
    forcing_noise: *const f64,
) -> FlexkinStatus {
    guard("flexkin_loop_sensor_observe", || {
        // SAFETY: null or a live handle by the contract.
        let Some(s) = (unsafe { sensor.as_mut() }) else {
            return fail(FLEXKIN_STATUS_NULL_POINTER, "sensor", &"is null");
        };
        for (name, p) in [
            ("omega", omega),
            ("zeta", zeta),
            ("measurement_variance", measurement_variance),
            ("forcing_noise", forcing_noise),
        ] {
            if p.is_null() {
                return fail(FLEXKIN_STATUS_NULL_POINTER, name, &"is null");
            }
        }
        let modes = match &s.inner {
            Inner::One(_) => 1,
            Inner::Two(_) => 2,
            _ => {
                return fail(
                    FLEXKIN_STATUS_INVALID_ARGUMENT,
                    "sensor",
                    &"already has an observer in the loop",
                );
            }
        };
        let mut observers = [None; 2];
        for (k, slot) in observers.iter_mut().take(modes).enumerate() {
            // SAFETY: the caller provides as many values as the sensor has modes.
            let (w, z, r, q) = unsafe {
                (
                    *omega.add(k),
                    *zeta.add(k),
                    *measurement_variance.add(k),
                    *forcing_noise.add(k),
                )
            };
            match ModeObserver::new(w, z, sample_rate, r, q) {
                Ok(o) => *slot = Some(o),
                Err(e) => {
                    return fail(
                        FLEXKIN_STATUS_INVALID_ARGUMENT,
                        "flexkin_loop_sensor_observe",
                        &format_args!("mode {}: {e}", k + 1),
                    );
                }
            }
        }
        let [Some(m1), m2] = observers else {
            unreachable!("at least one mode")
        };
        s.inner = match (&s.inner, m2) {
            (Inner::One(x), _) => Inner::ObservedOne(LoopObserver::new(*x, [[m1]; 3])),
            (Inner::Two(x), Some(m2)) => Inner::ObservedTwo(LoopObserver::new(*x, [[m1, m2]; 3])),
            _ => unreachable!("checked above"),
        };
        FLEXKIN_STATUS_OK
    })
}

/// One cycle: the joint readings `value`, their rates `rate` and accelerations `acc` (rad,
/// rad/s, rad/s²) in, the estimate out into `*out`. A failing cycle after a good one holds the
/// last good estimate (`sample_status = FLEXKIN_SAMPLE_HELD`, `held_error` the reason) and
/// returns `FLEXKIN_STATUS_OK`; a failure before any good cycle returns its code and leaves
/// `*out` unchanged. Allocation-free.
///
/// # Safety
/// `sensor` must be null or a live handle from `flexkin_loop_sensor_new`, used by one thread
/// at a time; the other pointers null or valid. With the observer in the loop
/// (`flexkin_loop_sensor_observe`) the deflection rates and accelerations are the observers'.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn flexkin_loop_sensor_cycle(
    sensor: *mut FlexkinLoopSensor,
    value: *const FlexkinReadings,
    rate: *const FlexkinReadings,
    acc: *const FlexkinReadings,
    out: *mut FlexkinLoopOutput,
) -> FlexkinStatus {
    guard("flexkin_loop_sensor_cycle", || {
        // SAFETY: each pointer is null or valid by the contract.
        let (s, v, r, a, o) = unsafe {
            (
                sensor.as_mut(),
                value.as_ref(),
                rate.as_ref(),
                acc.as_ref(),
                out.as_mut(),
            )
        };
        let (Some(s), Some(v), Some(r), Some(a), Some(o)) = (s, v, r, a, o) else {
            let which = if sensor.is_null() {
                "sensor"
            } else if value.is_null() {
                "value"
            } else if rate.is_null() {
                "rate"
            } else if acc.is_null() {
                "acc"
            } else {
                "out"
            };
            return fail(FLEXKIN_STATUS_NULL_POINTER, which, &"is null");
        };
        let (v, r, a) = (v.into(), r.into(), a.into());
        let result = match &mut s.inner {
            Inner::One(x) => x
                .estimate_or_hold(&v, &r, &a)
                .map(|(e, st)| fill(&e, &st, o)),
            Inner::Two(x) => x
                .estimate_or_hold(&v, &r, &a)
                .map(|(e, st)| fill(&e, &st, o)),
            Inner::ObservedOne(x) => x
                .estimate_or_hold(&v, &r, &a)
                .map(|(e, st)| fill(&e, &st, o)),
            Inner::ObservedTwo(x) => x
                .estimate_or_hold(&v, &r, &a)
                .map(|(e, st)| fill(&e, &st, o)),
        };
        match result {
            Ok(()) => FLEXKIN_STATUS_OK,
            Err(e) => fail(loop_code(&e), "flexkin_loop_sensor_cycle", &e),
        }
    })
}

/// The noise variance (m²) of each mode amplitude `sensor` solves at the pose of the readings
/// `value` when every encoder it reads carries white quantisation noise of a `quantum` (rad)
/// encoder and, for the platform-IMU arrangements (D, E), each platform-rotation component
/// white noise of variance `rotation_variance` (rad², 0 otherwise): the
/// `measurement_variance` of `flexkin_loop_sensor_observe`
/// (`flexkin::closed_loop::amplitude_variances`). Writes `3 × modes` values to `out`, link by
/// link (`out[link * modes + mode]`). The sensor is not changed. Call it before
/// `flexkin_loop_sensor_observe` (refused after). Errors: a null pointer, a non-positive or
/// non-finite quantum, a negative or non-finite rotation variance (named), or the cycle's
/// errors at that pose.
///
/// # Safety
/// `sensor` null or a live handle; `value` null or valid; `out` null or `3 × modes` writable
/// doubles.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn flexkin_loop_sensor_amplitude_variances(
    sensor: *const FlexkinLoopSensor,
    value: *const FlexkinReadings,
    quantum: f64,
    rotation_variance: f64,
    out: *mut f64,
) -> FlexkinStatus {
    guard("flexkin_loop_sensor_amplitude_variances", || {
        // SAFETY: null or valid by the contract.
        let (Some(s), Some(v)) = (unsafe { sensor.as_ref() }, unsafe { value.as_ref() }) else {
            let which = if sensor.is_null() { "sensor" } else { "value" };
            return fail(FLEXKIN_STATUS_NULL_POINTER, which, &"is null");
        };
        if out.is_null() {
            return fail(FLEXKIN_STATUS_NULL_POINTER, "out", &"is null");
        }
        let v = v.into();
        // SAFETY (both writes): the caller provides 3 × modes writable doubles at `out`.
        let result = match &s.inner {
            Inner::One(x) => amplitude_variances(x, &v, quantum, rotation_variance).map(|a| {
                for (i, link) in a.iter().enumerate() {
                    unsafe { *out.add(i) = link[0] };
                }
            }),
            Inner::Two(x) => amplitude_variances(x, &v, quantum, rotation_variance).map(|a| {
                for (i, link) in a.iter().enumerate() {
                    for (k, value) in link.iter().enumerate() {
                        unsafe { *out.add(2 * i + k) = *value };
                    }
                }
            }),
            _ => {
                return fail(
                    FLEXKIN_STATUS_INVALID_ARGUMENT,
                    "sensor",
                    &"has its observer in the loop: call this before flexkin_loop_sensor_observe",
                );
            }
        };
        match result {
            Ok(()) => FLEXKIN_STATUS_OK,
            Err(e) => fail(loop_code(&e), "flexkin_loop_sensor_amplitude_variances", &e),
        }
    })
}

/// Frees a handle from `flexkin_loop_sensor_new` (null is ignored).
///
/// # Safety
/// `sensor` must be null or a live handle, not used afterwards.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn flexkin_loop_sensor_free(sensor: *mut FlexkinLoopSensor) {
    if !sensor.is_null() {
        // SAFETY: a live handle from Box::into_raw, freed once by the contract.
        drop(unsafe { Box::from_raw(sensor) });
    }
}
