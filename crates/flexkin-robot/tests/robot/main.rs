//! Integration tests of the robot file: the paper's robot against the core's and the simulator's
//! own presets and against Euler–Bernoulli, other robots, and one bad file per class of mistake.
//!
//! One test binary for the crate; a module per area.

mod bad_files;
mod differentiators;
mod paper;
mod simulator;

/// The example robot files, as shipped.
pub const PAPER: &str = include_str!("../../../../examples/robot/paper.toml");
/// The paper's robot with other dimensions and 2-platen links.
pub const TWO_PLATEN: &str = include_str!("../../../../examples/robot/two_platen.toml");
