//! The recorded time series of a run: named columns with units, plus JSON metadata holding every
//! setting.

use serde::Serialize;

/// One recorded series.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Column {
    /// Column name (CSV header), e.g. `tip_deflection` or `l2_w_base_3_rate`.
    pub name: String,
    /// SI unit, e.g. `m`, `rad/s`.
    pub unit: String,
    /// What the column holds, in which frame and with which sign.
    pub description: String,
    /// Samples, one per recorded time.
    pub data: Vec<f64>,
}

/// A simulation record: columns of equal length (the first is `t` in s) and metadata.
#[derive(Clone, Debug, PartialEq)]
pub struct Record {
    /// The columns; `columns[0]` is `t`.
    pub columns: Vec<Column>,
    /// Every setting of the run and derived quantities (stiffness, damping coefficient, ζ values,
    /// wall time…), as a JSON object.
    pub metadata: serde_json::Value,
}

impl Record {
    /// The samples of column `name`, if present.
    pub fn get(&self, name: &str) -> Option<&[f64]> {
        self.columns
            .iter()
            .find(|c| c.name == name)
            .map(|c| c.data.as_slice())
    }

    /// Number of samples.
    pub fn len(&self) -> usize {
        self.columns.first().map_or(0, |c| c.data.len())
    }

    /// True when nothing was recorded.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Column names in order.
    pub fn names(&self) -> Vec<&str> {
        self.columns.iter().map(|c| c.name.as_str()).collect()
    }
}

/// How a column's value is produced.
#[derive(Clone, Debug)]
pub(crate) enum Kind {
    /// Read from the simulation state by the scenario.
    State,
    /// Acceleration of the rate column with this index, centred on the sample's time by the
    /// runner (`runner::RateStamp`), which also centres that rate column.
    Acc(usize),
    /// Component `axis` of the body angular velocity ([`crate::geometry::body_rate`]) of the
    /// rotation vector in the columns `rot` (each followed by its rate), filled by the runner
    /// once the rates are centred: what a gyroscope fixed to the body reads, in its frame.
    BodyRate { rot: [usize; 3], axis: usize },
    /// Component `axis` of the specific force `Rᵀ (a − g)` (m/s², body frame) of the point whose
    /// world acceleration is in the columns `acc`, for the rotation vector in the columns `rot`
    /// and gravity `−gravity ẑ`: what an accelerometer fixed to the body at that point reads.
    /// Filled by the runner after the accelerations.
    SpecificForce {
        rot: [usize; 3],
        acc: [usize; 3],
        gravity: f64,
        axis: usize,
    },
}

/// Column description used while recording.
#[derive(Clone, Debug)]
pub(crate) struct ColumnSpec {
    pub name: String,
    pub unit: String,
    pub description: String,
    pub kind: Kind,
}

impl ColumnSpec {
    pub(crate) fn state(
        name: impl Into<String>,
        unit: &str,
        description: impl Into<String>,
    ) -> Self {
        ColumnSpec {
            name: name.into(),
            unit: unit.into(),
            description: description.into(),
            kind: Kind::State,
        }
    }
}

/// Builds column lists: `value`, then optionally its `_rate` and `_acc` companions.
#[derive(Default)]
pub(crate) struct Columns {
    pub specs: Vec<ColumnSpec>,
}

impl Columns {
    /// A plain state column.
    pub fn push(&mut self, name: impl Into<String>, unit: &str, desc: impl Into<String>) {
        self.specs.push(ColumnSpec::state(name, unit, desc));
    }

    /// `name`, `name_rate` and `name_acc`: the time derivatives of `name` at the sample's time,
    /// to second order in the step (`runner::RateStamp`: rapier's from central differences of
    /// its positions over one step, the reduced model's from its state). `unit` is the unit of
    /// the value; rate and acceleration get `/s`, `/s^2`.
    pub fn push_with_derivatives(&mut self, name: &str, unit: &str, desc: &str) {
        self.push(name, unit, desc);
        let rate_idx = self.specs.len();
        self.push(
            format!("{name}_rate"),
            &format!("{unit}/s"),
            format!("time derivative of {name} at t (rapier: central difference of {name} over one integrator step each side; reduced: the state's rate)"),
        );
        self.specs.push(ColumnSpec {
            name: format!("{name}_acc"),
            unit: format!("{unit}/s^2"),
            description: format!(
                "second time derivative of {name} at t (rapier: second central difference of {name} over one integrator step; reduced: central difference of {name}_rate)"
            ),
            kind: Kind::Acc(rate_idx),
        });
    }
}

impl Columns {
    /// Index of the column `name` pushed so far.
    fn index(&self, name: &str) -> usize {
        self.specs
            .iter()
            .position(|s| s.name == name)
            .unwrap_or_else(|| panic!("column {name} is pushed before the IMU columns"))
    }

    /// An IMU fixed to the body whose rotation vector is in the columns `{rot}_{x,y,z}` (pushed
    /// with derivatives), at the point whose position is in `{pos}_{x,y,z}` (with derivatives):
    /// `{prefix}gyro_{x,y,z}` (rad/s) and `{prefix}accel_{x,y,z}` (m/s²), both in the body's
    /// frame ([`Kind::BodyRate`], [`Kind::SpecificForce`]), exact (no noise, no bias).
    pub fn push_imu(&mut self, prefix: &str, rot: &str, pos: &str, gravity: f64, who: &str) {
        let rot_cols = ["x", "y", "z"].map(|a| self.index(&format!("{rot}_{a}")));
        let acc_cols = ["x", "y", "z"].map(|a| self.index(&format!("{pos}_{a}_acc")));
        for (axis, a) in ["x", "y", "z"].into_iter().enumerate() {
            self.specs.push(ColumnSpec {
                name: format!("{prefix}gyro_{a}"),
                unit: "rad/s".into(),
                description: format!(
                    "{who} angular velocity {a} component in the {who}'s own frame (an ideal \
                     gyroscope: J_r({rot}) {rot}_rate)"
                ),
                kind: Kind::BodyRate {
                    rot: rot_cols,
                    axis,
                },
            });
        }
        for (axis, a) in ["x", "y", "z"].into_iter().enumerate() {
            self.specs.push(ColumnSpec {
                name: format!("{prefix}accel_{a}"),
                unit: "m/s^2".into(),
                description: format!(
                    "specific force (acceleration minus gravity) of {pos}, {a} component in the \
                     {who}'s own frame (an ideal accelerometer at {pos}: Rᵀ ({pos}_acc − g))"
                ),
                kind: Kind::SpecificForce {
                    rot: rot_cols,
                    acc: acc_cols,
                    gravity,
                    axis,
                },
            });
        }
    }

    /// The recorded link columns, in the order [`crate::chain::NodeQuantities::record_row`]
    /// writes them: `{prefix}tip_deflection`, `{prefix}tip_slope`, then per FEM node `j = 0..=n`
    /// `{prefix}w_base_j`, `theta_base_j`, `w_chord_j`, `theta_chord_j`, each with `_rate` and
    /// `_acc`. `who` names the link in descriptions, `base` its base frame.
    pub fn push_link(&mut self, prefix: &str, who: &str, base: &str, n: usize) {
        self.push_with_derivatives(
            &format!("{prefix}tip_deflection"),
            "m",
            &format!("{who}tip deflection δ = w_n along the base frame's +z ({base})"),
        );
        self.push_with_derivatives(
            &format!("{prefix}tip_slope"),
            "rad",
            &format!(
                "{who}tip slope θ_n relative to the root tangent, positive toward base +z (≈ dw/dx)"
            ),
        );
        for j in 0..=n {
            for (q, unit, d) in [
                ("w_base", "m", "deflection along the base frame's +z"),
                (
                    "theta_base",
                    "rad",
                    "slope relative to the root tangent, positive toward +z",
                ),
                (
                    "w_chord",
                    "m",
                    "deflection perpendicular to the root→tip chord",
                ),
                ("theta_chord", "rad", "slope relative to the chord"),
            ] {
                self.push_with_derivatives(
                    &format!("{prefix}{q}_{j}"),
                    unit,
                    &format!("{who}FEM node {j} (x = {j}/{n} l_T): {d}"),
                );
            }
        }
    }
}

/// Quantises an angle (rad) to an encoder of `counts` per revolution (round to nearest count).
pub fn quantise(angle: f64, counts: u64) -> f64 {
    let step = std::f64::consts::TAU / counts as f64;
    (angle / step).round() * step
}

/// A writer of one recorded row in column order: `put(v, false)` writes a value; `put(v, true)`
/// writes a rate and skips the `_acc` slot after it, which the runner fills.
pub(crate) fn row_writer(row: &mut [f64]) -> impl FnMut(f64, bool) + '_ {
    let mut i = 0;
    move |v: f64, skip_acc: bool| {
        row[i] = v;
        i += 1;
        if skip_acc {
            i += 1;
        }
    }
}
