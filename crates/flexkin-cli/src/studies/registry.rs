//! Every study of `reproduce`, in report order, and the selection by name (`--only`).

use crate::evaluation::StudyError;
use crate::studies::bc::Boundaries;
use crate::studies::closed_loop::ClosedLoop;
use crate::studies::encoders::Encoders;
use crate::studies::gravity_off::GravityOff;
use crate::studies::headline::Headline;
use crate::studies::hub::Hub;
use crate::studies::mismatch::ModelMismatch;
use crate::studies::quasi_static::QuasiStatic;
use crate::studies::study::Study;
use crate::studies::sweep::Sweep;

/// Every study, in the order of the report.
pub const ALL: [&dyn Study; 9] = [
    &Headline,
    &GravityOff,
    &QuasiStatic,
    &ClosedLoop,
    &ModelMismatch,
    &Boundaries,
    &Hub,
    &Encoders,
    &Sweep,
];

/// The names `--only` accepts, in report order.
pub fn names() -> Vec<&'static str> {
    ALL.iter().map(|s| s.name()).collect()
}

/// The studies named in `only` (every study for `None`), in report order; an unknown name is an
/// error that lists the known ones.
pub fn select(only: Option<&[String]>) -> Result<Vec<&'static dyn Study>, StudyError> {
    let Some(only) = only else {
        return Ok(ALL.to_vec());
    };
    if only.is_empty() {
        return Err(StudyError(format!(
            "--only: name at least one study of {}",
            names().join(", ")
        )));
    }
    for n in only {
        if !ALL.iter().any(|s| s.name() == n) {
            return Err(StudyError(format!(
                "--only: unknown study '{n}' (known: {})",
                names().join(", ")
            )));
        }
    }
    Ok(ALL
        .iter()
        .copied()
        .filter(|s| only.iter().any(|n| n == s.name()))
        .collect())
}
