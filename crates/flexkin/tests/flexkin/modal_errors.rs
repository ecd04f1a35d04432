//! Invalid modal problems return typed errors, never a panic or NaN.

use flexkin::fem::{Boundary, Element, Link, Section};
use flexkin::modal::{ModalError, solve_banded, solve_dense};

#[test]
fn massless_dof_is_a_singular_mass_error() {
    // A massless beam with a tip point mass but no rotary inertia: the slope DOFs carry no mass.
    let s = Section::massless(2.0).unwrap();
    let mut l = Link::uniform(1.0, s, 4, Boundary::ClampedFree).unwrap();
    l.add_point_mass(4, 0.5, 0.0).unwrap();
    for r in [solve_dense(&l, None), solve_banded(&l, 2)] {
        assert!(matches!(r, Err(ModalError::SingularMass { .. })), "{r:?}");
    }
    // Masses on every free DOF make it solvable: a weightless cantilever with one tip mass and
    // tiny rotary inertias everywhere has f1 → √(3EI/(m L³)) as the inertias vanish.
    for j in 1..=4 {
        l.add_point_mass(j, if j == 4 { 0.0 } else { 1e-9 }, 1e-12)
            .unwrap();
    }
    let m = solve_dense(&l, Some(1)).unwrap();
    let exact = (3.0 * 2.0 / 0.5f64).sqrt();
    assert!(
        (m.omega[0] / exact - 1.0).abs() < 1e-6,
        "{} vs {exact}",
        m.omega[0]
    );
    // A single massless element in an otherwise massive link still has a massive chain.
    let els = vec![
        Element {
            length: 0.5,
            section: Section::new(1.0, 1.0).unwrap(),
        },
        Element {
            length: 0.5,
            section: s,
        },
    ];
    let l2 = Link::from_elements(els, Boundary::ClampedFree).unwrap();
    assert!(matches!(
        solve_dense(&l2, None),
        Err(ModalError::SingularMass { dof: 4 | 5 })
    ));
}

#[test]
fn bad_mode_counts_and_fully_constrained_links() {
    let s = Section::new(1.0, 1.0).unwrap();
    let l = Link::uniform(1.0, s, 3, Boundary::ClampedFree).unwrap();
    let e = solve_banded(&l, 0).unwrap_err();
    assert_eq!(
        e,
        ModalError::BadModeCount {
            requested: 0,
            available: 6
        }
    );
    assert!(e.to_string().contains("0 modes"));
    assert!(matches!(
        solve_dense(&l, Some(7)),
        Err(ModalError::BadModeCount { .. })
    ));
    assert!(matches!(
        solve_banded(&l, 7),
        Err(ModalError::BadModeCount { .. })
    ));
    let all = Link::uniform(1.0, s, 1, Boundary::Dofs(vec![0, 1, 2, 3])).unwrap();
    assert_eq!(solve_dense(&all, None), Err(ModalError::NoFreeDofs));
    assert_eq!(solve_banded(&all, 1), Err(ModalError::NoFreeDofs));
}

#[test]
fn custom_dof_lists_and_springs_give_finite_modes() {
    // A free-free link on a soft translational spring at each end has no rigid modes left; a
    // custom constraint list equal to "clamped-free" reproduces the named set exactly.
    let s = Section::new(1.0, 1.0).unwrap();
    let mut l = Link::uniform(1.0, s, 40, Boundary::FreeFree).unwrap();
    l.add_spring(0, 1e-3, 0.0)
        .unwrap()
        .add_spring(40, 1e-3, 0.0)
        .unwrap();
    let m = solve_banded(&l, 4).unwrap();
    assert!(
        m.omega.iter().all(|w| w.is_finite() && *w > 0.0),
        "{:?}",
        m.omega
    );
    // Two "bounce/rock" modes on springs k with mass m = ρAL: ω² = 2k/m and 6k/m.
    assert!(
        (m.omega[0] / (2e-3f64).sqrt() - 1.0).abs() < 1e-3,
        "{:?}",
        m.omega
    );
    assert!(
        (m.omega[1] / (6e-3f64).sqrt() - 1.0).abs() < 1e-3,
        "{:?}",
        m.omega
    );
    let a = solve_banded(
        &Link::uniform(1.0, s, 40, Boundary::ClampedFree).unwrap(),
        3,
    )
    .unwrap();
    let b = solve_banded(
        &Link::uniform(1.0, s, 40, Boundary::Dofs(vec![1, 0])).unwrap(),
        3,
    )
    .unwrap();
    assert_eq!(a, b);
}

/// Found by a probe of the Python API: `EI / ρA` near 1e-310 (E = 1e-300 Pa with ρ = 1e300
/// kg/m³, or a section of EI 1e-300 and ρA 1e20) was accepted and every frequency and shape
/// came out NaN: the solver's shift `EI / (m L³)` underflowed. Both solvers refuse now, saying
/// why; the same link scaled into range solves.
#[test]
fn a_stiffness_to_mass_scale_outside_the_floats_range_is_refused_not_nan() {
    for (ei, rho_a) in [(1e-300, 1e20), (1e-300, 1e10), (1e300, 1e-20)] {
        let s = Section::new(ei, rho_a).unwrap();
        let l = Link::uniform(0.4, s, 3, Boundary::ClampedFree).unwrap();
        for r in [solve_dense(&l, Some(2)), solve_banded(&l, 2)] {
            match r {
                Err(ModalError::Unscalable { .. }) => {}
                other => panic!("EI {ei:e}, ρA {rho_a:e}: {other:?}"),
            }
        }
    }
    // Far beyond any real link but within range: solved, ω₁ = 1.875² √(EI/(ρA L⁴)).
    let (ei, rho_a) = (1e-150, 1e10);
    let s = Section::new(ei, rho_a).unwrap();
    let l = Link::uniform(0.4, s, 3, Boundary::ClampedFree).unwrap();
    let m = solve_dense(&l, Some(2)).unwrap();
    let w1 = 1.8751040687f64.powi(2) * (ei / (rho_a * 0.4f64.powi(4))).sqrt();
    assert!(
        (m.omega[0] / w1 - 1.0).abs() < 1e-2,
        "{:?} vs {w1:e}",
        m.omega
    );
}
