//! `#![no_std]` build check for flexkin's online path: a C-callable control-loop
//! step that reads an encoder count, differentiates it and runs the virtual sensor, with no heap
//! and no `std`; and the Delta robot's flexible direct kinematics from three tip-slope readings
//!; and the closed-loop sensor of arrangement B from platform and
//! elbow encoder readings, also with the observer in the loop, and of arrangements D and E with
//! the platform IMU's gyro integrated in the loop. Gains are stored numbers, as on a motion
//! controller without the FEM code.
#![no_std]

use flexkin::closed_loop::{Arrangement, JointReadings, LinkShape, LoopObserver, LoopSensor};
use flexkin::delta::DeltaGeometry;
use flexkin::encoder::{ModalKalman, ModeObserver, OscillatorMode, SavitzkyGolay};
use flexkin::estimator::{Estimator, Sample, TipSensor};
use flexkin::imu::{GyroAttitude, ImuChannel};

/// Tip-deflection gain of the platen (docs/design.md §3, 3 elements, clamped-free), m/rad.
const TIP_GAIN: f64 = 0.290_59;

/// Per-link state of the controller: differentiator and full nodal estimator (3 elements).
#[repr(C)]
pub struct LinkState {
    sg: SavitzkyGolay<7>,
    kf: ModalKalman<4>,
    est: Estimator<8, 1>,
    tip: TipSensor,
}

/// Platen f1, f2 (docs/design.md §3, 3-element FEM), rad/s.
const OMEGA: [f64; 2] = [96.885, 609.10];

/// Output of one step: tip deflection (m), its rate (m/s) and acceleration (m/s²); `ok = 0` when
/// no estimate is available yet (window filling) or the input was rejected.
#[repr(C)]
pub struct TipOut {
    pub deflection: f64,
    pub rate: f64,
    pub acceleration: f64,
    pub ok: i32,
}

/// Initialises `state` for an encoder of `counts_per_rev` at `sample_rate` Hz with the stored
/// gains `gains[8]` (nodal DOFs per rad of tip slope). Returns 0 on success, −1 on bad input.
///
/// # Safety
/// `state` must point to writable memory for a `LinkState`; `gains` to 8 readable `f64`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn flexkin_link_init(
    state: *mut LinkState,
    counts_per_rev: u64,
    sample_rate: f64,
    gains: *const f64,
) -> i32 {
    if state.is_null() || gains.is_null() || counts_per_rev == 0 {
        return -1;
    }
    let q = 2.0 * core::f64::consts::PI / counts_per_rev as f64;
    let mut g = [[0.0; 1]; 8];
    for (i, row) in g.iter_mut().enumerate() {
        // SAFETY: caller guarantees 8 readable values.
        row[0] = unsafe { *gains.add(i) };
    }
    let modes = OMEGA.map(|omega| OscillatorMode {
        omega,
        zeta: 0.0,
        accel_noise: 0.1,
    });
    let (Ok(sg), Ok(kf), Ok(est), Ok(tip)) = (
        SavitzkyGolay::<7>::new(q, sample_rate, 4, 3),
        ModalKalman::<4>::new(&modes, q, sample_rate, 0.0),
        Estimator::new(g),
        TipSensor::new(TIP_GAIN),
    ) else {
        return -1;
    };
    // SAFETY: caller guarantees `state` is valid for writes.
    unsafe { state.write(LinkState { sg, kf, est, tip }) };
    0
}

/// One control-loop step from the newest encoder count: Savitzky–Golay differentiator and nodal
/// estimator (delayed output), plus the no-delay modal observer through the tip sensor. Returns
/// the estimator's tip kinematics; see [`flexkin_link_step_observer`] for the observer's.
///
/// # Safety
/// `state` must have been initialised by [`flexkin_link_init`].
#[unsafe(no_mangle)]
pub unsafe extern "C" fn flexkin_link_step(state: *mut LinkState, counts: i64) -> TipOut {
    let none = TipOut {
        deflection: 0.0,
        rate: 0.0,
        acceleration: 0.0,
        ok: 0,
    };
    // SAFETY: caller guarantees an initialised state.
    let Some(s) = (unsafe { state.as_mut() }) else {
        return none;
    };
    let Some(d) = s.sg.push(counts) else {
        return none;
    };
    let sample = Sample {
        position: [d.angle],
        rate: Some([d.rate]),
        acceleration: Some([d.acceleration]),
    };
    let Ok(e) = s.est.step(&sample) else {
        return none;
    };
    let Ok(t) = s.tip.kinematics(d.angle, d.rate, d.acceleration) else {
        return none;
    };
    TipOut {
        deflection: e.tip_deflection(),
        rate: e.tip_deflection_rate().unwrap_or(t.rate),
        acceleration: e.tip_deflection_acceleration().unwrap_or(t.acceleration),
        ok: 1,
    }
}

/// The modal observer's tip kinematics (no delay, mode-1 share through the mode-1 gain).
///
/// # Safety
/// `state` must have been initialised by [`flexkin_link_init`].
#[unsafe(no_mangle)]
pub unsafe extern "C" fn flexkin_link_step_observer(state: *mut LinkState, counts: i64) -> TipOut {
    // SAFETY: caller guarantees an initialised state.
    let Some(s) = (unsafe { state.as_mut() }) else {
        return TipOut {
            deflection: 0.0,
            rate: 0.0,
            acceleration: 0.0,
            ok: 0,
        };
    };
    s.kf.push(counts);
    let m1 = s.kf.mode(0).unwrap_or([0.0; 3]);
    match s.tip.kinematics(m1[0], m1[1], m1[2]) {
        Ok(t) => TipOut {
            deflection: t.deflection,
            rate: t.rate,
            acceleration: t.acceleration,
            ok: 1,
        },
        Err(_) => TipOut {
            deflection: 0.0,
            rate: 0.0,
            acceleration: 0.0,
            ok: 0,
        },
    }
}

/// TCP of the paper's Delta robot (m, world frame) from motor angles `q[3]` (rad) and the three
/// links' tip slopes `tip_slope[3]` (rad): tip sensor → δ_i → flexible direct kinematics
/// (paper eq. 42). Returns 0 and writes `p_out[3]`, or −1 on bad input / no solution.
///
/// # Safety
/// `q` and `tip_slope` must point to 3 readable `f64`, `p_out` to 3 writable `f64`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn flexkin_delta_tcp(
    q: *const f64,
    tip_slope: *const f64,
    p_out: *mut f64,
) -> i32 {
    if q.is_null() || tip_slope.is_null() || p_out.is_null() {
        return -1;
    }
    let Ok(tip) = TipSensor::new(TIP_GAIN) else {
        return -1;
    };
    let mut qa = [0.0; 3];
    let mut delta = [0.0; 3];
    for i in 0..3 {
        // SAFETY: caller guarantees 3 readable values each.
        qa[i] = unsafe { *q.add(i) };
        let Ok(d) = tip.deflection(unsafe { *tip_slope.add(i) }) else {
            return -1;
        };
        delta[i] = d;
    }
    match DeltaGeometry::paper().forward_flex(qa, delta) {
        Ok(pose) => {
            for i in 0..3 {
                // SAFETY: caller guarantees 3 writable values.
                unsafe { p_out.add(i).write(pose.p[i]) };
            }
            0
        }
        Err(_) => -1,
    }
}

/// Closed-loop sensor state (arrangement B, two pinned-pinned modes per link).
#[repr(C)]
pub struct LoopState {
    sensor: LoopSensor<2>,
}

/// Initialises `state` for the paper's Delta. Returns 0, or −1 on a null pointer or bad model.
///
/// # Safety
/// `state` must point to writable memory for a `LoopState`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn flexkin_loop_init(state: *mut LoopState) -> i32 {
    match (state.is_null(), paper_sensor::<2>(Arrangement::PlatformAndElbow)) {
        (false, Some(sensor)) => {
            // SAFETY: caller guarantees writable memory.
            unsafe { state.write(LoopState { sensor }) };
            0
        }
        _ => -1,
    }
}

/// The paper's Delta with `K` exact pinned-pinned modes per link and arrangement `a`.
fn paper_sensor<const K: usize>(a: Arrangement) -> Option<LoopSensor<K>> {
    let g = DeltaGeometry::paper();
    let shape = LinkShape::<K>::pinned_pinned(g.lower_arm()).ok()?;
    LoopSensor::new(g, shape, a).ok()
}

/// One cycle: `x[9]` = motor, platform-joint and elbow angles (rad, 3 each), `v[9]`, `a[9]` their
/// rates and accelerations → `out[9]` = tip deflections (m), TCP (m, world), platform rotation
/// vector (rad). Returns 0, or −1 on bad input / no solution.
///
/// # Safety
/// `state` initialised by [`flexkin_loop_init`]; `x`, `v`, `a` 9 readable `f64`; `out` 9 writable.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn flexkin_loop_step(
    state: *mut LoopState,
    x: *const f64,
    v: *const f64,
    a: *const f64,
    out: *mut f64,
) -> i32 {
    // SAFETY: caller guarantees an initialised state.
    let Some(s) = (unsafe { state.as_mut() }) else {
        return -1;
    };
    // SAFETY: forwarded from the caller.
    unsafe { loop_step(&mut s.sensor, x, v, a, out) }
}

/// Closed-loop sensor state (arrangement A′: one elbow encoder and one mode per link).
#[repr(C)]
pub struct ElbowLoopState {
    sensor: LoopSensor<1>,
}

/// Initialises `state` for the paper's Delta with elbow encoders only (A′). Returns 0, or −1 on
/// a null pointer or bad model.
///
/// # Safety
/// `state` must point to writable memory for an `ElbowLoopState`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn flexkin_elbow_loop_init(state: *mut ElbowLoopState) -> i32 {
    match (state.is_null(), paper_sensor::<1>(Arrangement::Elbow)) {
        (false, Some(sensor)) => {
            // SAFETY: caller guarantees writable memory.
            unsafe { state.write(ElbowLoopState { sensor }) };
            0
        }
        _ => -1,
    }
}

/// One A′ cycle, the layout of [`flexkin_loop_step`] (the platform-joint values are not read).
///
/// # Safety
/// `state` initialised by [`flexkin_elbow_loop_init`]; `x`, `v`, `a` 9 readable `f64`; `out` 9
/// writable.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn flexkin_elbow_loop_step(
    state: *mut ElbowLoopState,
    x: *const f64,
    v: *const f64,
    a: *const f64,
    out: *mut f64,
) -> i32 {
    // SAFETY: caller guarantees an initialised state.
    let Some(s) = (unsafe { state.as_mut() }) else {
        return -1;
    };
    // SAFETY: forwarded from the caller.
    unsafe { loop_step(&mut s.sensor, x, v, a, out) }
}

/// Closed-loop sensor with the observer in the loop (B2: rates from a mode observer per link
/// and mode, 1 kHz, 2^20-count encoders).
#[repr(C)]
pub struct ObservedLoopState {
    observer: LoopObserver<2>,
}

/// Initialises `state` for the paper's Delta, B2 with the observer in the loop. The mode
/// observers are designed here, in `no_std` (exact discretisation and Riccati iteration):
/// `ω_k = k² · 272 rad/s`, `ζ_k = k · 0.014`, measurement variance 1.6e-15 m², forcing noise
/// 3.16e8 m²/s⁷ (the sensor guide's design on the paper run). Returns 0, or −1 on a null
/// pointer or bad model.
///
/// # Safety
/// `state` must point to writable memory for an `ObservedLoopState`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn flexkin_observed_loop_init(state: *mut ObservedLoopState) -> i32 {
    let Some(sensor) = paper_sensor::<2>(Arrangement::PlatformAndElbow) else {
        return -1;
    };
    let mode = |k: usize| ModeObserver::new(272.0 * (k * k) as f64, 0.014 * k as f64, 1000.0, 1.6e-15, 3.16e8);
    let (Ok(m1), Ok(m2)) = (mode(1), mode(2)) else {
        return -1;
    };
    if state.is_null() {
        return -1;
    }
    let observer = LoopObserver::new(sensor, [[m1, m2]; 3]);
    // SAFETY: caller guarantees writable memory.
    unsafe { state.write(ObservedLoopState { observer }) };
    0
}

/// One B2 cycle with the observer: `x[9]` as [`flexkin_loop_step`] (angles only; no rates
/// needed) → `out[9]` = tip deflections (m), their rates (m/s) and accelerations (m/s²) at this
/// sample. Returns 0, or −1 on bad input / no solution.
///
/// # Safety
/// `state` initialised by [`flexkin_observed_loop_init`]; `x` 9 readable `f64`; `out` 9 writable.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn flexkin_observed_loop_step(
    state: *mut ObservedLoopState,
    x: *const f64,
    out: *mut f64,
) -> i32 {
    // SAFETY: caller guarantees an initialised state.
    let Some(s) = (unsafe { state.as_mut() }) else {
        return -1;
    };
    if x.is_null() || out.is_null() {
        return -1;
    }
    // SAFETY: forwarded from the caller.
    let r = unsafe { read9(x) };
    let zero = JointReadings::default();
    match s.observer.estimate_or_hold(&r, &zero, &zero) {
        Ok((e, _)) => {
            // SAFETY: forwarded from the caller.
            unsafe { write9(out, [e.deflection, e.deflection_rate, e.deflection_acc]) };
            0
        }
        Err(_) => -1,
    }
}

/// Closed-loop sensor with the platform IMU (one mode per link): arrangement D (platform
/// encoders + IMU) or E (IMU only), the gyro integrated at 1 kHz from the rigid start.
#[repr(C)]
pub struct ImuLoopState {
    sensor: LoopSensor<1>,
    imu: ImuChannel,
}

/// Arrangement D with two modes per link and the platform IMU.
#[repr(C)]
pub struct ImuLoop2State {
    sensor: LoopSensor<2>,
    imu: ImuChannel,
}

/// The paper's Delta with `K` modes and arrangement `a`, and an IMU channel at 1 kHz from the
/// rigid start with the gyro bias `bias[3]` (rad/s, calibrated at rest) removed.
///
/// # Safety
/// `bias` null or 3 readable `f64`.
unsafe fn imu_loop<const K: usize>(
    a: Arrangement,
    bias: *const f64,
) -> Option<(LoopSensor<K>, ImuChannel)> {
    if bias.is_null() {
        return None;
    }
    let sensor = paper_sensor::<K>(a)?;
    let mut att = GyroAttitude::new([0.0; 3], 1000.0).ok()?;
    // SAFETY: caller guarantees 3 readable values.
    let b = unsafe { [*bias, *bias.add(1), *bias.add(2)] };
    att.calibrate_at_rest(&[b]).ok()?;
    Some((sensor, ImuChannel::new(att)))
}

/// Initialises `state` for the paper's Delta: arrangement D (one mode, least squares) when
/// `platform_encoders` is non-zero, else E; `bias[3]` the gyro bias calibrated at rest
/// (rad/s). Returns 0, or −1 on a null pointer or bad model.
///
/// # Safety
/// `state` must point to writable memory for an `ImuLoopState`; `bias` to 3 readable `f64`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn flexkin_imu_loop_init(
    state: *mut ImuLoopState,
    platform_encoders: i32,
    bias: *const f64,
) -> i32 {
    let a = if platform_encoders != 0 {
        Arrangement::PlatformJointAndImu
    } else {
        Arrangement::Imu
    };
    // SAFETY: forwarded from the caller.
    match (state.is_null(), unsafe { imu_loop::<1>(a, bias) }) {
        (false, Some((sensor, imu))) => {
            // SAFETY: caller guarantees writable memory.
            unsafe { state.write(ImuLoopState { sensor, imu }) };
            0
        }
        _ => -1,
    }
}

/// Initialises `state` for the paper's Delta, arrangement D with two modes per link; `bias` as
/// [`flexkin_imu_loop_init`]. Returns 0, or −1 on a null pointer or bad model.
///
/// # Safety
/// `state` must point to writable memory for an `ImuLoop2State`; `bias` to 3 readable `f64`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn flexkin_imu_loop2_init(state: *mut ImuLoop2State, bias: *const f64) -> i32 {
    // SAFETY: forwarded from the caller.
    match (state.is_null(), unsafe {
        imu_loop::<2>(Arrangement::PlatformJointAndImu, bias)
    }) {
        (false, Some((sensor, imu))) => {
            // SAFETY: caller guarantees writable memory.
            unsafe { state.write(ImuLoop2State { sensor, imu }) };
            0
        }
        _ => -1,
    }
}

/// One D or E cycle: `x[9]`, `v[9]`, `a[9]` as [`flexkin_loop_step`] (the elbow values are not
/// read; E reads only the motors), `gyro[3]` the gyro's sample (rad/s, platform frame) →
/// `out[9]` as [`flexkin_loop_step`]. Returns 0, or −1 on bad input / no solution.
///
/// # Safety
/// `state` initialised by [`flexkin_imu_loop_init`]; `x`, `v`, `a` 9 readable `f64`; `gyro` 3
/// readable; `out` 9 writable.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn flexkin_imu_loop_step(
    state: *mut ImuLoopState,
    x: *const f64,
    v: *const f64,
    a: *const f64,
    gyro: *const f64,
    out: *mut f64,
) -> i32 {
    // SAFETY: caller guarantees an initialised state.
    let Some(s) = (unsafe { state.as_mut() }) else {
        return -1;
    };
    // SAFETY: forwarded from the caller.
    unsafe { imu_step(&mut s.sensor, &mut s.imu, x, v, a, gyro, out) }
}

/// One two-mode D cycle, the layout of [`flexkin_imu_loop_step`].
///
/// # Safety
/// `state` initialised by [`flexkin_imu_loop2_init`]; the pointers as
/// [`flexkin_imu_loop_step`].
#[unsafe(no_mangle)]
pub unsafe extern "C" fn flexkin_imu_loop2_step(
    state: *mut ImuLoop2State,
    x: *const f64,
    v: *const f64,
    a: *const f64,
    gyro: *const f64,
    out: *mut f64,
) -> i32 {
    // SAFETY: caller guarantees an initialised state.
    let Some(s) = (unsafe { state.as_mut() }) else {
        return -1;
    };
    // SAFETY: forwarded from the caller.
    unsafe { imu_step(&mut s.sensor, &mut s.imu, x, v, a, gyro, out) }
}

/// The IMU cycle both IMU states run: the gyro sample into the attitude and its rates, then the
/// loop.
///
/// # Safety
/// `x`, `v`, `a` 9 readable `f64`, `gyro` 3 (or null: −1); `out` 9 writable.
unsafe fn imu_step<const K: usize>(
    sensor: &mut LoopSensor<K>,
    imu: &mut ImuChannel,
    x: *const f64,
    v: *const f64,
    a: *const f64,
    gyro: *const f64,
    out: *mut f64,
) -> i32 {
    if [x, v, a, gyro].iter().any(|p| p.is_null()) || out.is_null() {
        return -1;
    }
    // SAFETY: forwarded from the caller.
    let w = unsafe { [*gyro, *gyro.add(1), *gyro.add(2)] };
    let Ok(sample) = imu.read(w) else {
        return -1;
    };
    // SAFETY: forwarded from the caller.
    let (mut xr, mut vr, mut ar) = unsafe { (read9(x), read9(v), read9(a)) };
    xr.platform_rotation = sample.rotation;
    vr.platform_rotation = sample.rotation_rate;
    ar.platform_rotation = sample.rotation_acc;
    // SAFETY: forwarded from the caller.
    unsafe { solve_into(sensor, &xr, &vr, &ar, out) }
}

/// Motor, platform-joint and elbow values (3 each) from `p`.
///
/// # Safety
/// `p` 9 readable `f64`.
unsafe fn read9(p: *const f64) -> JointReadings {
    let mut r = JointReadings::default();
    for i in 0..3 {
        // SAFETY: caller guarantees 9 readable values.
        unsafe {
            r.motor[i] = *p.add(i);
            r.platform[i] = *p.add(3 + i);
            r.elbow[i] = *p.add(6 + i);
        }
    }
    r
}

/// Three per-link triples into `out[0..9]`.
///
/// # Safety
/// `out` 9 writable `f64`.
unsafe fn write9(out: *mut f64, v: [[f64; 3]; 3]) {
    for (k, triple) in v.iter().enumerate() {
        for (i, x) in triple.iter().enumerate() {
            // SAFETY: caller guarantees 9 writable values.
            unsafe { out.add(3 * k + i).write(*x) };
        }
    }
}

/// The cycle both loop states run.
///
/// # Safety
/// `x`, `v`, `a` 9 readable `f64` (or null: −1); `out` 9 writable.
unsafe fn loop_step<const K: usize>(
    sensor: &mut LoopSensor<K>,
    x: *const f64,
    v: *const f64,
    a: *const f64,
    out: *mut f64,
) -> i32 {
    if x.is_null() || v.is_null() || a.is_null() || out.is_null() {
        return -1;
    }
    // SAFETY: forwarded from the caller.
    let (x, v, a) = unsafe { (read9(x), read9(v), read9(a)) };
    // SAFETY: forwarded from the caller.
    unsafe { solve_into(sensor, &x, &v, &a, out) }
}

/// One cycle of `sensor` on readings `x`, rates `v`, accelerations `a` → `out[9]` as
/// [`flexkin_loop_step`]. Returns 0, or −1 with no solution.
///
/// # Safety
/// `out` 9 writable `f64`.
unsafe fn solve_into<const K: usize>(
    sensor: &mut LoopSensor<K>,
    x: &JointReadings,
    v: &JointReadings,
    a: &JointReadings,
    out: *mut f64,
) -> i32 {
    match sensor.estimate(x, v, a) {
        Ok(e) => {
            let (p, r) = (e.tcp, e.platform_rotation);
            // SAFETY: forwarded from the caller.
            unsafe { write9(out, [e.deflection, [p.x, p.y, p.z], [r.x, r.y, r.z]]) };
            0
        }
        Err(_) => -1,
    }
}

#[panic_handler]
fn panic(_: &core::panic::PanicInfo) -> ! {
    loop {}
}
