//! The evaluation layer: the virtual sensors run on reference-simulator records and compared with
//! the simulator's truth, with the error metrics of docs/design.md §5.
//!
//! It joins the core crate (estimator, kinematics) and the simulator, which know nothing of each
//! other, and is shared by both adapters — the `flexkin` command's studies and the Python
//! package's `flexkin.sweep` — so a study and a sweep compute the same numbers with one code.
//! Layers, each importing only those above it: `metrics` → `evaluation` → `closed_loop`
//! (docs/architecture.md).
#![warn(missing_docs)]

pub mod closed_loop;
pub mod evaluation;
pub mod metrics;
