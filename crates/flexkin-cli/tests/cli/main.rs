//! Integration tests of the `flexkin` command and its study layer.
//!
//! One test binary for the crate (one link, one `target/` entry); a module per area.

mod estimate_cli;
mod hardening_cli;
mod reproduce_short;
mod robot_cli;
mod simulate_cli;
mod support;
