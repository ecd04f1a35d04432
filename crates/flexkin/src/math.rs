//! Elementary functions that work with and without `std`, and the few SO(3) helpers the loop
//! closure needs (elementary rotations, the exponential map and its left Jacobian).
//!
//! With `std` the inherent `f64` methods compile to hardware instructions; without it `libm`
//! supplies portable implementations, so the same code runs on a motion controller.
#![allow(dead_code)]

use nalgebra::{Matrix3, Vector3};

#[inline(always)]
pub(crate) fn sqrt(x: f64) -> f64 {
    #[cfg(feature = "std")]
    {
        x.sqrt()
    }
    #[cfg(not(feature = "std"))]
    {
        libm::sqrt(x)
    }
}

#[inline(always)]
pub(crate) fn sin(x: f64) -> f64 {
    #[cfg(feature = "std")]
    {
        x.sin()
    }
    #[cfg(not(feature = "std"))]
    {
        libm::sin(x)
    }
}

#[inline(always)]
pub(crate) fn cos(x: f64) -> f64 {
    #[cfg(feature = "std")]
    {
        x.cos()
    }
    #[cfg(not(feature = "std"))]
    {
        libm::cos(x)
    }
}

#[inline(always)]
pub(crate) fn sin_cos(x: f64) -> (f64, f64) {
    #[cfg(feature = "std")]
    {
        x.sin_cos()
    }
    #[cfg(not(feature = "std"))]
    {
        (libm::sin(x), libm::cos(x))
    }
}

#[inline(always)]
pub(crate) fn atan2(y: f64, x: f64) -> f64 {
    #[cfg(feature = "std")]
    {
        y.atan2(x)
    }
    #[cfg(not(feature = "std"))]
    {
        libm::atan2(y, x)
    }
}

#[inline(always)]
pub(crate) fn asin(x: f64) -> f64 {
    #[cfg(feature = "std")]
    {
        x.asin()
    }
    #[cfg(not(feature = "std"))]
    {
        libm::asin(x)
    }
}

#[inline(always)]
pub(crate) fn acos(x: f64) -> f64 {
    #[cfg(feature = "std")]
    {
        x.acos()
    }
    #[cfg(not(feature = "std"))]
    {
        libm::acos(x)
    }
}

#[inline(always)]
pub(crate) fn abs(x: f64) -> f64 {
    #[cfg(feature = "std")]
    {
        x.abs()
    }
    #[cfg(not(feature = "std"))]
    {
        libm::fabs(x)
    }
}

#[inline(always)]
pub(crate) fn round(x: f64) -> f64 {
    #[cfg(feature = "std")]
    {
        x.round()
    }
    #[cfg(not(feature = "std"))]
    {
        libm::round(x)
    }
}

#[inline(always)]
pub(crate) fn log2(x: f64) -> f64 {
    #[cfg(feature = "std")]
    {
        x.log2()
    }
    #[cfg(not(feature = "std"))]
    {
        libm::log2(x)
    }
}

#[inline(always)]
pub(crate) fn ceil(x: f64) -> f64 {
    #[cfg(feature = "std")]
    {
        x.ceil()
    }
    #[cfg(not(feature = "std"))]
    {
        libm::ceil(x)
    }
}

#[inline(always)]
pub(crate) fn ln(x: f64) -> f64 {
    #[cfg(feature = "std")]
    {
        x.ln()
    }
    #[cfg(not(feature = "std"))]
    {
        libm::log(x)
    }
}

#[inline(always)]
pub(crate) fn exp(x: f64) -> f64 {
    #[cfg(feature = "std")]
    {
        x.exp()
    }
    #[cfg(not(feature = "std"))]
    {
        libm::exp(x)
    }
}

/// Rotation by `q` rad about `y`.
#[inline]
pub(crate) fn ry(q: f64) -> Matrix3<f64> {
    let (s, c) = sin_cos(q);
    Matrix3::new(c, 0.0, s, 0.0, 1.0, 0.0, -s, 0.0, c)
}

/// Rotation by `q` rad about `z`.
#[inline]
pub(crate) fn rz(q: f64) -> Matrix3<f64> {
    let (s, c) = sin_cos(q);
    Matrix3::new(c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0)
}

/// `exp([ρ]×)` (Rodrigues), series near zero.
#[inline]
pub(crate) fn rotation(rho: &Vector3<f64>) -> Matrix3<f64> {
    let t2 = rho.norm_squared();
    let (a, b) = if t2 < 1e-8 {
        (1.0 - t2 / 6.0, 0.5 - t2 / 24.0)
    } else {
        let t = sqrt(t2);
        let (s, c) = sin_cos(t);
        (s / t, (1.0 - c) / t2)
    };
    let k = hat(rho);
    Matrix3::identity() + k * a + k * k * b
}

/// `[w]×`, the cross-product matrix (nalgebra's `cross_matrix`).
#[inline]
pub(crate) fn hat(w: &Vector3<f64>) -> Matrix3<f64> {
    w.cross_matrix()
}

/// Left Jacobian of `exp([ρ]×)`: `d exp([ρ]×) = [J_l(ρ) dρ]× exp([ρ]×)`, series near zero.
#[inline]
pub(crate) fn left_jacobian(rho: &Vector3<f64>) -> Matrix3<f64> {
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

/// The spatial angular velocity `w = J_l(ρ) ρ̇` of `exp([ρ]×)` along the straight path
/// `ρ + s ρ̇`, and its derivative `ẇ = d/ds (J_l(ρ + s ρ̇) ρ̇)` at `s = 0`:
/// with `J_l = I + b [ρ]× + c [ρ]×²`, `ẇ = (ρ·ρ̇) (b₁ ρ × ρ̇ + c₁ ρ × (ρ × ρ̇)) + c ρ̇ × (ρ × ρ̇)`,
/// `b₁ = b'(θ)/θ`, `c₁ = c'(θ)/θ` (series below `θ² = 0.1`, where the closed forms lose
/// `12 ε/θ²` to cancellation).
#[inline]
pub(crate) fn left_jacobian_rate(
    rho: &Vector3<f64>,
    rho_dot: &Vector3<f64>,
) -> (Vector3<f64>, Vector3<f64>) {
    let t2 = rho.norm_squared();
    let t = sqrt(t2);
    let (s, co) = sin_cos(t);
    // `b, c` exactly as `left_jacobian` (so `w` is its product); `b₁, c₁` with their own branch.
    let (b, c) = if t2 < 1e-8 {
        (0.5 - t2 / 24.0, 1.0 / 6.0 - t2 / 120.0)
    } else {
        ((1.0 - co) / t2, (t - s) / (t2 * t))
    };
    let (b1, c1) = if t2 < 0.1 {
        // b₁ = Σ_{n≥1} (−1)ⁿ 2n θ^{2n−2} / (2n+2)!, c₁ = Σ_{n≥1} (−1)ⁿ 2n θ^{2n−2} / (2n+3)!,
        // through n = 6 (the next terms are below 1e-17 relative at θ² = 0.1).
        let p =
            |c: [f64; 6]| c[0] + t2 * (c[1] + t2 * (c[2] + t2 * (c[3] + t2 * (c[4] + t2 * c[5]))));
        (
            p([
                -1.0 / 12.0,
                1.0 / 180.0,
                -1.0 / 6720.0,
                1.0 / 453_600.0,
                -1.0 / 47_900_160.0,
                1.0 / 7_264_857_600.0,
            ]),
            p([
                -1.0 / 60.0,
                1.0 / 1260.0,
                -1.0 / 60_480.0,
                1.0 / 4_989_600.0,
                -1.0 / 622_702_080.0,
                1.0 / 108_972_864_000.0,
            ]),
        )
    } else {
        // 1 − cos θ as sin²θ / (1 + cos θ): no cancellation.
        let omc = s * s / (1.0 + co);
        let t4 = t2 * t2;
        (
            (t * s - 2.0 * omc) / t4,
            (t * omc - 3.0 * (t - s)) / (t4 * t),
        )
    };
    let x = rho.cross(rho_dot);
    let xx = rho.cross(&x);
    let w = rho_dot + x * b + xx * c;
    let w_dot = (x * b1 + xx * c1) * rho.dot(rho_dot) + rho_dot.cross(&x) * c;
    (w, w_dot)
}

/// The orientation residual's change for a change `dm` of the relative rotation `m`: the
/// derivative of `vee(skew(m))`, linear in `m`.
#[inline]
pub(crate) fn vee_skew(dm: &Matrix3<f64>) -> Vector3<f64> {
    Vector3::new(
        0.5 * (dm[(2, 1)] - dm[(1, 2)]),
        0.5 * (dm[(0, 2)] - dm[(2, 0)]),
        0.5 * (dm[(1, 0)] - dm[(0, 1)]),
    )
}

/// `(sin x, cos x)` for the joint angles of a cycle: the fdlibm kernel polynomials (degree 13
/// and 14 on `|r| ≤ π/4`, error below 1 ulp there) after a two-part Cody–Waite reduction by
/// `π/2`, a third of the library call's instructions; the library call beyond `|x| > 1e5` (or
/// for a non-finite `x`), where the short reduction would lose digits. Agrees with `sin_cos` to
/// a few ulp.
#[inline]
pub(crate) fn sin_cos_fast(x: f64) -> (f64, f64) {
    const FRAC_2_PI: f64 = core::f64::consts::FRAC_2_PI;
    // π/2 = PIO2_HI + PIO2_LO, PIO2_HI with 33 significant bits (exact products n · PIO2_HI).
    const PIO2_HI: f64 = 1.570_796_326_734_125_6;
    const PIO2_LO: f64 = 6.077_100_506_506_192e-11;
    // Also taken for NaN (the comparison is false).
    if abs(x) > 1e5 || x.is_nan() {
        return sin_cos(x);
    }
    // Below π/4 the reduction is the identity (n = 0, r = x exactly): skip it.
    if abs(x) < core::f64::consts::FRAC_PI_4 {
        return kernel_sin_cos(x);
    }
    // Round to nearest by the 1.5 · 2⁵² shift (exact for |x · 2/π| < 2⁵¹; `round` is a
    // software call on baseline x86-64).
    const SHIFT: f64 = 6_755_399_441_055_744.0;
    let n = (x * FRAC_2_PI + SHIFT) - SHIFT;
    let r = (x - n * PIO2_HI) - n * PIO2_LO;
    let (s, c) = kernel_sin_cos(r);
    match (n as i64) & 3 {
        0 => (s, c),
        1 => (c, -s),
        2 => (-s, -c),
        _ => (-c, s),
    }
}

/// `(sin t, cos t)` for the small tangent angles of a bent link: Taylor polynomials through
/// `t⁹` and `t⁸` for `|t| ≤ 0.1` (first omitted terms `t¹¹/11!` and `t¹⁰/10!`, below
/// 2.8e-17 there, a quarter of an ulp of the cosine), [`sin_cos_fast`] beyond. Agrees with it
/// to an ulp (tested).
#[inline(always)]
pub(crate) fn sin_cos_small(t: f64) -> (f64, f64) {
    if abs(t) <= SMALL_ANGLE {
        let z = t * t;
        let s = t + t
            * z
            * (-1.0 / 6.0 + z * (1.0 / 120.0 + z * (-1.0 / 5040.0 + z * (1.0 / 362_880.0))));
        let c = 1.0 + z * (-0.5 + z * (1.0 / 24.0 + z * (-1.0 / 720.0 + z * (1.0 / 40_320.0))));
        (s, c)
    } else {
        sin_cos_fast(t)
    }
}

/// The branch of [`sin_cos_small`]'s polynomials, rad.
pub(crate) const SMALL_ANGLE: f64 = 0.1;

/// fdlibm's `__kernel_sin` / `__kernel_cos` polynomials (no tail term) for `|r| ≤ π/4`.
#[inline(always)]
pub(crate) fn kernel_sin_cos(r: f64) -> (f64, f64) {
    const S1: f64 = -1.666_666_666_666_663_2e-1;
    const S2: f64 = 8.333_333_333_322_49e-3;
    const S3: f64 = -1.984_126_982_985_795e-4;
    const S4: f64 = 2.755_731_370_707_006_8e-6;
    const S5: f64 = -2.505_076_025_340_686_3e-8;
    const S6: f64 = 1.589_690_995_211_55e-10;
    const C1: f64 = 4.166_666_666_666_66e-2;
    const C2: f64 = -1.388_888_888_887_411e-3;
    const C3: f64 = 2.480_158_728_947_673e-5;
    const C4: f64 = -2.755_731_435_139_066_3e-7;
    const C5: f64 = 2.087_572_321_298_175e-9;
    const C6: f64 = -1.135_964_755_778_819_5e-11;
    let z = r * r;
    let w = z * z;
    let ps = S2 + z * (S3 + z * S4) + z * w * (S5 + z * S6);
    let s = r + r * z * (S1 + z * ps);
    let pc = z * (C1 + z * (C2 + z * C3)) + w * w * (C4 + z * (C5 + z * C6));
    let hz = 0.5 * z;
    let one_minus = 1.0 - hz;
    let c = one_minus + (((1.0 - one_minus) - hz) + z * pc);
    (s, c)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn left_jacobian_rate_is_the_derivative_of_the_angular_velocity() {
        // Independent truth: central differences of `J_l(ρ + s ρ̇) ρ̇`, in both branches; and the two branches agree
        // across their boundary θ² = 0.1 (the series' omitted terms and the closed forms'
        // cancellation are both below 1e-13 there).
        let rd = Vector3::new(0.7, -1.3, 0.5);
        for rho in [
            Vector3::new(0.4, -0.3, 0.2),
            Vector3::new(0.02, 0.01, -0.01),
            Vector3::new(0.2, -0.15, 0.1),
            Vector3::new(2e-5, -1e-5, 3e-5),
        ] {
            let (w, wd) = left_jacobian_rate(&rho, &rd);
            assert!((w - left_jacobian(&rho) * rd).amax() < 1e-15 * w.amax());
            let cd = |h: f64| {
                (left_jacobian(&(rho + rd * h)) * rd - left_jacobian(&(rho - rd * h)) * rd)
                    / (2.0 * h)
            };
            // Richardson on h = 1e-3, 5e-4: truncation h⁴, round-off ε |w| / h ≈ 4e-13.
            let fd = (cd(5e-4) * 4.0 - cd(1e-3)) / 3.0;
            // Floor: near ρ = 0 the differences themselves lose ε/θ² in `left_jacobian`'s
            // closed forms (≈ 3e-12 here).
            let tol = 1e-9 * wd.amax() + 1e-11;
            assert!((wd - fd).amax() < tol, "{rho:?}: {:e}", (wd - fd).amax());
        }
        let dir = Vector3::new(0.6, -0.48, 0.64);
        let below = dir * (0.1f64.sqrt() * (1.0 - 1e-14));
        let above = dir * (0.1f64.sqrt() * (1.0 + 1e-14));
        let (_, a) = left_jacobian_rate(&below, &rd);
        let (_, b) = left_jacobian_rate(&above, &rd);
        assert!(
            (a - b).amax() < 1e-12 * a.amax(),
            "{:e}",
            (a - b).amax() / a.amax()
        );
    }

    #[test]
    fn fast_sin_cos_agrees_with_the_library() {
        // Independent truth: the platform's libm. A few ulp over the joint-angle range and
        // beyond, the library itself past the reduction's limit and for non-finite input.
        let mut worst = 0.0f64;
        for k in -200_000..=200_000 {
            let x = k as f64 * 1.37e-4;
            let (s, c) = sin_cos_fast(x);
            let (s0, c0) = sin_cos(x);
            worst = worst.max(abs(s - s0)).max(abs(c - c0));
        }
        assert!(worst <= 4.0 * f64::EPSILON, "{worst:e}");
        // The small-angle polynomials, relative to the value, inside and across their branch.
        let mut worst = 0.0f64;
        for k in -30_000..=30_000 {
            let t = k as f64 * 1.01e-5;
            let (s, c) = sin_cos_small(t);
            let (s0, c0) = sin_cos(t);
            worst = worst
                .max(abs(s - s0) / abs(s0).max(1e-300))
                .max(abs(c - c0));
        }
        assert!(worst <= 2.0 * f64::EPSILON, "{worst:e}");
        for x in [1e6, -3e7, f64::INFINITY, f64::NAN] {
            let (s, c) = sin_cos_fast(x);
            let (s0, c0) = sin_cos(x);
            assert!(s.to_bits() == s0.to_bits() && c.to_bits() == c0.to_bits());
        }
    }
}
