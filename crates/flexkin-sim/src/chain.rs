//! The segmented compliant link: rigid segments joined by revolute joints about the bending axis
//! (local y) carrying rapier's implicit passive joint springs, with docs/design.md §7's mid-point
//! lumping — `N` springs at `x = (j − ½) l`, `l = l_T / N`, stiffness `k = EI / l`; the first half
//! segment is rigid with the root, the last segment is half length.
//!
//! Link frame ("base frame", docs/design.md §4): origin at the link root, x along the root tangent,
//! z in the deformation plane, y the bending axis. Measured quantities follow the core crate's
//! convention: the deflection `w` is the displacement along +z and the slope `θ` is the angle of
//! the tangent from +x toward +z (`θ ≈ dw/dx`; as a rotation it is right-handed about −y). A
//! spring coordinate `q_j` (right-handed about +y, rapier's joint coordinate) therefore bends the
//! chain by `θ` jumps of `−q_j`.

use rapier3d_f64::prelude::*;

use crate::config::LinkSpec;
use crate::glam::{DQuat, DVec3};

/// Rotation taking the joint's local x axis (rapier's revolute axis) onto +y.
pub(crate) fn axis_y() -> DQuat {
    DQuat::from_rotation_z(std::f64::consts::FRAC_PI_2)
}

/// Rotation taking the joint's local x axis onto +z.
pub(crate) fn axis_z() -> DQuat {
    DQuat::from_rotation_y(-std::f64::consts::FRAC_PI_2)
}

/// A revolute multibody/impulse joint description: axis `axis_rot · x̂` through `anchor1` of
/// body 1 (in body 1's frame, axes `rot1`) and `anchor2` of body 2.
pub(crate) fn revolute(anchor1: DVec3, rot1: DQuat, anchor2: DVec3, rot2: DQuat) -> GenericJoint {
    GenericJointBuilder::new(JointAxesMask::LOCKED_REVOLUTE_AXES)
        .local_frame1(Pose::from_parts(anchor1, rot1))
        .local_frame2(Pose::from_parts(anchor2, rot2))
        .build()
}

/// Geometry and lumped properties of a segmented link.
#[derive(Clone, Debug)]
pub struct ChainLayout {
    /// Number of springs `N`.
    pub n: usize,
    /// Link length `l_T` in m.
    pub length: f64,
    /// Segment pitch `l = l_T / N` in m.
    pub pitch: f64,
    /// Spring stiffness `EI / l` in N m/rad.
    pub k: f64,
    /// Joint damping `c = β k` in N m s/rad (stiffness-proportional; `β = 2 ζ_1 / ω_1,cf`).
    pub c: f64,
    /// Mass per unit length in kg/m.
    pub rho_a: f64,
    width: f64,
    thickness: f64,
}

impl ChainLayout {
    /// Layout of `link` with `n` springs and stiffness-proportional damping giving clamped-free
    /// mode 1 the damping ratio `zeta1`.
    pub fn new(link: &LinkSpec, n: usize, zeta1: f64) -> Self {
        let pitch = link.length / n as f64;
        let k = link.ei() / pitch;
        let beta = 2.0 * zeta1 / link.clamped_free_omega(0);
        ChainLayout {
            n,
            length: link.length,
            pitch,
            k,
            c: beta * k,
            rho_a: link.rho_a(),
            width: link.width,
            thickness: link.thickness * f64::from(link.platens),
        }
    }

    /// Stiffness-proportional damping coefficient `β` in s.
    pub fn beta(&self) -> f64 {
        self.c / self.k
    }

    /// Start of segment `j` (0 = root half segment) along the link, m.
    pub fn seg_start(&self, j: usize) -> f64 {
        if j == 0 {
            0.0
        } else {
            (j as f64 - 0.5) * self.pitch
        }
    }

    /// Length of segment `j` in m: `l/2` for the root (j = 0) and tip (j = N), `l` otherwise.
    pub fn seg_len(&self, j: usize) -> f64 {
        if j == 0 || j == self.n {
            0.5 * self.pitch
        } else {
            self.pitch
        }
    }

    /// Mass properties of segment `j` in its own frame (origin at the segment start, x along it).
    pub fn seg_mass_props(&self, j: usize) -> MassProperties {
        let len = self.seg_len(j);
        let m = self.rho_a * len;
        let (b, h) = (self.width, self.thickness);
        MassProperties::new(
            DVec3::new(0.5 * len, 0.0, 0.0),
            m,
            DVec3::new(
                m * (b * b + h * h) / 12.0,
                m * (len * len + h * h) / 12.0,
                m * (len * len + b * b) / 12.0,
            ),
        )
    }
}

/// The rapier bodies and joints of one chain.
#[derive(Clone, Debug)]
pub struct ChainHandles {
    /// Segment bodies 1..=N (index 0 holds segment 1); segment 0 is the root body.
    pub bodies: Vec<RigidBodyHandle>,
    /// Spring joints 1..=N (same indexing as `bodies`).
    pub joints: Vec<MultibodyJointHandle>,
}

/// Adds segments 1..=N to `world` as multibody links hanging from `root` (which holds segment 0),
/// where `root_frame` is the link frame in `root`'s local coordinates. The chain starts straight.
/// Springs are set here; damping is set by [`set_chain_damping`] once the multibody is complete.
pub(crate) fn build_chain(
    world: &mut PhysicsWorld,
    root: RigidBodyHandle,
    root_frame: Pose,
    layout: &ChainLayout,
) -> ChainHandles {
    let root_pose = *world.bodies[root].position() * root_frame;
    let mut bodies = Vec::with_capacity(layout.n);
    let mut joints = Vec::with_capacity(layout.n);
    let mut parent = root;
    for j in 1..=layout.n {
        let pose = root_pose * Pose::from_translation(DVec3::new(layout.seg_start(j), 0.0, 0.0));
        let rb = RigidBodyBuilder::dynamic()
            .pose(pose)
            .can_sleep(false)
            .additional_mass_properties(layout.seg_mass_props(j))
            .build();
        let h = world.bodies.insert(rb);
        let (anchor1, rot1) = if j == 1 {
            (
                root_frame.transform_point(DVec3::new(0.5 * layout.pitch, 0.0, 0.0)),
                root_frame.rotation * axis_y(),
            )
        } else {
            (DVec3::new(layout.seg_len(j - 1), 0.0, 0.0), axis_y())
        };
        let joint = revolute(anchor1, rot1, DVec3::ZERO, axis_y());
        let jh = world
            .multibody_joints
            .insert(parent, h, joint, true)
            .expect("a new chain segment always forms a valid multibody link");
        if let Some((mb, id)) = world.multibody_joints.get_mut(jh)
            && let Some(link) = mb.link_mut(id)
        {
            link.joint.set_spring(3, layout.k, 0.0);
        }
        bodies.push(h);
        joints.push(jh);
        parent = h;
    }
    ChainHandles { bodies, joints }
}

/// Zeroes every damping entry of the multibody holding `any_joint` (rapier's default 0.1 N m s
/// per angular DOF, docs/design.md §7).
pub(crate) fn zero_multibody_damping(world: &mut PhysicsWorld, any_joint: MultibodyJointHandle) {
    if let Some((mb, _)) = world.multibody_joints.get_mut(any_joint) {
        mb.damping_mut().fill(0.0);
    }
}

/// Sets the damping `c` of every spring joint of `chain` (after [`zero_multibody_damping`]).
pub(crate) fn set_chain_damping(world: &mut PhysicsWorld, chain: &ChainHandles, c: f64) {
    for &jh in &chain.joints {
        if let Some((mb, id)) = world.multibody_joints.get_mut(jh) {
            let idx = mb.link(id).map(|l| l.assembly_id());
            if let Some(idx) = idx {
                mb.damping_mut()[idx] = c;
            }
        }
    }
}

/// Coordinate (rad) and rate (rad/s) of the single-DOF multibody joint `jh`.
pub(crate) fn joint_state(
    world: &PhysicsWorld,
    jh: MultibodyJointHandle,
    axis: usize,
) -> (f64, f64) {
    match world.multibody_joints.get(jh) {
        Some((mb, id)) => match mb.link(id) {
            Some(link) => (link.joint().coords()[axis], mb.joint_velocity(link)[0]),
            None => (f64::NAN, f64::NAN),
        },
        None => (f64::NAN, f64::NAN),
    }
}

/// Spring coordinates `q_j` and rates of a chain, j = 1..=N, in rad and rad/s.
pub(crate) fn chain_state(world: &PhysicsWorld, chain: &ChainHandles) -> (Vec<f64>, Vec<f64>) {
    chain
        .joints
        .iter()
        .map(|&jh| joint_state(world, jh, 3))
        .unzip()
}

/// Link quantities at the FEM nodes `x_j = j l_T / n`, j = 0..=n (docs/design.md §4), with their
/// exact time derivatives from the joint rates.
#[derive(Clone, Debug, Default)]
pub struct NodeQuantities {
    /// Deflection along the base frame's z, m.
    pub w_base: Vec<f64>,
    /// Its rate, m/s.
    pub w_base_rate: Vec<f64>,
    /// Slope relative to the base frame (root tangent), rad (positive toward +z).
    pub theta_base: Vec<f64>,
    /// Its rate, rad/s.
    pub theta_base_rate: Vec<f64>,
    /// Deflection perpendicular to the chord (root→tip line), m, positive toward the base +z side.
    pub w_chord: Vec<f64>,
    /// Its rate, m/s.
    pub w_chord_rate: Vec<f64>,
    /// Slope relative to the chord, rad.
    pub theta_chord: Vec<f64>,
    /// Its rate, rad/s.
    pub theta_chord_rate: Vec<f64>,
}

impl NodeQuantities {
    /// Hands `put` the recorded link columns in their column order (`n` = FEM node count): tip
    /// deflection and tip slope, then per node `w_base`, `theta_base`, `w_chord`, `theta_chord`;
    /// each value is followed by its rate, passed with `true` (the runner fills the `_acc` slot
    /// after it).
    pub(crate) fn record_row(&self, n: usize, put: &mut impl FnMut(f64, bool)) {
        put(self.w_base[n], false);
        put(self.w_base_rate[n], true);
        put(self.theta_base[n], false);
        put(self.theta_base_rate[n], true);
        for j in 0..=n {
            put(self.w_base[j], false);
            put(self.w_base_rate[j], true);
            put(self.theta_base[j], false);
            put(self.theta_base_rate[j], true);
            put(self.w_chord[j], false);
            put(self.w_chord_rate[j], true);
            put(self.theta_chord[j], false);
            put(self.theta_chord_rate[j], true);
        }
    }
}

/// Evaluates [`NodeQuantities`] for spring coordinates `q`, rates `qd` at `nodes + 1` nodes.
/// Positions are exact for the segment chain (arc length = undeformed x); slopes are linearly
/// interpolated between segment centres `x = j l` (exact there), with the tip segment's angle
/// at `x = l_T`.
pub fn node_quantities(
    layout: &ChainLayout,
    q: &[f64],
    qd: &[f64],
    nodes: usize,
) -> NodeQuantities {
    let n = layout.n;
    // Segment tangent angles θ (toward +z) and rates; index 0 = root segment.
    let mut th = vec![0.0; n + 1];
    let mut thd = vec![0.0; n + 1];
    for j in 1..=n {
        th[j] = th[j - 1] - q[j - 1];
        thd[j] = thd[j - 1] - qd[j - 1];
    }
    let pos = |s: f64| -> (f64, f64, f64, f64) {
        let (mut x, mut z, mut xd, mut zd) = (0.0, 0.0, 0.0, 0.0);
        for j in 0..=n {
            let a = layout.seg_start(j);
            let b = a + layout.seg_len(j);
            let len = (s.min(b) - a).max(0.0);
            if len > 0.0 {
                let (sn, cs) = th[j].sin_cos();
                x += len * cs;
                z += len * sn;
                xd -= len * sn * thd[j];
                zd += len * cs * thd[j];
            }
        }
        (x, z, xd, zd)
    };
    let slope = |s: f64| -> (f64, f64) {
        // knots at x_k = k l (k < N) and x_N = l_T
        let knot = |k: usize| {
            if k == n {
                layout.length
            } else {
                k as f64 * layout.pitch
            }
        };
        let mut k = ((s / layout.pitch).floor() as usize).min(n - 1);
        while k + 1 < n && knot(k + 1) < s {
            k += 1;
        }
        let (x0, x1) = (knot(k), knot(k + 1));
        let f = ((s - x0) / (x1 - x0)).clamp(0.0, 1.0);
        (
            th[k] + f * (th[k + 1] - th[k]),
            thd[k] + f * (thd[k + 1] - thd[k]),
        )
    };
    let (xl, zl, xld, zld) = pos(layout.length);
    let gamma = zl.atan2(xl);
    let gamma_d = (xl * zld - zl * xld) / (xl * xl + zl * zl);
    let (sg, cg) = gamma.sin_cos();
    let mut out = NodeQuantities::default();
    for j in 0..=nodes {
        let s = layout.length * j as f64 / nodes as f64;
        let (x, z, xd, zd) = pos(s);
        let (t, td) = slope(s);
        out.w_base.push(z);
        out.w_base_rate.push(zd);
        out.theta_base.push(t);
        out.theta_base_rate.push(td);
        out.w_chord.push(-sg * x + cg * z);
        out.w_chord_rate
            .push(-cg * gamma_d * x - sg * xd - sg * gamma_d * z + cg * zd);
        out.theta_chord.push(t - gamma);
        out.theta_chord_rate.push(td - gamma_d);
    }
    out
}

/// Elastic energy `Σ ½ k q_j²` of a chain, J.
pub fn spring_energy(layout: &ChainLayout, q: &[f64]) -> f64 {
    q.iter().map(|q| 0.5 * layout.k * q * q).sum()
}
