//! The simulator's error type.

use std::fmt;

/// Everything that can go wrong when configuring, running or writing a simulation.
#[derive(Debug)]
pub enum SimError {
    /// A configuration value is out of range or inconsistent. `field` is the dotted path of the
    /// offending key (e.g. `link.youngs_modulus`, `dt`), `reason` says what was expected.
    InvalidConfig {
        /// Dotted path of the offending configuration key.
        field: String,
        /// What was wrong and what was expected.
        reason: String,
    },
    /// The configuration text could not be parsed (syntax error, unknown key, wrong type).
    Parse(String),
    /// The initial pose of the Delta cannot be assembled (the three spheres do not meet).
    Unreachable(String),
    /// The simulation produced a non-finite state (diverged) at time `t`.
    Diverged {
        /// Simulated time in s at which a non-finite value was detected.
        t: f64,
        /// Which quantity became non-finite.
        what: String,
    },
    /// The reduced backend's loop reached a constraint singularity at time `t`: its closure
    /// Jacobian (the passive joints and the platform pose against the loop equations) lost rank,
    /// so the link shapes no longer determine the rest of the loop (the platform's orientation
    /// loses its constraint and it can tilt over) and the reduced coordinates cannot continue.
    Singular {
        /// Simulated time in s at which the singularity was met.
        t: f64,
        /// What was measured there (conditioning, platform tilt).
        what: String,
    },
    /// Reading or writing a file failed.
    Io(std::io::Error),
    /// Reading or writing the file `path` failed.
    File {
        /// The file (or directory) concerned.
        path: std::path::PathBuf,
        /// The underlying error.
        source: std::io::Error,
    },
    /// The progress callback asked to stop.
    Cancelled,
}

impl SimError {
    pub(crate) fn invalid(field: impl Into<String>, reason: impl Into<String>) -> Self {
        SimError::InvalidConfig {
            field: field.into(),
            reason: reason.into(),
        }
    }
}

impl SimError {
    /// An i/o error on `path`.
    pub fn io(path: &std::path::Path, source: std::io::Error) -> Self {
        SimError::File {
            path: path.to_path_buf(),
            source,
        }
    }
}

impl fmt::Display for SimError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            SimError::InvalidConfig { field, reason } => {
                write!(f, "invalid config field `{field}`: {reason}")
            }
            SimError::Parse(m) => write!(f, "cannot parse config: {m}"),
            SimError::Unreachable(m) => write!(f, "unreachable initial pose: {m}"),
            SimError::Diverged { t, what } => {
                write!(f, "simulation diverged at t = {t} s: {what} is not finite")
            }
            SimError::Singular { t, what } => {
                write!(f, "the loop reached a singular pose at t = {t} s: {what}")
            }
            SimError::Io(e) => write!(f, "i/o error: {e}"),
            SimError::File { path, source } => write!(f, "{}: {source}", path.display()),
            SimError::Cancelled => write!(f, "simulation cancelled by the progress callback"),
        }
    }
}

impl std::error::Error for SimError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            SimError::Io(e) | SimError::File { source: e, .. } => Some(e),
            _ => None,
        }
    }
}

impl From<std::io::Error> for SimError {
    fn from(e: std::io::Error) -> Self {
        SimError::Io(e)
    }
}
