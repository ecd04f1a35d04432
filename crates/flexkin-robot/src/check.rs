//! `robot check`'s derived model: what the core makes of the robot file — the link's natural
//! frequencies, the sensors' gains, the differentiators' timing, and how much of the motor-angle
//! grid the Delta reaches. Numbers only; the command formats them.

use flexkin::delta::DeltaError;
use flexkin::modal::ReferenceLine;

use crate::model::{ChannelTiming, Robot};

/// Reachability of a grid of motor angles (rigid forward kinematics of the core).
#[derive(Clone, Debug, PartialEq)]
pub struct Reachability {
    /// Points per motor axis.
    pub points_per_axis: usize,
    /// Motor angle range spanned on every axis, rad.
    pub range: [f64; 2],
    /// Grid points in all (`points_per_axis³`).
    pub total: usize,
    /// Points where the forward kinematics gives a TCP.
    pub reachable: usize,
    /// Points where the three lower-link spheres do not meet.
    pub no_assembly: usize,
    /// Points refused as singular.
    pub singular: usize,
    /// Points failing otherwise.
    pub other: usize,
    /// Bounding box of the reachable TCPs, `[min, max]` per axis x, y, z, m (NaN if none).
    pub tcp_box: [[f64; 2]; 3],
}

impl Reachability {
    /// Reachable fraction of the grid.
    pub fn fraction(&self) -> f64 {
        self.reachable as f64 / self.total as f64
    }
}

/// The derived model of a robot file.
#[derive(Clone, Debug, PartialEq)]
pub struct Check {
    /// Natural frequencies of the link's modal model, Hz (rigid modes at 0 included).
    pub frequencies_hz: Vec<f64>,
    /// The constant-gain (paper eq. 39) tip gain of mode 1 of the modal model seen from the
    /// root tangent: tip deflection / tip slope, m/rad (None when mode 1 does not turn the tip).
    pub constant_gain: Option<f64>,
    /// Unknowns of the closed-loop sensor's system.
    pub unknowns: usize,
    /// Per mode of the closed-loop sensor's link shape: tip slope and tip deflection per unit
    /// amplitude, rad/m and m/m.
    pub mode_gains: Vec<[f64; 2]>,
    /// Per channel: its differentiator's timing.
    pub timing: Vec<ChannelTiming>,
    /// Reachability of the motor-angle grid.
    pub reachability: Reachability,
}

impl Robot {
    /// The derived model, with a `points_per_axis³` reachability grid over
    /// `geometry.motor_range` (`points_per_axis` ≥ 1; 1 gives the range's middle).
    pub fn check(&self, points_per_axis: usize) -> Result<Check, flexkin::encoder::EncoderError> {
        let rt = self.modal.relative_to(ReferenceLine::RootTangent);
        let n = self.link.elements;
        let constant_gain = (0..rt.n_modes())
            .find(|&k| self.modal.omega[k] > 0.0)
            .and_then(|k| {
                let s = rt.shape(k);
                (s[2 * n + 1].abs() > 0.0).then(|| s[2 * n] / s[2 * n + 1])
            });
        let timing = (0..self.channels.len())
            .map(|i| self.channel_timing(i))
            .collect::<Result<Vec<_>, _>>()?;
        Ok(Check {
            frequencies_hz: self.modal.frequencies_hz(),
            constant_gain,
            unknowns: self.sensor.unknowns(),
            mode_gains: self.sensor.mode_gains(),
            timing,
            reachability: self.reachability(points_per_axis),
        })
    }

    /// Reachability of a `points_per_axis³` grid of motor angles over `geometry.motor_range`.
    pub fn reachability(&self, points_per_axis: usize) -> Reachability {
        let n = points_per_axis.max(1);
        let [lo, hi] = self.motor_range;
        let q = |i: usize| {
            if n == 1 {
                0.5 * (lo + hi)
            } else {
                lo + (hi - lo) * i as f64 / (n - 1) as f64
            }
        };
        let mut r = Reachability {
            points_per_axis: n,
            range: self.motor_range,
            total: n * n * n,
            reachable: 0,
            no_assembly: 0,
            singular: 0,
            other: 0,
            tcp_box: [[f64::INFINITY, f64::NEG_INFINITY]; 3],
        };
        for i in 0..n {
            for j in 0..n {
                for k in 0..n {
                    match self.geometry.forward([q(i), q(j), q(k)]) {
                        Ok(p) => {
                            r.reachable += 1;
                            for (b, v) in r.tcp_box.iter_mut().zip(p.iter()) {
                                b[0] = b[0].min(*v);
                                b[1] = b[1].max(*v);
                            }
                        }
                        Err(DeltaError::NoIntersection) => r.no_assembly += 1,
                        Err(DeltaError::Singular { .. }) => r.singular += 1,
                        Err(_) => r.other += 1,
                    }
                }
            }
        }
        if r.reachable == 0 {
            r.tcp_box = [[f64::NAN; 2]; 3];
        }
        r
    }
}
