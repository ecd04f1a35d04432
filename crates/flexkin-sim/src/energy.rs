//! Mechanical energy bookkeeping of rigid bodies.

use rapier3d_f64::prelude::*;

use crate::glam::DVec3;

/// Standard gravity in m/s², acting along world −z when enabled.
pub const GRAVITY: f64 = 9.81;

/// A dynamic body with the mass properties the simulator gave it.
#[derive(Clone, Debug)]
pub(crate) struct BodyInfo {
    pub handle: RigidBodyHandle,
    pub mass: f64,
    pub local_com: DVec3,
    /// Principal inertia about the centre of mass, in the body's local axes.
    pub inertia: DVec3,
}

impl BodyInfo {
    pub fn new(handle: RigidBodyHandle, mp: &MassProperties) -> Self {
        BodyInfo {
            handle,
            mass: mp.mass(),
            local_com: mp.local_com,
            inertia: mp.principal_inertia(),
        }
    }

    /// Kinetic energy `½ m |v_c|² + ½ ωᵀ I ω` in J.
    pub fn kinetic(&self, world: &PhysicsWorld) -> f64 {
        let rb = &world.bodies[self.handle];
        let v = rb.linvel();
        let w_local = rb.rotation().inverse() * rb.angvel();
        0.5 * self.mass * v.length_squared() + 0.5 * (self.inertia * w_local).dot(w_local)
    }

    /// Height of the centre of mass (world z) in m.
    pub fn com_z(&self, world: &PhysicsWorld) -> f64 {
        world.bodies[self.handle]
            .position()
            .transform_point(self.local_com)
            .z
    }
}
