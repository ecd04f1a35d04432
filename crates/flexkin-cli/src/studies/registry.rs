//! Every study of `reproduce`, in report order, and the selection by name (`--only`).

use crate::studies::bc::BoundaryStudy;
use crate::studies::closed_loop::ClosedLoopStudy;
use crate::studies::encoders::EncoderStudy;
use crate::studies::gravity_off::GravityOffStudy;
use crate::studies::headline::HeadlineStudy;
use crate::studies::hub::HubStudy;
use crate::studies::mismatch::MismatchStudy;
use crate::studies::quasi_static::QuasiStaticStudy;
use crate::studies::sensor_guide::SensorGuideStudy;
use crate::studies::study::Study;
use crate::studies::sweep::SweepStudy;
use flexkin_eval::evaluation::StudyError;

/// Every study, in the order of the report.
pub const ALL: [&dyn Study; 10] = [
    &HeadlineStudy,
    &GravityOffStudy,
    &QuasiStaticStudy,
    &ClosedLoopStudy,
    &SensorGuideStudy,
    &MismatchStudy,
    &BoundaryStudy,
    &HubStudy,
    &EncoderStudy,
    &SweepStudy,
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
