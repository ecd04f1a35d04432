//! `flexkin reproduce`: the paper's validation (§4) run end to end against the reference
//! simulator, and the studies the paper does not make (docs/design.md §6); the studies live in
//! `crate::studies`, this module only drives them.

mod driver;
mod pool;

pub use crate::plan::Options;
pub use driver::{Outcome, plan, run, simulated_seconds};
pub use pool::parallel_map;
