//! The estimator on the crate's own FEM/modal path (`flexkin::fem`, `flexkin::modal`), checked
//! against the independent dense nalgebra solve of the tests and against analytic values.
// Index loops over DOFs mirror the maths.
#![allow(clippy::needless_range_loop)]
use crate::estimator_support;

use estimator_support::*;
use flexkin::estimator::{Measurement, design_gains, tip_slope_gains};
use flexkin::fem::{Boundary, Link, Section};
use flexkin::modal::{ModalModel, solve_dense};

fn fem_platen(n: usize, tip_mass: f64) -> ModalModel {
    let sec = Section::rectangular(E, RHO, B, H).unwrap();
    let mut link = Link::uniform(L, sec, n, Boundary::ClampedFree).unwrap();
    if tip_mass > 0.0 {
        link.add_point_mass(n, tip_mass, 0.0).unwrap();
    }
    solve_dense(&link, None).unwrap()
}

#[test]
fn fem_path_gains_match_the_independent_solve() {
    let fem = fem_platen(3, 0.0);
    let ind = platen();
    for k in 0..3 {
        assert!(rel(fem.omega[k], ind.omega[k]) < 1e-9, "mode {k}");
    }
    let gf = tip_slope_gains(&fem, 0).unwrap();
    let gi = tip_slope_gains(&ind, 0).unwrap();
    for d in 0..8 {
        let (a, b) = (gf.gain(d, 0).unwrap(), gi.gain(d, 0).unwrap());
        assert!(
            (a - b).abs() <= 1e-9 * b.abs().max(1e-3),
            "dof {d}: {a} vs {b}"
        );
    }
    assert!((gf.tip_deflection_gains()[0] - 0.29059).abs() < 5e-6);
    // Two modes, tip slope + node-1 deflection: same gains from both solves.
    let s = [
        Measurement::Slope { node: 3 },
        Measurement::Deflection { node: 1 },
    ];
    let (g2f, g2i) = (
        design_gains(&fem, &[0, 1], &s).unwrap(),
        design_gains(&ind, &[0, 1], &s).unwrap(),
    );
    for d in 0..8 {
        for m in 0..2 {
            let (a, b) = (g2f.gain(d, m).unwrap(), g2i.gain(d, m).unwrap());
            assert!(
                (a - b).abs() <= 1e-8 * b.abs().max(1e-2),
                "dof {d} m {m}: {a} vs {b}"
            );
        }
    }
}

/// The strain row equals the shared Hermite interpolation's curvature (fem::Link::interpolate).
#[test]
fn strain_row_matches_fem_interpolation() {
    let sec = Section::rectangular(E, RHO, B, H).unwrap();
    let link = Link::uniform(L, sec, 3, Boundary::ClampedFree).unwrap();
    let q: Vec<f64> = (0..8)
        .map(|i| ((i * 7 + 3) % 5) as f64 * 1e-3 - 2e-3)
        .collect();
    for &x in &[0.0, 0.05, L / 3.0, 0.2, 0.31, L] {
        let (w, _, w2) = link.interpolate(&q, x).unwrap();
        let c = H / 2.0;
        let e = Measurement::Strain {
            x,
            half_thickness: c,
        }
        .read(link.node_x(), &q)
        .unwrap();
        assert!(
            (e + c * w2).abs() <= 1e-12 * (c * w2).abs().max(1e-12),
            "x {x}"
        );
        let d = Measurement::DeflectionAt { x }
            .read(link.node_x(), &q)
            .unwrap();
        assert!((d - w).abs() <= 1e-15, "x {x}");
    }
}

/// Mesh refinement: the tip gain converges to the continuous beam's 0.7265 L; with a third of
/// the platform mass on the tip (docs/design.md §6) it moves toward the static 2/3 L.
#[test]
fn tip_gain_convergence_and_tip_mass() {
    let exact = analytic_mode1_ratio(L);
    let mut last = f64::INFINITY;
    for n in [1usize, 2, 3, 6, 12] {
        let g = tip_slope_gains(&fem_platen(n, 0.0), 0)
            .unwrap()
            .tip_deflection_gains()[0];
        let err = (g - exact).abs();
        println!(
            "n = {n}: tip gain {g:.7} m/rad ({:.5} L), error {err:.2e}",
            g / L
        );
        assert!(err < last, "not converging");
        last = err;
    }
    assert!(last / exact < 1e-6);
    let gm = tip_slope_gains(&fem_platen(12, 0.1278 / 3.0), 0)
        .unwrap()
        .tip_deflection_gains()[0];
    println!("tip mass 0.0426 kg: tip gain {:.5} L", gm / L);
    assert!(gm < exact && gm > 2.0 / 3.0 * L);
}

/// Other descriptions (docs/design.md §6): a pinned-pinned link seen from its root tangent has tip
/// deflection / tip slope `L/2` for its first mode `sin(πx/L)` (analytic: `w̃(L) = −πA`,
/// `θ̃(L) = −2πA/L`); seen from the chord, the tip lies on the reference line (gain 0).
#[test]
fn gains_in_other_reference_lines() {
    use flexkin::modal::ReferenceLine;
    let sec = Section::rectangular(E, RHO, B, H).unwrap();
    let link = Link::uniform(L, sec, 12, Boundary::PinnedPinned).unwrap();
    let pp = solve_dense(&link, Some(4))
        .unwrap()
        .relative_to(ReferenceLine::RootTangent);
    let g = tip_slope_gains(&pp, 0).unwrap().tip_deflection_gains()[0];
    println!("pinned-pinned, root tangent: tip gain {:.6} L", g / L);
    assert!(rel(g, L / 2.0) < 1e-4, "{g}");
    let chord = fem_platen(6, 0.0).relative_to(ReferenceLine::Chord);
    let gc = tip_slope_gains(&chord, 0).unwrap();
    assert_eq!(gc.tip_deflection_gains()[0], 0.0);
    // Mid-span deflection from the chord per chord-relative tip slope, from the test's own
    // transformation of the clamped-free mode: w̃ = w − w_L x/L, θ̃_L = θ_L − w_L/L.
    let cf = fem_platen(6, 0.0);
    let x1 = cf.shape(0);
    let (wl, tl) = (x1[12], x1[13]);
    let expect = (x1[6] - wl * 0.5) / (tl - wl / L);
    assert!(rel(gc.gain(6, 0).unwrap(), expect) < 1e-12);
}
