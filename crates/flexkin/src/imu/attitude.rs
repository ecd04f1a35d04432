//! The platform's attitude integrated from gyroscope samples.
// Index loops over the three axes read clearer than iterator chains.
#![allow(clippy::needless_range_loop)]

use nalgebra::{Matrix3, Vector3};

use super::error::{ImuError, finite};
use crate::math::{atan2, rotation};

/// The platform's rotation integrated from gyro samples at a fixed rate, from a known start,
/// with the gyro's bias removed as calibrated at rest.
///
/// Each [`Self::update`] advances `R ← R exp(h ω̄ + (h²/12) ω_{k−1} × ω_k)` with `ω̄` the mean of
/// the last two bias-corrected samples — the trapezoid rule with the coning (commutator) term
/// of the Magnus expansion, second order: a global error of about `T h² |ω̈| / 12` after `T` s
/// — and returns the rotation vector `ρ` (rad, world frame) at the newest sample.
///
/// **Drift.** Integration turns the gyro's errors into an attitude error that grows without
/// bound: a residual bias `δb` adds `δb·t`, the white noise a random walk `N √t`. What keeps
/// it bounded is calibrating at rest ([`Self::calibrate_at_rest`]): a robot at standstill
/// turns at exactly zero, so the mean of the gyro's samples there is its bias, to `N/√T` after
/// `T` s — a controller recalibrates at every standstill and re-aligns ([`Self::realign`]) to
/// the loop's own rigid pose, so the drift stays within `(N/√T)·t + N√t` of the time `t`
/// since. The IMU gives no absolute attitude of its own (an accelerometer's gravity direction
/// is swamped by the robot's own accelerations of several g), so D and E rely on the start
/// and on standstills (docs/design.md §6, "Platform IMU").
#[derive(Clone, Copy, Debug)]
pub struct GyroAttitude {
    r: Matrix3<f64>,
    bias: Vector3<f64>,
    h: f64,
    last: Option<Vector3<f64>>,
}

impl GyroAttitude {
    /// An attitude starting at the rotation vector `initial` (rad, world frame, `|initial| <
    /// 3`: the range the readings allow, where the rotation vector is smooth) for samples at
    /// `sample_rate` (Hz, > 0), no bias removed.
    pub fn new(initial: [f64; 3], sample_rate: f64) -> Result<Self, ImuError> {
        finite(&initial, "initial")?;
        let norm2 = initial.iter().map(|v| v * v).sum::<f64>();
        // Finite by the check above, so the comparison is the whole test.
        if norm2 >= 9.0 {
            return Err(ImuError::InvalidParameter {
                parameter: "initial (|initial| < 3 rad)",
                value: crate::math::sqrt(norm2),
            });
        }
        if !(sample_rate > 0.0 && sample_rate.is_finite()) {
            return Err(ImuError::InvalidParameter {
                parameter: "sample_rate (Hz, > 0)",
                value: sample_rate,
            });
        }
        Ok(Self {
            r: rotation(&Vector3::from(initial)),
            bias: Vector3::zeros(),
            h: 1.0 / sample_rate,
            last: None,
        })
    }

    /// Sets the bias to the mean of `samples` (rad/s), read with the platform at rest; returns
    /// it. Errors: no samples, or a non-finite one.
    pub fn calibrate_at_rest(&mut self, samples: &[[f64; 3]]) -> Result<[f64; 3], ImuError> {
        if samples.is_empty() {
            return Err(ImuError::InvalidParameter {
                parameter: "samples at rest (at least one)",
                value: 0.0,
            });
        }
        let mut m = Vector3::zeros();
        for s in samples {
            finite(s, "samples at rest")?;
            m += Vector3::from(*s);
        }
        self.bias = m / samples.len() as f64;
        Ok(self.bias.into())
    }

    /// Restarts the integration at the rotation vector `rho` (rad, world frame), keeping the
    /// bias: the next [`Self::update`] returns `rho`.
    pub fn realign(&mut self, rho: [f64; 3]) -> Result<(), ImuError> {
        finite(&rho, "rho")?;
        self.r = rotation(&Vector3::from(rho));
        self.last = None;
        Ok(())
    }

    /// The sample period `1 / sample_rate` (s).
    pub fn sample_period(&self) -> f64 {
        self.h
    }

    /// The bias removed (rad/s, platform frame).
    pub fn bias(&self) -> [f64; 3] {
        self.bias.into()
    }

    /// The gyro sample `omega` (rad/s, platform frame) with the bias removed.
    pub fn corrected(&self, omega: [f64; 3]) -> [f64; 3] {
        (Vector3::from(omega) - self.bias).into()
    }

    /// Takes the next gyro sample (rad/s, platform frame) and returns the rotation vector at its
    /// time (rad, world frame); the first sample after [`Self::new`] or [`Self::realign`] only
    /// starts the integration. Errors: a non-finite sample (the state is kept).
    pub fn update(&mut self, omega: [f64; 3]) -> Result<[f64; 3], ImuError> {
        finite(&omega, "omega")?;
        let w = Vector3::from(omega) - self.bias;
        if let Some(p) = self.last {
            let h = self.h;
            let inc = (p + w) * (0.5 * h) + p.cross(&w) * (h * h / 12.0);
            self.r *= rotation(&inc);
            // Keep R orthonormal against round-off (one Gram–Schmidt pass per sample).
            let x = self.r.column(0).normalize();
            let y = (self.r.column(1) - x * x.dot(&self.r.column(1))).normalize();
            let z = x.cross(&y);
            self.r = Matrix3::from_columns(&[x, y, z]);
        }
        self.last = Some(w);
        Ok(self.rotation_vector())
    }

    /// The current rotation vector (rad, world frame), the shorter way round.
    pub fn rotation_vector(&self) -> [f64; 3] {
        let r = &self.r;
        let v = Vector3::new(
            r[(2, 1)] - r[(1, 2)],
            r[(0, 2)] - r[(2, 0)],
            r[(1, 0)] - r[(0, 1)],
        ) * 0.5;
        let s = v.norm();
        let c = 0.5 * (r.trace() - 1.0);
        if s < 1e-300 {
            return [0.0; 3];
        }
        // |v| = sin θ, trace = 1 + 2 cos θ; atan2 keeps full precision at small angles.
        let theta = atan2(s, c);
        (v * (theta / s)).into()
    }
}

#[cfg(test)]
mod tests {
    //! Against analytic attitudes: a constant body rate turns the platform by `exp([ω t]×)`
    //! exactly; a coning motion (`ω_b` rotating) against its closed-form attitude; a bias
    //! drifts linearly and calibration at rest removes it.
    use super::*;

    #[test]
    fn constant_rate_integrates_exactly_and_bias_drifts_linearly() {
        let fs = 1000.0;
        let w = [0.3, -0.2, 0.5];
        let mut a = GyroAttitude::new([0.0; 3], fs).unwrap();
        let mut rho = [0.0; 3];
        for _ in 0..=1000 {
            rho = a.update(w).unwrap();
        }
        // Constant ω: exp([ω t]×) with t = 1 s.
        for i in 0..3 {
            assert!((rho[i] - w[i]).abs() < 1e-12, "{rho:?}");
        }
        // A bias b uncorrected: ρ = b t at rest; calibrated: zero.
        let b = [1e-3, -2e-3, 5e-4];
        let mut a = GyroAttitude::new([0.0; 3], fs).unwrap();
        for _ in 0..=2000 {
            rho = a.update(b).unwrap();
        }
        for i in 0..3 {
            assert!((rho[i] - 2.0 * b[i]).abs() < 1e-12);
        }
        let rest = [b; 10];
        let mut a = GyroAttitude::new([0.0; 3], fs).unwrap();
        a.calibrate_at_rest(&rest).unwrap();
        for _ in 0..=2000 {
            rho = a.update(b).unwrap();
        }
        assert!(rho.iter().all(|x| x.abs() < 1e-15), "{rho:?}");
    }

    #[test]
    fn coning_motion_follows_its_closed_form_attitude() {
        // R(t) = Rz(Ωt) Rx(β) Rz(−Ωt): Ṙ Rᵀ = [Ω ẑ − R Ω ẑ]×, so ω_w = Ω ẑ − R Ω ẑ and
        // ω_b = Rᵀ ω_w, a rate that turns in both frames (coning), where integrating the rate's
        // components separately would drift. Second order: halving h quarters the error, which
        // stays within T h² |ω̈| / 12 (|ω| = 2Ω sin(β/2), |ω̈| = Ω² |ω|).
        let (om, beta, t_end) = (7.0f64, 0.2f64, 2.0f64);
        let rzm = |a: f64| rotation(&Vector3::new(0.0, 0.0, a));
        let rx = rotation(&Vector3::new(beta, 0.0, 0.0));
        let r = |t: f64| rzm(om * t) * rx * rzm(-om * t);
        let wb = |t: f64| {
            let z = Vector3::new(0.0, 0.0, om);
            let w: Vector3<f64> = r(t).transpose() * (z - r(t) * z);
            [w.x, w.y, w.z]
        };
        let worst = |fs: f64| {
            // R(0) = Rx(β).
            let mut a = GyroAttitude::new([beta, 0.0, 0.0], fs).unwrap();
            let mut worst = 0.0f64;
            for k in 0..=(t_end * fs) as usize {
                let t = k as f64 / fs;
                let rho = a.update(wb(t)).unwrap();
                let e = r(t).transpose() * rotation(&Vector3::from(rho));
                let ang = 0.5
                    * ((e[(2, 1)] - e[(1, 2)]).powi(2)
                        + (e[(0, 2)] - e[(2, 0)]).powi(2)
                        + (e[(1, 0)] - e[(0, 1)]).powi(2))
                    .sqrt();
                worst = worst.max(ang);
            }
            worst
        };
        let (e1, e2) = (worst(1000.0), worst(2000.0));
        let wdd = om * om * 2.0 * om * (0.5 * beta).sin();
        let bound = t_end * 1e-6 * wdd / 12.0;
        assert!(e1 < bound, "{e1:e} beyond {bound:e}");
        assert!((3.5..4.5).contains(&(e1 / e2)), "order: {e1:e} / {e2:e}");
    }

    #[test]
    fn bad_input_is_refused_by_name() {
        assert!(matches!(
            GyroAttitude::new([0.0; 3], 0.0),
            Err(ImuError::InvalidParameter { .. })
        ));
        let mut a = GyroAttitude::new([0.0; 3], 100.0).unwrap();
        assert_eq!(
            a.update([f64::NAN, 0.0, 0.0]),
            Err(ImuError::NonFinite { argument: "omega" })
        );
        assert!(a.calibrate_at_rest(&[]).is_err());
        // Found by a probe of the Python API: a start beyond the 3 rad the readings allow was
        // silently rewritten (3.5 rad read back as −2.78 rad, 100 rad as −0.53 rad).
        for rho in [[3.5, 0.0, 0.0], [100.0, 0.0, 0.0], [0.0, 2.2, 2.2]] {
            assert!(
                matches!(
                    GyroAttitude::new(rho, 100.0),
                    Err(ImuError::InvalidParameter { .. })
                ),
                "{rho:?}"
            );
        }
        let a = GyroAttitude::new([2.9, 0.0, 0.0], 100.0).unwrap();
        assert!((a.rotation_vector()[0] - 2.9).abs() < 1e-12);
    }
}
