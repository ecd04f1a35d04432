//! The study layer behind the `flexkin` command: error metrics (docs/design.md §5), the virtual
//! sensor evaluated on reference-simulator records, and the paper reproduction (`reproduce`).
//!
//! It joins the core crate (estimator, kinematics) and the simulator, which know nothing of each
//! other.
#![warn(missing_docs)]

pub mod closed_loop;
pub mod metrics;
pub mod mismatch;
pub mod plot;
pub mod quasi_static;
pub mod reproduce;
pub mod study;
