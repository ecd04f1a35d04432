//! Integration tests of the reference simulator: statics, dynamics, drives, the reduced backend and the hardening of its inputs, each opening with the physics it checks.
//!
//! One test binary for the crate (one link, one `target/` entry); a module per area.

mod bad_config;
mod cantilever;
mod common;
mod delta;
mod hardening_sim;
mod hub_and_output;
mod hub_inertial_load;
mod imu;
mod prescribed_drive;
mod quasi_static;
mod recorded_rates;
mod reduced;
mod reduced_singular;
