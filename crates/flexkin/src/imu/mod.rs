//! The platform IMU of arrangements D and E ([`crate::closed_loop::Arrangement`]): a gyroscope
//! model, the attitude integrated from it, and the rotation-vector kinematics that turn the
//! gyroscope's body rate into the rates of the loop's platform rotation vector
//! (docs/design.md §6, "Platform IMU").
//!
//! Everything here is `no_std` and allocation-free.
//!
//! | file | what |
//! |---|---|
//! | `error.rs` | [`ImuError`] |
//! | `rotation.rs` | [`rotation_vector_rates`], [`body_rate`]: `ρ̇, ρ̈` from `ω_b, ω̇_b` and back |
//! | `gyro.rs` | [`Gyro`]: a 3-axis rate gyroscope with white noise and a constant bias |
//! | `attitude.rs` | [`GyroAttitude`]: the platform's rotation integrated from gyro samples, with a bias calibrated at rest |
//! | `channel.rs` | [`ImuChannel`], [`ImuSample`]: one gyro sample per cycle → the loop's `ρ, ρ̇, ρ̈` |
//!
//! # Frames and signs
//! The platform rotation `R = exp([ρ]×)` maps platform-frame vectors to the world frame; `ρ`
//! (rad) is in the world frame, as [`crate::closed_loop::LoopEstimate::platform_rotation`]. The
//! IMU's axes are the platform's; it reads the platform's angular velocity in its own frame,
//! `ω_b` with `Ṙ = R [ω_b]×` (rad/s), as the reference simulator's `imu_gyro_*` columns.

mod attitude;
mod channel;
mod error;
mod gyro;
mod rotation;

pub use attitude::GyroAttitude;
pub use channel::{ImuChannel, ImuSample};
pub use error::ImuError;
pub use gyro::Gyro;
pub use rotation::{body_rate, rotation_vector_rates};
