//! Boundary conditions: named sets of constrained DOFs, as text (`FromStr`/`Display`) too.

use core::fmt;
use core::str::FromStr;
use std::string::String;
use std::vec::Vec;

use super::FemError;

/// Named boundary-condition sets, or an arbitrary list of constrained DOFs.
///
/// "clamped" fixes deflection and slope, "pinned" fixes the deflection only, "free" nothing; the
/// first word is the root (node 0), the second the tip (node n).
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Boundary {
    /// Root clamped, tip free (the paper's description).
    ClampedFree,
    /// Both ends pinned.
    PinnedPinned,
    /// Root clamped, tip pinned.
    ClampedPinned,
    /// Both ends clamped.
    ClampedClamped,
    /// Both ends free (two rigid-body modes).
    FreeFree,
    /// Root pinned, tip free (one rigid-body mode).
    PinnedFree,
    /// Exactly these DOFs (indices into the nodal DOF layout) are fixed at 0.
    Dofs(Vec<usize>),
}

impl FromStr for Boundary {
    type Err = FemError;
    /// Parses `"clamped-free"`, `"pinned-pinned"`, `"clamped-pinned"`, `"clamped-clamped"`,
    /// `"free-free"`, `"pinned-free"` (case-insensitive; `_` or space also separate the words).
    fn from_str(s: &str) -> Result<Self, FemError> {
        let norm: String = s
            .trim()
            .chars()
            .map(|c| match c {
                '_' | ' ' => '-',
                c => c.to_ascii_lowercase(),
            })
            .collect();
        Ok(match norm.as_str() {
            "clamped-free" => Boundary::ClampedFree,
            "pinned-pinned" => Boundary::PinnedPinned,
            "clamped-pinned" => Boundary::ClampedPinned,
            "clamped-clamped" => Boundary::ClampedClamped,
            "free-free" => Boundary::FreeFree,
            "pinned-free" => Boundary::PinnedFree,
            _ => return Err(FemError::UnknownBoundary(s.into())),
        })
    }
}

impl fmt::Display for Boundary {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Boundary::ClampedFree => write!(f, "clamped-free"),
            Boundary::PinnedPinned => write!(f, "pinned-pinned"),
            Boundary::ClampedPinned => write!(f, "clamped-pinned"),
            Boundary::ClampedClamped => write!(f, "clamped-clamped"),
            Boundary::FreeFree => write!(f, "free-free"),
            Boundary::PinnedFree => write!(f, "pinned-free"),
            Boundary::Dofs(d) => write!(f, "dofs{d:?}"),
        }
    }
}

impl Boundary {
    /// Constrained DOFs of a link with `n_nodes` nodes, ascending and unique. Errors if a custom
    /// DOF is out of range or `n_nodes < 2`.
    pub fn constrained_dofs(&self, n_nodes: usize) -> Result<Vec<usize>, FemError> {
        if n_nodes < 2 {
            return Err(FemError::NoElements);
        }
        let t = 2 * (n_nodes - 1);
        let mut d = match self {
            Boundary::ClampedFree => std::vec![0, 1],
            Boundary::PinnedPinned => std::vec![0, t],
            Boundary::ClampedPinned => std::vec![0, 1, t],
            Boundary::ClampedClamped => std::vec![0, 1, t, t + 1],
            Boundary::FreeFree => Vec::new(),
            Boundary::PinnedFree => std::vec![0],
            Boundary::Dofs(d) => d.clone(),
        };
        let n_dofs = 2 * n_nodes;
        if let Some(&dof) = d.iter().find(|&&x| x >= n_dofs) {
            return Err(FemError::DofOutOfRange { dof, n_dofs });
        }
        d.sort_unstable();
        d.dedup();
        Ok(d)
    }
}
