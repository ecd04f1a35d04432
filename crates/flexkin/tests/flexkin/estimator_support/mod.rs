//! Test-only helpers: an independent modal model of the platen (docs/design.md §3) built with a dense
//! nalgebra Cholesky + symmetric eigen solve, and the analytic cantilever. This is a second
//! method beside the crate's FEM/modal code, written from the textbook element matrices.
#![allow(dead_code)]

use flexkin::modal::ModalModel;
use nalgebra::{DMatrix, SymmetricEigen};

/// Platen length (m).
pub const L: f64 = 0.400;
/// Platen thickness (m).
pub const H: f64 = 0.003;
/// Platen width (m).
pub const B: f64 = 0.015;
/// Young's modulus (Pa).
pub const E: f64 = 71e9;
/// Density (kg/m³).
pub const RHO: f64 = 2740.0;

pub fn ei() -> f64 {
    E * B * H * H * H / 12.0
}

pub fn rho_a() -> f64 {
    RHO * B * H
}

/// Clamped-free uniform beam with `n` Hermite elements: consistent mass, stiffness, root DOFs
/// removed, generalised eigen via Cholesky, shapes expanded to all DOFs, mass-normalised, sign
/// so that the largest |deflection| entry is positive.
pub fn cantilever_model(n: usize, len: f64, ei: f64, rho_a: f64) -> ModalModel {
    let l = len / n as f64;
    let dofs = 2 * (n + 1);
    let me = DMatrix::from_row_slice(
        4,
        4,
        &[
            156.0,
            22.0 * l,
            54.0,
            -13.0 * l,
            22.0 * l,
            4.0 * l * l,
            13.0 * l,
            -3.0 * l * l,
            54.0,
            13.0 * l,
            156.0,
            -22.0 * l,
            -13.0 * l,
            -3.0 * l * l,
            -22.0 * l,
            4.0 * l * l,
        ],
    ) * (rho_a * l / 420.0);
    let ke = DMatrix::from_row_slice(
        4,
        4,
        &[
            12.0,
            6.0 * l,
            -12.0,
            6.0 * l,
            6.0 * l,
            4.0 * l * l,
            -6.0 * l,
            2.0 * l * l,
            -12.0,
            -6.0 * l,
            12.0,
            -6.0 * l,
            6.0 * l,
            2.0 * l * l,
            -6.0 * l,
            4.0 * l * l,
        ],
    ) * (ei / (l * l * l));
    let mut m = DMatrix::zeros(dofs, dofs);
    let mut k = DMatrix::zeros(dofs, dofs);
    for e in 0..n {
        for a in 0..4 {
            for b in 0..4 {
                m[(2 * e + a, 2 * e + b)] += me[(a, b)];
                k[(2 * e + a, 2 * e + b)] += ke[(a, b)];
            }
        }
    }
    let free = dofs - 2;
    let mr: DMatrix<f64> = m.view((2, 2), (free, free)).into_owned();
    let kr: DMatrix<f64> = k.view((2, 2), (free, free)).into_owned();
    let chol = mr.clone().cholesky().expect("M is SPD");
    let lmat = chol.l();
    let linv = lmat.clone().try_inverse().expect("L invertible");
    let c: DMatrix<f64> = &linv * &kr * linv.transpose();
    let c = (&c + c.transpose()) * 0.5;
    let eig = SymmetricEigen::new(c);
    let mut order: Vec<usize> = (0..free).collect();
    order.sort_by(|&a, &b| eig.eigenvalues[a].total_cmp(&eig.eigenvalues[b]));
    let mut omega = Vec::new();
    let mut shapes = Vec::new();
    for &i in &order {
        let v = eig.eigenvectors.column(i);
        let x = linv.transpose() * v;
        let mut full = vec![0.0; dofs];
        full[2..].copy_from_slice(x.as_slice());
        let jmax = (0..=n)
            .max_by(|&a, &b| full[2 * a].abs().total_cmp(&full[2 * b].abs()))
            .unwrap();
        if full[2 * jmax] < 0.0 {
            full.iter_mut().for_each(|v| *v = -*v);
        }
        omega.push(eig.eigenvalues[i].max(0.0).sqrt());
        shapes.push(full);
    }
    ModalModel {
        omega,
        shapes,
        node_x: (0..=n).map(|j| j as f64 * l).collect(),
    }
}

/// The platen of docs/design.md §3, 3 elements, clamped-free.
pub fn platen() -> ModalModel {
    cantilever_model(3, L, ei(), rho_a())
}

/// Analytic clamped-free mode 1 of the continuous beam: ratio tip deflection / tip slope (m/rad).
pub fn analytic_mode1_ratio(len: f64) -> f64 {
    let bl: f64 = 1.875_104_068_711_961;
    let sigma = (bl.cosh() + bl.cos()) / (bl.sinh() + bl.sin());
    let phi = bl.cosh() - bl.cos() - sigma * (bl.sinh() - bl.sin());
    let dphi = bl.sinh() + bl.sin() - sigma * (bl.cosh() - bl.cos()); // per β
    len * phi / (bl * dphi)
}

/// Static tip load `p` on a cantilever: (w, w', w'') at x (Euler–Bernoulli, exact).
pub fn tip_load(p: f64, len: f64, ei: f64, x: f64) -> (f64, f64, f64) {
    (
        p * x * x * (3.0 * len - x) / (6.0 * ei),
        p * x * (2.0 * len - x) / (2.0 * ei),
        p * (len - x) / ei,
    )
}

/// Nodal DOF vector of the static tip-load solution.
pub fn tip_load_dofs(p: f64, model: &ModalModel) -> Vec<f64> {
    let len = *model.node_x.last().unwrap();
    model
        .node_x
        .iter()
        .flat_map(|&x| {
            let (w, t, _) = tip_load(p, len, ei(), x);
            [w, t]
        })
        .collect()
}

/// Second derivative of the Hermite interpolant at `x` (test's own, from the textbook shape
/// functions), right-hand element at interior nodes.
pub fn curvature(model: &ModalModel, q: &[f64], x: f64) -> f64 {
    let nx = &model.node_x;
    let n_el = nx.len() - 1;
    let e = (0..n_el).find(|&e| x < nx[e + 1]).unwrap_or(n_el - 1);
    let l = nx[e + 1] - nx[e];
    let s = (x - nx[e]) / l; // ξ ∈ [0,1]
    // d²/dx² of N1..N4 in ξ: N1 = 1-3ξ²+2ξ³, N2 = l(ξ-2ξ²+ξ³), N3 = 3ξ²-2ξ³, N4 = l(-ξ²+ξ³).
    let d = [
        (-6.0 + 12.0 * s) / (l * l),
        (-4.0 + 6.0 * s) / l,
        (6.0 - 12.0 * s) / (l * l),
        (-2.0 + 6.0 * s) / l,
    ];
    (0..4).map(|i| d[i] * q[2 * e + i]).sum()
}

/// Relative difference, guarded for zero.
pub fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs().max(a.abs()).max(1e-300)
}
