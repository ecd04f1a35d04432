//! Single-link scenarios: the clamped cantilever and the hub-driven link.
//!
//! World frame: link root at `(r, 0, 0)` (r = 0 for the cantilever, `hub_radius` for the hub),
//! link along +x, bending in the x–z plane (spring axes along y), gravity along −z. The base
//! frame of docs/design.md §4 is the clamp (cantilever: world; hub: the hub frame, i.e. world rotated
//! by the hub angle about y). The tip-slope encoder reads the tip slope relative to the clamp.
//!
//! The hub-driven link has two formulations of the same dynamics ([`HubDrive`]):
//! - `joint` (default): a kinematic hub joint about world y carries the chain, driven by the
//!   prescribed-motion mechanism of [`crate::drive`] that also drives the Delta's motors — the
//!   velocity written each step plus the inertial loads of its acceleration on every body. (The
//!   velocity alone leaves the chain's relative coordinates untouched, so the hub's acceleration
//!   never reaches the link: with gravity off that link did not bend at all.)
//! - `hub_frame`, the independent cross-check: the clamp fixed and every segment carrying the
//!   exact fictitious loads of the prescribed rotation ω = θ̇ ŷ, α = θ̈ ŷ — Euler `−m α×r`,
//!   centrifugal `−m ω×(ω×r)`, Coriolis `−2m ω×v` at its centre of mass and the Euler torque
//!   `−I_yy θ̈ ŷ` — plus gravity rotated into the hub frame, `Ry(−θ) g`. The motion is planar, so
//!   the gyroscopic cross terms vanish.

use rapier3d_f64::prelude::*;

use crate::chain::{
    self, ChainHandles, ChainLayout, build_chain, chain_state, node_quantities, spring_energy,
};
use crate::config::{CantileverConfig, HubConfig, HubDrive, LinkSpec, Numerics};
use crate::drive::{PrescribedJoint, reset_user_forces};
use crate::energy::{BodyInfo, GRAVITY};
use crate::glam::DVec3;
use crate::record::{ColumnSpec, Columns, quantise, row_writer};
use crate::runner::Scenario;

/// How the root of the single link moves.
#[derive(Clone, Debug)]
pub(crate) enum Root {
    /// Clamped to the fixed world.
    Fixed,
    /// Clamped to a hub turning about world y: `θ(t) = amplitude sin(2π f t)`.
    Hub {
        radius: f64,
        amplitude: f64,
        frequency_hz: f64,
        drive: HubDrive,
    },
}

impl Root {
    /// Prescribed root angle (rad), rate (rad/s) and acceleration (rad/s²) at time `t`.
    fn motion(&self, t: f64) -> (f64, f64, f64) {
        match *self {
            Root::Fixed => (0.0, 0.0, 0.0),
            Root::Hub {
                amplitude,
                frequency_hz,
                ..
            } => {
                let w = std::f64::consts::TAU * frequency_hz;
                let (sn, cs) = (w * t).sin_cos();
                (amplitude * sn, amplitude * w * cs, -amplitude * w * w * sn)
            }
        }
    }
}

/// A built single-link world.
pub(crate) struct SingleLink {
    pub layout: ChainLayout,
    chain: ChainHandles,
    root: Root,
    tip_load: f64,
    nodes: usize,
    counts: u64,
    gravity: bool,
    bodies: Vec<BodyInfo>,
    /// The kinematic hub joint (hub driven by [`HubDrive::Joint`]).
    hub: Option<PrescribedJoint>,
}

/// Parameters common to both single-link scenarios.
pub(crate) struct SingleParams<'a> {
    pub link: &'a LinkSpec,
    pub segments: usize,
    pub damping_ratio: f64,
    pub gravity: bool,
    pub numerics: Numerics,
    pub root: Root,
    pub tip_load: f64,
    pub initial_tip_load: f64,
}

impl SingleParams<'_> {
    pub fn cantilever(c: &CantileverConfig) -> SingleParams<'_> {
        SingleParams {
            link: &c.link,
            segments: c.segments,
            damping_ratio: c.damping_ratio,
            gravity: c.gravity,
            numerics: c.numerics(),
            root: Root::Fixed,
            tip_load: c.tip_load,
            initial_tip_load: c.initial_tip_load,
        }
    }

    pub fn hub(c: &HubConfig) -> SingleParams<'_> {
        SingleParams {
            link: &c.link,
            segments: c.segments,
            damping_ratio: c.damping_ratio,
            gravity: c.gravity,
            numerics: c.numerics(),
            root: Root::Hub {
                radius: c.hub_radius,
                amplitude: c.amplitude,
                frequency_hz: c.frequency_hz,
                drive: c.drive,
            },
            tip_load: 0.0,
            initial_tip_load: 0.0,
        }
    }
}

/// Builds the world of a single-link scenario.
pub(crate) fn build(p: &SingleParams<'_>, world: &mut PhysicsWorld) -> SingleLink {
    let layout = ChainLayout::new(p.link, p.segments, p.damping_ratio);
    let hub_frame = matches!(
        p.root,
        Root::Hub {
            drive: HubDrive::HubFrame,
            ..
        }
    );
    // In the hub frame gravity turns with the hub: it is applied per body in `before_step`.
    world.gravity = if p.gravity && !hub_frame {
        DVec3::new(0.0, 0.0, -GRAVITY)
    } else {
        DVec3::ZERO
    };
    let ground = world.bodies.insert(RigidBodyBuilder::fixed().build());
    let mut bodies = Vec::new();
    let mut hub = None;
    let (root_body, root_frame) = match p.root {
        Root::Fixed => (ground, Pose::IDENTITY),
        Root::Hub {
            radius,
            drive: HubDrive::HubFrame,
            ..
        } => (ground, Pose::from_translation(DVec3::new(radius, 0.0, 0.0))),
        Root::Hub {
            radius,
            drive: HubDrive::Joint,
            ..
        } => {
            // The hub body's own inertia loads only the kinematic DOF: any small value will do.
            let hub_mp = MassProperties::new(DVec3::ZERO, 1.0e-3, DVec3::splat(1.0e-9));
            let h = world.bodies.insert(
                RigidBodyBuilder::dynamic()
                    .can_sleep(false)
                    .additional_mass_properties(hub_mp)
                    .build(),
            );
            let joint = world
                .multibody_joints
                .insert_kinematic(
                    ground,
                    h,
                    chain::revolute(DVec3::ZERO, chain::axis_y(), DVec3::ZERO, chain::axis_y()),
                    true,
                )
                .expect("a hub joint on a fresh ground body is always a valid multibody link");
            hub = Some(PrescribedJoint { joint, axis: 3 });
            (h, Pose::from_translation(DVec3::new(radius, 0.0, 0.0)))
        }
    };
    let chain = build_chain(world, root_body, root_frame, &layout);
    for (j, &h) in chain.bodies.iter().enumerate() {
        bodies.push(BodyInfo::new(h, &layout.seg_mass_props(j + 1)));
    }
    chain::zero_multibody_damping(world, chain.joints[0]);
    chain::set_chain_damping(world, &chain, layout.c);
    // Pluck: the linearised static shape of the chain under a tip load P along +z,
    // q_j = −P (l_T − x_j) l / EI at x_j = (j − ½) l.
    if p.initial_tip_load != 0.0 {
        let ei = p.link.ei();
        if let Some((mb, _)) = world.multibody_joints.get_mut(chain.joints[0]) {
            let mut disp = vec![0.0; mb.ndofs()];
            for (j, &body) in chain.bodies.iter().enumerate() {
                let x = layout.seg_start(j + 1);
                if let Some(link) = mb.links().find(|l| l.rigid_body_handle() == body) {
                    disp[link.assembly_id()] =
                        -p.initial_tip_load * (layout.length - x) * layout.pitch / ei;
                }
            }
            mb.apply_displacements(&disp);
        }
    }
    let s = SingleLink {
        layout,
        chain,
        root: p.root.clone(),
        tip_load: p.tip_load,
        nodes: p.numerics.nodes,
        counts: p.numerics.encoder_counts_per_rev,
        gravity: p.gravity,
        bodies,
        hub,
    };
    if let Some(hub) = s.hub
        && let Some((mb, id)) = world.multibody_joints.get_mut(hub.joint)
        && let Some(idx) = mb.link(id).map(|l| l.assembly_id())
    {
        // Start on the prescribed motion: the hub turning at θ̇(0), the link carried rigidly.
        mb.generalized_velocity_mut()[idx] = s.root.motion(0.0).1;
    }
    sync_poses(world, s.chain.joints[0]);
    sync_velocities(world, s.chain.joints[0]);
    s
}

/// Sets the rigid-body velocities (centre of mass, angular) of the multibody holding `jh` from
/// its generalized velocities through the body Jacobians (rapier does this inside a step; before
/// the first one we do it so that the t = 0 sample and energy are consistent).
pub(crate) fn sync_velocities(world: &mut PhysicsWorld, jh: MultibodyJointHandle) {
    let PhysicsWorld {
        bodies,
        multibody_joints,
        ..
    } = world;
    if let Some((mb, _)) = multibody_joints.get_mut(jh) {
        mb.forward_kinematics(bodies, false);
        let v = mb.generalized_velocity().clone_owned();
        for id in 0..mb.num_links() {
            let vel = mb.body_jacobian(id) * &v;
            if let Some(h) = mb.link(id).map(|l| l.rigid_body_handle()) {
                let rb = &mut bodies[h];
                if rb.is_dynamic() {
                    rb.set_linvel(DVec3::new(vel[0], vel[1], vel[2]), false);
                    rb.set_angvel(DVec3::new(vel[3], vel[4], vel[5]), false);
                }
            }
        }
    }
}

/// Runs forward kinematics of the multibody holding `jh` and moves its rigid bodies there.
pub(crate) fn sync_poses(world: &mut PhysicsWorld, jh: MultibodyJointHandle) {
    let PhysicsWorld {
        bodies,
        multibody_joints,
        colliders,
        ..
    } = world;
    // Mass properties given with `additional_mass_properties` only take effect at the first
    // step; apply them now so the centre-of-mass offsets (and the t = 0 sample) are right.
    let handles: Vec<RigidBodyHandle> = bodies.iter().map(|(h, _)| h).collect();
    for h in handles {
        bodies[h].recompute_mass_properties_from_colliders(colliders);
    }
    if let Some((mb, _)) = multibody_joints.get_mut(jh) {
        mb.forward_kinematics(bodies, false);
        mb.update_rigid_bodies(bodies, true);
    }
}

impl SingleLink {
    /// Loads of the hub frame's rotation on every segment at time `t` (module docs).
    fn apply_hub_loads(&self, world: &mut PhysicsWorld, t: f64) {
        let (theta, omega, alpha) = self.root.motion(t);
        let w = DVec3::new(0.0, omega, 0.0);
        let a = DVec3::new(0.0, alpha, 0.0);
        let (sn, cs) = theta.sin_cos();
        let g = if self.gravity {
            DVec3::new(sn * GRAVITY, 0.0, -cs * GRAVITY)
        } else {
            DVec3::ZERO
        };
        for b in &self.bodies {
            let rb = &mut world.bodies[b.handle];
            let r = rb.center_of_mass();
            let v = rb.linvel();
            let m = b.mass;
            let force = m * g - m * a.cross(r) - m * w.cross(w.cross(r)) - 2.0 * m * w.cross(v);
            // The segment's rotational inertia about the bending (y) axis: its local y is world y.
            let torque = DVec3::new(0.0, -b.inertia.y * alpha, 0.0);
            rb.add_force(force, false);
            rb.add_torque(torque, false);
        }
    }

    /// The world point of the link tip.
    fn tip_point(&self, world: &PhysicsWorld) -> DVec3 {
        let tip = *self.chain.bodies.last().expect("N ≥ 1");
        world.bodies[tip].position().transform_point(DVec3::new(
            self.layout.seg_len(self.layout.n),
            0.0,
            0.0,
        ))
    }
}

impl Scenario for SingleLink {
    fn columns(&self) -> Vec<ColumnSpec> {
        let mut c = Columns::default();
        c.push("t", "s", "simulated time");
        c.push_link("", "", "the clamp", self.nodes);
        c.push(
            "tip_encoder",
            "rad",
            "tip-slope encoder reading (exact): tip tangent relative to the clamp",
        );
        c.push(
            "tip_encoder_quantised",
            "rad",
            format!("tip_encoder rounded to {} counts/rev", self.counts),
        );
        c.push_with_derivatives(
            "hub_angle",
            "rad",
            "hub angle, right-handed about world +y (the hub joint's coordinate: the prescription to round-off)",
        );
        c.push("energy_kinetic", "J", "kinetic energy of the moving bodies");
        c.push("energy_spring", "J", "elastic energy Σ ½ k q²");
        c.push(
            "energy_gravity",
            "J",
            "gravitational potential Σ m g z_com (0 without gravity)",
        );
        c.push("energy", "J", "kinetic + spring + gravity");
        c.specs
    }

    fn before_step(&mut self, world: &mut PhysicsWorld, t: f64, dt: f64) {
        reset_user_forces(world);
        match (&self.root, self.hub) {
            (Root::Hub { .. }, Some(hub)) => {
                hub.drive(
                    world,
                    self.root.motion(t + dt).0,
                    self.root.motion(t + 2.0 * dt).0,
                    dt,
                );
            }
            (Root::Hub { .. }, None) => self.apply_hub_loads(world, t),
            (Root::Fixed, _) => {}
        }
        if self.tip_load != 0.0 {
            let p = self.tip_point(world);
            let tip = *self.chain.bodies.last().expect("N ≥ 1");
            world.bodies[tip].add_force_at_point(DVec3::new(0.0, 0.0, self.tip_load), p, false);
        }
    }

    fn measure(&mut self, world: &PhysicsWorld, t: f64, row: &mut [f64]) {
        let (q, qd) = chain_state(world, &self.chain);
        let nq = node_quantities(&self.layout, &q, &qd, self.nodes);
        let n = self.nodes;
        let mut put = row_writer(row);
        put(t, false);
        nq.record_row(n, &mut put);
        put(nq.theta_base[n], false);
        put(quantise(nq.theta_base[n], self.counts), false);
        let (hq, hqd) = match self.hub {
            Some(hub) => chain::joint_state(world, hub.joint, 3),
            None => {
                let (q, qd, _) = self.root.motion(t);
                (q, qd)
            }
        };
        put(hq, false);
        put(hqd, true);
        let ke: f64 = self.bodies.iter().map(|b| b.kinetic(world)).sum();
        let se = spring_energy(&self.layout, &q);
        let ge: f64 = if self.gravity {
            self.bodies
                .iter()
                .map(|b| b.mass * GRAVITY * b.com_z(world))
                .sum()
        } else {
            0.0
        };
        put(ke, false);
        put(se, false);
        put(ge, false);
        put(ke + se + ge, false);
    }
}
