//! The studies of `reproduce`, one file each; each declares the runs it needs and turns their
//! records into its typed summary part and report section (`study::Study`).

mod bc;
mod closed_loop;
mod encoders;
mod files;
mod gravity_off;
mod headline;
mod hub;
mod mismatch;
mod quasi_static;
mod registry;
mod report;
mod sensor_guide;
mod study;
mod sweep;

pub use bc::{BOUNDARIES, BoundaryStudy};
pub use closed_loop::ClosedLoopStudy;
pub use encoders::EncoderStudy;
pub use files::{save_run, write_atomic};
pub use gravity_off::GravityOffStudy;
pub use headline::HeadlineStudy;
pub use hub::HubStudy;
pub use mismatch::{DURATION as MISMATCH_DURATION, MismatchStudy, robots as mismatch_robots};
pub use quasi_static::{
    BOUND as QUASI_STATIC_BOUND, INSTANTS as QUASI_STATIC_INSTANTS, QuasiStaticStudy,
};
pub use registry::{ALL, names, select};
pub use report::{describe_reference, link_rows, pct, tcp_line, tcp_rows};
pub use sensor_guide::{GUIDE_COUNTS, SensorGuideStudy, recommend, sensors_needed};
pub use study::{Context, RunError, Study, StudyOutput};
pub use sweep::SweepStudy;
