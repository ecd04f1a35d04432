//! Prescribed motion of a kinematic multibody joint, with the inertial load it puts on the
//! multibody (the one mechanism behind the hub-driven link and the Delta's three motors).
//!
//! Rapier 0.36 integrates a kinematic multibody DOF with whatever velocity the user writes into
//! it, and solves the free DOFs from `M_ff a_f = f_f − (velocity-product terms)`: its mass
//! matrices are dimensioned on the non-kinematic DOFs only (`Multibody::update_mass_matrix`
//! removes the kinematic rows and columns), so the coupling column `M_fk` never multiplies the
//! kinematic DOF's acceleration. Overwriting the motor's velocity therefore drags the bodies
//! behind it along rigidly — their relative coordinates do not feel the prescribed acceleration,
//! and a link carried by the motor is not bent by its own inertia (see `crates/flexkin-sim/README.md`,
//! "What rapier does").
//!
//! The missing generalized force is `−M[:, k] q̈_k`. It is applied here as body loads: every body
//! `b` of the multibody gets
//!
//! `F_b = −m_b J_b,v[:, k] q̈_k`,  `τ_b = −I_b J_b,ω[:, k] q̈_k`
//!
//! (`J_b` the body Jacobian of its centre-of-mass velocity and angular velocity, `I_b` its world
//! inertia), whose generalized force is `−Σ_b J_bᵀ M_b J_b[:, k] q̈_k = −M[:, k] q̈_k` exactly.
//! `q̈_k` is the discrete acceleration at the step's midpoint, `(v_next − v_old) / 2dt` (the mean
//! of the jump written at this step's start and of the next one), so the loads are centred on
//! the step they act over (second order in `dt`) and their impulses sum to the velocity change. The velocity-product
//! terms of the prescribed motion (centrifugal, Coriolis, gyroscopic) need nothing: rapier's
//! recursion forms them from the actual body velocities, the kinematic DOF's included.
//!
//! The motor angle stays exact: the velocity written is `(q_target(t + dt) − q) / dt`, so the
//! coordinate lands on the target at the end of the step to round-off.

use rapier3d_f64::prelude::*;

use crate::glam::DVec3;

/// A kinematic single-DOF multibody joint whose coordinate is prescribed.
#[derive(Clone, Copy, Debug)]
pub(crate) struct PrescribedJoint {
    /// The kinematic joint.
    pub joint: MultibodyJointHandle,
    /// Joint axis index (rapier's `JointAxis` as usize: 3 = AngX for a revolute).
    pub axis: usize,
}

impl PrescribedJoint {
    /// Writes the velocity that takes the joint to `target` at `t + dt` and adds the inertial
    /// loads of the prescribed acceleration over the step to every body of the joint's
    /// multibody (module docs); `next_target` is the coordinate at `t + 2 dt`. Forces are
    /// *added*: the caller resets the user forces once per step before any load is applied.
    /// Returns the discrete acceleration `q̈` used, rad/s².
    pub fn drive(&self, world: &mut PhysicsWorld, target: f64, next_target: f64, dt: f64) -> f64 {
        let PhysicsWorld {
            bodies,
            multibody_joints,
            ..
        } = world;
        let Some((mb, id)) = multibody_joints.get_mut(self.joint) else {
            return 0.0;
        };
        let Some(link) = mb.link(id) else {
            return 0.0;
        };
        let k = link.assembly_id();
        let q = link.joint().coords()[self.axis];
        let v_old = mb.generalized_velocity()[k];
        let v_new = (target - q) / dt;
        mb.generalized_velocity_mut()[k] = v_new;
        // The velocity written jumps at the step's start, but the loads act over the whole step
        // (rapier sub-steps it): held at the jump's `(v_new − v_old)/dt`, the acceleration of
        // `t`, they would lag the motion by half a step — a first-order error in `dt` (15 % of
        // the paper run's tip-deflection rate at dt = 0.2 ms). The acceleration of the step's
        // midpoint, the mean of this jump's and the next one's, is second order; the impulses
        // still sum to the velocity change.
        let v_next = (next_target - target) / dt;
        let acc = (v_next - v_old) / (2.0 * dt);
        // The body Jacobians at the current configuration (forward kinematics refreshes them).
        mb.forward_kinematics(bodies, false);
        for lid in 0..mb.num_links() {
            let Some(h) = mb.link(lid).map(|l| l.rigid_body_handle()) else {
                continue;
            };
            let jac = mb.body_jacobian(lid);
            let lin = DVec3::new(jac[(0, k)], jac[(1, k)], jac[(2, k)]) * acc;
            let ang = DVec3::new(jac[(3, k)], jac[(4, k)], jac[(5, k)]) * acc;
            let rb = &mut bodies[h];
            if !rb.is_dynamic() {
                continue;
            }
            let force = -rb.mass() * lin;
            let torque = -world_inertia_times(rb, ang);
            rb.add_force(force, false);
            rb.add_torque(torque, false);
        }
        acc
    }
}

/// `I w` with `I` the body's inertia about its centre of mass in world axes.
pub(crate) fn world_inertia_times(rb: &RigidBody, w: DVec3) -> DVec3 {
    let mp = &rb.mass_properties().local_mprops;
    let frame = *rb.rotation() * mp.principal_inertia_local_frame;
    let i = mp.principal_inertia();
    frame * (i * (frame.inverse() * w))
}

/// Clears the user forces and torques of every body, before a step's loads are added.
pub(crate) fn reset_user_forces(world: &mut PhysicsWorld) {
    for (_, rb) in world.bodies.iter_mut() {
        rb.reset_forces(false);
        rb.reset_torques(false);
    }
}
