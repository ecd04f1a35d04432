//! The flexible Delta robot (docs/design.md §3) in rapier: one multibody per arm — fixed base →
//! upper arm (kinematic revolute about the arm's y: the prescribed motor angle `q_a`) → elbow
//! cross (revolute about y: `q_na`) → link root half segment (revolute about z: `α`) → the
//! segmented compliant link → platform-joint cross (revolute about the link's z) — and the
//! platform, a free rigid body, joined to each platform-joint cross by an impulse revolute
//! joint about the arm's y axis. A rigid robot's platform then only translates; with bending
//! links it may tilt, and its rotation is recorded, never suppressed (docs/design.md §6).
//!
//! The motors are driven by [`crate::drive::PrescribedJoint`]: the motor angle is exact to
//! round-off and its acceleration loads every body of the arm (the upper arm, the crosses and
//! the link's segments) as rapier's kinematic joint alone would not.

use rapier3d_f64::prelude::*;

use crate::chain::{
    self, ChainHandles, ChainLayout, NodeQuantities, axis_y, axis_z, build_chain, chain_state,
    node_quantities, revolute, spring_energy,
};
use crate::config::DeltaConfig;
use crate::drive::{PrescribedJoint, reset_user_forces};
use crate::energy::{BodyInfo, GRAVITY};
use crate::error::SimError;
use crate::geometry::{DeltaKinematics, arm_angle};
use crate::glam::{DQuat, DVec3};
use crate::record::{ColumnSpec, Columns, quantise, row_writer};
use crate::runner::Scenario;

struct Arm {
    beta: f64,
    motor: MultibodyJointHandle,
    elbow_qna: MultibodyJointHandle,
    elbow_alpha: MultibodyJointHandle,
    chain: ChainHandles,
    tip_joint: MultibodyJointHandle,
    tip_cross: RigidBodyHandle,
    platform_offset: DVec3,
}

/// A built Delta world.
pub(crate) struct DeltaSim {
    cfg: DeltaConfig,
    layout: ChainLayout,
    arms: Vec<Arm>,
    platform: RigidBodyHandle,
    bodies: Vec<BodyInfo>,
    max_loop_error: f64,
    max_platform_rotation: f64,
    /// Constant body loads (force, torque; world frame, N and N m) added every step — the
    /// d'Alembert loads of the quasi-static check (`crate::quasi_static`); empty in a dynamic run.
    pub(crate) static_loads: Vec<(RigidBodyHandle, DVec3, DVec3)>,
}

fn assembly_id(world: &PhysicsWorld, jh: MultibodyJointHandle) -> Option<usize> {
    let (mb, id) = world.multibody_joints.get(jh)?;
    mb.link(id).map(|l| l.assembly_id())
}

fn set_coord_and_rate(
    world: &mut PhysicsWorld,
    disp: &mut [f64],
    jh: MultibodyJointHandle,
    q: f64,
    v: f64,
) {
    if let Some(idx) = assembly_id(world, jh) {
        disp[idx] = q;
        if let Some((mb, _)) = world.multibody_joints.get_mut(jh) {
            mb.generalized_velocity_mut()[idx] = v;
        }
    }
}

/// Builds the Delta world at the rigid pose of the motor angles at t = 0.
pub(crate) fn build(cfg: &DeltaConfig, world: &mut PhysicsWorld) -> Result<DeltaSim, SimError> {
    let g = &cfg.geometry;
    let kin = DeltaKinematics::new(g, cfg.link.length);
    let q0 = [
        cfg.motors[0].angle(0.0),
        cfg.motors[1].angle(0.0),
        cfg.motors[2].angle(0.0),
    ];
    let qd0 = if cfg.consistent_initial_velocity {
        [
            cfg.motors[0].rate(0.0),
            cfg.motors[1].rate(0.0),
            cfg.motors[2].rate(0.0),
        ]
    } else {
        [0.0; 3]
    };
    let pose = kin.inverse_passive(q0)?;
    let (pd, qnad, alphad) = kin.rigid_velocities(q0, qd0)?;
    let layout = ChainLayout::new(&cfg.link, cfg.segments, cfg.damping_ratio);
    world.gravity = if cfg.gravity {
        DVec3::new(0.0, 0.0, -GRAVITY)
    } else {
        DVec3::ZERO
    };

    let platform_mp = MassProperties::new(
        DVec3::ZERO,
        g.platform_mass,
        DVec3::from_array(g.platform_inertia),
    );
    let platform = world.bodies.insert(
        RigidBodyBuilder::dynamic()
            .translation(pose.p)
            .linvel(pd)
            .can_sleep(false)
            .additional_mass_properties(platform_mp)
            .build(),
    );
    let mut bodies = vec![BodyInfo::new(platform, &platform_mp)];
    let cross_mp = MassProperties::new(
        DVec3::ZERO,
        g.joint_cross_mass,
        DVec3::splat(g.joint_cross_inertia),
    );
    let mut arms = Vec::new();
    for i in 0..3 {
        let beta = arm_angle(i);
        let rb = DQuat::from_rotation_z(beta);
        let dynamic = |mp: MassProperties| {
            RigidBodyBuilder::dynamic()
                .can_sleep(false)
                .additional_mass_properties(mp)
                .build()
        };
        let ua_mp = MassProperties::new(
            DVec3::new(0.5 * g.upper_arm_length, 0.0, 0.0),
            g.upper_arm_mass,
            DVec3::from_array(g.upper_arm_inertia),
        );
        // A fixed base body per arm: rapier merges every multibody joint hanging from one body
        // into one multibody, and one dense multibody for the three arms costs ≈ 3^2.7 more.
        let ground = world.bodies.insert(RigidBodyBuilder::fixed().build());
        let ua = world.bodies.insert(dynamic(ua_mp));
        let ec = world.bodies.insert(dynamic(cross_mp));
        let r0_mp = layout.seg_mass_props(0);
        let r0 = world.bodies.insert(dynamic(r0_mp));
        let a_i = crate::geometry::rot_z(beta, DVec3::new(g.base_radius, 0.0, 0.0));
        let mj = &mut world.multibody_joints;
        let motor = mj
            .insert_kinematic(
                ground,
                ua,
                revolute(a_i, rb * axis_y(), DVec3::ZERO, axis_y()),
                true,
            )
            .ok_or_else(|| SimError::Unreachable("cannot insert the motor joint".into()))?;
        let elbow_qna = mj
            .insert(
                ua,
                ec,
                revolute(
                    DVec3::new(g.upper_arm_length, 0.0, 0.0),
                    axis_y(),
                    DVec3::ZERO,
                    axis_y(),
                ),
                true,
            )
            .ok_or_else(|| SimError::Unreachable("cannot insert the elbow joint".into()))?;
        let elbow_alpha = mj
            .insert(
                ec,
                r0,
                revolute(DVec3::ZERO, axis_z(), DVec3::ZERO, axis_z()),
                true,
            )
            .ok_or_else(|| SimError::Unreachable("cannot insert the elbow joint".into()))?;
        let chain = build_chain(world, r0, Pose::IDENTITY, &layout);
        let tc = world.bodies.insert(dynamic(cross_mp));
        let tip = *chain.bodies.last().expect("N ≥ 1");
        let tip_joint = world
            .multibody_joints
            .insert(
                tip,
                tc,
                revolute(
                    DVec3::new(layout.seg_len(layout.n), 0.0, 0.0),
                    axis_z(),
                    DVec3::ZERO,
                    axis_z(),
                ),
                true,
            )
            .ok_or_else(|| SimError::Unreachable("cannot insert the platform joint".into()))?;
        let d_i = kin.platform_offset(i);
        world.impulse_joints.insert(
            tc,
            platform,
            revolute(DVec3::ZERO, axis_y(), d_i, rb * axis_y()),
            true,
        );
        chain::zero_multibody_damping(world, motor);
        chain::set_chain_damping(world, &chain, layout.c);
        // Initial rigid pose and velocities.
        let ndofs = world
            .multibody_joints
            .get(motor)
            .map_or(0, |(mb, _)| mb.ndofs());
        let mut disp = vec![0.0; ndofs];
        set_coord_and_rate(world, &mut disp, motor, q0[i], qd0[i]);
        set_coord_and_rate(world, &mut disp, elbow_qna, pose.q_na[i], qnad[i]);
        set_coord_and_rate(world, &mut disp, elbow_alpha, pose.alpha[i], alphad[i]);
        set_coord_and_rate(world, &mut disp, tip_joint, -pose.alpha[i], -alphad[i]);
        if let Some((mb, _)) = world.multibody_joints.get_mut(motor) {
            mb.apply_displacements(&disp);
        }
        crate::single::sync_poses(world, motor);
        bodies.push(BodyInfo::new(ua, &ua_mp));
        bodies.push(BodyInfo::new(ec, &cross_mp));
        bodies.push(BodyInfo::new(r0, &r0_mp));
        for (j, &h) in chain.bodies.iter().enumerate() {
            bodies.push(BodyInfo::new(h, &layout.seg_mass_props(j + 1)));
        }
        bodies.push(BodyInfo::new(tc, &cross_mp));
        arms.push(Arm {
            beta,
            motor,
            elbow_qna,
            elbow_alpha,
            chain,
            tip_joint,
            tip_cross: tc,
            platform_offset: d_i,
        });
    }
    // Rigid-body velocities of the multibody links follow from the generalized velocities at the
    // first step; set them now so the t = 0 sample and energy are consistent.
    for arm in &arms {
        crate::single::sync_velocities(world, arm.motor);
    }
    Ok(DeltaSim {
        cfg: cfg.clone(),
        layout,
        arms,
        platform,
        bodies,
        max_loop_error: 0.0,
        max_platform_rotation: 0.0,
        static_loads: Vec::new(),
    })
}

impl DeltaSim {
    /// Largest loop-closure position error seen at the recorded samples, m.
    pub fn max_loop_error(&self) -> f64 {
        self.max_loop_error
    }

    /// Every moving body (platform, then per arm: upper arm, crosses, segments), in build order.
    pub fn body_handles(&self) -> impl Iterator<Item = RigidBodyHandle> + '_ {
        self.bodies.iter().map(|b| b.handle)
    }

    /// Largest platform rotation angle seen at the recorded samples, rad.
    pub fn max_platform_rotation(&self) -> f64 {
        self.max_platform_rotation
    }

    fn node_q(&self, world: &PhysicsWorld, arm: &Arm) -> (NodeQuantities, Vec<f64>) {
        let (q, qd) = chain_state(world, &arm.chain);
        (node_quantities(&self.layout, &q, &qd, self.cfg.nodes), q)
    }

    /// Angle (rad) and rate (rad/s) of the platform-joint cross relative to the platform,
    /// right-handed about the arm's y axis; rigid value `q_a + q_na`.
    fn platform_joint_y(&self, world: &PhysicsWorld, arm: &Arm) -> (f64, f64) {
        let p = &world.bodies[self.platform];
        let c = &world.bodies[arm.tip_cross];
        let axis_p = DQuat::from_rotation_z(arm.beta) * DVec3::Y;
        let rel = p.rotation().inverse() * *c.rotation();
        let s = DVec3::new(rel.x, rel.y, rel.z).dot(axis_p);
        let angle = 2.0 * s.atan2(rel.w);
        let axis_w = *p.rotation() * axis_p;
        let rate = (c.angvel() - p.angvel()).dot(axis_w);
        (wrap(angle), rate)
    }

    fn loop_errors(&self, world: &PhysicsWorld, arm: &Arm) -> (f64, f64) {
        let p = &world.bodies[self.platform];
        let c = &world.bodies[arm.tip_cross];
        let anchor_p = p.position().transform_point(arm.platform_offset);
        let pos_err = (c.translation() - anchor_p).length();
        let a1 = *c.rotation() * DVec3::Y;
        let a2 = *p.rotation() * (DQuat::from_rotation_z(arm.beta) * DVec3::Y);
        (pos_err, a1.cross(a2).length())
    }
}

/// `a` wrapped into [−π, π].
pub(crate) fn wrap(a: f64) -> f64 {
    let t = std::f64::consts::TAU;
    let mut x = a % t;
    if x > std::f64::consts::PI {
        x -= t;
    } else if x < -std::f64::consts::PI {
        x += t;
    }
    x
}

/// The Delta's recorded columns (both backends record the same ones, in this order).
pub(crate) fn delta_columns(cfg: &DeltaConfig) -> Vec<ColumnSpec> {
    let mut c = Columns::default();
    let n = cfg.nodes;
    c.push("t", "s", "simulated time");
    for a in ["x", "y", "z"] {
        c.push_with_derivatives(
            &format!("tcp_{a}"),
            "m",
            &format!("platform centre (TCP) {a}, world frame"),
        );
    }
    for a in ["x", "y", "z"] {
        c.push_with_derivatives(
            &format!("platform_rot_{a}"),
            "rad",
            &format!("platform rotation vector (axis·angle) {a} component, world frame"),
        );
    }
    c.push(
        "platform_rot_angle",
        "rad",
        "platform rotation angle (never suppressed)",
    );
    for i in 1..=3 {
        let l = format!("l{i}_");
        c.push_link(&l, &format!("link {i} "), "root tangent frame T_0^i4", n);
        c.push_with_derivatives(&format!("{l}motor_angle"), "rad", &format!("arm {i} motor angle q_a (prescribed), about the arm's y, positive moves the elbow down"));
        c.push_with_derivatives(&format!("{l}elbow_q_na"), "rad", &format!("arm {i} elbow joint angle q_na (elbow cross relative to the upper arm, about the arm's y)"));
        c.push_with_derivatives(
            &format!("{l}elbow_alpha"),
            "rad",
            &format!(
                "arm {i} elbow joint angle α (link root relative to the elbow cross, about its z)"
            ),
        );
        c.push_with_derivatives(&format!("{l}platform_joint_z"), "rad", &format!("arm {i} platform joint angle about the link's tip z (cross relative to the tip segment; rigid value −α)"));
        c.push_with_derivatives(&format!("{l}platform_joint_y"), "rad", &format!("arm {i} platform joint angle about the arm's y (cross relative to the platform; rigid value q_a + q_na)"));
        c.push(
            format!("{l}tip_encoder"),
            "rad",
            format!("arm {i} platform-joint encoder reading (= {l}platform_joint_y), exact"),
        );
        c.push(
            format!("{l}tip_encoder_quantised"),
            "rad",
            format!(
                "{l}tip_encoder rounded to {} counts/rev",
                cfg.encoder_counts_per_rev
            ),
        );
        c.push(
            format!("{l}loop_error"),
            "m",
            format!("arm {i} loop-closure position error at the platform joint"),
        );
        c.push(
            format!("{l}loop_angle_error"),
            "rad",
            format!("arm {i} loop-closure axis misalignment at the platform joint"),
        );
    }
    c.push(
        "loop_error_max",
        "m",
        "largest loop-closure position error of the three arms",
    );
    c.push("energy_kinetic", "J", "kinetic energy of every moving body");
    c.push("energy_spring", "J", "elastic energy of the three links");
    c.push(
        "energy_gravity",
        "J",
        "gravitational potential Σ m g z_com (0 without gravity)",
    );
    c.push(
        "energy",
        "J",
        "kinetic + spring + gravity (not conserved: the motors do work)",
    );
    // A platform IMU at the platform centre, axes along the platform's (docs/design.md §4).
    let g = if cfg.gravity { GRAVITY } else { 0.0 };
    c.push_imu("imu_", "platform_rot", "tcp", g, "platform");
    c.specs
}

impl Scenario for DeltaSim {
    fn columns(&self) -> Vec<ColumnSpec> {
        delta_columns(&self.cfg)
    }

    fn before_step(&mut self, world: &mut PhysicsWorld, t: f64, dt: f64) {
        reset_user_forces(world);
        for (i, arm) in self.arms.iter().enumerate() {
            let motor = PrescribedJoint {
                joint: arm.motor,
                axis: 3,
            };
            let m = &self.cfg.motors[i];
            motor.drive(world, m.angle(t + dt), m.angle(t + 2.0 * dt), dt);
        }
        for &(h, force, torque) in &self.static_loads {
            let rb = &mut world.bodies[h];
            rb.add_force(force, false);
            rb.add_torque(torque, false);
        }
    }

    fn measure(&mut self, world: &PhysicsWorld, t: f64, row: &mut [f64]) {
        let n = self.cfg.nodes;
        let mut put = row_writer(row);
        put(t, false);
        let p = &world.bodies[self.platform];
        let (x, v) = (p.translation(), p.linvel());
        for k in 0..3 {
            put(x[k], false);
            put(v[k], true);
        }
        let rv = crate::geometry::rotation_vector(*p.rotation());
        // The rates are replaced by the positions' differences (`runner::RateStamp`).
        let rvd = crate::geometry::rotation_vector_rate(rv, p.angvel());
        for k in 0..3 {
            put(rv[k], false);
            put(rvd[k], true);
        }
        put(rv.length(), false);
        self.max_platform_rotation = self.max_platform_rotation.max(rv.length());
        let mut spring = 0.0;
        let mut loop_max: f64 = 0.0;
        for arm in &self.arms {
            let (nq, q) = self.node_q(world, arm);
            spring += spring_energy(&self.layout, &q);
            nq.record_row(n, &mut put);
            for jh in [arm.motor, arm.elbow_qna, arm.elbow_alpha, arm.tip_joint] {
                let (q, qd) = chain::joint_state(world, jh, 3);
                put(q, false);
                put(qd, true);
            }
            let (py, pyd) = self.platform_joint_y(world, arm);
            put(py, false);
            put(pyd, true);
            put(py, false);
            put(quantise(py, self.cfg.encoder_counts_per_rev), false);
            let (pe, ae) = self.loop_errors(world, arm);
            loop_max = loop_max.max(pe);
            put(pe, false);
            put(ae, false);
        }
        self.max_loop_error = self.max_loop_error.max(loop_max);
        put(loop_max, false);
        let ke: f64 = self.bodies.iter().map(|b| b.kinetic(world)).sum();
        let ge: f64 = if self.cfg.gravity {
            self.bodies
                .iter()
                .map(|b| b.mass * GRAVITY * b.com_z(world))
                .sum()
        } else {
            0.0
        };
        put(ke, false);
        put(spring, false);
        put(ge, false);
        put(ke + spring + ge, false);
    }
}
