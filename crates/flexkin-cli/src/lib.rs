//! The study layer behind the `flexkin` command: error metrics (docs/design.md §5), the virtual
//! sensor evaluated on reference-simulator records, and the paper reproduction (`reproduce`).
//!
//! It joins the core crate (estimator, kinematics) and the simulator, which know nothing of each
//! other. Layers, each importing only those above it: `metrics`, `plot` → `evaluation`,
//! `closed_loop` → `plan` → `summary` → `studies` → `reproduce` (docs/architecture.md).
#![warn(missing_docs)]

pub mod closed_loop;
pub mod evaluation;
pub mod metrics;
pub mod plan;
pub mod plot;
pub mod reproduce;
pub mod studies;
pub mod summary;
