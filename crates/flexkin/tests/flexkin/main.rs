//! Integration tests of the core crate: FEM, modal analysis, the estimator, encoders and differentiators, Delta kinematics and the closed-loop sensor, each against independent truth.
//!
//! One test binary for the crate (one link, one `target/` entry); a module per area.

mod closed_loop;
mod closed_loop_robust;
mod closed_loop_solvers;
mod delta_diff;
mod delta_errors;
mod delta_flex;
mod delta_fused;
mod delta_rigid;
mod encoder_accuracy;
mod encoder_kalman;
mod encoder_mode_observer;
mod encoder_pipeline;
mod encoder_resolution;
mod encoder_support;
mod estimator_alloc;
mod estimator_errors;
mod estimator_fem;
mod estimator_gains;
mod estimator_support;
mod fem_model;
mod hardening;
mod kernels;
mod modal_analytic;
mod modal_errors;
mod modal_reference_line;
mod modal_tip_mass;
