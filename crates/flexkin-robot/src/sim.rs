//! The robot in the simulator: the robot file's geometry, link, masses and sample rate written
//! into the simulator's own `DeltaConfig` (its types, its validation), so that a simulated run
//! and an estimate of the same robot file describe the same robot. The run config (excitation,
//! duration, numerics) comes from a separate file or the paper preset and may not set what the
//! robot file sets.

use std::path::Path;

use flexkin_sim::{Config, DeltaConfig, LinkSpec, SimError};

use crate::error::{ErrorKind, RobotError};
use crate::locate::{Document, KeyPath, Seg};
use crate::model::{LinkSection, Robot, Source};

/// Keys of a Delta run config that the robot file sets: a run config used with a robot may not
/// contain them.
pub const ROBOT_KEYS: [&str; 3] = ["geometry", "link", "sample_rate"];

impl Robot {
    /// The simulator's Delta config of this robot, with the excitation and numerics of `run`
    /// (which may set neither geometry nor link nor sample rate: they are the robot's). Validated
    /// by the simulator; its errors are placed at the robot file's key where it has one.
    pub fn delta_config(&self, run: &DeltaConfig) -> Result<DeltaConfig, RobotError> {
        let config = self.overlay(run)?;
        Config::Delta(config.clone())
            .validate()
            .map_err(|e| self.sim_error(e, None))?;
        Ok(config)
    }

    /// `run` with this robot's geometry, link, masses and sample rate (not validated).
    fn overlay(&self, run: &DeltaConfig) -> Result<DeltaConfig, RobotError> {
        let src = &self.source;
        let link = match self.link.section {
            LinkSection::Rectangular {
                width,
                thickness,
                youngs_modulus,
                density,
            } => LinkSpec {
                length: self.link.length,
                youngs_modulus,
                density,
                width,
                thickness,
                platens: self.link.platens,
            },
            LinkSection::Stiffness { .. } => {
                return Err(src.error(
                    &KeyPath::root("link").key("ei"),
                    ErrorKind::Unsupported,
                    "the simulator builds its link segments from the section (width, thickness, \
                     youngs_modulus, density: the segments' rotary inertia needs them); give the \
                     section instead of ei and rho_a"
                        .into(),
                ));
            }
        };
        let beta = self.geometry.beta();
        let symmetric = flexkin::delta::DeltaGeometry::paper().beta();
        for i in 0..3 {
            if (beta[i] - symmetric[i]).abs() > 1e-12 {
                return Err(src.error(
                    &KeyPath::root("geometry").key("beta").index(i),
                    ErrorKind::Unsupported,
                    format!(
                        "the simulator builds the symmetric Delta, β = 0, 2π/3, 4π/3 rad (got {} \
                         for arm {})",
                        beta[i],
                        i + 1
                    ),
                ));
            }
        }
        let m = &self.masses;
        let geometry = flexkin_sim::DeltaSpec {
            base_radius: self.geometry.base_radius(),
            upper_arm_length: self.geometry.upper_arm(),
            platform_radius: self.geometry.platform_radius(),
            upper_arm_mass: m.upper_arm,
            upper_arm_inertia: m.upper_arm_inertia,
            platform_mass: m.platform,
            platform_inertia: m.platform_inertia,
            joint_cross_mass: m.joint_cross,
            joint_cross_inertia: m.joint_cross_inertia,
        };
        Ok(DeltaConfig {
            geometry,
            link,
            sample_rate: self.sample_rate,
            ..run.clone()
        })
    }

    /// The simulator config of this robot under the paper preset's excitation and numerics
    /// (`flexkin simulate --robot FILE` without `--config`).
    pub fn paper_run(&self) -> Result<Config, RobotError> {
        self.delta_config(&DeltaConfig::default())
            .map(Config::Delta)
    }

    /// The simulator config of this robot with the run settings of a Delta run config (TOML)
    /// `text` named `file` in errors: the simulator's `scenario = "delta"` keys (the scenario
    /// key may be left out) without [`ROBOT_KEYS`].
    pub fn run_from_toml_str(&self, text: &str, file: &str) -> Result<Config, RobotError> {
        let run_src = Source {
            file: file.to_string(),
            text: text.to_string(),
        };
        let doc = Document::parse(text).map_err(|e| run_src.toml_error(None, &e))?;
        for key in ROBOT_KEYS {
            let path = KeyPath::root(key);
            if doc.span_of(&path) != (0..0) {
                return Err(run_src.error(
                    &path,
                    ErrorKind::Inconsistent,
                    format!(
                        "set by the robot file {}; remove it from the run config",
                        self.source.file
                    ),
                ));
            }
        }
        // The scenario is implied (a robot file is a Delta); if given it must say so. It is
        // blanked out in place, so that the rest parses as the simulator's own `DeltaConfig`
        // (unknown keys refused) with every span, and so every position, unchanged.
        let mut body = text.to_string();
        if let Some((span, value)) = doc.top_entry("scenario") {
            if value.as_deref() != Some("delta") {
                return Err(run_src.error(
                    &KeyPath::root("scenario"),
                    ErrorKind::Inconsistent,
                    format!(
                        "a robot file describes a Delta: the run config's scenario must be \
                         \"delta\" (got {})",
                        value.map_or("a non-string".into(), |v| format!("\"{v}\""))
                    ),
                ));
            }
            let blank: String = text[span.clone()]
                .chars()
                .map(|c| if c == '\n' { '\n' } else { ' ' })
                .collect();
            body.replace_range(span, &blank);
        }
        let run: DeltaConfig =
            toml::from_str(&body).map_err(|e| run_src.toml_error(Some(&doc), &e))?;
        let out = self.overlay(&run)?;
        Config::Delta(out.clone())
            .validate()
            .map_err(|e| self.sim_error(e, Some(&run_src)))?;
        Ok(Config::Delta(out))
    }

    /// Reads a Delta run config file (TOML) and gives [`Self::run_from_toml_str`]. A `.json`
    /// run config is refused (its keys could not be placed by line and column).
    pub fn run_from_path(&self, path: &Path) -> Result<Config, RobotError> {
        if path.extension().and_then(|e| e.to_str()) == Some("json") {
            return Err(RobotError::File {
                file: path.display().to_string(),
                line: 1,
                column: 1,
                key: String::new(),
                kind: ErrorKind::Unsupported,
                message: "with a robot file the run config must be TOML".into(),
            });
        }
        let text = std::fs::read_to_string(path).map_err(|source| RobotError::Io {
            path: path.to_path_buf(),
            source,
        })?;
        self.run_from_toml_str(&text, &path.display().to_string())
    }

    /// A simulator validation error placed at the robot file's key (geometry, link, masses,
    /// sample rate) or, for the run's own keys, at the run config's (`run`; the paper preset if
    /// none).
    fn sim_error(&self, e: SimError, run: Option<&Source>) -> RobotError {
        let robot_key = |field: &str| -> Option<KeyPath> {
            let (head, rest) = field.split_once('.').unwrap_or((field, ""));
            let (name, index) = match rest.split_once('[') {
                Some((n, i)) => (n, i.trim_end_matches(']').parse::<usize>().ok()),
                None => (rest, None),
            };
            let path = match (head, name) {
                ("link", n) => KeyPath::root("link").key(n),
                ("geometry", "base_radius" | "upper_arm_length" | "platform_radius") => {
                    KeyPath::root("geometry").key(name)
                }
                ("geometry", n) => {
                    let n = n.trim_end_matches("_mass");
                    KeyPath::root("masses").key(n)
                }
                ("sample_rate", _) => KeyPath::root("sensor").key("sample_rate"),
                _ => return None,
            };
            Some(match index {
                Some(i) => path.index(i),
                None => path,
            })
        };
        match e {
            SimError::InvalidConfig { field, reason } => match robot_key(&field) {
                Some(path) => self.source.error(
                    &path,
                    ErrorKind::Unsupported,
                    format!("the simulator refuses {field}: {reason}"),
                ),
                None => match run {
                    Some(run) => run.error(
                        &KeyPath(field.split('.').map(|s| Seg::Key(s.to_string())).collect()),
                        ErrorKind::Invalid,
                        reason,
                    ),
                    None => RobotError::File {
                        file: "<paper preset>".into(),
                        line: 1,
                        column: 1,
                        key: field,
                        kind: ErrorKind::Invalid,
                        message: reason,
                    },
                },
            },
            SimError::Unreachable(why) => {
                let msg =
                    format!("the Delta does not assemble at the run's initial motor angles: {why}");
                match run {
                    Some(run) => run.error(&KeyPath::root("motors"), ErrorKind::Inconsistent, msg),
                    None => self.source.error(
                        &KeyPath::root("link").key("length"),
                        ErrorKind::Inconsistent,
                        msg,
                    ),
                }
            }
            other => RobotError::File {
                file: self.source.file.clone(),
                line: 1,
                column: 1,
                key: String::new(),
                kind: ErrorKind::Unsupported,
                message: other.to_string(),
            },
        }
    }
}
