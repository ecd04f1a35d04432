//! Unit tests of the solvers' internal kernels (equalities between fast and plain forms).

use super::band::*;
use super::krylov::*;
use super::lanczos::*;
use super::nested;
use super::prepare::*;
use super::*;
use crate::fem::{Boundary, Link, Section, SymBand};
use std::vec::Vec;

fn link(n: usize, bc: Boundary) -> Link {
    let sec = Section::rectangular(71e9, 2740.0, 0.015, 0.003).unwrap();
    Link::uniform(0.4, sec, n, bc).unwrap()
}

fn vectors(n: usize, count: usize) -> Vec<Vec<f64>> {
    let mut rng = Lcg(42);
    (0..count)
        .map(|_| (0..n).map(|_| rng.next()).collect())
        .collect()
}

/// The interleaved banded solve equals one `PairSolve::solve_rows` per column bit for bit, for
/// every group size and for tiny systems (the single solve is what every modal test checks).
#[test]
fn interleaved_solves_equal_single_solves() {
    for (n_el, bc) in [(2usize, Boundary::ClampedFree), (300, Boundary::FreeFree)] {
        let l = link(n_el, bc);
        let p = prepare(&l).unwrap();
        let n = p.free.len();
        let mut scratch = Vec::new();
        for count in 1..=9 {
            let rhs = vectors(n, count);
            let mut many = rhs.clone();
            let mut views: Vec<&mut [f64]> = many.iter_mut().map(|x| x.as_mut_slice()).collect();
            p.fast.solve_many(&mut views, &mut scratch);
            for (x, b) in many.iter().zip(&rhs) {
                let mut single = b.clone();
                p.fast.solve_rows(&mut single);
                assert_eq!(x, &single, "n {n}, {count} vectors");
            }
        }
    }
}

/// The paired solve of the Lanczos iteration and the row-by-row solve with `D⁻¹` multiplied
/// agree with the factor's plain solve to round-off
/// (both are the same factor's triangular solves, reassociated), for odd and even orders.
#[test]
fn paired_solve_agrees_with_row_by_row_solve() {
    for (n_el, bc) in [
        (3usize, Boundary::ClampedFree),
        (4, Boundary::PinnedFree),
        (5, Boundary::PinnedFree),
        (300, Boundary::ClampedFree),
        (301, Boundary::PinnedFree),
        (2000, Boundary::FreeFree),
    ] {
        let l = link(n_el, bc);
        let p = prepare(&l).unwrap();
        let n = p.free.len();
        for b in vectors(n, 3) {
            let (mut x1, mut x2, mut x3) = (b.clone(), b.clone(), b.clone());
            p.fast.f.solve_in_place(&mut x1);
            p.fast.solve_in_place(&mut x2);
            p.fast.solve_rows(&mut x3);
            let scale = x1.iter().fold(0.0f64, |s, v| s.max(v.abs()));
            for x in [&x2, &x3] {
                let err = x1
                    .iter()
                    .zip(x)
                    .fold(0.0f64, |s, (a, c)| s.max((a - c).abs()));
                assert!(err <= 1e-12 * scale, "n {n}: {err:e} of {scale:e}");
                assert!(x.iter().all(|v| v.is_finite()));
            }
        }
    }
}

/// The factor with its rows from 3 on written out equals the general banded elimination
/// (the loop every row used to go through) bit for bit, including the inertia count of an
/// indefinite shift.
#[test]
fn unrolled_factor_equals_general_elimination() {
    fn general(a: &SymBand, shift: f64, b: &SymBand) -> (Vec<[f64; 4]>, usize) {
        let n = a.dim();
        let mut rows = a.rows.clone();
        for (r, br) in rows.iter_mut().zip(&b.rows) {
            for (x, y) in r.iter_mut().zip(br) {
                *x += shift * y;
            }
        }
        let mut negatives = 0;
        for i in 0..n {
            let lo = i.saturating_sub(3);
            for j in lo..i {
                let mut s = rows[i][3 - (i - j)];
                for k in lo..j {
                    s -= rows[i][3 - (i - k)] * rows[k][3] * rows[j][3 - (j - k)];
                }
                rows[i][3 - (i - j)] = s / rows[j][3];
            }
            let mut d = rows[i][3];
            for k in lo..i {
                let l = rows[i][3 - (i - k)];
                d -= l * l * rows[k][3];
            }
            if d < 0.0 {
                negatives += 1;
            }
            if d == 0.0 {
                d = f64::MIN_POSITIVE;
            }
            rows[i][3] = d;
        }
        (rows, negatives)
    }
    for (n_el, bc) in [
        (1usize, Boundary::ClampedFree),
        (2, Boundary::PinnedFree),
        (200, Boundary::FreeFree),
    ] {
        let l = link(n_el, bc);
        let (k, m, _) = l.reduced();
        for shift in [0.0, 1e3, -1e7] {
            let (f, neg) = BandLdlt::factor(&k, Some((shift, &m)));
            let (rows, neg_ref) = general(&k, shift, &m);
            assert_eq!(f.rows, rows, "n_el {n_el}, shift {shift}");
            assert_eq!(neg, neg_ref);
            // The fused factor: the stored factor of K + σM and the two streaming
            // eliminations (of M: smallest pivot ratio; of K − sM: negative pivots) equal
            // the general loop's.
            let sturm = -shift;
            let ((fa, na), (ratio, at), below) =
                band::factor_with_checks(&k, &m, shift, Some(sturm));
            assert_eq!((fa.rows, na), (f.rows.clone(), neg), "fused, shift {shift}");
            let (fm, _) = general(&m, 0.0, &k);
            let (ratio_ref, at_ref) = fm
                .iter()
                .zip(&m.rows)
                .enumerate()
                .map(|(i, (r, o))| (r[3] / o[3], i))
                .fold((f64::INFINITY, 0), |b, x| if x.0 < b.0 { x } else { b });
            assert_eq!((ratio, at), (ratio_ref, at_ref), "mass check, n_el {n_el}");
            let (_, below_ref) = general(&k, -sturm, &m);
            assert_eq!(below, Some(below_ref), "Sturm count, shift {sturm}");
            assert_eq!(band::factor_with_checks(&k, &m, shift, None).2, None);
            if shift < 0.0 && n_el == 200 {
                assert!(neg > 0, "the indefinite case must count negative pivots");
            }
        }
    }
}

/// The refined multi-vector solve equals the same solve of each vector alone bit for bit
/// (including a zero right-hand side, which leaves at once), and it converges to the
/// solution of the deformation-form system: more CG iterations agree with it to the
/// accuracy the two iterations reach, and its residual is far below the factor's own.
#[test]
fn refined_many_equals_refined_single() {
    let l = link(2500, Boundary::FreeFree);
    let mut p = prepare(&l).unwrap();
    let n = p.free.len();
    let mut xs = vectors(n, 5);
    xs[2].iter_mut().for_each(|v| *v = 0.0);
    let mut many = xs.clone();
    p.solve_many(&mut many);
    for (x, b) in many.iter().zip(&xs) {
        let mut single = std::vec![b.clone()];
        p.solve_many(&mut single);
        assert_eq!(x, &single[0]);
    }
    assert!(many[2].iter().all(|&v| v == 0.0));
    let two = many;
    p.refine = 40;
    let mut conv = xs.clone();
    p.solve_many(&mut conv);
    let maxdiff = |a: &[f64], b: &[f64]| {
        a.iter()
            .zip(b)
            .fold(0.0f64, |s, (x, y)| s.max((x - y).abs()))
    };
    for v in [0usize, 1, 3, 4] {
        let scale = conv[v].iter().fold(0.0f64, |s, x| s.max(x.abs()));
        let mut plain = xs[v].clone();
        p.fast.solve_rows(&mut plain);
        let (d_plain, d_two) = (
            maxdiff(&plain, &conv[v]) / scale,
            maxdiff(&two[v], &conv[v]) / scale,
        );
        // (The residual b − A x is no measure here: evaluating A x cancels ~1e-3 of b.)
        assert!(
            d_plain > 1e-3 && d_two < 1e-7,
            "vector {v}: plain {d_plain:e}, two {d_two:e}"
        );
    }
}

/// The blocked M-product of the nested iteration equals the single-vector one column by
/// column (to round-off: the interior rows sum in another order), edges and tiny orders
/// included.
#[test]
fn blocked_mass_product_equals_single_products() {
    for n_el in [2usize, 3, 50] {
        let l = link(n_el, Boundary::PinnedPinned);
        let (_, m, _) = l.reduced();
        let mm = BandMul::new(&m);
        let n = m.dim();
        let cols = vectors(n, 6);
        let block: Vec<[f64; 6]> = (0..n)
            .map(|i| core::array::from_fn(|j| cols[j][i]))
            .collect();
        let mut out = std::vec![[0.0; 6]; n];
        mm.mul_block(&block, &mut out);
        let mut y = std::vec![0.0; n];
        for (j, c) in cols.iter().enumerate() {
            mm.mul_vec(c, &mut y);
            let scale = y.iter().fold(0.0f64, |s, v| s.max(v.abs()));
            for i in 0..n {
                assert!((out[i][j] - y[i]).abs() <= 1e-14 * scale, "n {n}, row {i}");
            }
        }
    }
}

/// A non-uniform link with everything the coarse mesh must keep as nodes: three sections,
/// element lengths that vary, point masses, a spring and an interior support (custom DOFs).
pub(super) fn featured_link() -> Link {
    use crate::fem::Element;
    let els: Vec<Element> = (0..2400)
        .map(|i| Element {
            length: 0.001 + 1e-5 * (i % 7) as f64,
            section: match i {
                0..=802 => Section::new(1.0, 0.2).unwrap(),
                803..=1706 => Section::new(2.5, 0.35).unwrap(),
                _ => Section::new(0.7, 0.1).unwrap(),
            },
        })
        .collect();
    let mut l = Link::from_elements(els, Boundary::Dofs(std::vec![0, 1, 2 * 1900])).unwrap();
    l.add_point_mass(777, 0.05, 1e-5).unwrap();
    l.add_point_mass(1500, 0.02, 0.0).unwrap();
    l.add_spring(1234, 50.0, 0.3).unwrap();
    l
}

/// The nested iteration (coarse-mesh start, blocked subspace iteration) and block Lanczos on
/// the fine mesh are two independent methods for the same modes: they must agree, on uniform
/// links of several boundary conditions (rigid modes included), on every block width, and on
/// a non-uniform link with masses, a spring and an interior support.
#[test]
fn nested_iteration_agrees_with_fine_lanczos() {
    let cases: [(Link, usize); 5] = [
        (link(2500, Boundary::ClampedFree), 5),
        (link(2200, Boundary::PinnedPinned), 3),
        (link(2100, Boundary::FreeFree), 4),
        (link(3000, Boundary::ClampedPinned), 1),
        (featured_link(), 6),
    ];
    for (l, k) in cases {
        let nested = nested::solve(&l, k)
            .unwrap()
            .unwrap_or_else(|| panic!("nested iteration declined {:?}", l.boundary()));
        let p = prepare(&l).unwrap();
        let fine = lanczos(&p, k).unwrap();
        assert_eq!(nested.len(), k);
        for (r, ((wn, xn), (wl, xl))) in nested.iter().zip(&fine).enumerate() {
            if *wl == 0.0 {
                assert_eq!(*wn, 0.0, "{:?} mode {r}: rigid", l.boundary());
                continue;
            }
            assert!(
                ((wn - wl) / wl).abs() < 1e-10,
                "{:?} mode {r}: ω {wn} vs {wl}",
                l.boundary()
            );
            // Up to sign: an antisymmetric mode has two extreme deflections of equal size,
            // so the sign convention is decided by round-off.
            let scale = xl.iter().fold(0.0f64, |s, v| s.max(v.abs()));
            let diff = |sign: f64| {
                xn.iter()
                    .zip(xl)
                    .fold(0.0f64, |s, (a, b)| s.max((a - sign * b).abs()))
            };
            let diff = diff(1.0).min(diff(-1.0));
            assert!(
                diff < 1e-6 * scale,
                "{:?} mode {r}: shape {diff:e}",
                l.boundary()
            );
        }
    }
}

/// The nested iteration declines what it is not built for, and the public path still
/// answers: more modes than its widest block, and meshes with no coarser mesh.
#[test]
fn nested_iteration_declines_and_lanczos_answers() {
    let l = link(2500, Boundary::ClampedFree);
    assert!(nested::solve(&l, 8).unwrap().is_none());
    let m = solve_banded(&l, 8).unwrap();
    let k4 = solve_banded(&l, 4).unwrap();
    for r in 0..4 {
        assert!((m.omega[r] / k4.omega[r] - 1.0).abs() < 1e-10);
    }
    assert!(
        nested::solve(&link(250, Boundary::ClampedFree), 3)
            .unwrap()
            .is_none()
    );
}
