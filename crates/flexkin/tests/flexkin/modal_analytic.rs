//! Modal solvers against analytic Euler–Bernoulli beams.
//!
//! Truth: `ω_n = (β_n L)² √(EI / (ρA L⁴))` with `β_n L` the roots of the textbook frequency
//! equations (e.g. Blevins, *Formulas for Natural Frequency and Mode Shape*, Table 8-1),
//! recomputed here by bisection to full double precision (the 9-digit tabulated roots alone
//! carry ~1e-9 relative error in ω, too coarse for the 1e-8 checks):
//! clamped-free `cos x cosh x = −1`; free-free and clamped-clamped `cos x cosh x = 1`;
//! clamped-pinned `tan x = tanh x`; pinned-pinned `x = nπ`.

use flexkin::fem::{Boundary, Link, Section};
use flexkin::modal::{ModalModel, solve_banded, solve_dense};
use std::f64::consts::PI;

const EI: f64 = 2.0;
const RHO_A: f64 = 0.5;
const LEN: f64 = 1.3;

fn bisect(f: impl Fn(f64) -> f64, mut a: f64, mut b: f64) -> f64 {
    let fa0 = f(a);
    assert!(fa0 * f(b) < 0.0, "no sign change in [{a}, {b}]");
    let mut fa = fa0;
    for _ in 0..200 {
        let m = 0.5 * (a + b);
        let fm = f(m);
        if fm == 0.0 || b - a < 1e-15 * m {
            return m;
        }
        if fa * fm < 0.0 {
            b = m;
        } else {
            a = m;
            fa = fm;
        }
    }
    0.5 * (a + b)
}

/// First three flexible βL roots for `bc`, refined from the tabulated values (divided forms
/// avoid overflow of cosh).
fn beta_l(bc: &Boundary) -> [f64; 3] {
    let refine =
        |seeds: [f64; 3], f: &dyn Fn(f64) -> f64| seeds.map(|s| bisect(f, s - 1e-3, s + 1e-3));
    match bc {
        Boundary::ClampedFree => refine([1.87510407, 4.69409113, 7.85475744], &|x: f64| {
            x.cos() + 1.0 / x.cosh()
        }),
        Boundary::FreeFree | Boundary::ClampedClamped => {
            refine([4.73004074, 7.85320462, 10.9956078], &|x: f64| {
                x.cos() - 1.0 / x.cosh()
            })
        }
        Boundary::ClampedPinned => refine([3.92660231, 7.06858275, 10.21017612], &|x: f64| {
            x.sin() - x.cos() * x.tanh()
        }),
        Boundary::PinnedPinned => [PI, 2.0 * PI, 3.0 * PI],
        _ => unreachable!(),
    }
}

fn analytic_omega(bl: f64) -> f64 {
    bl * bl * (EI / (RHO_A * LEN.powi(4))).sqrt()
}

fn n_rigid(bc: &Boundary) -> usize {
    match bc {
        Boundary::FreeFree => 2,
        Boundary::PinnedFree => 1,
        _ => 0,
    }
}

fn link(n: usize, bc: Boundary) -> Link {
    Link::uniform(LEN, Section::new(EI, RHO_A).unwrap(), n, bc).unwrap()
}

const BCS: [Boundary; 5] = [
    Boundary::ClampedFree,
    Boundary::PinnedPinned,
    Boundary::ClampedPinned,
    Boundary::FreeFree,
    Boundary::ClampedClamped,
];

fn flexible_rel_errors(m: &ModalModel, bc: &Boundary) -> [f64; 3] {
    let r = n_rigid(bc);
    let bl = beta_l(bc);
    [0, 1, 2].map(|i| m.omega[r + i] / analytic_omega(bl[i]) - 1.0)
}

#[test]
fn paper_platen_three_elements() {
    // docs/design.md §3: f1 = 15.420 Hz, f2 = 96.94 Hz (±0.01 %), mode-1 tip
    // deflection / tip slope = 0.29059 m (±1e-5 m).
    let sec = Section::rectangular(71e9, 2740.0, 0.015, 0.003).unwrap();
    let l = Link::uniform(0.4, sec, 3, Boundary::ClampedFree).unwrap();
    for m in [solve_dense(&l, None).unwrap(), solve_banded(&l, 3).unwrap()] {
        let f = m.frequencies_hz();
        assert!((f[0] / 15.420 - 1.0).abs() < 1e-4, "f1 = {}", f[0]);
        assert!((f[1] / 96.94 - 1.0).abs() < 1e-4, "f2 = {}", f[1]);
        let ratio = m.deflection(0, 3) / m.slope(0, 3);
        assert!((ratio - 0.29059).abs() < 1e-5, "ratio = {ratio}");
    }
}

#[test]
fn mode_one_sensor_ratio_converges_to_the_analytic_shape() {
    // Analytic clamped-free mode: w = cosh βx − cos βx − k (sinh βx − sin βx),
    // k = (cosh βL + cos βL)/(sinh βL + sin βL); ratio w(L)/w'(L) ≈ 0.7265 L (docs/design.md §2).
    let b = beta_l(&Boundary::ClampedFree)[0] / LEN;
    let bl = b * LEN;
    let k = (bl.cosh() + bl.cos()) / (bl.sinh() + bl.sin());
    let w = bl.cosh() - bl.cos() - k * (bl.sinh() - bl.sin());
    let dw = b * (bl.sinh() + bl.sin() - k * (bl.cosh() - bl.cos()));
    let exact = w / dw;
    assert!((exact / LEN - 0.7265).abs() < 1e-4);
    let m = solve_banded(&link(50, Boundary::ClampedFree), 3).unwrap();
    let ratio = m.deflection(0, 50) / m.slope(0, 50);
    assert!((ratio / exact - 1.0).abs() < 1e-7, "{ratio} vs {exact}");
    // Sign convention: largest deflection entry positive (the tip for mode 1).
    assert!(m.deflection(0, 50) > 0.0);
}

#[test]
fn coarse_meshes_within_tolerance_and_error_falls_with_n() {
    for bc in BCS {
        let mut prev = [f64::INFINITY; 3];
        for n in [3usize, 5, 8, 10, 20] {
            let m = solve_dense(&link(n, bc.clone()), None).unwrap();
            let e = flexible_rel_errors(&m, &bc);
            for i in 0..3 {
                // Hermite elements with consistent mass bound frequencies from above.
                assert!(e[i] > -1e-12, "{bc} n={n} mode {i}: {e:?}");
                assert!(
                    e[i] < prev[i],
                    "{bc} n={n} mode {i}: {e:?} not below {prev:?}"
                );
            }
            // With 3 elements only the first mode is within 0.3 % for every BC (a correct
            // Hermite model gives +0.33 % for clamped-free mode 2 — the f2 = 96.94 Hz of
            // acceptance 2 — and +11 % for pinned-pinned mode 3); all three are from n = 8.
            // (Clamped-clamped, not among the four, has only 4 free DOFs at n = 3 and
            // mode 1 at +0.41 %.)
            if n == 3 && bc != Boundary::ClampedClamped {
                assert!(e[0].abs() < 3e-3, "{bc} n=3: {e:?}");
            }
            if n == 8 {
                assert!(e.iter().all(|x| x.abs() < 3e-3), "{bc} n=8: {e:?}");
            }
            if n == 20 {
                assert!(e.iter().all(|x| x.abs() < 1e-4), "{bc} n=20: {e:?}");
            }
            prev = e;
        }
    }
}

fn check_omega1(m: &ModalModel, bc: &Boundary, what: &str) {
    let r = n_rigid(bc);
    let e = m.omega[r] / analytic_omega(beta_l(bc)[0]) - 1.0;
    assert!(e.abs() < 1e-8, "{what} {bc}: ω1 rel err {e:e}");
    for &w in &m.omega {
        assert!(w.is_finite() && w >= 0.0);
    }
}

#[test]
fn banded_omega1_exact_on_fine_meshes() {
    for bc in BCS {
        for n in [100usize, 1000, 10_000] {
            let m = solve_banded(&link(n, bc.clone()), 4 + n_rigid(&bc)).unwrap();
            check_omega1(&m, &bc, &format!("banded n={n}"));
        }
    }
}

#[test]
fn dense_omega1_exact_at_n100() {
    for bc in BCS {
        let m = solve_dense(&link(100, bc.clone()), Some(3 + n_rigid(&bc))).unwrap();
        check_omega1(&m, &bc, "dense n=100");
    }
}

// One dense n = 1000 solve per test (each takes a few seconds), so they run in parallel.
#[test]
fn dense_omega1_exact_at_n1000_clamped_free() {
    let bc = Boundary::ClampedFree;
    check_omega1(
        &solve_dense(&link(1000, bc.clone()), Some(3)).unwrap(),
        &bc,
        "dense n=1000",
    );
}

#[test]
fn dense_omega1_exact_at_n1000_free_free() {
    let bc = Boundary::FreeFree;
    let m = solve_dense(&link(1000, bc.clone()), Some(5)).unwrap();
    check_omega1(&m, &bc, "dense n=1000");
    assert!(m.omega[0] == 0.0 && m.omega[1] == 0.0);
}

#[test]
fn dense_omega1_exact_at_n1000_pinned_pinned() {
    let bc = Boundary::PinnedPinned;
    check_omega1(
        &solve_dense(&link(1000, bc.clone()), Some(3)).unwrap(),
        &bc,
        "dense n=1000",
    );
}

#[test]
fn dense_omega1_exact_at_n1000_clamped_pinned() {
    let bc = Boundary::ClampedPinned;
    check_omega1(
        &solve_dense(&link(1000, bc.clone()), Some(3)).unwrap(),
        &bc,
        "dense n=1000",
    );
}

/// Max deviations of `Xᵀ M X` from `I` and of `Xᵀ K X` from `diag(ω²)`, each entry relative to
/// `ω_i ω_j` (floored at the first flexible ω², so rigid modes are held to the same scale).
fn orthogonality(link: &Link, m: &ModalModel, deformation_form: bool) -> (f64, f64) {
    let mm = link.mass();
    let kk = link.stiffness();
    let nd = link.n_dofs();
    let w_flex = m.omega.iter().copied().find(|&w| w > 0.0).unwrap();
    let (mut em, mut ek) = (0.0f64, 0.0f64);
    let mut mx = vec![0.0; nd];
    let mut kx = vec![0.0; nd];
    for j in 0..m.n_modes() {
        let xj = m.shape(j);
        mm.mul_vec(xj, &mut mx);
        if deformation_form {
            link.apply_stiffness(xj, &mut kx).unwrap();
        } else {
            kk.mul_vec(xj, &mut kx);
        }
        for i in 0..m.n_modes() {
            let xi = m.shape(i);
            let mij: f64 = xi.iter().zip(&mx).map(|(a, b)| a * b).sum();
            let kij: f64 = xi.iter().zip(&kx).map(|(a, b)| a * b).sum();
            let d = if i == j { 1.0 } else { 0.0 };
            em = em.max((mij - d).abs());
            let scale = (m.omega[i] * m.omega[j]).max(w_flex * w_flex);
            ek = ek.max((kij - d * m.omega[i] * m.omega[i]).abs() / scale);
        }
    }
    (em, ek)
}

#[test]
fn modes_are_mass_and_stiffness_orthonormal() {
    // Every mode of small meshes through the assembled matrices.
    for bc in BCS.iter().cloned().chain([Boundary::PinnedFree]) {
        for n in [3usize, 10] {
            let l = link(n, bc.clone());
            let m = solve_dense(&l, None).unwrap();
            assert_eq!(m.n_modes(), l.free_dofs().len());
            let (em, ek) = orthogonality(&l, &m, false);
            assert!(em < 1e-9 && ek < 1e-9, "{bc} n={n}: {em:e} {ek:e}");
        }
        // The first modes of fine meshes (the assembled K loses digits to cancellation at
        // n ≥ 1000, so K is applied in its deformation form there).
        let l = link(100, bc.clone());
        let (em, ek) = orthogonality(&l, &solve_dense(&l, Some(10)).unwrap(), false);
        assert!(em < 1e-9 && ek < 1e-9, "{bc} dense n=100: {em:e} {ek:e}");
        for n in [100usize, 1000, 10_000] {
            let l = link(n, bc.clone());
            let m = solve_banded(&l, 8).unwrap();
            let (em, ek) = orthogonality(&l, &m, n > 100);
            assert!(em < 1e-9 && ek < 1e-9, "{bc} banded n={n}: {em:e} {ek:e}");
        }
    }
}

#[test]
fn rigid_body_modes_are_rigid_and_exactly_zero() {
    for (bc, rigid, ns) in [
        (Boundary::FreeFree, 2usize, &[3usize, 100, 1000, 10_000][..]),
        (Boundary::PinnedFree, 1, &[3, 100, 1000, 10_000][..]),
    ] {
        for &n in ns {
            let l = link(n, bc.clone());
            let m = if n <= 100 {
                solve_dense(&l, Some(rigid + 3)).unwrap()
            } else {
                solve_banded(&l, rigid + 3).unwrap()
            };
            assert!(m.omega.iter().all(|w| w.is_finite()));
            let w1 = m.omega[rigid];
            assert!(w1 > 0.0);
            for k in 0..rigid {
                assert!(m.omega[k].abs() < 1e-6 * w1, "{bc} n={n}: {:?}", m.omega);
                // Rigid: θ_j constant = b and w_j = a + b x_j.
                let b = m.slope(k, 0);
                let a = m.deflection(k, 0);
                let scale = m.shape(k).iter().fold(0.0f64, |s, v| s.max(v.abs()));
                // Round-off near a free end grows with n on the single-mesh path (module docs of
                // `modal`): measured ~4e-10 at n = 100, 1.5e-7 at n = 1000. Above 2000 elements
                // the rigid modes come from the coarse mesh (linear functions, prolonged exactly)
                // and stay rigid to ~2e-13 (free-free) and ~4e-14 (pinned-free) at n = 10 000.
                let tol = match n {
                    0..=999 => 1e-9,
                    1000..=2000 => 1e-6,
                    _ => 1e-11,
                };
                for (j, &x) in m.node_x.iter().enumerate() {
                    assert!((m.slope(k, j) - b).abs() < tol * scale / LEN, "{bc} n={n}");
                    assert!((m.deflection(k, j) - (a + b * x)).abs() < tol * scale);
                }
                if bc == Boundary::PinnedFree {
                    assert_eq!(a, 0.0);
                }
            }
        }
    }
}

#[test]
fn clamped_clamped_shares_free_free_flexible_frequencies() {
    let a = solve_banded(&link(200, Boundary::ClampedClamped), 3).unwrap();
    let b = solve_banded(&link(200, Boundary::FreeFree), 5).unwrap();
    for i in 0..3 {
        assert!((a.omega[i] / b.omega[i + 2] - 1.0).abs() < 1e-8);
    }
}

#[test]
fn dense_and_banded_agree_on_a_non_uniform_link() {
    use flexkin::fem::Element;
    let els: Vec<Element> = (0..120)
        .map(|i| Element {
            length: 0.005 + 0.0001 * (i % 7) as f64,
            section: Section::new(1.0 + 0.01 * i as f64, 0.2 + 0.001 * (i % 5) as f64).unwrap(),
        })
        .collect();
    let mut l = Link::from_elements(els, Boundary::PinnedFree).unwrap();
    l.add_point_mass(120, 0.05, 1e-5).unwrap();
    l.add_spring(60, 50.0, 0.0).unwrap();
    let d = solve_dense(&l, Some(6)).unwrap();
    let b = solve_banded(&l, 6).unwrap();
    for k in 0..6 {
        assert!((d.omega[k] - b.omega[k]).abs() < 1e-9 * d.omega[5]);
        for (x, y) in d.shape(k).iter().zip(b.shape(k)) {
            assert!((x - y).abs() < 1e-7 * d.shape(k).iter().fold(0.0f64, |s, v| s.max(v.abs())));
        }
    }
}
