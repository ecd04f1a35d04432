//! The file as written: serde types of schema `flexkin.robot/1`, every table with
//! `deny_unknown_fields`. Nothing here is validated; `model.rs` turns it into the core's types.
//! The schema itself is documented in the crate docs (`lib.rs`) and `examples/robot/paper.toml`.

use serde::Deserialize;

/// The whole file.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawRobot {
    pub schema: String,
    #[serde(default)]
    pub name: Option<String>,
    pub geometry: RawGeometry,
    pub link: RawLink,
    pub masses: RawMasses,
    pub sensor: RawSensor,
    pub differentiator: RawDifferentiator,
    pub channels: Vec<RawChannel>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawGeometry {
    pub base_radius: f64,
    pub upper_arm_length: f64,
    pub platform_radius: f64,
    #[serde(default)]
    pub beta: Option<[f64; 3]>,
    #[serde(default)]
    pub motor_range: Option<[f64; 2]>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawLink {
    pub length: f64,
    #[serde(default)]
    pub width: Option<f64>,
    #[serde(default)]
    pub thickness: Option<f64>,
    #[serde(default)]
    pub youngs_modulus: Option<f64>,
    #[serde(default)]
    pub density: Option<f64>,
    #[serde(default)]
    pub ei: Option<f64>,
    #[serde(default)]
    pub rho_a: Option<f64>,
    #[serde(default)]
    pub platens: Option<u32>,
    #[serde(default)]
    pub boundary: Option<String>,
    #[serde(default)]
    pub elements: Option<usize>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawMasses {
    pub upper_arm: f64,
    pub upper_arm_inertia: [f64; 3],
    pub platform: f64,
    pub platform_inertia: [f64; 3],
    #[serde(default)]
    pub joint_cross: Option<f64>,
    #[serde(default)]
    pub joint_cross_inertia: Option<f64>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawSensor {
    pub arrangement: String,
    pub modes: usize,
    pub sample_rate: f64,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawDifferentiator {
    #[serde(rename = "type")]
    pub kind: String,
    // Savitzky–Golay.
    #[serde(default)]
    pub window: Option<usize>,
    #[serde(default)]
    pub order: Option<usize>,
    #[serde(default)]
    pub lag: Option<usize>,
    // Modal Kalman observer.
    #[serde(default)]
    pub accel_noise: Option<Vec<f64>>,
    #[serde(default)]
    pub zeta: Option<f64>,
    #[serde(default)]
    pub noise_counts: Option<f64>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawChannel {
    pub name: String,
    pub reading: String,
    pub link: usize,
    pub counts_per_rev: u64,
    #[serde(default)]
    pub zero_offset: Option<f64>,
    #[serde(default)]
    pub direction: Option<i64>,
}
