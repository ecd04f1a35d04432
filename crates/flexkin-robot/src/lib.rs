//! # flexkin-robot — the robot file
//!
//! One file, `robot.toml`, describes a user's Delta for both the sensor (the core, `flexkin`) and
//! the reference simulator (`flexkin-sim`): [`Robot::from_path`] reads it, checks every value and
//! turns it into the core's types ([`flexkin::delta::DeltaGeometry`], the FEM link and its
//! [`flexkin::modal::ModalModel`], [`flexkin::closed_loop::LinkShape`] /
//! [`flexkin::closed_loop::LoopSensor`], [`flexkin::encoder::Encoder`] and the differentiators);
//! [`Robot::delta_config`] / [`Robot::run_from_path`] write the same robot into the simulator's
//! own [`flexkin_sim::DeltaConfig`], so a simulation and an estimate of one robot file cannot
//! drift apart. [`Robot::check`] is the derived model `flexkin robot check` prints.
//!
//! This crate holds no physics: it parses, validates and calls the core. It is a crate of its own
//! because the core is `no_std` and must not depend on toml, and because the command line, the
//! Python bindings and later adapters all need the same reader.
//!
//! # Errors
//!
//! Every mistake in a file is one [`RobotError::File`] naming the key as a dotted path
//! (`link.thickness`, `channels[1].counts_per_rev`), its line and column (from toml's spans; for
//! a missing key, the table that lacks it) and the [`ErrorKind`]; it displays as
//! `robot.toml:12:1: link.thickness: invalid value: must be finite and > 0 m (got -0.003)`.
//! Unknown keys are refused everywhere (`deny_unknown_fields`).
//!
//! # Schema `flexkin.robot/1`
//!
//! Units are SI (m, kg, s, rad, Pa). `?` marks an optional key with its default.
//!
//! | key | meaning |
//! |---|---|
//! | `schema` | `"flexkin.robot/1"` |
//! | `name` ? | free text |
//! | **`[geometry]`** | the Delta (docs/design.md §3) |
//! | `base_radius` | `a`: motor axis distance from the base centre, m, > 0 |
//! | `upper_arm_length` | `L`, m, > 0 |
//! | `platform_radius` | `r`: platform joint distance from the TCP, m, > 0 |
//! | `beta` ? | arm angles `[β₁, β₂, β₃]` about world z from world x, rad, pairwise distinct; default `[0, 2π/3, 4π/3]` (the simulator builds only these) |
//! | `motor_range` ? | `[min, max]` motor angles the robot uses, rad, in (−π, π); default `[-0.5, 0.5]`; the robot must assemble at its middle, `robot check`'s grid spans it |
//! | **`[link]`** | the lower link, the same on all three arms |
//! | `length` | `l_T`, m, > 0 (the core's lower-arm length) |
//! | `width`, `thickness`, `youngs_modulus`, `density` | the rectangular section of one platen (thickness along the bending direction), m, m, Pa, kg/m³ — or instead: |
//! | `ei`, `rho_a` | bending stiffness and mass per length of one platen, N m², kg/m (the sensor only: the simulator needs the section) |
//! | `platens` ? | identical platens side by side, 1 or 2 (default 1); `EI` and `ρA` scale with it |
//! | `boundary` ? | the modal model's boundary conditions, root first: `pinned-pinned` (default; the closed loop's, docs/design.md §6: the sensor then uses the exact pinned-pinned shapes), `clamped-free`, `clamped-pinned`, `clamped-clamped`, `free-free`, `pinned-free` (the sensor then uses the FEM shapes) |
//! | `elements` ? | Hermite elements of the FEM model, 1..=200 (default 10) |
//! | **`[masses]`** | rigid bodies (the simulator's) |
//! | `upper_arm`, `upper_arm_inertia` | kg; principal inertia `[xx, yy, zz]` about its centre of mass in the arm frame, kg m² |
//! | `platform`, `platform_inertia` | kg; principal inertia about the TCP in world axes, kg m² |
//! | `joint_cross` ?, `joint_cross_inertia` ? | the simulator's universal-joint crosses, kg (1e-3), kg m² (1e-6) |
//! | **`[sensor]`** | the closed-loop sensor |
//! | `arrangement` | `platform-joint` (A), `platform-and-elbow` (B), `root-tangent-slope` (C), or the letter (the core's names) |
//! | `modes` | modes per link, 1 or 2 (2 only with B) |
//! | `sample_rate` | every channel's sample rate, Hz (also the simulator's recording rate) |
//! | **`[differentiator]`** | rate and acceleration from counts |
//! | `type` | `savitzky-golay` or `modal-kalman` |
//! | `window`, `order`, `lag` ? | Savitzky–Golay: samples, 2..=4, samples (default `(window − 1)/2`, centred) |
//! | `accel_noise`, `zeta` ?, `noise_counts` ? | modal Kalman: one acceleration-noise intensity per oscillator (rad s^-3/2; oscillator 0 the rigid motion, ω = 0, oscillator k the link's flexible mode k), the link modes' damping ratio (0), the encoder noise in counts (0) |
//! | **`[[channels]]`** | one per joint the arrangement reads on each link (motor and platform for A, plus elbow for B; motor and tip slope for C), each exactly once |
//! | `name` | unique; the channel's column in a log (not `t`, no comma, no leading or trailing spaces) |
//! | `reading` | `motor`, `platform`, `elbow`, `tip_slope` |
//! | `link` | 1, 2 or 3 (the simulator's `l1_…` columns) |
//! | `counts_per_rev` | encoder resolution, 2 ..= 2^40 |
//! | `zero_offset` ? | the angle at zero counts, rad (0) |
//! | `direction` ? | 1 when counts grow with the model's angle, −1 against it (1) |
//!
//! The model's angle of a reading is `zero_offset + direction · counts · 2π / counts_per_rev`
//! ([`ChannelSpec::angle`]). `examples/robot/paper.toml` is the paper's robot in this schema.
#![warn(missing_docs)]

mod channel;
mod check;
mod error;
mod locate;
mod log;
mod model;
mod schema;
mod sim;

pub use channel::{ModelSample, RobotDifferentiator};
pub use check::{Check, Reachability};
pub use error::{ErrorKind, RobotError};
pub use locate::KeyPath;
pub use log::{
    ESTIMATE_COLUMNS, EstimateRow, EstimateStats, LogError, LogEstimator, LogOptions, LogReader,
    LogRow, LogUnits, MAX_HELD_MESSAGES, MAX_JOINT_SPEED, TIME_TOLERANCE, estimate_columns,
};
pub use model::{
    ChannelSpec, ChannelTiming, DEFAULT_ELEMENTS, DEFAULT_MOTOR_RANGE, DifferentiatorSpec,
    LinkModel, LinkSection, MAX_ELEMENTS, MAX_OSCILLATORS, Masses, Robot, SCHEMA, Sensor,
    reading_name, readings_of,
};
pub use sim::ROBOT_KEYS;
