//! The deformation model of one lower link: mode shapes of the tangent angle, the tip by
//! Gauss–Legendre quadrature.
// `!(x > tol)` is deliberate: it is true for NaN too.
#![allow(clippy::neg_cmp_op_on_partial_ord, clippy::needless_range_loop)]

use core::f64::consts::PI;

use super::error::LoopError;
use crate::math::{SMALL_ANGLE, abs, sin_cos, sin_cos_small};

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
pub(super) fn quadrature(length: f64) -> ([f64; QUADRATURE_POINTS], [f64; QUADRATURE_POINTS]) {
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
    pub(super) length: f64,
    pub(super) weights: [f64; QUADRATURE_POINTS],
    pub(super) psi: [[f64; QUADRATURE_POINTS]; K],
    pub(super) tip_psi: [f64; K],
    /// The one-mode tip's amplitude series ([`Self::tip_fast`]).
    series: TipSeries,
}

/// For one mode (`θ = a ψ`), the tip integrals are power series in `a` whose coefficients are
/// the quadrature's moments `μ_m = Σ_q w_q ψ_q^m`: `X = Σ (−1)ⁿ a²ⁿ μ₂ₙ/(2n)!`,
/// `Z = Σ (−1)ⁿ a²ⁿ⁺¹ μ₂ₙ₊₁/(2n+1)!`, through `a⁹` — exactly [`small_angle_poly`] at each
/// point, summed over the points once and for all, valid while `|a| max|ψ_q| ≤ SMALL_ANGLE`.
#[derive(Clone, Copy, Debug, PartialEq)]
struct TipSeries {
    /// `(−1)ⁿ μ₂ₙ/(2n)!` and `(−1)ⁿ μ₂ₙ₊₁/(2n+1)!`, n = 0..5.
    cx: [f64; 5],
    cz: [f64; 5],
    /// `max_q |ψ_q|` of the first mode, rad/m.
    psi_max: f64,
}

impl TipSeries {
    fn new(weights: &[f64; QUADRATURE_POINTS], psi: &[f64; QUADRATURE_POINTS]) -> Self {
        let mut mu = [0.0; 10];
        let mut psi_max = 0.0f64;
        for q in 0..QUADRATURE_POINTS {
            let mut p = weights[q];
            for m in 0..10 {
                mu[m] += p;
                p *= psi[q];
            }
            psi_max = psi_max.max(abs(psi[q]));
        }
        let (mut cx, mut cz) = ([0.0; 5], [0.0; 5]);
        let mut fact = 1.0;
        for m in 0..10 {
            if m > 0 {
                fact *= m as f64;
            }
            let sign = if (m / 2) % 2 == 0 { 1.0 } else { -1.0 };
            if m % 2 == 0 {
                cx[m / 2] = sign * mu[m] / fact;
            } else {
                cz[m / 2] = sign * mu[m] / fact;
            }
        }
        Self { cx, cz, psi_max }
    }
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
pub(super) fn small_sin_cos(t: f64) -> (f64, f64) {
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
        // (K ≥ 1: both constructors refuse zero modes before this.)
        let series = TipSeries::new(&weights, &psi[0]);
        Ok(Self {
            length,
            weights,
            psi,
            tip_psi,
            series,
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
    pub(super) fn tangent_angles(&self, a: &[f64; K]) -> [f64; QUADRATURE_POINTS] {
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
        LinkTip {
            x,
            z,
            slope: self.tip_slope(a),
        }
    }

    /// The tip's tangent angle `θ_tip = Σ a_k ψ_k(L)` (rad; linear in the amplitudes, the same
    /// value as [`Self::tip`]'s without the quadrature).
    #[inline]
    pub(super) fn tip_slope(&self, a: &[f64; K]) -> f64 {
        let mut slope = 0.0;
        for k in 0..K {
            slope += a[k] * self.tip_psi[k];
        }
        slope
    }

    /// [`Self::tip`] and its derivatives with respect to each amplitude: per mode `k`,
    /// `[∂X/∂a_k, ∂Z/∂a_k, ∂θ_tip/∂a_k]` = `[−∫sin θ ψ_k, ∫cos θ ψ_k, ψ_k(L)]` (same quadrature).
    pub(super) fn tip_and_derivatives(&self, a: &[f64; K]) -> (LinkTip, [[f64; 3]; K]) {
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

    /// [`Self::tip`] for the structured solver, with the derivatives of
    /// [`Self::tip_and_derivatives`] written to `d` when given; the tangent angles' sines and
    /// cosines from [`crate::math::sin_cos_small`] (short Taylor polynomials below 0.1 rad, the
    /// fdlibm kernels beyond) instead of [`Self::tip`]'s (the same values to a few ulp).
    /// `sc`, when given, receives the tangent angles' `(sin, cos)` at the quadrature points
    /// (for [`Self::tip_along`]).
    #[inline]
    pub(super) fn tip_fast(
        &self,
        a: &[f64; K],
        d: Option<&mut [[f64; 3]; K]>,
        sc_out: Option<&mut [(f64, f64); QUADRATURE_POINTS]>,
    ) -> LinkTip {
        let ts = &self.series;
        if K == 1 && sc_out.is_none() && abs(a[0]) * ts.psi_max <= SMALL_ANGLE {
            // One mode, small angles: the amplitude series (type docs of `TipSeries`).
            let (a0, u) = (a[0], a[0] * a[0]);
            let (cx, cz) = (&ts.cx, &ts.cz);
            let x = cx[0] + u * (cx[1] + u * (cx[2] + u * (cx[3] + u * cx[4])));
            let z = a0 * (cz[0] + u * (cz[1] + u * (cz[2] + u * (cz[3] + u * cz[4]))));
            if let Some(d) = d {
                let dx =
                    a0 * (2.0 * cx[1] + u * (4.0 * cx[2] + u * (6.0 * cx[3] + u * 8.0 * cx[4])));
                let dz = cz[0]
                    + u * (3.0 * cz[1] + u * (5.0 * cz[2] + u * (7.0 * cz[3] + u * 9.0 * cz[4])));
                d[0] = [dx, dz, self.tip_psi[0]];
            }
            return LinkTip {
                x,
                z,
                slope: a0 * self.tip_psi[0],
            };
        }
        let th = self.tangent_angles(a);
        let (mut x, mut z) = (0.0, 0.0);
        let mut sc = [(0.0, 0.0); QUADRATURE_POINTS];
        for q in 0..QUADRATURE_POINTS {
            let t = th[q];
            sc[q] = sin_cos_small(t);
            x += self.weights[q] * sc[q].1;
            z += self.weights[q] * sc[q].0;
        }
        let mut slope = 0.0;
        for k in 0..K {
            slope += a[k] * self.tip_psi[k];
        }
        if let Some(d) = d {
            for k in 0..K {
                let (mut dx, mut dz) = (0.0, 0.0);
                for q in 0..QUADRATURE_POINTS {
                    let wp = self.weights[q] * self.psi[k][q];
                    dx -= wp * sc[q].0;
                    dz += wp * sc[q].1;
                }
                d[k] = [dx, dz, self.tip_psi[k]];
            }
        }
        if let Some(out) = sc_out {
            *out = sc;
        }
        LinkTip { x, z, slope }
    }

    /// The tip's first and second derivatives along a constant amplitude rate `a_dot`, from the
    /// tangent angles' `(sin, cos)` `sc` of [`Self::tip_fast`] at the amplitudes:
    /// `[X', Z'] = [−∫sin θ θ̇, ∫cos θ θ̇]`, `[X'', Z''] = [−∫cos θ θ̇², −∫sin θ θ̇²]` with
    /// `θ̇ = Σ ψ_k ȧ_k` (the slope is linear in `a`: its rate is `Σ ψ_k(L) ȧ_k`, its second
    /// derivative zero). Returns `([X', Z'], [X'', Z''], θ̇_tip)`, m/s, m/s², rad/s per unit
    /// parameter rate.
    #[inline]
    pub(super) fn tip_along(
        &self,
        sc: &[(f64, f64); QUADRATURE_POINTS],
        a_dot: &[f64; K],
    ) -> ([f64; 2], [f64; 2], f64) {
        let thd = self.tangent_angles(a_dot);
        let (mut d1, mut d2) = ([0.0; 2], [0.0; 2]);
        for q in 0..QUADRATURE_POINTS {
            let (s, c) = sc[q];
            let w = self.weights[q] * thd[q];
            d1[0] -= w * s;
            d1[1] += w * c;
            d2[0] -= w * thd[q] * c;
            d2[1] -= w * thd[q] * s;
        }
        let mut slope = 0.0;
        for k in 0..K {
            slope += a_dot[k] * self.tip_psi[k];
        }
        (d1, d2, slope)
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
        let mut sc = [(0.0, 0.0); QUADRATURE_POINTS];
        for q in 0..QUADRATURE_POINTS {
            sc[q] = small_sin_cos(th[q]);
        }
        self.tip_deflection_kinematics_at(&sc, a_dot, a_ddot)
    }

    /// [`Self::tip_deflection_kinematics`] from the tangent angles' `(sin, cos)` at the
    /// quadrature points (as [`Self::tip_fast`] gives them).
    #[inline]
    pub(super) fn tip_deflection_kinematics_at(
        &self,
        sc: &[(f64, f64); QUADRATURE_POINTS],
        a_dot: &[f64; K],
        a_ddot: &[f64; K],
    ) -> [f64; 3] {
        let thd = self.tangent_angles(a_dot);
        let thdd = self.tangent_angles(a_ddot);
        let mut out = [0.0; 3];
        for q in 0..QUADRATURE_POINTS {
            let (s, c) = sc[q];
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
        // (K ≥ 1: both constructors refuse zero modes before this.)
        let series = TipSeries::new(&weights, &psi[0]);
        Ok(Self {
            length,
            weights,
            psi,
            tip_psi,
            series,
        })
    }
}

#[cfg(test)]
mod tests {
    //! The structured solver's tip evaluation (the one-mode amplitude series and the pointwise
    //! polynomials) against the same quadrature with the library's sine and cosine, and its
    //! derivatives against central differences of that.
    use super::*;

    /// The tip by the quadrature with the platform's libm (independent of both polynomials).
    fn libm_tip<const K: usize>(shape: &LinkShape<K>, a: &[f64; K]) -> LinkTip {
        let th = shape.tangent_angles(a);
        let (mut x, mut z) = (0.0, 0.0);
        for q in 0..QUADRATURE_POINTS {
            let (s, c) = sin_cos(th[q]);
            x += shape.weights[q] * c;
            z += shape.weights[q] * s;
        }
        LinkTip {
            x,
            z,
            slope: shape.tip_slope(a),
        }
    }

    fn check<const K: usize>(shape: &LinkShape<K>, a: [f64; K]) {
        let reference = libm_tip(shape, &a);
        let mut d = [[0.0; 3]; K];
        let fast = shape.tip_fast(&a, Some(&mut d), None);
        let mut sc = [(0.0, 0.0); QUADRATURE_POINTS];
        let mut d2 = [[0.0; 3]; K];
        let pointwise = shape.tip_fast(&a, Some(&mut d2), Some(&mut sc));
        let l = shape.length;
        for t in [&fast, &pointwise] {
            assert!(
                (t.x - reference.x).abs() < 4e-16 * l,
                "{a:?}: X {:e}",
                t.x - reference.x
            );
            assert!(
                (t.z - reference.z).abs() < 4e-16 * l,
                "{a:?}: Z {:e}",
                t.z - reference.z
            );
            assert_eq!(t.slope, reference.slope);
        }
        for k in 0..K {
            let h = 1e-6;
            let (mut ap, mut am) = (a, a);
            ap[k] += h;
            am[k] -= h;
            let (tp, tm) = (libm_tip(shape, &ap), libm_tip(shape, &am));
            let fd = [(tp.x - tm.x) / (2.0 * h), (tp.z - tm.z) / (2.0 * h)];
            for j in 0..2 {
                assert!(
                    (d[k][j] - fd[j]).abs() < 1e-8,
                    "{a:?} mode {k}: {:e}",
                    d[k][j] - fd[j]
                );
                let e = (d[k][j] - d2[k][j]).abs();
                assert!(e < 1e-14 * d2[k][j].abs().max(1.0), "{a:?} mode {k}: {e:e}");
            }
        }
    }

    #[test]
    fn the_fast_tip_agrees_with_the_reference_inside_and_beyond_the_small_angle_series() {
        let one = LinkShape::<1>::pinned_pinned(0.4).unwrap();
        // Mode 1's largest tangent angle is 2π/L · a: the series holds to |a| ≤ 0.1 L / 2π.
        let edge = SMALL_ANGLE / one.series.psi_max;
        for a in [
            0.0,
            1e-5,
            -3e-3,
            0.5 * edge,
            -0.999 * edge,
            1.001 * edge,
            0.02,
            -0.05,
        ] {
            check(&one, [a]);
        }
        let two = LinkShape::<2>::pinned_pinned(0.4).unwrap();
        for a in [[0.0, 0.0], [3e-3, -1e-3], [-0.01, 0.004], [0.02, 0.01]] {
            check(&two, a);
        }
    }
}
