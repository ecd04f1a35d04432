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
