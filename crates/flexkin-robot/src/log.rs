//! Encoder logs: a CSV of one robot's channels, read row by row and checked, and the stream of
//! estimates the robot's sensor makes of it, cycle by cycle as a controller would.
//!
//! # The log format
//!
//! Plain CSV (comma-separated, no quoting), UTF-8:
//!
//! - line 1 is the header: a time column `t` (s) and one column per `[[channels]]` entry of the
//!   robot file, named by its `name`; columns may come in any order, other columns are ignored,
//!   a name may appear once only;
//! - every further line is one sample: the time and each channel's reading. Empty lines and
//!   lines starting with `#` are skipped (their line numbers still count);
//! - the readings are raw encoder **counts** (integers, [`LogUnits::Counts`], the default) or
//!   the model's joint **angles** in rad ([`LogUnits::Radians`], `flexkin estimate --units rad`),
//!   which are read as the channel's encoder would read them: `counts =
//!   direction · round((angle − zero_offset) / q)` ([`ChannelSpec::counts`]), so a log of angles
//!   finer than the quantum is quantised to it;
//! - time strictly increases with the robot's sample period `1 / sensor.sample_rate`, within
//!   ±[`LogOptions::time_tolerance`] of it per step (5 % by default), and on average within
//!   [`RATE_TOLERANCE`] (0.1 %): after `k` steps from the first sample, `|t − t₀ − k T|` at most
//!   `time_tolerance · T + RATE_TOLERANCE · k T`. The differentiators assume a regular rate,
//!   and the reader does not resample;
//! - counts (and angles in counts of their quantum) stay within ±2^52, where every integer is
//!   exact in the f64 the estimator computes with;
//!
//! A count may not change between two samples by more than a joint turning at
//! [`MAX_JOINT_SPEED`] (100 rad/s, ≈ 950 rpm: ten times the paper's excitation peak, 11 rad/s,
//! and above the joint speeds of industrial Delta robots) can turn in one period,
//! `⌈max_joint_speed / (sample_rate · q)⌉` counts; more is a glitch, a wrapped counter or a
//! channel in the wrong column ([`LogOptions::max_joint_speed`] changes the bound).
//!
//! Each mistake is one [`LogError`] naming the file, the line (1-based, the header is line 1)
//! and the column.
//!
//! # The estimates
//!
//! [`LogEstimator`] runs each channel's counts through the file's differentiator (the core's
//! [`flexkin::encoder::EncoderChannel`], built by [`Robot::encoder_channel`]) and, once every
//! channel answers, the loop sensor's cycle ([`flexkin::closed_loop::LoopSensor::estimate_or_hold`])
//! on the angles, rates and accelerations at the derivatives' time stamp (`lag` samples back:
//! the centred Savitzky–Golay filter's 3 samples in `examples/robot/paper.toml`, 0 for the modal
//! Kalman observer). An [`EstimateRow`]'s `t` is the log time of that stamp. Memory is constant
//! in the log length: one line buffer, one row of counts, the channels' windows.

// `!(x > 0.0)` is deliberate: it is true for NaN too.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

use std::fmt;
use std::fs::File;
use std::io::{BufRead, BufReader};
use std::path::Path;

use flexkin::closed_loop::{
    JointReadings, LoopError, LoopEstimate, LoopSensor, Reading, SampleStatus,
};
use flexkin::encoder::{EncoderChannel, EncoderError, MAX_CHANNEL_LAG};

use crate::channel::RobotDifferentiator;
use crate::model::{ChannelSpec, Robot, Sensor, reading_name};

/// Default bound on a joint's speed used to refuse count jumps, rad/s (module docs).
pub const MAX_JOINT_SPEED: f64 = 100.0;

/// Default tolerance of a time step, as a fraction of the robot's sample period.
pub const TIME_TOLERANCE: f64 = 0.05;

/// Largest deviation of the log's mean sample period from the robot's, as a fraction of it
/// (module docs): a log at another rate whose every step passes [`TIME_TOLERANCE`] (961.5 Hz
/// for a 1 kHz robot) would give rates off by that fraction. A controller's clock drifts by
/// 1e-4 or less.
pub const RATE_TOLERANCE: f64 = 1e-3;

/// Most held-sample messages an estimate run keeps (the first ones).
pub const MAX_HELD_MESSAGES: usize = 20;

/// What a log's channel cells hold.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
#[non_exhaustive]
pub enum LogUnits {
    /// Raw encoder counts, integers (the default).
    #[default]
    Counts,
    /// The model's joint angles, rad (quantised to each channel's encoder on reading).
    Radians,
}

impl LogUnits {
    /// `"counts"` or `"rad"`.
    pub fn name(self) -> &'static str {
        match self {
            LogUnits::Counts => "counts",
            LogUnits::Radians => "rad",
        }
    }
}

impl std::str::FromStr for LogUnits {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "counts" => Ok(LogUnits::Counts),
            "rad" | "radians" => Ok(LogUnits::Radians),
            _ => Err(format!("unknown log units \"{s}\" (counts or rad)")),
        }
    }
}

/// How a log is read.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LogOptions {
    /// What the channel cells hold.
    pub units: LogUnits,
    /// Largest joint speed a count jump may imply, rad/s (finite, > 0).
    pub max_joint_speed: f64,
    /// Largest deviation of a time step from the sample period, as a fraction of it (finite,
    /// in (0, 1)).
    pub time_tolerance: f64,
}

impl Default for LogOptions {
    fn default() -> Self {
        Self {
            units: LogUnits::Counts,
            max_joint_speed: MAX_JOINT_SPEED,
            time_tolerance: TIME_TOLERANCE,
        }
    }
}

/// Everything that can be wrong with a log (or with reading it); each names the file, and
/// where it applies the line and the column.
#[derive(Debug)]
#[non_exhaustive]
pub enum LogError {
    /// The file could not be read (or an output could not be written: `file` names it).
    Io {
        /// The file.
        file: String,
        /// Why.
        source: std::io::Error,
    },
    /// A line that is not UTF-8 text.
    NotUtf8 {
        /// The log.
        file: String,
        /// 1-based line.
        line: usize,
    },
    /// No header, or a header and no samples.
    Empty {
        /// The log.
        file: String,
        /// True when even the header is missing.
        no_header: bool,
    },
    /// A channel of the robot file (or the time column `t`) has no column in the header.
    MissingColumn {
        /// The log.
        file: String,
        /// The column name looked for.
        column: String,
        /// What the column is (`"time, s"`, `"channels[3]: the platform encoder of link 1"`).
        what: String,
    },
    /// A column name appears twice in the header.
    DuplicateColumn {
        /// The log.
        file: String,
        /// The name.
        column: String,
    },
    /// A row with another number of cells than the header.
    RowLength {
        /// The log.
        file: String,
        /// 1-based line.
        line: usize,
        /// Cells in the header.
        expected: usize,
        /// Cells in the row.
        found: usize,
    },
    /// A cell that is not a number of the kind its column needs.
    BadCell {
        /// The log.
        file: String,
        /// 1-based line.
        line: usize,
        /// Column name.
        column: String,
        /// The cell's text.
        cell: String,
        /// What it should be.
        expected: &'static str,
    },
    /// Time does not increase from one row to the next.
    NonMonotonicTime {
        /// The log.
        file: String,
        /// 1-based line.
        line: usize,
        /// This row's time, s.
        t: f64,
        /// The previous sample's line.
        previous_line: usize,
        /// The previous sample's time, s.
        previous_t: f64,
    },
    /// A time step that is not the robot's sample period (a gap, another rate).
    IrregularTime {
        /// The log.
        file: String,
        /// 1-based line.
        line: usize,
        /// This row's time, s.
        t: f64,
        /// The previous sample's line.
        previous_line: usize,
        /// The step, s.
        step: f64,
        /// The robot's sample rate, Hz.
        sample_rate: f64,
        /// The tolerance, fraction of the period.
        tolerance: f64,
    },
    /// The mean time step since the first sample is off the robot's sample period by more than
    /// [`RATE_TOLERANCE`] (beyond the per-step tolerance): a log at another rate.
    RateDrift {
        /// The log.
        file: String,
        /// 1-based line where the drift exceeded the bound.
        line: usize,
        /// The first sample's line.
        first_line: usize,
        /// Steps since it.
        steps: usize,
        /// Their mean, s.
        mean_step: f64,
        /// The robot's sample rate, Hz.
        sample_rate: f64,
    },
    /// A count changed by more than a joint at the speed bound can turn in one period.
    CountJump {
        /// The log.
        file: String,
        /// 1-based line.
        line: usize,
        /// Column name.
        column: String,
        /// The change from the previous sample, counts.
        jump: i64,
        /// The bound, counts.
        bound: i64,
        /// The channel's quantum, rad/count.
        quantum: f64,
        /// The speed bound, rad/s.
        max_joint_speed: f64,
        /// The robot's sample rate, Hz.
        sample_rate: f64,
    },
    /// Fewer samples than the differentiator needs before its first output.
    TooShort {
        /// The log.
        file: String,
        /// Samples in the log.
        rows: usize,
        /// Samples before the first output.
        warm_up: usize,
    },
    /// The sensor's first cycles failed, so there is no good estimate to hold (readings that
    /// do not close the robot's loop: a wrong robot file, zero offset or direction).
    Sensor {
        /// The log.
        file: String,
        /// 1-based line of the newest sample of that cycle.
        line: usize,
        /// Why.
        error: LoopError,
    },
    /// A bad option or a channel whose differentiator cannot be built.
    Setup(String),
}

impl fmt::Display for LogError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            LogError::Io { file, source } => write!(f, "{file}: {source}"),
            LogError::NotUtf8 { file, line } => write!(
                f,
                "{file}:{line}: not UTF-8 text (a byte that begins no UTF-8 character): save the \
                 log as UTF-8 or ASCII"
            ),
            LogError::Empty {
                file,
                no_header: true,
            } => write!(
                f,
                "{file}: empty log: no header line (expected `t` and one column per channel of \
                 the robot file)"
            ),
            LogError::Empty { file, .. } => {
                write!(f, "{file}: empty log: a header and no samples")
            }
            LogError::MissingColumn { file, column, what } => write!(
                f,
                "{file}:1: missing column \"{column}\" ({what}): the header must name it"
            ),
            LogError::DuplicateColumn { file, column } => {
                write!(
                    f,
                    "{file}:1: column \"{column}\" appears twice in the header"
                )
            }
            LogError::RowLength {
                file,
                line,
                expected,
                found,
            } => write!(
                f,
                "{file}:{line}: {found} cells, but the header has {expected} columns"
            ),
            LogError::BadCell {
                file,
                line,
                column,
                cell,
                expected,
            } => write!(
                f,
                "{file}:{line}: column \"{column}\": \"{cell}\" is not {expected}"
            ),
            LogError::NonMonotonicTime {
                file,
                line,
                t,
                previous_line,
                previous_t,
            } => write!(
                f,
                "{file}:{line}: column \"t\": time {t} s does not increase from {previous_t} s at \
                 line {previous_line}: the log must be sorted by strictly increasing time"
            ),
            LogError::IrregularTime {
                file,
                line,
                t,
                previous_line,
                step,
                sample_rate,
                tolerance,
            } => write!(
                f,
                "{file}:{line}: column \"t\": time step {step:.6e} s from line {previous_line} \
                 (to t = {t} s) is not the robot's sample period {:.6e} s (sensor.sample_rate = \
                 {sample_rate} Hz) within ±{:.1} %: the log has a gap or another rate and must \
                 be resampled to {sample_rate} Hz first (flexkin estimate does not resample)",
                1.0 / sample_rate,
                100.0 * tolerance
            ),
            LogError::RateDrift {
                file,
                line,
                first_line,
                steps,
                mean_step,
                sample_rate,
            } => write!(
                f,
                "{file}:{line}: column \"t\": the {steps} time steps from line {first_line} have \
                 a mean of {mean_step:.6e} s, {:+.2} % off the robot's sample period {:.6e} s \
                 (sensor.sample_rate = {sample_rate} Hz; at most ±{:.1} % on average): the log \
                 is at another rate and must be resampled to {sample_rate} Hz first, or the \
                 robot file's sample_rate corrected",
                100.0 * (mean_step * sample_rate - 1.0),
                1.0 / sample_rate,
                100.0 * RATE_TOLERANCE
            ),
            LogError::CountJump {
                file,
                line,
                column,
                jump,
                bound,
                quantum,
                max_joint_speed,
                sample_rate,
            } => write!(
                f,
                "{file}:{line}: column \"{column}\": the count jumps by {jump} ({:.4e} rad) from \
                 the previous sample, more than the {bound} counts a joint at {max_joint_speed} \
                 rad/s can turn in one sample period ({:.4e} s): a glitch, a wrapped counter or \
                 another channel's column",
                *jump as f64 * quantum,
                1.0 / sample_rate
            ),
            LogError::TooShort {
                file,
                rows,
                warm_up,
            } => write!(
                f,
                "{file}: {rows} samples, but the differentiator gives its first output after \
                 {} (no estimate)",
                warm_up + 1
            ),
            LogError::Sensor { file, line, error } => write!(
                f,
                "{file}:{line}: the loop sensor has no good estimate yet to hold: {error} \
                 (do the robot file's geometry, zero_offset and direction match the log?)"
            ),
            LogError::Setup(m) => f.write_str(m),
        }
    }
}

impl std::error::Error for LogError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            LogError::Io { source, .. } => Some(source),
            _ => None,
        }
    }
}

/// One sample of a log: its line, time and each robot channel's count (in the robot file's
/// channel order).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LogRow<'a> {
    /// 1-based line in the file.
    pub line: usize,
    /// Time, s.
    pub t: f64,
    /// Counts per channel, in the order of [`Robot::channels`].
    pub counts: &'a [i64],
}

/// A streaming reader of a robot's encoder log (module docs: format and checks).
pub struct LogReader<R> {
    file: String,
    reader: R,
    buf: String,
    line: usize,
    bytes: u64,
    /// Per header column: `Some(0)` time, `Some(1 + j)` channel `j`, `None` ignored.
    slot_of: Vec<Option<usize>>,
    names: Vec<String>,
    channels: Vec<ChannelSpec>,
    units: LogUnits,
    bounds: Vec<i64>,
    period: f64,
    sample_rate: f64,
    tolerance: f64,
    max_joint_speed: f64,
    counts: Vec<i64>,
    previous: Vec<i64>,
    previous_t: Option<(usize, f64)>,
    /// The first sample's line and time (the mean-rate check's origin).
    first_t: Option<(usize, f64)>,
    rows: usize,
}

impl LogReader<BufReader<File>> {
    /// Opens the log at `path` for `robot` and reads its header.
    pub fn open(robot: &Robot, path: &Path, options: LogOptions) -> Result<Self, LogError> {
        let file = path.display().to_string();
        let f = File::open(path).map_err(|source| LogError::Io {
            file: file.clone(),
            source,
        })?;
        Self::new(robot, BufReader::with_capacity(1 << 16, f), &file, options)
    }
}

impl<R: BufRead> LogReader<R> {
    /// A reader of `reader` (named `file` in errors) for `robot`: reads and checks the header.
    pub fn new(
        robot: &Robot,
        reader: R,
        file: &str,
        options: LogOptions,
    ) -> Result<Self, LogError> {
        if !(options.max_joint_speed.is_finite() && options.max_joint_speed > 0.0) {
            return Err(LogError::Setup(format!(
                "max joint speed must be finite and > 0 rad/s (got {})",
                options.max_joint_speed
            )));
        }
        if !(options.time_tolerance > 0.0 && options.time_tolerance < 1.0) {
            return Err(LogError::Setup(format!(
                "time tolerance must lie in (0, 1) of the sample period (got {})",
                options.time_tolerance
            )));
        }
        let fs = robot.sample_rate;
        let mut r = LogReader {
            file: file.to_string(),
            reader,
            buf: String::new(),
            line: 0,
            bytes: 0,
            slot_of: Vec::new(),
            names: Vec::new(),
            channels: robot.channels.clone(),
            units: options.units,
            bounds: robot
                .channels
                .iter()
                .map(|c| (options.max_joint_speed / (fs * c.quantum())).ceil() as i64)
                .collect(),
            period: 1.0 / fs,
            sample_rate: fs,
            tolerance: options.time_tolerance,
            max_joint_speed: options.max_joint_speed,
            counts: vec![0; robot.channels.len()],
            previous: vec![0; robot.channels.len()],
            previous_t: None,
            first_t: None,
            rows: 0,
        };
        if !r.next_line()? {
            return Err(LogError::Empty {
                file: r.file,
                no_header: true,
            });
        }
        let names: Vec<String> = r.buf.split(',').map(|c| c.trim().to_string()).collect();
        for (i, n) in names.iter().enumerate() {
            if names[..i].contains(n) {
                return Err(LogError::DuplicateColumn {
                    file: r.file,
                    column: n.clone(),
                });
            }
        }
        let mut slot_of = vec![None; names.len()];
        let find = |name: &str| names.iter().position(|n| n == name);
        let Some(ti) = find("t") else {
            return Err(LogError::MissingColumn {
                file: r.file,
                column: "t".into(),
                what: "time, s".into(),
            });
        };
        slot_of[ti] = Some(0);
        for (j, c) in robot.channels.iter().enumerate() {
            let Some(ci) = find(&c.name) else {
                return Err(LogError::MissingColumn {
                    file: r.file,
                    column: c.name.clone(),
                    what: format!(
                        "channels[{j}]: the {} encoder of link {}",
                        reading_name(c.channel.reading),
                        c.channel.link + 1
                    ),
                });
            };
            slot_of[ci] = Some(1 + j);
        }
        r.slot_of = slot_of;
        r.names = names;
        Ok(r)
    }

    /// Reads the next line that is not empty or a `#` comment into `buf` (without its line
    /// end); false at the end of the file.
    fn next_line(&mut self) -> Result<bool, LogError> {
        loop {
            self.buf.clear();
            let n = self.reader.read_line(&mut self.buf).map_err(|source| {
                if source.kind() == std::io::ErrorKind::InvalidData {
                    LogError::NotUtf8 {
                        file: self.file.clone(),
                        line: self.line + 1,
                    }
                } else {
                    LogError::Io {
                        file: self.file.clone(),
                        source,
                    }
                }
            })?;
            if n == 0 {
                return Ok(false);
            }
            self.bytes += n as u64;
            self.line += 1;
            let len = self.buf.trim_end_matches(['\n', '\r']).len();
            self.buf.truncate(len);
            let s = self.buf.trim_start();
            if !(s.is_empty() || s.starts_with('#')) {
                return Ok(true);
            }
        }
    }

    /// The log's name in errors.
    pub fn file(&self) -> &str {
        &self.file
    }

    /// Bytes of the file consumed so far.
    pub fn bytes_read(&self) -> u64 {
        self.bytes
    }

    /// Samples read so far.
    pub fn rows(&self) -> usize {
        self.rows
    }

    /// The count-jump bound of each channel, counts (robot channel order).
    pub fn jump_bounds(&self) -> &[i64] {
        &self.bounds
    }

    /// The next sample, checked (module docs); `Ok(None)` at the end of the file, an
    /// [`LogError::Empty`] error there if the log had no sample at all.
    pub fn next_row(&mut self) -> Result<Option<LogRow<'_>>, LogError> {
        if !self.next_line()? {
            if self.rows == 0 {
                return Err(LogError::Empty {
                    file: self.file.clone(),
                    no_header: false,
                });
            }
            return Ok(None);
        }
        let line = self.line;
        let mut t = f64::NAN;
        let mut cells = 0;
        for (i, cell) in self.buf.split(',').enumerate() {
            cells += 1;
            let Some(Some(slot)) = self.slot_of.get(i) else {
                continue;
            };
            let cell = cell.trim();
            let bad = |expected: &'static str| LogError::BadCell {
                file: self.file.clone(),
                line,
                column: self.names[i].clone(),
                cell: cell.to_string(),
                expected,
            };
            if *slot == 0 {
                t = cell
                    .parse::<f64>()
                    .ok()
                    .filter(|x| x.is_finite())
                    .ok_or_else(|| bad("a finite time in s"))?;
                continue;
            }
            let j = slot - 1;
            self.counts[j] = match self.units {
                LogUnits::Counts => {
                    let c = cell
                        .parse::<i64>()
                        .map_err(|_| bad("an integer encoder count"))?;
                    // Beyond 2^52 the count's angle loses whole counts in f64.
                    if c.unsigned_abs() > 1 << 52 {
                        return Err(bad("an encoder count within ±2^52 (exact in f64)"));
                    }
                    c
                }
                LogUnits::Radians => {
                    let a = cell
                        .parse::<f64>()
                        .ok()
                        .filter(|x| x.is_finite())
                        .ok_or_else(|| bad("a finite angle in rad"))?;
                    self.channels[j].counts(a).map_err(|e| match e {
                        EncoderError::AngleOutOfRange => {
                            bad("an angle within 2^52 counts of the zero offset")
                        }
                        _ => bad("a finite angle in rad"),
                    })?
                }
            };
        }
        if cells != self.slot_of.len() {
            return Err(LogError::RowLength {
                file: self.file.clone(),
                line,
                expected: self.slot_of.len(),
                found: cells,
            });
        }
        if let Some((pl, pt)) = self.previous_t {
            let step = t - pt;
            if !(step > 0.0) {
                return Err(LogError::NonMonotonicTime {
                    file: self.file.clone(),
                    line,
                    t,
                    previous_line: pl,
                    previous_t: pt,
                });
            }
            if !((step - self.period).abs() <= self.tolerance * self.period) {
                return Err(LogError::IrregularTime {
                    file: self.file.clone(),
                    line,
                    t,
                    previous_line: pl,
                    step,
                    sample_rate: self.sample_rate,
                    tolerance: self.tolerance,
                });
            }
            if let Some((fl, ft)) = self.first_t {
                let k = self.rows as f64;
                let off = t - ft - k * self.period;
                if !(off.abs() <= (self.tolerance + RATE_TOLERANCE * k) * self.period) {
                    return Err(LogError::RateDrift {
                        file: self.file.clone(),
                        line,
                        first_line: fl,
                        steps: self.rows,
                        mean_step: (t - ft) / k,
                        sample_rate: self.sample_rate,
                    });
                }
            }
            for j in 0..self.counts.len() {
                let jump = self.counts[j].saturating_sub(self.previous[j]);
                if jump.unsigned_abs() > self.bounds[j].unsigned_abs() {
                    let column = self.channels[j].name.clone();
                    return Err(LogError::CountJump {
                        file: self.file.clone(),
                        line,
                        column,
                        jump,
                        bound: self.bounds[j],
                        quantum: self.channels[j].quantum(),
                        max_joint_speed: self.max_joint_speed,
                        sample_rate: self.sample_rate,
                    });
                }
            }
        }
        self.previous_t = Some((line, t));
        if self.first_t.is_none() {
            self.first_t = Some((line, t));
        }
        self.previous.copy_from_slice(&self.counts);
        self.rows += 1;
        Ok(Some(LogRow {
            line,
            t,
            counts: &self.counts,
        }))
    }
}

/// The columns of an estimate, in [`EstimateRow::values`] order: name, unit, description.
pub fn estimate_columns() -> Vec<(String, &'static str, String)> {
    let mut c = vec![(
        "t".to_string(),
        "s",
        "log time of the sample the estimate refers to (the newest sample minus the \
         differentiator's lag)"
            .to_string(),
    )];
    c.push((
        "status".into(),
        "1",
        "the cycle's status: 0 ok, 1 unchecked (no prediction yet: run start, re-acquisition), \
         2 ill-conditioned (condition estimate above the limit), 3 held (the cycle failed; the \
         last good estimate)"
            .into(),
    ));
    for i in 1..=3 {
        for (s, u, d) in [
            ("", "m", "tip deflection δ along the link's base frame +z"),
            ("_rate", "m/s", "tip deflection rate"),
            ("_acc", "m/s^2", "tip deflection acceleration"),
        ] {
            c.push((
                format!("l{i}_tip_deflection{s}_est"),
                u,
                format!("link {i}: estimated {d}"),
            ));
        }
    }
    for a in ["x", "y", "z"] {
        c.push((
            format!("tcp_{a}_est"),
            "m",
            format!("estimated TCP {a}, world frame"),
        ));
    }
    for a in ["x", "y", "z"] {
        c.push((
            format!("platform_rotation_{a}_est"),
            "rad",
            format!("estimated platform rotation vector, world {a} component"),
        ));
    }
    c.push((
        "platform_tilt_est".into(),
        "rad",
        "estimated platform tilt: the rotation vector's norm".into(),
    ));
    c.push((
        "iterations".into(),
        "1",
        "Newton iterations of the cycle (0 when held)".into(),
    ));
    c.push((
        "condition".into(),
        "1",
        "condition estimate of the loop Jacobian (NaN never: 0 when held)".into(),
    ));
    c
}

/// Number of columns of an estimate ([`estimate_columns`]).
pub const ESTIMATE_COLUMNS: usize = 2 + 9 + 3 + 3 + 1 + 2;

/// One estimate of a log's sample.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EstimateRow {
    /// Line of the newest log sample of this cycle.
    pub line: usize,
    /// Log time of the sample the estimate refers to (the derivatives' stamp), s.
    pub t: f64,
    /// The cycle's status.
    pub status: SampleStatus,
    /// Per link: tip deflection, m.
    pub deflection: [f64; 3],
    /// Per link: tip deflection rate, m/s.
    pub deflection_rate: [f64; 3],
    /// Per link: tip deflection acceleration, m/s².
    pub deflection_acc: [f64; 3],
    /// TCP, world frame, m.
    pub tcp: [f64; 3],
    /// Platform rotation vector, rad.
    pub platform_rotation: [f64; 3],
    /// Its norm, the tilt, rad.
    pub platform_tilt: f64,
    /// Newton iterations (0 when held).
    pub iterations: usize,
    /// Condition estimate (0 when held).
    pub condition: f64,
}

impl EstimateRow {
    /// The values in [`estimate_columns`] order.
    pub fn values(&self) -> [f64; ESTIMATE_COLUMNS] {
        let mut v = [0.0; ESTIMATE_COLUMNS];
        v[0] = self.t;
        v[1] = f64::from(self.status.code());
        for i in 0..3 {
            v[2 + 3 * i] = self.deflection[i];
            v[3 + 3 * i] = self.deflection_rate[i];
            v[4 + 3 * i] = self.deflection_acc[i];
        }
        v[11..14].copy_from_slice(&self.tcp);
        v[14..17].copy_from_slice(&self.platform_rotation);
        v[17] = self.platform_tilt;
        v[18] = self.iterations as f64;
        v[19] = self.condition;
        v
    }
}

fn row_of<const K: usize>(
    line: usize,
    t: f64,
    e: &LoopEstimate<K>,
    status: SampleStatus,
) -> EstimateRow {
    let held = matches!(status, SampleStatus::Held(_));
    let r = e.platform_rotation;
    EstimateRow {
        line,
        t,
        status,
        deflection: e.deflection,
        deflection_rate: e.deflection_rate,
        deflection_acc: e.deflection_acc,
        tcp: [e.tcp[0], e.tcp[1], e.tcp[2]],
        platform_rotation: [r[0], r[1], r[2]],
        platform_tilt: r.norm(),
        iterations: if held { 0 } else { e.iterations },
        condition: if held { 0.0 } else { e.quality.condition },
    }
}

/// What an estimate run saw, for the metadata.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct EstimateStats {
    /// Log samples read.
    pub rows: usize,
    /// Estimates made.
    pub estimates: usize,
    /// Estimates by status code 0–3 (ok, unchecked, ill-conditioned, held).
    pub status_counts: [usize; 4],
    /// The first [`MAX_HELD_MESSAGES`] held cycles: line, time (s) and why.
    pub held: Vec<(usize, f64, String)>,
    /// First and last estimate time, s.
    pub t_range: [f64; 2],
}

/// The robot's sensor run on a stream of log samples (module docs).
pub struct LogEstimator {
    channels: Vec<EncoderChannel<RobotDifferentiator>>,
    specs: Vec<ChannelSpec>,
    sensor: Sensor,
    times: [f64; MAX_CHANNEL_LAG + 1],
    lines: [usize; MAX_CHANNEL_LAG + 1],
    seen: usize,
    file: String,
    stats: EstimateStats,
}

impl LogEstimator {
    /// The estimator of `robot` (fresh sensor state; channels built by
    /// [`Robot::encoder_channel`]); `file` names the log in errors.
    pub fn new(robot: &Robot, file: &str) -> Result<Self, LogError> {
        let channels = (0..robot.channels.len())
            .map(|i| {
                robot.encoder_channel(i).map_err(|e| {
                    LogError::Setup(format!(
                        "channels[{i}] ({}): the differentiator cannot be built: {e}",
                        robot.channels[i].name
                    ))
                })
            })
            .collect::<Result<Vec<_>, _>>()?;
        Ok(Self {
            channels,
            specs: robot.channels.clone(),
            sensor: robot.sensor,
            times: [0.0; MAX_CHANNEL_LAG + 1],
            lines: [0; MAX_CHANNEL_LAG + 1],
            seen: 0,
            file: file.to_string(),
            stats: EstimateStats::default(),
        })
    }

    /// The derivatives' lag, samples (the same for every channel: one differentiator spec).
    pub fn lag(&self) -> usize {
        self.channels.first().map_or(0, |c| c.lag())
    }

    /// Samples before the first estimate.
    pub fn warm_up(&self) -> usize {
        self.channels.first().map_or(0, |c| c.warm_up())
    }

    /// The derivatives' delay, s.
    pub fn delay(&self) -> f64 {
        self.channels.first().map_or(0.0, |c| c.delay())
    }

    /// What the run saw so far.
    pub fn stats(&self) -> &EstimateStats {
        &self.stats
    }

    /// One cycle: pushes a sample's counts through every channel and, once they answer, the
    /// loop sensor; `None` while the differentiators fill.
    pub fn push(&mut self, row: &LogRow<'_>) -> Result<Option<EstimateRow>, LogError> {
        let slot = self.seen % (MAX_CHANNEL_LAG + 1);
        self.times[slot] = row.t;
        self.lines[slot] = row.line;
        self.seen += 1;
        self.stats.rows += 1;
        let mut value = JointReadings::default();
        let mut rate = JointReadings::default();
        let mut acc = JointReadings::default();
        let mut stamp = None;
        for (j, ch) in self.channels.iter_mut().enumerate() {
            // The robot's differentiators never refuse a count (core docs); pass it on anyway.
            let out = ch
                .push(row.counts[j])
                .map_err(|e| LogError::Setup(format!("{}:{}: {e}", self.file, row.line)))?;
            let Some(s) = out else { continue };
            let m = self.specs[j].model_sample(&s);
            stamp = Some(m.stamp);
            let c = self.specs[j].channel;
            for (dst, v) in [
                (&mut value, m.angle_at_stamp),
                (&mut rate, m.rate),
                (&mut acc, m.acceleration),
            ] {
                match c.reading {
                    Reading::Motor => dst.motor[c.link] = v,
                    Reading::Platform => dst.platform[c.link] = v,
                    Reading::Elbow => dst.elbow[c.link] = v,
                    _ => dst.tip_slope[c.link] = v,
                }
            }
        }
        // One differentiator spec: every channel answers from the same sample on.
        let Some(stamp) = stamp else { return Ok(None) };
        let t = self.times[stamp % (MAX_CHANNEL_LAG + 1)];
        let fail = |error: LoopError| LogError::Sensor {
            file: self.file.clone(),
            line: row.line,
            error,
        };
        let est = match &mut self.sensor {
            Sensor::One(s) => hold(s, &value, &rate, &acc, row.line, t).map_err(fail)?,
            Sensor::Two(s) => hold(s, &value, &rate, &acc, row.line, t).map_err(fail)?,
        };
        let st = &mut self.stats;
        st.estimates += 1;
        st.status_counts[usize::from(est.status.code()).min(3)] += 1;
        if let (SampleStatus::Held(e), true) = (est.status, st.held.len() < MAX_HELD_MESSAGES) {
            st.held.push((row.line, t, e.to_string()));
        }
        if st.estimates == 1 {
            st.t_range[0] = t;
        }
        st.t_range[1] = t;
        Ok(Some(est))
    }

    /// Reads every sample of `reader`, estimates, and hands each estimate to `sink` with the
    /// bytes of the log read so far (for a progress indication). Errors: the log's
    /// ([`LogReader::next_row`]), the sensor's, [`LogError::TooShort`], and `sink`'s (as
    /// [`LogError::Io`] naming `output`).
    pub fn run<R: BufRead>(
        &mut self,
        reader: &mut LogReader<R>,
        output: &str,
        mut sink: impl FnMut(&EstimateRow, u64) -> std::io::Result<()>,
    ) -> Result<&EstimateStats, LogError> {
        while let Some(row) = reader.next_row()? {
            if let Some(est) = self.push(&row)? {
                sink(&est, reader.bytes_read()).map_err(|source| LogError::Io {
                    file: output.to_string(),
                    source,
                })?;
            }
        }
        if self.stats.estimates == 0 {
            return Err(LogError::TooShort {
                file: self.file.clone(),
                rows: self.stats.rows,
                warm_up: self.warm_up(),
            });
        }
        Ok(&self.stats)
    }
}

fn hold<const K: usize>(
    s: &mut LoopSensor<K>,
    value: &JointReadings,
    rate: &JointReadings,
    acc: &JointReadings,
    line: usize,
    t: f64,
) -> Result<EstimateRow, LoopError> {
    let (e, status) = s.estimate_or_hold(value, rate, acc)?;
    Ok(row_of(line, t, &e, status))
}
