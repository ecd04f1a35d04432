//! The boundary's contract: every bad call returns a code and a message naming the argument,
//! never a crash; a cycle allocates nothing (a counting allocator armed on this thread only).

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::ffi::CStr;

use flexkin_ffi::*;

struct Counting;

std::thread_local! {
    static ARMED: Cell<bool> = const { Cell::new(false) };
    static COUNT: Cell<usize> = const { Cell::new(0) };
}

// SAFETY: forwards to the system allocator; only counts on an armed thread.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, l: Layout) -> *mut u8 {
        if ARMED.try_with(Cell::get).unwrap_or(false) {
            COUNT.with(|c| c.set(c.get() + 1));
        }
        // SAFETY: same layout contract as the caller's.
        unsafe { System.alloc(l) }
    }
    unsafe fn dealloc(&self, p: *mut u8, l: Layout) {
        // SAFETY: p was allocated by System with l.
        unsafe { System.dealloc(p, l) }
    }
}

#[global_allocator]
static ALLOC: Counting = Counting;

fn paper() -> FlexkinDeltaParams {
    let Config::Delta(c) = flexkin_sim::Config::paper() else {
        unreachable!()
    };
    FlexkinDeltaParams {
        base_radius: c.geometry.base_radius,
        upper_arm_length: c.geometry.upper_arm_length,
        lower_arm_length: c.link.length,
        platform_radius: c.geometry.platform_radius,
        arm_angles: [
            0.0,
            std::f64::consts::TAU / 3.0,
            2.0 * std::f64::consts::TAU / 3.0,
        ],
    }
}
use flexkin_sim::Config;

fn last_error() -> String {
    let mut buf = [0 as std::ffi::c_char; 512];
    // SAFETY: buf has 512 writable bytes.
    unsafe { flexkin_last_error_message(buf.as_mut_ptr(), buf.len()) };
    // SAFETY: the function NUL-terminates within the buffer.
    unsafe { CStr::from_ptr(buf.as_ptr()) }
        .to_string_lossy()
        .into_owned()
}

/// The core's kinematics of the same dimensions (the second method the boundary is checked
/// against).
fn core_geometry(p: &FlexkinDeltaParams) -> flexkin::delta::DeltaGeometry {
    flexkin::delta::DeltaGeometry::new(
        p.base_radius,
        p.upper_arm_length,
        p.lower_arm_length,
        p.platform_radius,
        p.arm_angles,
    )
    .unwrap()
}

fn new(
    params: &FlexkinDeltaParams,
    arr: u32,
    modes: u32,
) -> (FlexkinStatus, *mut FlexkinLoopSensor) {
    let mut s = std::ptr::null_mut();
    // SAFETY: valid pointers.
    let code = unsafe { flexkin_loop_sensor_new(params, arr, modes, &mut s) };
    (code, s)
}

#[test]
fn bad_creation_arguments_get_codes_that_name_them() {
    let p = paper();
    let (code, s) = new(&p, 7, 1);
    assert_eq!((code, s.is_null()), (FLEXKIN_STATUS_INVALID_ARGUMENT, true));
    assert!(last_error().contains("arrangement"), "{}", last_error());
    let (code, _) = new(&p, FLEXKIN_ARRANGEMENT_PLATFORM_AND_ELBOW, 3);
    assert_eq!(code, FLEXKIN_STATUS_INVALID_ARGUMENT);
    assert!(last_error().contains("modes"), "{}", last_error());
    // One platform encoder cannot fix two modes per link.
    let (code, _) = new(&p, FLEXKIN_ARRANGEMENT_PLATFORM_JOINT, 2);
    assert_eq!(code, FLEXKIN_STATUS_UNDERDETERMINED, "{}", last_error());
    let mut bad = p;
    bad.upper_arm_length = f64::NAN;
    let (code, _) = new(&bad, FLEXKIN_ARRANGEMENT_PLATFORM_JOINT, 1);
    assert!(
        matches!(
            code,
            FLEXKIN_STATUS_INVALID_ARGUMENT | FLEXKIN_STATUS_NON_FINITE
        ),
        "{code}"
    );
    // SAFETY: null pointers are part of the contract.
    let code = unsafe { flexkin_loop_sensor_new(std::ptr::null(), 0, 1, std::ptr::null_mut()) };
    assert_eq!(code, FLEXKIN_STATUS_NULL_POINTER);
    // SAFETY: as above.
    let code =
        unsafe { flexkin_loop_sensor_new(std::ptr::null(), 0, 1, &mut std::ptr::null_mut()) };
    assert_eq!(code, FLEXKIN_STATUS_NULL_POINTER);
    assert!(last_error().contains("params"));
    // SAFETY: static strings.
    let msg = unsafe { CStr::from_ptr(flexkin_status_message(FLEXKIN_STATUS_SINGULAR)) };
    assert_eq!(msg.to_str().unwrap(), "singular configuration");
    // SAFETY: as above.
    let msg = unsafe { CStr::from_ptr(flexkin_status_message(12345)) };
    assert_eq!(msg.to_str().unwrap(), "unknown status");
    // SAFETY: null is ignored.
    unsafe { flexkin_loop_sensor_free(std::ptr::null_mut()) };
}

/// The rigid pose of motor angles `q` through the sensor itself: readings of a rigid robot
/// (platform = q_a + q_na from the rigid inverse; here from one cold cycle of arrangement C with
/// zero slopes, which solves the rigid loop).
fn rigid_readings(q: [f64; 3]) -> FlexkinReadings {
    let (code, s) = new(&paper(), FLEXKIN_ARRANGEMENT_ROOT_TANGENT_SLOPE, 1);
    assert_eq!(code, FLEXKIN_STATUS_OK);
    let r = FlexkinReadings {
        motor: q,
        ..FlexkinReadings::default()
    };
    let zero = FlexkinReadings::default();
    let mut out = FlexkinLoopOutput::default();
    // SAFETY: valid pointers and handle.
    let code = unsafe { flexkin_loop_sensor_cycle(s, &r, &zero, &zero, &mut out) };
    assert_eq!(code, FLEXKIN_STATUS_OK, "{}", last_error());
    // SAFETY: live handle, freed once.
    unsafe { flexkin_loop_sensor_free(s) };
    r
}

#[test]
fn cycles_check_their_inputs_and_allocate_nothing() {
    let (code, s) = new(&paper(), FLEXKIN_ARRANGEMENT_ROOT_TANGENT_SLOPE, 1);
    assert_eq!(code, FLEXKIN_STATUS_OK);
    let zero = FlexkinReadings::default();
    let mut out = FlexkinLoopOutput::default();
    let mut r = rigid_readings([0.1, -0.05, 0.2]);
    // Null output, NaN reading before any good cycle: codes, not crashes.
    // SAFETY: null pointers are part of the contract.
    let code = unsafe { flexkin_loop_sensor_cycle(s, &r, &zero, &zero, std::ptr::null_mut()) };
    assert_eq!(code, FLEXKIN_STATUS_NULL_POINTER);
    assert!(last_error().contains("out"));
    let mut nan = r;
    nan.motor[1] = f64::NAN;
    // SAFETY: valid pointers.
    let code = unsafe { flexkin_loop_sensor_cycle(s, &nan, &zero, &zero, &mut out) };
    assert_eq!(code, FLEXKIN_STATUS_NON_FINITE, "{}", last_error());
    // Good cycles, counted: no allocation on this thread.
    ARMED.with(|a| a.set(true));
    for k in 0..50 {
        r.motor[0] = 0.1 + 1e-4 * k as f64;
        r.tip_slope = [1e-3 * (k as f64 * 0.1).sin(); 3];
        // SAFETY: valid pointers.
        let code = unsafe { flexkin_loop_sensor_cycle(s, &r, &zero, &zero, &mut out) };
        assert_eq!(code, FLEXKIN_STATUS_OK);
    }
    // A failing cycle after good ones is held, still without allocating.
    // SAFETY: valid pointers.
    let code = unsafe { flexkin_loop_sensor_cycle(s, &nan, &zero, &zero, &mut out) };
    ARMED.with(|a| a.set(false));
    assert_eq!(code, FLEXKIN_STATUS_OK);
    assert_eq!(out.sample_status, FLEXKIN_SAMPLE_HELD);
    assert_eq!(out.held_error, FLEXKIN_STATUS_NON_FINITE);
    assert_eq!(COUNT.with(Cell::get), 0, "a cycle allocated");
    assert!(out.deflection.iter().all(|d| d.is_finite()));
    // SAFETY: live handle, freed once.
    unsafe { flexkin_loop_sensor_free(s) };
}

#[test]
fn the_paper_sensor_gives_the_eq_42_pose_and_refuses_bad_gains() {
    let p = paper();
    let mut s = std::ptr::null_mut();
    // SAFETY: valid pointers.
    assert_eq!(
        unsafe { flexkin_paper_sensor_new(&p, f64::INFINITY, &mut s) },
        FLEXKIN_STATUS_INVALID_ARGUMENT
    );
    assert!(s.is_null() && last_error().contains("tip_gain"));
    // SAFETY: valid pointers.
    assert_eq!(
        unsafe { flexkin_paper_sensor_new(&p, 0.2, &mut s) },
        FLEXKIN_STATUS_OK
    );
    let q = [0.1, -0.05, 0.2];
    let mut out = FlexkinPaperOutput::default();
    // Zero slopes: the rigid forward kinematics of the core.
    // SAFETY: valid pointers and handle.
    let code =
        unsafe { flexkin_paper_sensor_cycle(s, &q, &[0.0; 3], &[0.0; 3], &[0.0; 3], &mut out) };
    assert_eq!(code, FLEXKIN_STATUS_OK);
    let g = core_geometry(&p);
    let rigid = g.forward(q).unwrap();
    for k in 0..3 {
        assert!(
            (out.tcp[k] - rigid[k]).abs() < 1e-12,
            "{:?} vs {:?}",
            out.tcp,
            rigid
        );
    }
    // δ = g θ.
    // SAFETY: valid pointers and handle.
    let code = unsafe {
        flexkin_paper_sensor_cycle(s, &q, &[0.0; 3], &[0.01, 0.0, -0.01], &[0.0; 3], &mut out)
    };
    assert_eq!(code, FLEXKIN_STATUS_OK);
    assert_eq!(out.deflection, [0.2 * 0.01, 0.0, -0.2 * 0.01]);
    // SAFETY: valid pointers and handle.
    let code = unsafe {
        flexkin_paper_sensor_cycle(s, &q, &[0.0; 3], &[f64::NAN; 3], &[0.0; 3], &mut out)
    };
    assert_eq!(code, FLEXKIN_STATUS_NON_FINITE);
    // Found by a probe: slopes of ±20 rad (δ = 4 m on a 0.4 m link) returned OK with a TCP 4 m
    // below the base. A deflection of the link length or more is out of range, link named.
    for th in [[0.0, 20.0, 0.0], [0.0, 0.0, -2.0]] {
        let before = out;
        // SAFETY: valid pointers and handle.
        let code =
            unsafe { flexkin_paper_sensor_cycle(s, &q, &[0.0; 3], &th, &[0.0; 3], &mut out) };
        assert_eq!(code, FLEXKIN_STATUS_OUT_OF_RANGE, "{th:?}");
        assert!(last_error().contains("link"), "{}", last_error());
        assert_eq!(out, before, "output written on failure");
    }
    // SAFETY: live handle, freed once.
    unsafe { flexkin_paper_sensor_free(s) };
}

#[test]
fn the_observer_in_the_loop_is_the_cores_and_allocates_nothing() {
    // Second method: the core's `LoopObserver` on the same readings gives the same rates, bit
    // for bit; the boundary adds only checks. Readings of a consistent robot: arrangement C's
    // solution (core) for motor sines and a 43 Hz tip-slope oscillation, read as B's φ, q_na.
    use flexkin::closed_loop::{Arrangement, JointReadings, LinkShape, LoopObserver, LoopSensor};
    use flexkin::encoder::ModeObserver;
    let p = paper();
    let g = core_geometry(&p);
    let l = g.lower_arm();
    let (w, z, r, q) = ([272.0, 1088.0], [0.014, 0.028], [1.6e-15; 2], [3.16e8; 2]);
    let (code, s) = new(&p, FLEXKIN_ARRANGEMENT_PLATFORM_AND_ELBOW, 2);
    assert_eq!(code, FLEXKIN_STATUS_OK);
    // Refusals: null arrays, a bad observer parameter (named), a second observer.
    // SAFETY: a live handle; null arrays are part of the contract.
    let code = unsafe {
        flexkin_loop_sensor_observe(
            s,
            1000.0,
            std::ptr::null(),
            z.as_ptr(),
            r.as_ptr(),
            q.as_ptr(),
        )
    };
    assert_eq!(code, FLEXKIN_STATUS_NULL_POINTER);
    assert!(last_error().contains("omega"), "{}", last_error());
    let bad = [-1.0, 1088.0];
    // SAFETY: a live handle and two readable values per array.
    let code = unsafe {
        flexkin_loop_sensor_observe(s, 1000.0, bad.as_ptr(), z.as_ptr(), r.as_ptr(), q.as_ptr())
    };
    assert_eq!(code, FLEXKIN_STATUS_INVALID_ARGUMENT);
    assert!(last_error().contains("mode 1"), "{}", last_error());
    // SAFETY: as above.
    let code = unsafe {
        flexkin_loop_sensor_observe(s, 1000.0, w.as_ptr(), z.as_ptr(), r.as_ptr(), q.as_ptr())
    };
    assert_eq!(code, FLEXKIN_STATUS_OK, "{}", last_error());
    // SAFETY: as above.
    let code = unsafe {
        flexkin_loop_sensor_observe(s, 1000.0, w.as_ptr(), z.as_ptr(), r.as_ptr(), q.as_ptr())
    };
    assert_eq!(code, FLEXKIN_STATUS_INVALID_ARGUMENT);
    assert!(last_error().contains("already"), "{}", last_error());

    let mode = |k: usize| ModeObserver::new(w[k], z[k], 1000.0, r[k], q[k]).unwrap();
    let b2 = LoopSensor::new(
        g,
        LinkShape::<2>::pinned_pinned(l).unwrap(),
        Arrangement::PlatformAndElbow,
    )
    .unwrap();
    let mut core = LoopObserver::new(b2, [[mode(0), mode(1)]; 3]);
    let mut c = LoopSensor::new(
        g,
        LinkShape::<1>::pinned_pinned(l).unwrap(),
        Arrangement::RootTangentSlope,
    )
    .unwrap();
    let zero_core = JointReadings::default();
    let zero = FlexkinReadings::default();
    let mut out = FlexkinLoopOutput::default();
    let f = [3.0, 2.25, 3.6];
    let mut moved = 0.0f64;
    for k in 0..300 {
        let t = k as f64 * 1e-3;
        let mut x = JointReadings::default();
        for (i, fi) in f.iter().enumerate() {
            x.motor[i] = 0.3 * (std::f64::consts::TAU * fi * t).sin();
            x.tip_slope[i] = 0.01 * (std::f64::consts::TAU * 43.0 * t + i as f64).sin();
        }
        let e = c.estimate(&x, &zero_core, &zero_core).unwrap();
        for i in 0..3 {
            x.platform[i] = e.joints[i][3];
            x.elbow[i] = e.joints[i][0];
        }
        let (expect, _) = core.estimate_or_hold(&x, &zero_core, &zero_core).unwrap();
        let v = FlexkinReadings {
            motor: x.motor,
            platform: x.platform,
            elbow: x.elbow,
            ..FlexkinReadings::default()
        };
        ARMED.with(|a| a.set(true));
        // SAFETY: valid pointers and handle.
        let code = unsafe { flexkin_loop_sensor_cycle(s, &v, &zero, &zero, &mut out) };
        ARMED.with(|a| a.set(false));
        assert_eq!(code, FLEXKIN_STATUS_OK, "{}", last_error());
        assert_eq!(out.deflection_rate, expect.deflection_rate, "sample {k}");
        assert_eq!(out.deflection_acc, expect.deflection_acc, "sample {k}");
        moved = moved.max(out.deflection_rate[0].abs());
    }
    // The rates are the observer's (the reading rates passed were zero).
    assert!(moved > 1e-3, "{moved}");
    assert_eq!(COUNT.with(Cell::get), 0, "a cycle allocated");
    // SAFETY: live handle, freed once.
    unsafe { flexkin_loop_sensor_free(s) };
}

/// The header sent C users to the Rust-only `amplitude_variances` for the observer's
/// measurement variances (found by a probe of the C ABI): the C ABI has it now, and it is the
/// core's function (second method: called directly on the same sensor and reading, bit for
/// bit); it refuses a handle whose observer is already in the loop and a bad quantum by name.
#[test]
fn amplitude_variances_are_the_cores_and_refuse_bad_arguments() {
    use flexkin::closed_loop::{
        Arrangement, JointReadings, LinkShape, LoopSensor, amplitude_variances,
    };
    let p = paper();
    let g = core_geometry(&p);
    let q = [0.1, -0.05, 0.2];
    let (code, s) = new(&p, FLEXKIN_ARRANGEMENT_PLATFORM_AND_ELBOW, 2);
    assert_eq!(code, FLEXKIN_STATUS_OK);
    // B readings of the rigid pose: φ and q_na from C's solution at zero slope.
    let core_c = LoopSensor::<1>::new(
        g,
        LinkShape::pinned_pinned(g.lower_arm()).unwrap(),
        Arrangement::RootTangentSlope,
    )
    .unwrap();
    let mut c = core_c;
    let zero = JointReadings::default();
    let mut x = JointReadings {
        motor: q,
        ..JointReadings::default()
    };
    let e = c.estimate(&x, &zero, &zero).unwrap();
    for i in 0..3 {
        x.platform[i] = e.joints[i][3];
        x.elbow[i] = e.joints[i][0];
    }
    let reading = FlexkinReadings {
        motor: x.motor,
        platform: x.platform,
        elbow: x.elbow,
        ..FlexkinReadings::default()
    };
    let quantum = std::f64::consts::TAU / (1u64 << 20) as f64;
    let mut out = [0.0; 6];
    // SAFETY: valid pointers, 6 writable doubles for 2 modes.
    let code = unsafe {
        flexkin_loop_sensor_amplitude_variances(s, &reading, quantum, 0.0, out.as_mut_ptr())
    };
    assert_eq!(code, FLEXKIN_STATUS_OK, "{}", last_error());
    let core_b = LoopSensor::<2>::new(
        g,
        LinkShape::pinned_pinned(g.lower_arm()).unwrap(),
        Arrangement::PlatformAndElbow,
    )
    .unwrap();
    let want = amplitude_variances(&core_b, &x, quantum, 0.0).unwrap();
    for i in 0..3 {
        for k in 0..2 {
            assert_eq!(out[2 * i + k], want[i][k], "link {i} mode {k}");
            assert!(want[i][k] > 0.0);
        }
    }
    // A bad quantum, a null output.
    // SAFETY: valid pointers.
    let code = unsafe {
        flexkin_loop_sensor_amplitude_variances(s, &reading, -1.0, 0.0, out.as_mut_ptr())
    };
    assert_eq!(code, FLEXKIN_STATUS_INVALID_ARGUMENT);
    assert!(last_error().contains("quantum"), "{}", last_error());
    // SAFETY: null output.
    let code = unsafe {
        flexkin_loop_sensor_amplitude_variances(s, &reading, quantum, 0.0, std::ptr::null_mut())
    };
    assert_eq!(code, FLEXKIN_STATUS_NULL_POINTER);
    // After the observer is in the loop: refused (the design comes before).
    let (w, z, r, f) = (
        [272.0, 1088.0],
        [0.014, 0.028],
        [want[0][0], want[0][1]],
        [1e6, 1e6],
    );
    // SAFETY: valid pointers, 2 values each.
    let code = unsafe {
        flexkin_loop_sensor_observe(s, 1000.0, w.as_ptr(), z.as_ptr(), r.as_ptr(), f.as_ptr())
    };
    assert_eq!(code, FLEXKIN_STATUS_OK, "{}", last_error());
    // SAFETY: valid pointers.
    let code = unsafe {
        flexkin_loop_sensor_amplitude_variances(s, &reading, quantum, 0.0, out.as_mut_ptr())
    };
    assert_eq!(code, FLEXKIN_STATUS_INVALID_ARGUMENT);
    assert!(last_error().contains("observe"), "{}", last_error());
    // SAFETY: live handle, freed once.
    unsafe { flexkin_loop_sensor_free(s) };
}

/// The header sent C users of the IMU arrangements to the Rust-only `rotation_vector_rates`
/// (found by a probe of the C ABI); the C ABI has it now: the core's values bit for bit, and
/// nulls, NaN and `|ρ| ≥ 3` refused by name.
#[test]
fn rotation_vector_rates_are_the_cores() {
    let (rho, w, wd) = ([0.02, -0.01, 0.3], [0.5, -1.0, 2.0], [10.0, 3.0, -4.0]);
    let (mut a, mut b) = ([0.0; 3], [0.0; 3]);
    // SAFETY: valid pointers.
    let code = unsafe { flexkin_rotation_vector_rates(&rho, &w, &wd, &mut a, &mut b) };
    assert_eq!(code, FLEXKIN_STATUS_OK);
    assert_eq!(
        (a, b),
        flexkin::imu::rotation_vector_rates(rho, w, wd).unwrap()
    );
    // SAFETY: a null input.
    let code =
        unsafe { flexkin_rotation_vector_rates(&rho, std::ptr::null(), &wd, &mut a, &mut b) };
    assert_eq!(code, FLEXKIN_STATUS_NULL_POINTER);
    assert!(last_error().contains("omega_body"), "{}", last_error());
    // SAFETY: valid pointers.
    let code =
        unsafe { flexkin_rotation_vector_rates(&[f64::NAN, 0.0, 0.0], &w, &wd, &mut a, &mut b) };
    assert_eq!(code, FLEXKIN_STATUS_NON_FINITE);
    // SAFETY: valid pointers.
    let code = unsafe { flexkin_rotation_vector_rates(&[3.1, 0.0, 0.0], &w, &wd, &mut a, &mut b) };
    assert_eq!(code, FLEXKIN_STATUS_INVALID_ARGUMENT, "{}", last_error());
}
