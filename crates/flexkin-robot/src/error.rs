//! The robot file's one error type: every variant that comes from the file names the key (a
//! dotted path such as `link.thickness` or `channels[1].counts_per_rev`) and its position.

use std::fmt;
use std::path::PathBuf;

/// What kind of mistake a [`RobotError::File`] reports.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum ErrorKind {
    /// Not valid TOML.
    Syntax,
    /// A key the schema does not have (typo, or a key of another section).
    UnknownKey,
    /// A required key is absent.
    MissingKey,
    /// A value of the wrong type (a string for a number, a float for an integer, …) or an
    /// unknown name (arrangement, boundary model, differentiator type).
    WrongType,
    /// A value of the right type that is not physical: non-finite, non-positive length,
    /// out-of-range count, unknown enum name.
    Invalid,
    /// Values that are each fine but do not make a robot together: a Delta that does not
    /// assemble, a sensor that cannot solve for its modes, channels missing or repeated.
    Inconsistent,
    /// Valid for the sensor, but the simulator cannot build it (`flexkin simulate --robot`).
    Unsupported,
}

impl ErrorKind {
    /// The kind in words, as the message prints it.
    pub fn describe(self) -> &'static str {
        match self {
            ErrorKind::Syntax => "syntax error",
            ErrorKind::UnknownKey => "unknown key",
            ErrorKind::MissingKey => "missing key",
            ErrorKind::WrongType => "wrong type",
            ErrorKind::Invalid => "invalid value",
            ErrorKind::Inconsistent => "inconsistent robot",
            ErrorKind::Unsupported => "not supported by the simulator",
        }
    }
}

/// Everything that can go wrong reading a robot file (or a run config used with it).
#[derive(Debug)]
#[non_exhaustive]
pub enum RobotError {
    /// A mistake in a file, at a key and a position.
    File {
        /// The file as the user named it (or `<robot>` for text given directly).
        file: String,
        /// 1-based line of the key (of its deepest ancestor present, for a missing key).
        line: usize,
        /// 1-based column, in characters.
        column: usize,
        /// Dotted key path, e.g. `link.thickness`; empty for a syntax error outside any key.
        key: String,
        /// What kind of mistake.
        kind: ErrorKind,
        /// What was wrong and what was expected.
        message: String,
    },
    /// The file could not be read.
    Io {
        /// The file.
        path: PathBuf,
        /// The underlying error.
        source: std::io::Error,
    },
}

impl RobotError {
    /// The dotted key path of a [`RobotError::File`] (None for an i/o error).
    pub fn key(&self) -> Option<&str> {
        match self {
            RobotError::File { key, .. } => Some(key),
            RobotError::Io { .. } => None,
        }
    }

    /// The kind of a [`RobotError::File`] (None for an i/o error).
    pub fn kind(&self) -> Option<ErrorKind> {
        match self {
            RobotError::File { kind, .. } => Some(*kind),
            RobotError::Io { .. } => None,
        }
    }

    /// `(line, column)` of a [`RobotError::File`], 1-based.
    pub fn position(&self) -> Option<(usize, usize)> {
        match self {
            RobotError::File { line, column, .. } => Some((*line, *column)),
            RobotError::Io { .. } => None,
        }
    }
}

impl fmt::Display for RobotError {
    /// `file:line:column: key: kind: message`, the key left out when there is none.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            RobotError::File {
                file,
                line,
                column,
                key,
                kind,
                message,
            } => {
                write!(f, "{file}:{line}:{column}: ")?;
                if !key.is_empty() {
                    write!(f, "{key}: ")?;
                }
                write!(f, "{}: {message}", kind.describe())
            }
            RobotError::Io { path, source } => write!(f, "{}: {source}", path.display()),
        }
    }
}

impl std::error::Error for RobotError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            RobotError::Io { source, .. } => Some(source),
            RobotError::File { .. } => None,
        }
    }
}
