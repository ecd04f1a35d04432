//! The reduced-order flexible Delta: a second, independent backend for the Delta scenario
//! (`backend = "reduced"`), built from the same discrete physics as the rapier reference but
//! with each link's chain angles restricted to its first few linear modes.
//!
//! - [`modes`]: the clamped chain's linear modes (the Ritz basis).
//! - [`closure`]: the loop closure — given the motor angles and the three links' shapes, the
//!   passive joint angles and the platform pose, by Newton's method.
//! - [`dynamics`]: Lagrange's equations in the modal coordinates alone (the closure eliminates
//!   every other coordinate), integrated by classical Runge–Kutta.

pub(crate) mod closure;
pub(crate) mod dynamics;
pub(crate) mod modes;

pub(crate) use dynamics::simulate;
