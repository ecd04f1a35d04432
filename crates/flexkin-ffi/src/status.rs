//! Status codes, their messages, and the calling thread's last error in a fixed buffer (no
//! allocation on the failure path either).

use core::cell::RefCell;
use core::ffi::c_char;
use core::fmt::Write;

use flexkin::closed_loop::LoopError;
use flexkin::delta::DeltaError;

/// Result code of every function: 0 on success, a `FLEXKIN_STATUS_*` value otherwise.
pub type FlexkinStatus = i32;

/// Success.
pub const FLEXKIN_STATUS_OK: FlexkinStatus = 0;
/// A required pointer argument was null.
pub const FLEXKIN_STATUS_NULL_POINTER: FlexkinStatus = 1;
/// A parameter is out of range or inconsistent (the message names it).
pub const FLEXKIN_STATUS_INVALID_ARGUMENT: FlexkinStatus = 2;
/// A reading, rate or acceleration is NaN or infinite (the message names it).
pub const FLEXKIN_STATUS_NON_FINITE: FlexkinStatus = 3;
/// The loop closure's Newton iteration did not converge.
pub const FLEXKIN_STATUS_NOT_CONVERGED: FlexkinStatus = 4;
/// The linearised loop closure is singular (or the sensor set does not observe a mode here).
pub const FLEXKIN_STATUS_SINGULAR: FlexkinStatus = 5;
/// The pose is out of the workspace (rigid start, or the flexible direct kinematics).
pub const FLEXKIN_STATUS_UNREACHABLE: FlexkinStatus = 6;
/// The readings do not fit the predicted state (an encoder fault or a motion the model
/// cannot follow).
pub const FLEXKIN_STATUS_INCONSISTENT: FlexkinStatus = 7;
/// The solution jumped to another branch of the loop closure.
pub const FLEXKIN_STATUS_BRANCH_JUMP: FlexkinStatus = 8;
/// The arrangement cannot determine this many modes.
pub const FLEXKIN_STATUS_UNDERDETERMINED: FlexkinStatus = 9;
/// A panic inside the library was caught at the boundary (a bug: please report it).
pub const FLEXKIN_STATUS_PANIC: FlexkinStatus = 10;
/// A link bent beyond the model's range: a closed-loop solution beyond the mode model's range
/// (another branch of the loop closure, not a bent link), or a paper-sensor deflection of the
/// link length or more.
pub const FLEXKIN_STATUS_OUT_OF_RANGE: FlexkinStatus = 11;
/// Any other failure.
pub const FLEXKIN_STATUS_OTHER: FlexkinStatus = 99;

/// Sample status of a loop-sensor cycle: solved, checked against the prediction, well
/// conditioned.
pub const FLEXKIN_SAMPLE_OK: i32 = 0;
/// Solved and well conditioned, without a prediction to check it against (first cycles).
pub const FLEXKIN_SAMPLE_UNCHECKED: i32 = 1;
/// Solved, but the loop Jacobian is ill-conditioned: the estimate may be poorly determined.
pub const FLEXKIN_SAMPLE_ILL_CONDITIONED: i32 = 2;
/// The cycle failed; the output holds the last good estimate (`held_error` says why).
pub const FLEXKIN_SAMPLE_HELD: i32 = 3;

/// The code of a loop-sensor error.
pub(crate) fn loop_code(e: &LoopError) -> FlexkinStatus {
    match e {
        LoopError::InvalidParameter { .. } => FLEXKIN_STATUS_INVALID_ARGUMENT,
        LoopError::Underdetermined { .. } => FLEXKIN_STATUS_UNDERDETERMINED,
        LoopError::NonFinite { .. } => FLEXKIN_STATUS_NON_FINITE,
        LoopError::NotConverged { .. } => FLEXKIN_STATUS_NOT_CONVERGED,
        LoopError::Inconsistent { .. } => FLEXKIN_STATUS_INCONSISTENT,
        LoopError::BranchJump { .. } => FLEXKIN_STATUS_BRANCH_JUMP,
        LoopError::Singular => FLEXKIN_STATUS_SINGULAR,
        LoopError::OutOfRange { .. } => FLEXKIN_STATUS_OUT_OF_RANGE,
        LoopError::Kinematics(d) => delta_code(d),
        #[allow(unreachable_patterns)]
        _ => FLEXKIN_STATUS_OTHER,
    }
}

/// The code of a kinematics error.
pub(crate) fn delta_code(e: &DeltaError) -> FlexkinStatus {
    match e {
        DeltaError::NonFinite { .. } => FLEXKIN_STATUS_NON_FINITE,
        DeltaError::InvalidGeometry { .. } | DeltaError::InvalidOption { .. } => {
            FLEXKIN_STATUS_INVALID_ARGUMENT
        }
        DeltaError::Unreachable { .. } | DeltaError::NoIntersection => FLEXKIN_STATUS_UNREACHABLE,
        DeltaError::DeflectionTooLarge { .. } => FLEXKIN_STATUS_OUT_OF_RANGE,
        DeltaError::Singular { .. } => FLEXKIN_STATUS_SINGULAR,
        DeltaError::NotConverged { .. } => FLEXKIN_STATUS_NOT_CONVERGED,
        _ => FLEXKIN_STATUS_OTHER,
    }
}

const LAST_ERROR_BYTES: usize = 512;

/// A fixed buffer the last error's text is formatted into (truncated at a char boundary).
struct Buffer {
    bytes: [u8; LAST_ERROR_BYTES],
    len: usize,
}

impl Write for Buffer {
    fn write_str(&mut self, s: &str) -> core::fmt::Result {
        for ch in s.chars() {
            let mut tmp = [0u8; 4];
            let b = ch.encode_utf8(&mut tmp).as_bytes();
            if self.len + b.len() >= LAST_ERROR_BYTES {
                return Ok(());
            }
            self.bytes[self.len..self.len + b.len()].copy_from_slice(b);
            self.len += b.len();
        }
        Ok(())
    }
}

std::thread_local! {
    static LAST: RefCell<Buffer> = const {
        RefCell::new(Buffer { bytes: [0; LAST_ERROR_BYTES], len: 0 })
    };
}

/// Records `what: detail` as the calling thread's last error and returns `code`.
pub(crate) fn fail(
    code: FlexkinStatus,
    what: &str,
    detail: &dyn core::fmt::Display,
) -> FlexkinStatus {
    LAST.with(|b| {
        if let Ok(mut b) = b.try_borrow_mut() {
            b.len = 0;
            let _ = write!(b, "{what}: {detail}");
        }
    });
    code
}

/// Runs `f` with panics caught at the boundary.
pub(crate) fn guard(what: &str, f: impl FnOnce() -> FlexkinStatus) -> FlexkinStatus {
    match std::panic::catch_unwind(std::panic::AssertUnwindSafe(f)) {
        Ok(code) => code,
        Err(_) => fail(
            FLEXKIN_STATUS_PANIC,
            what,
            &"a panic was caught at the C boundary",
        ),
    }
}

/// A static, NUL-terminated English name of `status` (never null; unknown codes get
/// "unknown status").
#[unsafe(no_mangle)]
pub extern "C" fn flexkin_status_message(status: FlexkinStatus) -> *const c_char {
    let s: &'static [u8] = match status {
        FLEXKIN_STATUS_OK => b"ok\0",
        FLEXKIN_STATUS_NULL_POINTER => b"a required pointer argument is null\0",
        FLEXKIN_STATUS_INVALID_ARGUMENT => b"a parameter is out of range\0",
        FLEXKIN_STATUS_NON_FINITE => b"an input is NaN or infinite\0",
        FLEXKIN_STATUS_NOT_CONVERGED => b"the loop closure did not converge\0",
        FLEXKIN_STATUS_SINGULAR => b"singular configuration\0",
        FLEXKIN_STATUS_UNREACHABLE => b"pose out of the workspace\0",
        FLEXKIN_STATUS_INCONSISTENT => b"readings inconsistent with the predicted state\0",
        FLEXKIN_STATUS_BRANCH_JUMP => b"the solution jumped to another branch\0",
        FLEXKIN_STATUS_UNDERDETERMINED => b"the arrangement cannot determine this many modes\0",
        FLEXKIN_STATUS_PANIC => b"internal error (panic caught at the boundary)\0",
        FLEXKIN_STATUS_OUT_OF_RANGE => b"a link bent beyond the model's range\0",
        FLEXKIN_STATUS_OTHER => b"other error\0",
        _ => b"unknown status\0",
    };
    s.as_ptr().cast()
}

/// Copies the message of the calling thread's last failed call (NUL-terminated, truncated to
/// fit) into `buf` of `len` bytes and returns the message's length in bytes without the NUL
/// (0 when no call on this thread has failed yet; nothing is written when `buf` is null or
/// `len` is 0). A successful call does not clear it, so read it only after a call returned a
/// failure code; a held sample returns `FLEXKIN_STATUS_OK` and writes no message (its reason
/// is the output's `held_error`).
///
/// # Safety
/// `buf` must be null or point to `len` writable bytes.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn flexkin_last_error_message(buf: *mut c_char, len: usize) -> usize {
    LAST.with(|b| {
        let Ok(b) = b.try_borrow() else { return 0 };
        if !buf.is_null() && len > 0 {
            let n = b.len.min(len - 1);
            // SAFETY: the caller provides `len` writable bytes at `buf`; n + 1 <= len.
            unsafe {
                core::ptr::copy_nonoverlapping(b.bytes.as_ptr(), buf.cast::<u8>(), n);
                *buf.add(n) = 0;
            }
        }
        b.len
    })
}
