//! What the loop sensor reads from the platform IMU each cycle: the attitude and its rates.
// Index loops over the three axes read clearer than iterator chains.
#![allow(clippy::needless_range_loop)]

use nalgebra::Vector3;

use super::attitude::GyroAttitude;
use super::error::ImuError;
use super::rotation::rotation_vector_rates;

/// One cycle's IMU reading in the loop's coordinates: the platform's rotation vector `ρ`
/// (rad, world frame) and its rate and acceleration (rad/s, rad/s²) — the
/// [`crate::closed_loop::JointReadings::platform_rotation`] of the value, rate and acceleration
/// readings.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ImuSample {
    /// `ρ`, rad.
    pub rotation: [f64; 3],
    /// `ρ̇`, rad/s.
    pub rotation_rate: [f64; 3],
    /// `ρ̈`, rad/s².
    pub rotation_acc: [f64; 3],
}

/// The platform IMU's channel into the loop sensor (arrangements D and E), one gyro sample per
/// cycle: the attitude from [`GyroAttitude`] (bias removed), the body rate as read (bias
/// removed), the body angular acceleration from the endpoint second-order difference of the
/// last three rates `(3ω_k − 4ω_{k−1} + ω_{k−2}) / 2h` (no delay; relative error `(ωh)²/3` at
/// frequency `ω`, 2.7 % at 50 Hz and 1 kHz; white-noise gain `√26 / 2h`), all turned into the
/// rotation vector's `ρ, ρ̇, ρ̈` ([`rotation_vector_rates`]). The first two samples use
/// zero and first-order differences.
#[derive(Clone, Copy, Debug)]
pub struct ImuChannel {
    attitude: GyroAttitude,
    last: [Option<Vector3<f64>>; 2],
}

impl ImuChannel {
    /// A channel integrating with `attitude` (its start, bias and sample rate).
    pub fn new(attitude: GyroAttitude) -> Self {
        Self {
            attitude,
            last: [None; 2],
        }
    }

    /// The attitude integrator.
    pub fn attitude(&self) -> &GyroAttitude {
        &self.attitude
    }

    /// Takes the next gyro sample (rad/s, platform frame, as read: bias and noise included).
    /// Errors: a non-finite sample, or an attitude beyond 3 rad (the state is kept).
    pub fn read(&mut self, omega: [f64; 3]) -> Result<ImuSample, ImuError> {
        let saved = self.attitude;
        let rho = self.attitude.update(omega)?;
        let w = Vector3::from(self.attitude.corrected(omega));
        let h = self.attitude.sample_period();
        let wd = match self.last {
            [Some(p1), Some(p2)] => (w * 3.0 - p1 * 4.0 + p2) / (2.0 * h),
            [Some(p1), None] => (w - p1) / h,
            _ => Vector3::zeros(),
        };
        let (rd, rdd) = match rotation_vector_rates(rho, w.into(), wd.into()) {
            Ok(r) => r,
            Err(e) => {
                self.attitude = saved;
                return Err(e);
            }
        };
        self.last = [Some(w), self.last[0]];
        Ok(ImuSample {
            rotation: rho,
            rotation_rate: rd,
            rotation_acc: rdd,
        })
    }
}

#[cfg(test)]
mod tests {
    //! A platform coning at a constant rate about a tilted axis: ρ, ρ̇ and ρ̈ against the
    //! closed-form rotation vector of `exp([ω t]×)` — constant `ρ̇ = ω`, zero `ρ̈`.
    use super::*;

    #[test]
    fn constant_body_rate_reads_a_linear_rotation_vector() {
        let fs = 1000.0;
        let w = [0.2, -0.1, 0.3];
        let mut c = ImuChannel::new(GyroAttitude::new([0.0; 3], fs).unwrap());
        for k in 0..=500 {
            let s = c.read(w).unwrap();
            let t = k as f64 / fs;
            for i in 0..3 {
                assert!((s.rotation[i] - w[i] * t).abs() < 1e-12);
                assert!((s.rotation_rate[i] - w[i]).abs() < 1e-12);
                assert!(s.rotation_acc[i].abs() < 1e-9);
            }
        }
        assert!(c.read([f64::INFINITY, 0.0, 0.0]).is_err());
    }
}
