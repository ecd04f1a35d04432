//! The study layer behind the `flexkin` command: the paper reproduction (`reproduce`) and its
//! studies, built on the evaluation layer (`flexkin-eval`: the virtual sensors run on
//! reference-simulator records, error metrics of docs/design.md §5).
//!
//! Layers, each importing only those above it: `plot` → `plan` → `summary` → `studies` →
//! `reproduce` (docs/architecture.md).
#![warn(missing_docs)]

pub mod plan;
pub mod plot;
pub mod reproduce;
pub mod studies;
pub mod summary;
