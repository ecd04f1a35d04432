//! Cross-crate regression tests: the core checked against the simulator.
//!
//! One test binary for the crate (one link, one `target/` entry); a module per area.

mod layering;
mod sim_vs_fem;
