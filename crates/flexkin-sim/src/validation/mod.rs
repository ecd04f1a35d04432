//! The reference's self-checks that need more than one run: the d'Alembert quasi-static
//! solution of the Delta and the zero-phase low-pass it is compared through.

mod lowpass;
mod quasi_static;

pub use lowpass::lowpass_zero_phase;
pub use quasi_static::{
    QuasiStatic, QuasiStaticCheck, QuasiStaticOptions, QuasiStaticRow, dalembert_check,
    quasi_static,
};
