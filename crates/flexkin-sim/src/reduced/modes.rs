//! The Ritz basis of a reduced link: Rayleigh–Ritz modes of the segmented link clamped at its
//! root (the rapier reference's chain, `crate::chain`), in the chain's own coordinates.
//!
//! Chain coordinates `q_j` (j = 1..N) are the spring angles, right-handed about the link's +y;
//! segment `j` is turned by `Θ_j = Σ_{i≤j} q_i` from the root. Linearised, segment `j`'s centre
//! of mass moves by `−Σ_{i≤j} q_i (c_j − s_i)` along the link's z (`s_i` the spring, `c_j` the
//! centre) and turns by `Θ_j`, so the mass matrix is `M = Σ_j m_j a_j a_jᵀ + I_j b_j b_jᵀ` and the
//! stiffness `K = k I`. Each mode is scaled to a unit linearised tip deflection, so modal
//! coordinates are in m.

use rapier3d_f64::na::{DMatrix, SymmetricEigen};

use crate::chain::ChainLayout;
use crate::error::SimError;

/// The first `m` clamped-chain modes: `phi` is N × m (column k: the spring angles per metre of
/// linearised tip deflection), `omega` their angular frequencies in rad/s (ascending).
pub(crate) struct ChainModes {
    pub phi: DMatrix<f64>,
    pub omega: Vec<f64>,
}

/// Linearised mass matrix of the clamped chain in its spring coordinates.
fn mass_matrix(layout: &ChainLayout) -> DMatrix<f64> {
    let n = layout.n;
    let mut m = DMatrix::zeros(n, n);
    for j in 1..=n {
        let mp = layout.seg_mass_props(j);
        let mass = mp.mass();
        let iyy = mp.principal_inertia().y;
        let c = layout.seg_start(j) + 0.5 * layout.seg_len(j);
        for a in 1..=j {
            for b in 1..=j {
                let la = c - layout.seg_start(a);
                let lb = c - layout.seg_start(b);
                m[(a - 1, b - 1)] += mass * la * lb + iyy;
            }
        }
    }
    m
}

/// The `m` Ritz modes of the chain of `layout` (1 ≤ m ≤ N) on the polynomial space
/// `q_j = Σ_{p<m} c_p ((L − s_j)/L)^p`: spring angles (curvature) polynomial in the distance from
/// the tip, so deflections are polynomials of degree ≤ m + 1 clamped at the root. With m = 3 the
/// space holds the exact static shapes of a tip moment, a tip force and a uniform load, the loads
/// the loop puts on a link; the Rayleigh–Ritz eigenproblem `(VᵀKV) y = ω² (VᵀMV) y` makes the
/// basis orthogonal, and its frequencies are upper bounds that converge to the chain's from above.
pub(crate) fn chain_modes(layout: &ChainLayout, m: usize) -> Result<ChainModes, SimError> {
    let n = layout.n;
    if m == 0 || m > n {
        return Err(SimError::invalid(
            "reduced_modes",
            format!("must be between 1 and the segment count {n}, got {m}"),
        ));
    }
    let mut v = DMatrix::zeros(n, m);
    for j in 0..n {
        let u = (layout.length - layout.seg_start(j + 1)) / layout.length;
        for p in 0..m {
            v[(j, p)] = u.powi(p as i32);
        }
    }
    let mass = mass_matrix(layout);
    let mr = v.transpose() * &mass * &v;
    let kr = v.transpose() * &v * layout.k;
    let chol = mr.cholesky().ok_or_else(|| {
        SimError::invalid(
            "reduced_modes",
            "the Ritz basis is degenerate (ill-conditioned mass matrix)",
        )
    })?;
    let l = chol.l();
    let linv = l
        .clone()
        .try_inverse()
        .ok_or_else(|| SimError::invalid("reduced_modes", "the Ritz basis is degenerate"))?;
    let a = &linv * kr * linv.transpose();
    let eig = SymmetricEigen::new(a);
    let mut order: Vec<usize> = (0..m).collect();
    order.sort_by(|&x, &y| eig.eigenvalues[x].total_cmp(&eig.eigenvalues[y]));
    let mut phi = DMatrix::zeros(n, m);
    let mut omega = Vec::with_capacity(m);
    for (col, &k) in order.iter().enumerate() {
        let y = eig.eigenvectors.column(k).into_owned();
        let q = &v * (linv.transpose() * y);
        // Linearised tip deflection of these spring angles: −Σ q_i (L − s_i).
        let tip: f64 = (1..=n)
            .map(|i| -q[i - 1] * (layout.length - layout.seg_start(i)))
            .sum();
        if tip.abs() < 1e-12 * q.amax().max(1e-300) {
            return Err(SimError::invalid(
                "reduced_modes",
                format!(
                    "mode {} does not move the tip and cannot be scaled",
                    col + 1
                ),
            ));
        }
        phi.set_column(col, &(q / tip));
        omega.push(eig.eigenvalues[k].max(0.0).sqrt());
    }
    Ok(ChainModes { phi, omega })
}
