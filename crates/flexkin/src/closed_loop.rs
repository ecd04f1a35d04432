//! The closed-loop virtual sensor: the Delta's loop-closure equations (eq. 41) with each flexible
//! link described by pinned-pinned modes, solved online for everything a real robot does not
//! measure — passive joint angles, mode amplitudes and the platform's full pose, tilt included —
//! from the joint angles it does measure (docs/design.md §4 "What an encoder can actually read", §6).
//!
//! # Why not the paper's constant gain alone
//!
//! In the closed loop the link root is pinned (the elbow turns about the bending axis) and the
//! platform holds the tip (docs/design.md §6), so the link's deformation is a pinned-pinned shape seen
//! from wherever the sensor sits; and an encoder reads a *joint* angle, which also moves with the
//! link's rigid rotation and with the platform's tilt. This module therefore keeps the paper's
//! idea — a few constant mode shapes, amplitudes fixed by the encoder readings — but instead of a
//! scalar gain it closes the kinematic loop exactly, with the structure of the robot:
//!
//! ```text
//! arm i:  elbow_i(q_a) + F_i Ry(q_na) Rz(α) [X(a), 0, Z(a)]ᵀ = p + R_p Rz(β_i) [r, 0, 0]ᵀ      (position)
//!         F_i Ry(q_na) Rz(α) Ry(−θ_tip(a)) Rz(ψ)          = R_p Rz(β_i) Ry(φ)                (orientation)
//! ```
//!
//! with `F_i = Rz(β_i) Ry(q_a,i)` (eq. 33–34), `R_p = exp([ρ]×)` the platform rotation, `ψ` the
//! platform joint's angle about the link's tip `z`, `φ` the platform joint's angle about the arm's
//! `y` (the reading of a platform encoder; rigid value `q_a + q_na`), and `X, Z, θ_tip` the tip
//! position and tangent angle of the deformed link in its root-tangent frame, from the mode
//! amplitudes `a` ([`LinkShape`]). Eighteen equations; the unknowns depend on the
//! [`Arrangement`]:
//!
//! | arrangement | measured per link | unknown per link | modes `K` | system |
//! |---|---|---|---|---|
//! | (A) [`Arrangement::PlatformJoint`] | `φ` | `q_na, α, ψ, a₁` | 1 | 18 × 18 |
//! | (B) [`Arrangement::PlatformAndElbow`] | `φ`, `q_na` | `α, ψ, a₁(, a₂)` | 1 or 2 | 18 × 15 (least squares) or 18 × 18 |
//! | (C) [`Arrangement::RootTangentSlope`] | `θ_tip` (the paper's idealised input) | `q_na, α, ψ, φ` | 1 | 18 × 18 |
//!
//! plus the platform position `p` and rotation vector `ρ` (6). The motor angles `q_a` are known.
//! Newton's method (Gauss–Newton for the least-squares case) solves it, warm-started from the
//! previous cycle (the first cycle starts from the rigid pose); rates and accelerations follow
//! from the implicit-function theorem, `J ż = −∂R/∂u · u̇` and
//! `J z̈ = −(∂R/∂u · ü + D²R[(ż, u̇)])`, with the measured joint rates and accelerations `u̇, ü`
//! (from an encoder differentiator, [`crate::encoder`]).
//!
//! Everything is `no_std` and allocation-free (fixed-size nalgebra types). The derivatives of
//! the loop closure with respect to every slot (unknowns and inputs) are exact, derived by hand
//! (the platform rotation through the left Jacobian of the exponential map, the amplitudes
//! through the tip quadrature) and checked against central differences to 2e-10; only the
//! second-order term `D²R[(ż, u̇)]` of the accelerations is a central second difference.
//!
//! # Frames, units and signs
//!
//! World frame as in [`crate::delta`]. Tip deflection `δ_i = Z` (m) along the link's root-tangent
//! frame `+z` (`T_0^{i4}` from the *actual* passive angles, docs/design.md §4), tip slope `θ_i` (rad)
//! the tip tangent's angle from the root tangent toward `+z`, exactly the simulator's
//! `l{i}_tip_deflection` and `l{i}_tip_slope`. TCP `p` (m) is the platform centre; `ρ` (rad) the
//! platform's rotation vector in the world frame (zero for a rigid robot).
// `!(x > tol)` is deliberate: it is true for NaN too.
#![allow(clippy::neg_cmp_op_on_partial_ord, clippy::needless_range_loop)]

use core::f64::consts::PI;
use core::fmt;

use nalgebra::{Cholesky, Const, LU, Matrix3, SMatrix, SVector, Vector3};

use crate::delta::{DeltaError, DeltaGeometry};
use crate::math::{abs, sin_cos, sqrt};

/// Gauss–Legendre points per link for the tip integrals `X = ∫cos θ dx`, `Z = ∫sin θ dx`.
pub const QUADRATURE_POINTS: usize = 8;

const GL_X: [f64; 4] = [
    0.183_434_642_495_649_8,
    0.525_532_409_916_329,
    0.796_666_477_413_626_7,
    0.960_289_856_497_536_3,
];
const GL_W: [f64; 4] = [
    0.362_683_783_378_362,
    0.313_706_645_877_887_3,
    0.222_381_034_453_374_5,
    0.101_228_536_290_376_3,
];

/// Quadrature abscissae (m from the root) and weights (m) on `[0, L]`.
fn quadrature(length: f64) -> ([f64; QUADRATURE_POINTS], [f64; QUADRATURE_POINTS]) {
    let mut x = [0.0; QUADRATURE_POINTS];
    let mut w = [0.0; QUADRATURE_POINTS];
    let h = 0.5 * length;
    for k in 0..4 {
        x[3 - k] = h * (1.0 - GL_X[k]);
        x[4 + k] = h * (1.0 + GL_X[k]);
        w[3 - k] = h * GL_W[k];
        w[4 + k] = h * GL_W[k];
    }
    (x, w)
}

/// Errors of the closed-loop sensor. Never a NaN instead. A failed cycle leaves the sensor's
/// state (warm start, history, last good estimate) as it was.
#[derive(Clone, Copy, Debug, PartialEq)]
#[non_exhaustive]
pub enum LoopError {
    /// A shape or option parameter is non-finite or out of range.
    InvalidParameter {
        /// Which parameter.
        parameter: &'static str,
        /// Its value.
        value: f64,
    },
    /// The arrangement cannot determine this many modes (more unknowns than equations, or the
    /// idealised tip-slope input with more than one mode).
    Underdetermined {
        /// Modes asked for.
        modes: usize,
        /// Unknowns of the loop-closure system (or, for a shape built from an FEM model, the
        /// flexible modes it has).
        unknowns: usize,
        /// Why, in words.
        reason: &'static str,
    },
    /// A reading, rate or acceleration used by the arrangement is NaN or infinite.
    NonFinite {
        /// Which input.
        argument: &'static str,
    },
    /// Newton's method did not converge, the refreshed (full Newton) phase included (reading
    /// inconsistent with the model, or a jump larger than the warm start can follow;
    /// [`LoopSensor::reset`] restarts from the rigid pose).
    NotConverged {
        /// Iterations taken (both phases).
        iterations: usize,
        /// Scaled max-norm of the last step (angles in rad, lengths divided by `l_T` or `l_T/π`).
        step: f64,
    },
    /// The readings do not fit the state the last three cycles predict: the loop residual at the
    /// predicted state with the new readings (the *innovation*, scaled max-norm: position gap /
    /// `l_T`, orientation in rad) exceeds [`LoopOptions::innovation_tolerance`] — an encoder
    /// fault (stuck channel, count jump, stale or garbage value) or a motion the model cannot
    /// follow. `channel` is the measured channel whose loop-closure column best explains the
    /// innovation (its direction cosine with the innovation, 1 = fully explained), when one does.
    Inconsistent {
        /// The innovation, scaled max-norm.
        innovation: f64,
        /// The channel that best explains it, if its direction cosine exceeds 0.9.
        channel: Option<Channel>,
        /// That direction cosine (0 when no channel is named).
        fit: f64,
    },
    /// The Newton solution is further from the predicted state than
    /// [`LoopOptions::jump_tolerance`] while the readings fit the prediction: the iteration
    /// jumped to another solution branch of the loop closure. The solution is not passed on.
    BranchJump {
        /// Scaled max-norm distance between the solution and the prediction.
        distance: f64,
    },
    /// The linearised loop closure is singular (a kinematic singularity, or a sensor set that
    /// does not observe a mode here).
    Singular,
    /// The rigid start pose could not be computed.
    Kinematics(DeltaError),
}

impl fmt::Display for LoopError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::InvalidParameter { parameter, value } => {
                write!(f, "invalid parameter {parameter} = {value}")
            }
            Self::Underdetermined {
                modes,
                unknowns,
                reason,
            } => write!(
                f,
                "{modes} mode(s) per link cannot be determined: {reason} ({unknowns})"
            ),
            Self::NonFinite { argument } => write!(f, "{argument} is not finite"),
            Self::NotConverged { iterations, step } => write!(
                f,
                "loop closure did not converge in {iterations} iterations (last step {step:e})"
            ),
            Self::Inconsistent {
                innovation,
                channel,
                fit,
            } => {
                write!(
                    f,
                    "readings inconsistent with the predicted state (innovation {innovation:e})"
                )?;
                match channel {
                    Some(c) => write!(f, ", best explained by {c} (direction cosine {fit:.3})"),
                    None => write!(f, ", no single channel explains it"),
                }
            }
            Self::BranchJump { distance } => write!(
                f,
                "the loop closure jumped to another solution branch (distance {distance:e} from \
                 the prediction)"
            ),
            Self::Singular => write!(f, "the linearised loop closure is singular here"),
            Self::Kinematics(e) => write!(f, "rigid start pose: {e}"),
        }
    }
}

impl core::error::Error for LoopError {}

impl From<DeltaError> for LoopError {
    fn from(e: DeltaError) -> Self {
        Self::Kinematics(e)
    }
}

/// The deformation model of one lower link: `K` shapes of the tangent angle relative to the root
/// tangent, `θ(x) = Σ_k a_k ψ_k(x)`, with amplitudes `a_k` (m).
///
/// [`LinkShape::pinned_pinned`] gives the exact pinned-pinned modes (docs/design.md §6: the elbow turns
/// about the bending axis and the platform holds the tip; a tip mass on a pinned tip does not
/// change them): in the chord frame `w_c = Σ a_k sin(kπx/L)`, so `a_k` is the chord-frame
/// amplitude of mode `k` and, seen from the root tangent,
/// `ψ_k(x) = (kπ/L)(cos(kπx/L) − 1)`. Mode 1 gives tip deflection / tip slope `L/2`, mid-span
/// chord deflection / end chord slope `L/π`; mode 2 moves the tip without turning it relative to
/// the root tangent (`θ_tip = 0`, `δ = −2π a₂`) — which is why one tip-slope reading can never see
/// it. [`LinkShape::from_modal`] takes the shapes from the FEM instead.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LinkShape<const K: usize> {
    length: f64,
    weights: [f64; QUADRATURE_POINTS],
    psi: [[f64; QUADRATURE_POINTS]; K],
    tip_psi: [f64; K],
}

/// Tip of a deformed link in its root-tangent frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LinkTip {
    /// Along the root tangent, m (`L` minus the foreshortening).
    pub x: f64,
    /// Tip deflection δ along the root-tangent frame's `+z`, m.
    pub z: f64,
    /// Tip slope θ: tip tangent angle from the root tangent toward `+z`, rad.
    pub slope: f64,
}

/// `(sin t, cos t)`: Taylor polynomials for the small link angles (error < 1e-10 for |t| < 0.35),
/// the library functions beyond.
#[inline]
fn small_sin_cos(t: f64) -> (f64, f64) {
    if abs(t) < 0.35 {
        let t2 = t * t;
        let s = t * (1.0 - t2 / 6.0 * (1.0 - t2 / 20.0 * (1.0 - t2 / 42.0 * (1.0 - t2 / 72.0))));
        let c = 1.0 - t2 / 2.0 * (1.0 - t2 / 12.0 * (1.0 - t2 / 30.0 * (1.0 - t2 / 56.0)));
        (s, c)
    } else {
        sin_cos(t)
    }
}

impl<const K: usize> LinkShape<K> {
    /// The first `K` exact pinned-pinned modes of a link of `length` m (type docs).
    /// Errors: non-finite or non-positive length, `K` = 0.
    pub fn pinned_pinned(length: f64) -> Result<Self, LoopError> {
        if !(length > 0.0 && length.is_finite()) {
            return Err(LoopError::InvalidParameter {
                parameter: "length",
                value: length,
            });
        }
        if K == 0 {
            return Err(LoopError::InvalidParameter {
                parameter: "modes",
                value: 0.0,
            });
        }
        let (x, weights) = quadrature(length);
        let mut psi = [[0.0; QUADRATURE_POINTS]; K];
        let mut tip_psi = [0.0; K];
        for k in 0..K {
            let kk = (k + 1) as f64 * PI / length;
            for q in 0..QUADRATURE_POINTS {
                psi[k][q] = kk * (sin_cos(kk * x[q]).1 - 1.0);
            }
            tip_psi[k] = kk * (sin_cos(kk * length).1 - 1.0);
        }
        Ok(Self {
            length,
            weights,
            psi,
            tip_psi,
        })
    }

    /// Link length `L`, m.
    pub fn length(&self) -> f64 {
        self.length
    }

    /// Tip slope per unit amplitude of each mode, rad/m (pinned-pinned: `−2π/L`, 0).
    pub fn tip_slope_per_amplitude(&self) -> [f64; K] {
        self.tip_psi
    }

    /// Tangent angles relative to the root tangent at the quadrature points, rad.
    fn tangent_angles(&self, a: &[f64; K]) -> [f64; QUADRATURE_POINTS] {
        let mut th = [0.0; QUADRATURE_POINTS];
        for k in 0..K {
            for q in 0..QUADRATURE_POINTS {
                th[q] += a[k] * self.psi[k][q];
            }
        }
        th
    }

    /// Tip position and slope for mode amplitudes `a` (m), root-tangent frame. Exact for the
    /// inextensible link (`X = ∫cos θ`, `Z = ∫sin θ`, 8-point Gauss–Legendre).
    pub fn tip(&self, a: &[f64; K]) -> LinkTip {
        let th = self.tangent_angles(a);
        let (mut x, mut z) = (0.0, 0.0);
        for q in 0..QUADRATURE_POINTS {
            let (s, c) = small_sin_cos(th[q]);
            x += self.weights[q] * c;
            z += self.weights[q] * s;
        }
        let mut slope = 0.0;
        for k in 0..K {
            slope += a[k] * self.tip_psi[k];
        }
        LinkTip { x, z, slope }
    }

    /// [`Self::tip`] and its derivatives with respect to each amplitude: per mode `k`,
    /// `[∂X/∂a_k, ∂Z/∂a_k, ∂θ_tip/∂a_k]` = `[−∫sin θ ψ_k, ∫cos θ ψ_k, ψ_k(L)]` (same quadrature).
    fn tip_and_derivatives(&self, a: &[f64; K]) -> (LinkTip, [[f64; 3]; K]) {
        let th = self.tangent_angles(a);
        let (mut x, mut z) = (0.0, 0.0);
        let mut d = [[0.0; 3]; K];
        for q in 0..QUADRATURE_POINTS {
            let (s, c) = small_sin_cos(th[q]);
            let (ws, wc) = (self.weights[q] * s, self.weights[q] * c);
            x += wc;
            z += ws;
            for k in 0..K {
                d[k][0] -= ws * self.psi[k][q];
                d[k][1] += wc * self.psi[k][q];
            }
        }
        let mut slope = 0.0;
        for k in 0..K {
            slope += a[k] * self.tip_psi[k];
            d[k][2] = self.tip_psi[k];
        }
        (LinkTip { x, z, slope }, d)
    }

    /// Tip deflection with its rate and acceleration from the amplitudes and their derivatives:
    /// `δ̇ = ∫cos θ θ̇`, `δ̈ = ∫(cos θ θ̈ − sin θ θ̇²)`, in m, m/s, m/s².
    pub fn tip_deflection_kinematics(
        &self,
        a: &[f64; K],
        a_dot: &[f64; K],
        a_ddot: &[f64; K],
    ) -> [f64; 3] {
        let th = self.tangent_angles(a);
        let thd = self.tangent_angles(a_dot);
        let thdd = self.tangent_angles(a_ddot);
        let mut out = [0.0; 3];
        for q in 0..QUADRATURE_POINTS {
            let (s, c) = small_sin_cos(th[q]);
            out[0] += self.weights[q] * s;
            out[1] += self.weights[q] * c * thd[q];
            out[2] += self.weights[q] * (c * thdd[q] - s * thd[q] * thd[q]);
        }
        out
    }
}

#[cfg(feature = "std")]
impl<const K: usize> LinkShape<K> {
    /// The first `K` flexible modes of an FEM model (`modal`, any boundary conditions; modes with
    /// `ω = 0` are skipped), seen from the root tangent ([`crate::modal::ModalModel::relative_to`])
    /// and interpolated with the Hermite shape functions of `link`. Each mode is scaled so that
    /// its largest chord-frame deflection over the nodes is 1 m in magnitude per unit amplitude,
    /// with a positive chord-frame slope at the root (for the
    /// pinned-pinned model this is [`Self::pinned_pinned`] up to the FEM's discretisation error).
    /// Errors: fewer than `K` flexible modes, a mode with no chord-frame deflection.
    pub fn from_modal(
        link: &crate::fem::Link,
        modal: &crate::modal::ModalModel,
    ) -> Result<Self, LoopError> {
        use crate::modal::ReferenceLine;
        let length = link.length();
        let rt = modal.relative_to(ReferenceLine::RootTangent);
        let chord = modal.relative_to(ReferenceLine::Chord);
        let flexible: std::vec::Vec<usize> = (0..modal.n_modes())
            .filter(|&k| modal.omega[k] > 0.0)
            .take(K)
            .collect();
        if flexible.len() < K || K == 0 {
            return Err(LoopError::Underdetermined {
                modes: K,
                unknowns: flexible.len(),
                reason: "the modal model has fewer flexible modes (count given)",
            });
        }
        let (x, weights) = quadrature(length);
        let mut psi = [[0.0; QUADRATURE_POINTS]; K];
        let mut tip_psi = [0.0; K];
        let x0 = modal.node_x[0];
        for (slot, &k) in flexible.iter().enumerate() {
            let c = &chord.shapes[k];
            let peak = (0..modal.n_nodes())
                .map(|j| c[2 * j].abs())
                .fold(0.0_f64, f64::max);
            // Sign: positive chord-frame slope at the root (as sin(kπx/L)).
            let scale = if c[1] < 0.0 { -peak } else { peak };
            if !(scale.abs() > 0.0) {
                return Err(LoopError::InvalidParameter {
                    parameter: "mode without chord-frame deflection",
                    value: k as f64,
                });
            }
            let s = &rt.shapes[k];
            for q in 0..QUADRATURE_POINTS {
                let (_, slope, _) =
                    link.interpolate(s, x0 + x[q])
                        .map_err(|_| LoopError::InvalidParameter {
                            parameter: "modal model does not match the link",
                            value: x[q],
                        })?;
                psi[slot][q] = slope / scale;
            }
            tip_psi[slot] = s[2 * (modal.n_nodes() - 1) + 1] / scale;
        }
        Ok(Self {
            length,
            weights,
            psi,
            tip_psi,
        })
    }
}

/// Which joint angles the robot measures (docs/design.md §4).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Arrangement {
    /// (A) one encoder per link at the platform joint, reading `φ_i` about the arm's `y`
    /// (the paper's placement, as a real encoder reads it).
    PlatformJoint,
    /// (B) encoders at the platform joint (`φ_i`) and at the elbow (`q_na,i`).
    PlatformAndElbow,
    /// (C) the paper's idealised input: the root-tangent-relative tip slope `θ_i` itself.
    RootTangentSlope,
}

impl Arrangement {
    fn unknowns(self, modes: usize) -> usize {
        6 + 3 * match self {
            Self::PlatformJoint => 3 + modes,
            Self::PlatformAndElbow => 2 + modes,
            Self::RootTangentSlope => 4,
        }
    }
}

/// One value per link of what the robot measures, in rad (or the rates / accelerations of
/// these, rad/s, rad/s²). Only the fields the [`Arrangement`] uses are read.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct JointReadings {
    /// Motor angles `q_a,i` (always used).
    pub motor: [f64; 3],
    /// Platform-joint angles `φ_i` about the arm's `y` (A, B); rigid value `q_a + q_na`.
    pub platform: [f64; 3],
    /// Elbow angles `q_na,i` (B).
    pub elbow: [f64; 3],
    /// Root-tangent-relative tip slopes `θ_i` (C).
    pub tip_slope: [f64; 3],
}

/// One measured joint channel: which reading and which link (0, 1, 2).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Channel {
    /// Which reading of [`JointReadings`].
    pub reading: Reading,
    /// Link index 0, 1, 2.
    pub link: usize,
}

/// The fields of [`JointReadings`], as channel kinds.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum Reading {
    /// Motor angle `q_a,i`.
    Motor,
    /// Platform-joint angle `φ_i`.
    Platform,
    /// Elbow angle `q_na,i`.
    Elbow,
    /// Root-tangent tip slope `θ_i`.
    TipSlope,
}

impl fmt::Display for Channel {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let name = match self.reading {
            Reading::Motor => "motor",
            Reading::Platform => "platform",
            Reading::Elbow => "elbow",
            Reading::TipSlope => "tip_slope",
        };
        write!(f, "{name} channel of link {}", self.link + 1)
    }
}

/// Residual floor of the loop closure, scaled max-norm (position gap / `l_T`, orientation in
/// rad): a cycle of a square arrangement whose residual is at or below it has solved the
/// equations to round-off and is accepted whatever its last step (near a singular pose the
/// steps cannot fall below `κ ε` and the tolerance test alone would refuse a solved cycle).
/// `2⁹ ε ≈ 1.1e-13`; the residual of a solution evaluated in f64 is 1–3e-16 (measured at
/// converged poses), so the floor leaves a 400× margin and still bounds the solution error by
/// `κ · 1.1e-13`. In physical units: `1.1e-13 l_T` m of position gap (4.5e-14 m for the
/// paper's 0.4 m link) and 1.1e-13 rad. Not used for the least-squares arrangement, whose
/// residual at the solution is the model's misfit.
pub const RESIDUAL_FLOOR: f64 = 512.0 * f64::EPSILON;

/// Samples a prediction may coast over failed cycles before the sensor re-acquires without
/// one ([`SampleStatus::Unchecked`]).
pub const COAST_SAMPLES: usize = 4;

/// Largest [`LoopOptions::max_iterations`] accepted: 1000 (the warm-started Newton iteration
/// converges in 1–3 per phase, a cold start in under 10; more only burns time on an inconsistent reading).
pub const MAX_LOOP_ITERATIONS: usize = 1000;

/// Newton options and the thresholds of the self-checks of [`LoopSensor`].
#[derive(Clone, Copy, Debug, PartialEq)]
#[non_exhaustive]
pub struct LoopOptions {
    /// Iteration cap of each phase per cycle: the warm-started phase (the previous cycle's
    /// factor, refreshed when it contracts by less than 4× per step), then, only if that hits
    /// the cap, a full-Newton phase (fresh Jacobian every step) with the same cap.
    pub max_iterations: usize,
    /// Converged when every length step (TCP, mode amplitudes) is at or below this, m ...
    pub position_tolerance: f64,
    /// ... and every angle step (passive angles, platform rotation) at or below this, rad
    /// (or the residual is at [`RESIDUAL_FLOOR`]).
    pub angle_tolerance: f64,
    /// A cycle whose loop-Jacobian condition estimate ([`LoopQuality::condition`]) exceeds this
    /// is flagged [`SampleStatus::IllConditioned`] (dimensionless, scaled variables).
    pub condition_limit: f64,
    /// Innovation above which the readings are refused as inconsistent
    /// ([`LoopError::Inconsistent`]), scaled max-norm; `f64::INFINITY` turns the check off.
    pub innovation_tolerance: f64,
    /// Distance of the solution from the prediction above which it is refused as a branch jump
    /// ([`LoopError::BranchJump`]), scaled max-norm; `f64::INFINITY` turns the check off.
    pub jump_tolerance: f64,
}

impl Default for LoopOptions {
    fn default() -> Self {
        Self {
            max_iterations: 12,
            position_tolerance: 1e-11,
            angle_tolerance: 1e-10,
            condition_limit: 1e3,
            innovation_tolerance: 5e-3,
            jump_tolerance: 5e-3,
        }
    }
}

/// How one cycle converged and how well the state is determined, for a controller to decide.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LoopQuality {
    /// Newton iterations, both phases.
    pub iterations: usize,
    /// Fresh Jacobian factorisations during the iteration (0 in the usual warm-started cycle).
    pub refreshes: usize,
    /// True when the residual floor, not the step tolerance, ended the iteration.
    pub at_residual_floor: bool,
    /// Largest loop position gap at the solution, m.
    pub residual_position: f64,
    /// Largest loop orientation gap at the solution, rad.
    pub residual_angle: f64,
    /// Estimated 2-norm condition number of the loop Jacobian in scaled variables,
    /// `‖J‖_F / σ_min` with `σ_min` from one step of inverse iteration on `JᵀJ` per cycle, warm
    /// started from the last cycle's vector (six steps on a cold start). Large: the readings
    /// stop observing some combination of the unknowns.
    pub condition: f64,
    /// Innovation (residual at the predicted state with the new readings, scaled max-norm), or
    /// `None` without a prediction (fewer than three consecutive good cycles, or a coast longer
    /// than [`COAST_SAMPLES`]).
    pub innovation: Option<f64>,
    /// Scaled max-norm distance of the solution from the prediction, or `None` without one.
    pub prediction_distance: Option<f64>,
}

/// The per-sample status of [`LoopSensor::estimate_or_hold`].
#[derive(Clone, Copy, Debug, PartialEq)]
#[non_exhaustive]
pub enum SampleStatus {
    /// Solved, checked against the prediction, well conditioned.
    Ok,
    /// Solved and well conditioned, but without a prediction to check it against (the first
    /// cycles of a run, or re-acquisition after more than [`COAST_SAMPLES`] failed ones).
    Unchecked,
    /// Solved, but the loop Jacobian's condition estimate exceeds
    /// [`LoopOptions::condition_limit`]: the estimate may be poorly determined.
    IllConditioned,
    /// The cycle failed with this error; the estimate returned is the last good one.
    Held(LoopError),
}

impl SampleStatus {
    /// Integer code for the adapters' status arrays: 0 Ok, 1 Unchecked, 2 IllConditioned,
    /// 3 held (any error).
    pub fn code(&self) -> u8 {
        match self {
            Self::Ok => 0,
            Self::Unchecked => 1,
            Self::IllConditioned => 2,
            Self::Held(_) => 3,
        }
    }
}

/// What one cycle of [`LoopSensor`] estimates.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LoopEstimate<const K: usize> {
    /// Tip deflection δ_i (m), root-tangent frame `+z`.
    pub deflection: [f64; 3],
    /// `δ̇_i`, m/s.
    pub deflection_rate: [f64; 3],
    /// `δ̈_i`, m/s².
    pub deflection_acc: [f64; 3],
    /// Tip slope θ_i relative to the root tangent, rad.
    pub tip_slope: [f64; 3],
    /// Mode amplitudes per link, m.
    pub amplitudes: [[f64; K]; 3],
    /// Their rates, m/s.
    pub amplitude_rates: [[f64; K]; 3],
    /// Their accelerations, m/s².
    pub amplitude_accs: [[f64; K]; 3],
    /// TCP (platform centre), m, world frame.
    pub tcp: Vector3<f64>,
    /// TCP velocity, m/s.
    pub tcp_rate: Vector3<f64>,
    /// TCP acceleration, m/s².
    pub tcp_acc: Vector3<f64>,
    /// Platform rotation vector, rad, world frame (0 for a rigid robot).
    pub platform_rotation: Vector3<f64>,
    /// Passive angles per link `[q_na, α, ψ, φ]`, rad (measured ones copied from the input).
    pub joints: [[f64; 4]; 3],
    /// Newton iterations this cycle.
    pub iterations: usize,
    /// Max-norm of the scaled loop-closure residual at the solution (≈ round-off for the square
    /// systems; the model's misfit for the least-squares arrangement).
    pub residual: f64,
    /// Convergence and conditioning record of this cycle.
    pub quality: LoopQuality,
}

/// Unknown/input slots: `[p(3), ρ(3), per link (q_na, α, ψ, φ, a₁, a₂), q_a(3)]`.
const NZ: usize = 27;
const NR: usize = 18;
type Slots = [f64; NZ];

const fn leg_slot(i: usize, k: usize) -> usize {
    6 + 6 * i + k
}

/// The closed-loop virtual sensor (module docs): state (the warm start) plus the model.
#[derive(Clone, Copy, Debug)]
pub struct LoopSensor<const K: usize> {
    geometry: DeltaGeometry,
    shape: LinkShape<K>,
    arrangement: Arrangement,
    options: LoopOptions,
    /// Unknown slots (true) vs measured / fixed (false).
    active: [bool; NZ],
    /// Slot scales: 1 for angles, `l_T` for lengths.
    scale: Slots,
    /// Active slots in order, `n_active` of them.
    act: [usize; NR],
    n_active: usize,
    rz: [Matrix3<f64>; 3],
    z: Slots,
    warm: bool,
    /// Factor of the linearised loop closure at the last solution (the next cycle's Newton
    /// matrix).
    factor: Option<Factor>,
    /// Last three accepted solutions, newest first, `hist_len` of them consecutive.
    hist: [Slots; 3],
    /// Their residuals (zero to round-off unless least squares).
    hist_r: [SVector<f64, NR>; 3],
    /// Residual of the current solution.
    last_r: SVector<f64, NR>,
    hist_len: usize,
    /// Failed cycles since the last accepted one.
    gap: usize,
    /// Inverse-iteration vector of the condition estimate (unit 2-norm, or zero: cold).
    cond_v: SVector<f64, NR>,
    /// Last good estimate, held by [`LoopSensor::estimate_or_hold`].
    last_good: Option<LoopEstimate<K>>,
}

/// Compressed Jacobian: 18 residuals × at most 18 unknowns.
type Jac = SMatrix<f64, NR, NR>;

// Both variants live on the stack of a no_std controller; boxing is not an option there.
#[allow(clippy::large_enum_variant)]
#[derive(Clone, Copy, Debug)]
enum Factor {
    Square(LU<f64, Const<NR>, Const<NR>>),
    LeastSquares(Cholesky<f64, Const<NR>>, Jac),
}

#[inline]
fn ry(q: f64) -> Matrix3<f64> {
    let (s, c) = sin_cos(q);
    Matrix3::new(c, 0.0, s, 0.0, 1.0, 0.0, -s, 0.0, c)
}

#[inline]
fn rz(q: f64) -> Matrix3<f64> {
    let (s, c) = sin_cos(q);
    Matrix3::new(c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0)
}

/// `exp([ρ]×)` (Rodrigues), series near zero.
#[inline]
fn rotation(rho: &Vector3<f64>) -> Matrix3<f64> {
    let t2 = rho.norm_squared();
    let (a, b) = if t2 < 1e-8 {
        (1.0 - t2 / 6.0, 0.5 - t2 / 24.0)
    } else {
        let t = sqrt(t2);
        let (s, c) = sin_cos(t);
        (s / t, (1.0 - c) / t2)
    };
    let k = Matrix3::new(0.0, -rho.z, rho.y, rho.z, 0.0, -rho.x, -rho.y, rho.x, 0.0);
    Matrix3::identity() + k * a + k * k * b
}

/// `[w]×`, the cross-product matrix.
#[inline]
fn hat(w: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(0.0, -w.z, w.y, w.z, 0.0, -w.x, -w.y, w.x, 0.0)
}

/// Left Jacobian of `exp([ρ]×)`: `d exp([ρ]×) = [J_l(ρ) dρ]× exp([ρ]×)`, series near zero.
#[inline]
fn left_jacobian(rho: &Vector3<f64>) -> Matrix3<f64> {
    let t2 = rho.norm_squared();
    let (b, c) = if t2 < 1e-8 {
        (0.5 - t2 / 24.0, 1.0 / 6.0 - t2 / 120.0)
    } else {
        let t = sqrt(t2);
        let (s, co) = sin_cos(t);
        ((1.0 - co) / t2, (t - s) / (t2 * t))
    };
    let k = hat(rho);
    Matrix3::identity() + k * b + k * k * c
}

/// The orientation residual's change for a change `dm` of the relative rotation `m`: the
/// derivative of `vee(skew(m))`, linear in `m`.
#[inline]
fn vee_skew(dm: &Matrix3<f64>) -> Vector3<f64> {
    Vector3::new(
        0.5 * (dm[(2, 1)] - dm[(1, 2)]),
        0.5 * (dm[(0, 2)] - dm[(2, 0)]),
        0.5 * (dm[(1, 0)] - dm[(0, 1)]),
    )
}

/// Derivatives of the 18 scaled residuals with respect to all 27 scaled slots (measured and
/// fixed ones included: their columns carry the input rates into the rate equations).
type Derivatives = SMatrix<f64, NR, NZ>;

/// One link's loop closure at a state ([`LoopSensor::leg_pose`]).
struct LegPose {
    /// Root-tangent frame `F_i Ry(q_na) Rz(α)`.
    r0: Matrix3<f64>,
    /// Tip in that frame `(X, 0, Z)`, m.
    t: Vector3<f64>,
    /// Tip frame relative to `r0`: `Ry(−θ_tip) Rz(ψ)`.
    bm: Matrix3<f64>,
    /// Platform joint's offset from the TCP, world frame, m.
    rpc: Vector3<f64>,
    /// Platform joint frame `R_p Rz(β_i) Ry(φ)`.
    plat: Matrix3<f64>,
    /// Relative rotation platform joint → link tip (identity when closed).
    m: Matrix3<f64>,
    /// Position gap link tip − platform joint, m.
    pos: Vector3<f64>,
}

impl LegPose {
    /// The six scaled residuals: position gap / `l_T`, `vee(skew(m))` (rad).
    #[inline]
    fn residual(&self, l: f64) -> [f64; 6] {
        let o = vee_skew(&self.m);
        [
            self.pos.x / l,
            self.pos.y / l,
            self.pos.z / l,
            o.x,
            o.y,
            o.z,
        ]
    }
}

impl<const K: usize> LoopSensor<K> {
    /// A sensor for `geometry` (its lower-arm length must equal the shape's link length) and
    /// `arrangement`. Errors: [`LoopError::Underdetermined`] when the arrangement cannot fix `K`
    /// modes (A: `K` = 1; B: `K` ≤ 2; C: `K` = 1), [`LoopError::InvalidParameter`] for a length
    /// mismatch or `K` > 2.
    pub fn new(
        geometry: DeltaGeometry,
        shape: LinkShape<K>,
        arrangement: Arrangement,
    ) -> Result<Self, LoopError> {
        if K == 0 || K > 2 {
            return Err(LoopError::InvalidParameter {
                parameter: "modes (1 or 2)",
                value: K as f64,
            });
        }
        let l = geometry.lower_arm();
        if !(abs(shape.length - l) <= 1e-12 * l) {
            return Err(LoopError::InvalidParameter {
                parameter: "shape length (must equal the lower arm)",
                value: shape.length,
            });
        }
        let unknowns = arrangement.unknowns(K);
        if arrangement == Arrangement::RootTangentSlope && K != 1 {
            return Err(LoopError::Underdetermined {
                modes: K,
                unknowns,
                reason: "one tip-slope reading per link fixes one mode; the second pinned-pinned \
                         mode does not turn the tip relative to the root tangent (unknowns given)",
            });
        }
        if unknowns > NR {
            return Err(LoopError::Underdetermined {
                modes: K,
                unknowns,
                reason: "more unknowns than the 18 loop-closure equations (unknowns given)",
            });
        }
        let mut active = [false; NZ];
        let mut scale = [1.0; NZ];
        for s in 0..6 {
            active[s] = true;
        }
        for s in 0..3 {
            scale[s] = l;
        }
        for i in 0..3 {
            for k in 0..4 {
                active[leg_slot(i, k)] = true;
            }
            for k in 0..K {
                active[leg_slot(i, 4 + k)] = arrangement != Arrangement::RootTangentSlope;
                scale[leg_slot(i, 4 + k)] = l / PI;
            }
            match arrangement {
                Arrangement::PlatformJoint => active[leg_slot(i, 3)] = false,
                Arrangement::PlatformAndElbow => {
                    active[leg_slot(i, 3)] = false;
                    active[leg_slot(i, 0)] = false;
                }
                Arrangement::RootTangentSlope => {}
            }
        }
        let mut act = [0usize; NR];
        let mut n_active = 0;
        for s in 0..NZ {
            if active[s] {
                act[n_active] = s;
                n_active += 1;
            }
        }
        debug_assert_eq!(n_active, unknowns);
        let rz = [
            geometry.arm_frame(0)?,
            geometry.arm_frame(1)?,
            geometry.arm_frame(2)?,
        ];
        Ok(Self {
            geometry,
            shape,
            arrangement,
            options: LoopOptions::default(),
            active,
            scale,
            act,
            n_active,
            rz,
            z: [0.0; NZ],
            warm: false,
            factor: None,
            hist: [[0.0; NZ]; 3],
            hist_r: [SVector::zeros(); 3],
            last_r: SVector::zeros(),
            hist_len: 0,
            gap: 0,
            cond_v: SVector::zeros(),
            last_good: None,
        })
    }

    /// Replaces the Newton options. Errors: a tolerance or the condition limit not a positive
    /// finite number, an innovation or jump tolerance not positive (infinity allowed: check
    /// off), or `max_iterations` outside `1..=`[`MAX_LOOP_ITERATIONS`].
    pub fn with_options(mut self, options: LoopOptions) -> Result<Self, LoopError> {
        for (parameter, value) in [
            ("position_tolerance", options.position_tolerance),
            ("angle_tolerance", options.angle_tolerance),
            ("condition_limit", options.condition_limit),
        ] {
            if !(value > 0.0 && value.is_finite()) {
                return Err(LoopError::InvalidParameter { parameter, value });
            }
        }
        for (parameter, value) in [
            ("innovation_tolerance", options.innovation_tolerance),
            ("jump_tolerance", options.jump_tolerance),
        ] {
            if !(value > 0.0) {
                return Err(LoopError::InvalidParameter { parameter, value });
            }
        }
        if options.max_iterations == 0 || options.max_iterations > MAX_LOOP_ITERATIONS {
            return Err(LoopError::InvalidParameter {
                parameter: "max_iterations (1..=1000)",
                value: options.max_iterations as f64,
            });
        }
        self.options = options;
        Ok(self)
    }

    /// The sensing arrangement.
    pub fn arrangement(&self) -> Arrangement {
        self.arrangement
    }

    /// The link model.
    pub fn shape(&self) -> &LinkShape<K> {
        &self.shape
    }

    /// Forgets the warm start, the prediction history and the last good estimate: the next
    /// cycle starts from the rigid pose of its motor angles.
    pub fn reset(&mut self) {
        self.warm = false;
        self.factor = None;
        self.hist_len = 0;
        self.gap = 0;
        self.cond_v = SVector::zeros();
        self.last_good = None;
    }

    /// The options in use.
    pub fn options(&self) -> &LoopOptions {
        &self.options
    }

    /// Number of unknowns of the loop-closure system (18 unless least squares).
    pub fn unknowns(&self) -> usize {
        self.arrangement.unknowns(K)
    }

    fn amplitudes(z: &Slots, i: usize) -> [f64; K] {
        let mut a = [0.0; K];
        for k in 0..K {
            a[k] = z[leg_slot(i, 4 + k)];
        }
        a
    }

    /// The closure of link `i` for the tip `tip` of its amplitudes (the module's equations):
    /// the intermediate frames the derivatives need, the position gap (m) and the relative
    /// rotation between the link's tip and its platform joint.
    #[inline]
    fn leg_pose(&self, z: &Slots, rp: &Matrix3<f64>, i: usize, tip: &LinkTip) -> LegPose {
        let g = &self.geometry;
        let q = z[24 + i];
        let b = leg_slot(i, 0);
        let (qna, alpha, psi, phi) = (z[b], z[b + 1], z[b + 2], z[b + 3]);
        let (sq, cq) = sin_cos(q);
        let rzb = &self.rz[i];
        let elbow = rzb
            * Vector3::new(
                g.base_radius() + g.upper_arm() * cq,
                0.0,
                -g.upper_arm() * sq,
            );
        let r0 = rzb * ry(q + qna) * rz(alpha);
        let t = Vector3::new(tip.x, 0.0, tip.z);
        let bm = ry(-tip.slope) * rz(psi);
        let rpc = rp * (rzb * Vector3::new(g.platform_radius(), 0.0, 0.0));
        let plat = rp * rzb * ry(phi);
        let m = plat.transpose() * (r0 * bm);
        let pos = elbow + r0 * t - Vector3::new(z[0], z[1], z[2]) - rpc;
        LegPose {
            r0,
            t,
            bm,
            rpc,
            plat,
            m,
            pos,
        }
    }

    /// Scaled residual of link `i` (position / `l_T`, orientation in rad).
    #[inline]
    fn leg_residual(&self, z: &Slots, rp: &Matrix3<f64>, i: usize) -> [f64; 6] {
        let pose = self.leg_pose(z, rp, i, &self.shape.tip(&Self::amplitudes(z, i)));
        pose.residual(self.geometry.lower_arm())
    }

    /// The residual and its exact derivatives [`Derivatives`] at `z` (module docs: the
    /// position and orientation closure of each arm, differentiated by hand — `ρ` through the
    /// left Jacobian of the exponential map, the amplitudes through the tip quadrature). Each
    /// link's rows depend on its own slots, its motor angle and the platform's six.
    fn residual_and_derivatives(&self, z: &Slots) -> (SVector<f64, NR>, Derivatives) {
        let g = &self.geometry;
        let l = g.lower_arm();
        let rho = Vector3::new(z[3], z[4], z[5]);
        let rp = rotation(&rho);
        let jl = left_jacobian(&rho);
        let (ey, ez) = (Vector3::y(), Vector3::z());
        let mut r = SVector::<f64, NR>::zeros();
        let mut d = Derivatives::zeros();
        for i in 0..3 {
            let b = leg_slot(i, 0);
            let (tip, dtip) = self.shape.tip_and_derivatives(&Self::amplitudes(z, i));
            let pose = self.leg_pose(z, &rp, i, &tip);
            let (r0, t, bm, rpc, plat, m) = (pose.r0, pose.t, pose.bm, pose.rpc, pose.plat, pose.m);
            let (sq, cq) = sin_cos(z[24 + i]);
            let d_elbow = self.rz[i] * Vector3::new(-g.upper_arm() * sq, 0.0, -g.upper_arm() * cq);
            let (alpha, psi) = (z[b + 1], z[b + 2]);
            let row = 6 * i;
            let mut put = |slot: usize, dpos: Vector3<f64>, dm: Vector3<f64>| {
                let sc = self.scale[slot];
                for k in 0..3 {
                    d[(row + k, slot)] = dpos[k] / l * sc;
                    d[(row + 3 + k, slot)] = dm[k] * sc;
                }
            };
            // Platform position and rotation.
            for k in 0..3 {
                let mut e = Vector3::zeros();
                e[k] = -1.0;
                put(k, e, Vector3::zeros());
                let w = jl.column(k).into_owned();
                let wp = plat.transpose() * w;
                put(3 + k, -w.cross(&rpc), vee_skew(&(-hat(&wp) * m)));
            }
            // Elbow angle q_na (and the motor angle, which also moves the elbow): r0 turns
            // about u = Rz(α)ᵀ y.
            let (sa, ca) = sin_cos(alpha);
            let u = Vector3::new(sa, ca, 0.0);
            let dpos_u = r0 * u.cross(&t);
            let dm_u = vee_skew(&(m * hat(&(bm.transpose() * u))));
            put(b, dpos_u, dm_u);
            put(24 + i, dpos_u + d_elbow, dm_u);
            // α: r0 turns about its z.
            put(
                b + 1,
                r0 * ez.cross(&t),
                vee_skew(&(m * hat(&(bm.transpose() * ez)))),
            );
            // ψ: the leg turns about its tip z.
            put(b + 2, Vector3::zeros(), vee_skew(&(m * hat(&ez))));
            // φ: the platform joint turns about the arm's y.
            put(b + 3, Vector3::zeros(), vee_skew(&(-hat(&ey) * m)));
            // Amplitudes: tip position through the quadrature, tip slope about v = Rz(ψ)ᵀ y.
            let (sp, cp) = sin_cos(psi);
            let v = Vector3::new(sp, cp, 0.0);
            let dm_v = vee_skew(&(m * hat(&v)));
            for k in 0..K {
                let dt = Vector3::new(dtip[k][0], 0.0, dtip[k][1]);
                put(b + 4 + k, r0 * dt, dm_v * (-dtip[k][2]));
            }
            let leg_r = pose.residual(l);
            for k in 0..6 {
                r[row + k] = leg_r[k];
            }
        }
        (r, d)
    }

    /// The active (unknown) columns of `d`, compressed: column `c` for slot `self.act[c]`.
    fn active_columns(&self, d: &Derivatives) -> Jac {
        let mut j = Jac::zeros();
        for c in 0..self.n_active {
            j.set_column(c, &d.column(self.act[c]));
        }
        j
    }

    /// `Σ_s ∂R/∂z_s · v_s` over the measured and fixed slots (unscaled `v`).
    fn along_inputs(&self, d: &Derivatives, v: &Slots) -> SVector<f64, NR> {
        let mut out = SVector::<f64, NR>::zeros();
        for s in 0..NZ {
            if !self.active[s] && v[s] != 0.0 {
                out += d.column(s) * (v[s] / self.scale[s]);
            }
        }
        out
    }

    fn residual(&self, z: &Slots) -> SVector<f64, NR> {
        let rp = rotation(&Vector3::new(z[3], z[4], z[5]));
        let mut r = SVector::<f64, NR>::zeros();
        for i in 0..3 {
            let leg = self.leg_residual(z, &rp, i);
            for k in 0..6 {
                r[6 * i + k] = leg[k];
            }
        }
        r
    }

    /// Forward-difference Jacobian of the residual with respect to the active slots (scaled
    /// variables, column `c` for slot `self.act[c]`) — the independent check of
    /// [`Self::residual_and_derivatives`] in the tests.
    #[cfg(test)]
    fn jacobian(&self, z: &Slots, r0: &SVector<f64, NR>) -> Jac {
        const H: f64 = 1e-7;
        let mut j = Jac::zeros();
        let mut zp = *z;
        let rp = rotation(&Vector3::new(z[3], z[4], z[5]));
        for c in 0..self.n_active {
            let s = self.act[c];
            zp[s] = z[s] + H * self.scale[s];
            if s < 6 {
                let r = self.residual(&zp);
                for row in 0..NR {
                    j[(row, c)] = (r[row] - r0[row]) / H;
                }
            } else {
                let i = (s - 6) / 6;
                let leg = self.leg_residual(&zp, &rp, i);
                for k in 0..6 {
                    j[(6 * i + k, c)] = (leg[k] - r0[6 * i + k]) / H;
                }
            }
            zp[s] = z[s];
        }
        j
    }

    /// Factorises the linearised loop closure: LU of `J` for the square arrangements, Cholesky
    /// of `JᵀJ` (unused columns padded with the identity) for the least-squares one.
    fn factor(&self, j: &Jac) -> Result<Factor, LoopError> {
        if self.n_active == NR {
            let lu = j.lu();
            if !lu.is_invertible() {
                return Err(LoopError::Singular);
            }
            Ok(Factor::Square(lu))
        } else {
            let mut n: Jac = j.transpose() * j;
            for c in self.n_active..NR {
                n[(c, c)] = 1.0;
            }
            let chol = n.cholesky().ok_or(LoopError::Singular)?;
            Ok(Factor::LeastSquares(chol, *j))
        }
    }

    /// `x = −J⁺ rhs` in active (scaled) coordinates.
    fn apply(f: &Factor, rhs: &SVector<f64, NR>) -> Result<SVector<f64, NR>, LoopError> {
        let x = match f {
            Factor::Square(lu) => lu.solve(&(-rhs)).ok_or(LoopError::Singular)?,
            Factor::LeastSquares(chol, j) => chol.solve(&(-(j.transpose() * rhs))),
        };
        if x.iter().all(|v| v.is_finite()) {
            Ok(x)
        } else {
            Err(LoopError::Singular)
        }
    }

    /// Adds the active-coordinate step `dx` (scaled) to `z`; returns its max-norm.
    fn step(&self, z: &mut Slots, dx: &SVector<f64, NR>) -> f64 {
        let mut m = 0.0f64;
        for c in 0..self.n_active {
            let s = self.act[c];
            z[s] += dx[c] * self.scale[s];
            m = m.max(abs(dx[c]));
        }
        m
    }

    fn check(values: &[f64; 3], argument: &'static str) -> Result<(), LoopError> {
        if values.iter().all(|v| v.is_finite()) {
            Ok(())
        } else {
            Err(LoopError::NonFinite { argument })
        }
    }

    /// Writes the arrangement's inputs (value, rate or acceleration readings) into slots.
    fn inputs(
        &self,
        u: &JointReadings,
        out: &mut Slots,
        what: &'static str,
    ) -> Result<(), LoopError> {
        Self::check(&u.motor, what)?;
        out[24..27].copy_from_slice(&u.motor);
        match self.arrangement {
            Arrangement::PlatformJoint => {
                Self::check(&u.platform, what)?;
                for i in 0..3 {
                    out[leg_slot(i, 3)] = u.platform[i];
                }
            }
            Arrangement::PlatformAndElbow => {
                Self::check(&u.platform, what)?;
                Self::check(&u.elbow, what)?;
                for i in 0..3 {
                    out[leg_slot(i, 3)] = u.platform[i];
                    out[leg_slot(i, 0)] = u.elbow[i];
                }
            }
            Arrangement::RootTangentSlope => {
                Self::check(&u.tip_slope, what)?;
                let per = self.shape.tip_psi[0];
                for i in 0..3 {
                    out[leg_slot(i, 4)] = u.tip_slope[i] / per;
                }
            }
        }
        Ok(())
    }

    /// Rigid start: the rigid pose of the motor angles, zero amplitudes, `φ = q_a + q_na`,
    /// `ψ = −α`.
    fn rigid_start(&mut self, q: [f64; 3]) -> Result<(), LoopError> {
        let g = &self.geometry;
        let p = g.forward(q)?;
        let pa = g.passive_angles(q, [0.0; 3], &p)?;
        let mut z = [0.0; NZ];
        z[0] = p.x;
        z[1] = p.y;
        z[2] = p.z;
        for i in 0..3 {
            z[leg_slot(i, 0)] = pa[i].q_na;
            z[leg_slot(i, 1)] = pa[i].alpha;
            z[leg_slot(i, 2)] = -pa[i].alpha;
            z[leg_slot(i, 3)] = q[i] + pa[i].q_na;
        }
        self.z = z;
        self.warm = true;
        Ok(())
    }

    /// One control cycle: readings (rad), their rates (rad/s) and accelerations (rad/s²) →
    /// [`LoopEstimate`]. The state moves to the new solution only on success.
    ///
    /// The cycle checks itself: Newton starts from the state the last three good cycles predict
    /// (quadratic extrapolation; the previous solution before there are three), the innovation
    /// (residual there with the new readings, minus the residual the history predicts — zero
    /// for the square arrangements) must stay within [`LoopOptions::innovation_tolerance`], the
    /// warm-started iteration falls back to full Newton before giving up, a residual at
    /// [`RESIDUAL_FLOOR`] is accepted, and the solution must stay within
    /// [`LoopOptions::jump_tolerance`] of the prediction. [`LoopEstimate::quality`] records how.
    ///
    /// Errors: [`LoopError::NonFinite`] for a used input that is NaN/inf,
    /// [`LoopError::Inconsistent`], [`LoopError::NotConverged`], [`LoopError::BranchJump`],
    /// [`LoopError::Singular`], [`LoopError::Kinematics`] (rigid start out of the workspace).
    pub fn estimate(
        &mut self,
        reading: &JointReadings,
        rate: &JointReadings,
        acc: &JointReadings,
    ) -> Result<LoopEstimate<K>, LoopError> {
        let mut zin = [0.0; NZ];
        self.inputs(reading, &mut zin, "reading")?;
        let mut ud = [0.0; NZ];
        self.inputs(rate, &mut ud, "rate")?;
        let mut udd = [0.0; NZ];
        self.inputs(acc, &mut udd, "acceleration")?;
        let (saved, saved_factor, saved_warm) = (self.z, self.factor, self.warm);
        // Cold start on the first cycle and when re-acquiring after more than COAST_SAMPLES
        // failed ones: the stale warm start could lead Newton onto another solution branch; the
        // rigid pose (zero amplitudes) leads it to the one of small deflections.
        if !self.warm || self.gap > COAST_SAMPLES {
            if let Err(e) = self.rigid_start(reading.motor) {
                self.gap = self.gap.saturating_add(1);
                return Err(e);
            }
            self.factor = None;
            self.hist_len = 0;
        }
        let result = self.solve(&zin, &ud, &udd);
        match &result {
            Ok(e) => {
                if self.gap > 0 {
                    self.hist_len = 0;
                }
                self.hist[2] = self.hist[1];
                self.hist[1] = self.hist[0];
                self.hist[0] = self.z;
                self.hist_r[2] = self.hist_r[1];
                self.hist_r[1] = self.hist_r[0];
                self.hist_r[0] = self.last_r;
                self.hist_len = (self.hist_len + 1).min(3);
                self.gap = 0;
                self.last_good = Some(*e);
            }
            Err(_) => {
                self.z = saved;
                self.factor = saved_factor;
                self.warm = saved_warm;
                self.gap = self.gap.saturating_add(1);
            }
        }
        result
    }

    /// [`Self::estimate`] for a controller that must not stop: on failure the last good
    /// estimate with [`SampleStatus::Held`] (the error inside), else the new one with its
    /// status ([`Self::status`]). A later good sample recovers by itself (no [`Self::reset`]).
    /// Errors: only when a cycle fails before any good one (nothing to hold).
    pub fn estimate_or_hold(
        &mut self,
        reading: &JointReadings,
        rate: &JointReadings,
        acc: &JointReadings,
    ) -> Result<(LoopEstimate<K>, SampleStatus), LoopError> {
        match self.estimate(reading, rate, acc) {
            Ok(e) => Ok((e, self.status(&e))),
            Err(err) => match self.last_good {
                Some(g) => Ok((g, SampleStatus::Held(err))),
                None => Err(err),
            },
        }
    }

    /// The status of a successful cycle's estimate: [`SampleStatus::IllConditioned`] above
    /// [`LoopOptions::condition_limit`], else [`SampleStatus::Unchecked`] without a prediction,
    /// else [`SampleStatus::Ok`].
    pub fn status(&self, e: &LoopEstimate<K>) -> SampleStatus {
        if !(e.quality.condition <= self.options.condition_limit) {
            SampleStatus::IllConditioned
        } else if e.quality.innovation.is_none() {
            SampleStatus::Unchecked
        } else {
            SampleStatus::Ok
        }
    }

    /// The last good estimate (what [`Self::estimate_or_hold`] holds), if any since the last
    /// [`Self::reset`].
    pub fn last_good(&self) -> Option<&LoopEstimate<K>> {
        self.last_good.as_ref()
    }

    /// The state and residual the last good cycles predict for this one: quadratic
    /// extrapolation over uniformly spaced samples, coasting over `gap` failed ones (at most
    /// [`COAST_SAMPLES`]); `None` with fewer than three consecutive good cycles.
    fn prediction(&self) -> Option<(Slots, SVector<f64, NR>)> {
        if self.hist_len < 3 || self.gap > COAST_SAMPLES {
            return None;
        }
        let s = (self.gap + 1) as f64;
        let c = 0.5 * s * (s + 1.0);
        let (z1, z2, z3) = (&self.hist[0], &self.hist[1], &self.hist[2]);
        let mut p = [0.0; NZ];
        for k in 0..NZ {
            p[k] = z1[k] + s * (z1[k] - z2[k]) + c * (z1[k] - 2.0 * z2[k] + z3[k]);
        }
        let (r1, r2, r3) = (&self.hist_r[0], &self.hist_r[1], &self.hist_r[2]);
        let r = r1 + (r1 - r2) * s + (r1 - r2 * 2.0 + r3) * c;
        Some((p, r))
    }

    /// Whether every component of the active step `dx` (scaled) is within the physical
    /// tolerances (lengths in m, angles in rad).
    fn small_step(&self, dx: &SVector<f64, NR>) -> bool {
        (0..self.n_active).all(|c| {
            let s = self.act[c];
            let is_length = s < 3 || (6..24).contains(&s) && (s - 6) % 6 >= 4;
            let tol = if is_length {
                self.options.position_tolerance
            } else {
                self.options.angle_tolerance
            };
            abs(dx[c] * self.scale[s]) <= tol
        })
    }

    /// The inconsistency error for the innovation `r` at state `z`: the measured channel whose
    /// loop-closure column is most nearly parallel to `r`.
    fn inconsistent(&self, z: &Slots, r: &SVector<f64, NR>) -> LoopError {
        let (_, d) = self.residual_and_derivatives(z);
        let rn = r.norm();
        let (mut best, mut fit) = (None, 0.0f64);
        for s in 0..NZ {
            if self.active[s] {
                continue;
            }
            let channel = if s >= 24 {
                Channel {
                    reading: Reading::Motor,
                    link: s - 24,
                }
            } else {
                let (link, k) = ((s - 6) / 6, (s - 6) % 6);
                let reading = match k {
                    0 => Reading::Elbow,
                    3 => Reading::Platform,
                    4 => Reading::TipSlope,
                    _ => continue,
                };
                Channel { reading, link }
            };
            let col = d.column(s);
            let cn = col.norm();
            if cn > 0.0 && rn > 0.0 {
                let cos = abs(col.dot(r)) / (cn * rn);
                if cos > fit {
                    fit = cos;
                    best = Some(channel);
                }
            }
        }
        let named = fit > 0.9;
        LoopError::Inconsistent {
            innovation: r.amax(),
            channel: if named { best } else { None },
            fit: if named { fit } else { 0.0 },
        }
    }

    /// `(JᵀJ)⁻¹ x` with the factor of `J`.
    fn inverse_normal(f: &Factor, x: &SVector<f64, NR>) -> Option<SVector<f64, NR>> {
        match f {
            Factor::Square(lu) => {
                // P J = L U, so Jᵀ y = x is Uᵀ Lᵀ (P y) = x.
                let mut b = *x;
                if !lu.u().tr_solve_upper_triangular_mut(&mut b) {
                    return None;
                }
                if !lu.l().tr_solve_lower_triangular_mut(&mut b) {
                    return None;
                }
                lu.p().inv_permute_rows(&mut b);
                lu.solve(&b)
            }
            Factor::LeastSquares(chol, _) => Some(chol.solve(x)),
        }
    }

    /// Condition estimate `‖J‖_F / σ_min` ([`LoopQuality::condition`]) and the next
    /// inverse-iteration vector; infinity when the solves fail.
    fn condition(&self, f: &Factor, j: &Jac) -> (f64, SVector<f64, NR>) {
        let mut v = self.cond_v;
        let steps = if v.norm_squared() > 0.0 {
            1
        } else {
            let e = 1.0 / sqrt(self.n_active as f64);
            for c in 0..self.n_active {
                v[c] = e;
            }
            6
        };
        let mut lam = 0.0;
        for _ in 0..steps {
            let Some(y) = Self::inverse_normal(f, &v) else {
                return (f64::INFINITY, SVector::zeros());
            };
            lam = y.norm();
            if !(lam > 0.0 && lam.is_finite()) {
                return (f64::INFINITY, SVector::zeros());
            }
            v = y / lam;
        }
        let k = j.norm() * sqrt(lam);
        if k.is_finite() {
            (k, v)
        } else {
            (f64::INFINITY, SVector::zeros())
        }
    }

    fn fresh_factor(&self, z: &Slots) -> Result<Factor, LoopError> {
        self.factor(&self.active_columns(&self.residual_and_derivatives(z).1))
    }

    fn solve(
        &mut self,
        zin: &Slots,
        ud: &Slots,
        udd: &Slots,
    ) -> Result<LoopEstimate<K>, LoopError> {
        let pred = self.prediction();
        let mut z = match &pred {
            Some((p, _)) => *p,
            None => self.z,
        };
        for s in 0..NZ {
            if !self.active[s] {
                z[s] = zin[s];
            }
        }
        // Newton with the factor of the previous cycle's solution (1 ms away at 1 kHz: linear
        // convergence with a small ratio), refreshed when a step contracts by less than 4×; if
        // that hits the cap, full Newton (fresh Jacobian every step) with the same cap. One
        // Jacobian per cycle in the usual case — the one at the solution, needed for the rates.
        let mut factor = match self.factor {
            Some(f) => f,
            None => self.fresh_factor(&z)?,
        };
        let square = self.n_active == NR;
        let cap = self.options.max_iterations;
        let (mut iterations, mut refreshes) = (0usize, 0usize);
        let (mut converged, mut at_floor) = (false, false);
        let mut innovation = None;
        let mut last = f64::INFINITY;
        'phases: for phase in 0..2 {
            if phase == 1 {
                factor = self.fresh_factor(&z)?;
                refreshes += 1;
            }
            let mut prev = f64::INFINITY;
            for _ in 0..cap {
                let r = self.residual(&z);
                if iterations == 0
                    && let Some((_, rp)) = &pred
                {
                    let inn = r - rp;
                    let v = inn.amax();
                    innovation = Some(v);
                    if !(v <= self.options.innovation_tolerance) {
                        return Err(self.inconsistent(&z, &inn));
                    }
                }
                if square && r.amax() <= RESIDUAL_FLOOR {
                    converged = true;
                    at_floor = true;
                    break 'phases;
                }
                let dx = Self::apply(&factor, &r)?;
                last = self.step(&mut z, &dx);
                iterations += 1;
                if self.small_step(&dx) {
                    converged = true;
                    break 'phases;
                }
                if phase == 1 || last > 0.25 * prev {
                    factor = self.fresh_factor(&z)?;
                    refreshes += 1;
                }
                prev = last;
            }
        }
        if !converged {
            return Err(LoopError::NotConverged {
                iterations,
                step: last,
            });
        }
        let (mut r, dr) = self.residual_and_derivatives(&z);
        let factor = self.factor(&self.active_columns(&dr))?;
        if self.n_active < NR {
            // Gauss–Newton: one step with the Jacobian at the solution, so that Jᵀr = 0 holds
            // for this Jacobian and not the previous cycle's.
            let dx = Self::apply(&factor, &r)?;
            self.step(&mut z, &dx);
            r = self.residual(&z);
        }
        let residual = r.amax();
        let prediction_distance = pred.as_ref().map(|(p, _)| {
            let mut m = 0.0f64;
            for c in 0..self.n_active {
                let s = self.act[c];
                m = m.max(abs(z[s] - p[s]) / self.scale[s]);
            }
            m
        });
        if let Some(d) = prediction_distance
            && !(d <= self.options.jump_tolerance)
        {
            return Err(LoopError::BranchJump { distance: d });
        }
        let (condition, cond_v) = self.condition(&factor, &self.active_columns(&dr));
        let (mut res_pos, mut res_ang) = (0.0f64, 0.0f64);
        for i in 0..3 {
            for k in 0..3 {
                res_pos = res_pos.max(abs(r[6 * i + k]));
                res_ang = res_ang.max(abs(r[6 * i + 3 + k]));
            }
        }
        let quality = LoopQuality {
            iterations,
            refreshes,
            at_residual_floor: at_floor,
            residual_position: res_pos * self.geometry.lower_arm(),
            residual_angle: res_ang,
            condition,
            innovation,
            prediction_distance,
        };
        // Rates: J ż = −R_u u̇, with R_u the exact derivatives' input columns.
        let dir_u = |v: &Slots| {
            let mut d = [0.0; NZ];
            for s in 0..NZ {
                if !self.active[s] {
                    d[s] = v[s];
                }
            }
            d
        };
        let along = |d: &Slots, h: f64, sign: f64| {
            let mut out = z;
            for s in 0..NZ {
                out[s] += sign * h * d[s];
            }
            out
        };
        let step_for = |d: &Slots, target: f64| {
            let mut m = 0.0_f64;
            for s in 0..NZ {
                m = m.max(abs(d[s]) / self.scale[s]);
            }
            if m > 0.0 { target / m } else { 0.0 }
        };
        let du = dir_u(ud);
        let mut zdot = du;
        let x = Self::apply(&factor, &self.along_inputs(&dr, &du))?;
        for c in 0..self.n_active {
            let s = self.act[c];
            zdot[s] = x[c] * self.scale[s];
        }
        // Accelerations: J z̈ = −(R_u ü + D²R[(ż, u̇)]).
        let h2 = step_for(&zdot, 1e-4);
        let second = if h2 > 0.0 {
            (self.residual(&along(&zdot, h2, 1.0)) + self.residual(&along(&zdot, h2, -1.0))
                - r * 2.0)
                / (h2 * h2)
        } else {
            SVector::zeros()
        };
        let duu = dir_u(udd);
        let mut zddot = duu;
        let x = Self::apply(&factor, &(self.along_inputs(&dr, &duu) + second))?;
        for c in 0..self.n_active {
            let s = self.act[c];
            zddot[s] = x[c] * self.scale[s];
        }
        let finite = z.iter().chain(&zdot).chain(&zddot).all(|v| v.is_finite());
        if !finite {
            return Err(LoopError::NonFinite {
                argument: "loop closure (overflow)",
            });
        }
        let mut est = LoopEstimate {
            deflection: [0.0; 3],
            deflection_rate: [0.0; 3],
            deflection_acc: [0.0; 3],
            tip_slope: [0.0; 3],
            amplitudes: [[0.0; K]; 3],
            amplitude_rates: [[0.0; K]; 3],
            amplitude_accs: [[0.0; K]; 3],
            tcp: Vector3::new(z[0], z[1], z[2]),
            tcp_rate: Vector3::new(zdot[0], zdot[1], zdot[2]),
            tcp_acc: Vector3::new(zddot[0], zddot[1], zddot[2]),
            platform_rotation: Vector3::new(z[3], z[4], z[5]),
            joints: [[0.0; 4]; 3],
            iterations,
            residual,
            quality,
        };
        let mut all_finite = true;
        for i in 0..3 {
            let a = Self::amplitudes(&z, i);
            let (ad, add) = (Self::amplitudes(&zdot, i), Self::amplitudes(&zddot, i));
            let k = self.shape.tip_deflection_kinematics(&a, &ad, &add);
            all_finite &= k.iter().all(|v| v.is_finite());
            est.amplitude_rates[i] = ad;
            est.amplitude_accs[i] = add;
            est.deflection[i] = k[0];
            est.deflection_rate[i] = k[1];
            est.deflection_acc[i] = k[2];
            est.tip_slope[i] = self.shape.tip(&a).slope;
            est.amplitudes[i] = a;
            for m in 0..4 {
                est.joints[i][m] = z[leg_slot(i, m)];
            }
        }
        // The tip kinematics multiply rates and accelerations: inputs near the f64 range (e.g.
        // motor accelerations of 1e308 rad/s²) overflow there although the state stayed finite.
        if !(all_finite && est.tip_slope.iter().all(|v| v.is_finite())) {
            return Err(LoopError::NonFinite {
                argument: "tip deflection kinematics (overflow: rates or accelerations too large)",
            });
        }
        // Only a cycle that succeeded moves the state.
        self.z = z;
        self.factor = Some(factor);
        self.cond_v = cond_v;
        self.last_r = r;
        Ok(est)
    }
}

#[cfg(test)]
mod tests {
    //! The hand-derived derivatives of the loop closure against central differences of the
    //! residual itself, at states that are not solutions (the derivatives hold everywhere):
    //! a tilted platform both beyond and inside the rotation's series branch, two bent modes,
    //! passive angles off their rigid values.
    use super::*;

    fn state(g: &DeltaGeometry, rho: [f64; 3]) -> Slots {
        let q = [0.3, -0.15, 0.42];
        let p = g.forward(q).unwrap();
        let pa = g.passive_angles(q, [0.0; 3], &p).unwrap();
        let mut z = [0.0; NZ];
        z[0] = p.x + 1e-3;
        z[1] = p.y - 2e-3;
        z[2] = p.z + 5e-4;
        z[3..6].copy_from_slice(&rho);
        for i in 0..3 {
            let b = leg_slot(i, 0);
            z[b] = pa[i].q_na + 0.01 * (i as f64 + 1.0);
            z[b + 1] = pa[i].alpha - 0.02;
            z[b + 2] = -pa[i].alpha + 0.03;
            z[b + 3] = q[i] + pa[i].q_na - 0.015;
            z[b + 4] = 2e-3 * (1.0 - i as f64);
            z[b + 5] = -5e-4 + 3e-4 * i as f64;
            z[24 + i] = q[i];
        }
        z
    }

    #[test]
    fn exact_derivatives_equal_central_differences() {
        let g = DeltaGeometry::paper();
        let shape = LinkShape::<2>::pinned_pinned(g.lower_arm()).unwrap();
        let s = LoopSensor::new(g, shape, Arrangement::PlatformAndElbow).unwrap();
        for rho in [[0.03, -0.02, 0.05], [2e-5, 1e-5, -3e-5]] {
            let z = state(&g, rho);
            let (r, d) = s.residual_and_derivatives(&z);
            assert!((r - s.residual(&z)).amax() < 1e-15);
            let h = 1e-6;
            let mut worst = 0.0f64;
            for slot in 0..NZ {
                let (mut zp, mut zm) = (z, z);
                zp[slot] += h * s.scale[slot];
                zm[slot] -= h * s.scale[slot];
                let fd = (s.residual(&zp) - s.residual(&zm)) / (2.0 * h);
                let col = d.column(slot);
                worst = worst.max((fd - col).amax());
                assert!(col.amax() > 1e-3, "slot {slot} moves no residual");
            }
            println!("ρ = {rho:?}: worst mismatch {worst:e}");
            assert!(worst < 1e-8, "ρ = {rho:?}: worst mismatch {worst:e}");
            // The forward-difference Jacobian of the active columns agrees to its own accuracy.
            let fdj = s.jacobian(&z, &r);
            let exact = s.active_columns(&d);
            assert!((fdj - exact).amax() < 1e-5, "{:e}", (fdj - exact).amax());
        }
    }

    #[test]
    fn condition_estimate_brackets_the_svd() {
        // Independent truth: nalgebra's SVD of the same Jacobian. With `‖J‖_F ∈ [σ_max,
        // √n σ_max]` and inverse iteration converging to `σ_min`, the estimate lies in
        // `[κ₂, √n κ₂]` once the vector has converged (a few cycles at one pose).
        let g = DeltaGeometry::paper();
        for arr in [Arrangement::PlatformJoint, Arrangement::RootTangentSlope] {
            let shape = LinkShape::<1>::pinned_pinned(g.lower_arm()).unwrap();
            let mut s = LoopSensor::new(g, shape, arr).unwrap();
            for q in [[0.3, -0.15, 0.42], [0.0, 0.0, 0.0], [-0.45, 0.5, 0.1]] {
                let p = g.forward(q).unwrap();
                let pa = g.passive_angles(q, [0.0; 3], &p).unwrap();
                let r = JointReadings {
                    motor: q,
                    platform: [0, 1, 2].map(|i| q[i] + pa[i].q_na),
                    elbow: [0, 1, 2].map(|i| pa[i].q_na),
                    tip_slope: [0.0; 3],
                };
                s.reset();
                let zero = JointReadings::default();
                let mut e = s.estimate(&r, &zero, &zero).unwrap();
                for _ in 0..30 {
                    e = s.estimate(&r, &zero, &zero).unwrap();
                }
                let j = s.active_columns(&s.residual_and_derivatives(&s.z).1);
                let sv = j.svd(false, false).singular_values;
                let kappa = sv.max() / sv.min();
                let est = e.quality.condition;
                println!(
                    "{arr:?} {q:?}: estimate {est:.4e}, SVD {kappa:.4e}, residual {:.2e}",
                    e.residual
                );
                assert!(est >= kappa * (1.0 - 1e-6), "{est} < {kappa}");
                assert!(
                    est <= kappa * sqrt(NR as f64) * (1.0 + 1e-6),
                    "{est} > √18 {kappa}"
                );
            }
        }
    }
}
