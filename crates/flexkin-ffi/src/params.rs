//! The plain-data structs a C caller fills: the robot's dimensions and one set of joint
//! readings.

use flexkin::closed_loop::{Arrangement, JointReadings};
use flexkin::delta::DeltaGeometry;

use crate::status::{FLEXKIN_STATUS_INVALID_ARGUMENT, FlexkinStatus, delta_code, fail};

/// One platform-joint encoder per link (`φ_i`), the paper's placement (arrangement A).
pub const FLEXKIN_ARRANGEMENT_PLATFORM_JOINT: u32 = 0;
/// Platform-joint and elbow encoders per link (`φ_i`, `q_na,i`) (arrangement B).
pub const FLEXKIN_ARRANGEMENT_PLATFORM_AND_ELBOW: u32 = 1;
/// The root-tangent tip slope `θ_i` per link, the paper's idealised input (arrangement C).
pub const FLEXKIN_ARRANGEMENT_ROOT_TANGENT_SLOPE: u32 = 2;
/// One elbow encoder per link (`q_na,i`), mounted near the base (arrangement A′; one mode).
pub const FLEXKIN_ARRANGEMENT_ELBOW: u32 = 3;
/// One platform-joint encoder per link (`φ_i`) and a platform IMU's attitude
/// (`platform_rotation`) (arrangement D; one mode, least squares, or two).
pub const FLEXKIN_ARRANGEMENT_PLATFORM_JOINT_AND_IMU: u32 = 4;
/// The motor encoders and a platform IMU's attitude only (arrangement E; one mode; singular
/// with the TCP on the robot's axis, where bending does not tilt the platform).
pub const FLEXKIN_ARRANGEMENT_IMU: u32 = 5;

/// The Delta robot's dimensions (docs/design.md §3), m and rad.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FlexkinDeltaParams {
    /// Base radius `|a_i|`, m.
    pub base_radius: f64,
    /// Upper (motor) arm length `L`, m.
    pub upper_arm_length: f64,
    /// Lower (flexible) link length `l_T`, m.
    pub lower_arm_length: f64,
    /// Platform radius `|d_i|`, m.
    pub platform_radius: f64,
    /// Arm angles `β_i` about the world z axis, rad (the paper: 0, 2π/3, 4π/3).
    pub arm_angles: [f64; 3],
}

/// One value per link of what the robot measures (or their rates / accelerations), rad
/// (rad/s, rad/s²). Only the fields the arrangement uses are read.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct FlexkinReadings {
    /// Motor angles `q_a,i` (always used).
    pub motor: [f64; 3],
    /// Platform-joint angles `φ_i` about the arm's y (arrangements A, B, D).
    pub platform: [f64; 3],
    /// Elbow angles `q_na,i` (arrangements B, A′).
    pub elbow: [f64; 3],
    /// Root-tangent tip slopes `θ_i` (arrangement C).
    pub tip_slope: [f64; 3],
    /// The platform's rotation vector `ρ` (rad, world frame) from the platform IMU's attitude
    /// (arrangements D, E); its rate and acceleration are `ρ̇`, `ρ̈`, not the gyro's body rate
    /// (`flexkin_rotation_vector_rates` converts).
    pub platform_rotation: [f64; 3],
}

impl From<&FlexkinReadings> for JointReadings {
    fn from(r: &FlexkinReadings) -> Self {
        JointReadings {
            motor: r.motor,
            platform: r.platform,
            elbow: r.elbow,
            tip_slope: r.tip_slope,
            platform_rotation: r.platform_rotation,
        }
    }
}

/// The core's kinematics for `p`, or the failure recorded.
pub(crate) fn geometry(p: &FlexkinDeltaParams) -> Result<DeltaGeometry, FlexkinStatus> {
    DeltaGeometry::new(
        p.base_radius,
        p.upper_arm_length,
        p.lower_arm_length,
        p.platform_radius,
        p.arm_angles,
    )
    .map_err(|e| fail(delta_code(&e), "params", &e))
}

/// The arrangement of a `FLEXKIN_ARRANGEMENT_*` code.
pub(crate) fn arrangement(code: u32) -> Result<Arrangement, FlexkinStatus> {
    match code {
        FLEXKIN_ARRANGEMENT_PLATFORM_JOINT => Ok(Arrangement::PlatformJoint),
        FLEXKIN_ARRANGEMENT_PLATFORM_AND_ELBOW => Ok(Arrangement::PlatformAndElbow),
        FLEXKIN_ARRANGEMENT_ROOT_TANGENT_SLOPE => Ok(Arrangement::RootTangentSlope),
        FLEXKIN_ARRANGEMENT_ELBOW => Ok(Arrangement::Elbow),
        FLEXKIN_ARRANGEMENT_PLATFORM_JOINT_AND_IMU => Ok(Arrangement::PlatformJointAndImu),
        FLEXKIN_ARRANGEMENT_IMU => Ok(Arrangement::Imu),
        _ => Err(fail(
            FLEXKIN_STATUS_INVALID_ARGUMENT,
            "arrangement",
            &format_args!("{code} is not a FLEXKIN_ARRANGEMENT_* value (0 to 5)"),
        )),
    }
}
