//! # flexkin — kinematic virtual sensor for flexible links
//!
//! Implements (and extends) Bengoa et al., *Virtual Sensor for Kinematic Estimation of Flexible
//! Links in Parallel Robots*, Sensors 2017, 17, 1934. `docs/design.md` (shared with the project) fixes
//! the paper's misprints and defines every quantity; this crate follows it.
//!
//! | module | what it holds | `no_std` |
//! |---|---|---|
//! | [`fem`] | Euler–Bernoulli Hermite beam elements, assembly, end masses, boundary conditions | no (std) |
//! | [`modal`] | generalised symmetric eigen solve `K X = ω² M X` (dense and banded) | no (std) |
//! | [`estimator`] | the virtual sensor: offline gain design (std) and the online step (no_std) | online part |
//! | [`encoder`] | encoder quantisation model, online differentiator, resolution requirements | yes |
//! | [`delta`] | Delta robot kinematics, rigid and flexible (paper eq. 41–42) | yes |
//! | [`online`] | the one per-sample convention (`step(&mut self, input) -> Result<Output, Error>`) of every online part | yes |
//! | [`closed_loop`] | the closed-loop sensor: loop closure with pinned-pinned link modes from real joint readings (arrangements A, A′, B, C, D, E) | yes |
//! | [`imu`] | the platform IMU of arrangements D and E: gyroscope model, attitude, rotation-vector rates | yes |
//!
//! Units are SI throughout (m, rad, s, kg, N). Nodal DOF layout of a link with nodes `j = 0..=n`
//! (node 0 at the root, `x_j` measured from the root along the undeformed link): DOF `2j` is the
//! transverse deflection `w_j` (m, along the link frame's +z), DOF `2j + 1` the slope `θ_j` (rad,
//! `dw/dx`, positive when the deflection grows toward the tip).
#![cfg_attr(not(feature = "std"), no_std)]
#![warn(missing_docs)]

#[cfg(feature = "std")]
extern crate std;

pub mod closed_loop;
pub mod delta;
pub mod encoder;
pub mod estimator;
#[cfg(feature = "std")]
pub mod fem;
pub mod imu;
mod math;
#[cfg(feature = "std")]
pub mod modal;
mod name;
pub mod online;

pub use name::UnknownName;
