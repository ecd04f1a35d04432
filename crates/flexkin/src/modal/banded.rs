//! The banded path's entry ([`solve_banded`]): the nested iteration on fine meshes, where it
//! applies and verifies, else block Lanczos on the link's own mesh.

use super::lanczos::{REFINED_MIN_ELEMENTS, solve_single_mesh};
use super::prepare::assemble_model;
use super::{ModalError, ModalModel, nested};
use crate::fem::Link;

/// The first `n_modes` modes of `link` in `O(n k²)` (module docs: shift-invert block Lanczos,
/// Sturm check, Rayleigh–Ritz). Same conventions and output as [`super::solve_dense`]; small problems
/// (fewer than `4 n_modes + 40` free DOFs) are handed to [`super::solve_dense`].
pub fn solve_banded(link: &Link, n_modes: usize) -> Result<ModalModel, ModalError> {
    if link.n_elements() > REFINED_MIN_ELEMENTS
        && let Some(modes) = nested::solve(link, n_modes)?
    {
        return Ok(assemble_model(link, modes));
    }
    solve_single_mesh(link, n_modes)
}
