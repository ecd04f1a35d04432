//! Modal analysis of one link: first 5 modes of the paper platen, clamped-free,
//! n = 3, 10, 100, 1000 elements by the dense and banded paths (and every mode by the dense
//! path, `dense_all_modes`), the banded path also at
//! n = 10 000, against a plain nalgebra reduction (Cholesky of M, `L⁻¹ K L⁻ᵀ`, SymmetricEigen —
//! the textbook way, dev-dependency only) on the same matrices.
//!
//! Run: `cargo bench --bench modal`. scipy's `eigh`/`eigsh` on the same matrices:
//! `benches/python/compare.py`.

use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use flexkin::fem::{Boundary, Link, Section};
use flexkin::modal::{solve_banded, solve_dense};
use nalgebra::DMatrix;
use std::hint::black_box;
use std::time::Duration;

const MODES: usize = 5;

fn platen(n: usize) -> Link {
    let sec = Section::rectangular(71e9, 2740.0, 0.015, 0.003).expect("valid section");
    Link::uniform(0.400, sec, n, Boundary::ClampedFree).expect("valid link")
}

/// Reduced (free-DOF) K and M as dense nalgebra matrices.
fn dense_km(link: &Link) -> (DMatrix<f64>, DMatrix<f64>) {
    let (k, m, free) = link.reduced();
    let n = free.len();
    let (kd, md) = (k.to_dense(), m.to_dense());
    (
        DMatrix::from_row_slice(n, n, &kd),
        DMatrix::from_row_slice(n, n, &md),
    )
}

/// Baseline: `M = L Lᵀ`, `C = L⁻¹ K L⁻ᵀ`, all eigenpairs of C, the lowest `MODES` back-transformed.
fn nalgebra_baseline(k: &DMatrix<f64>, m: &DMatrix<f64>) -> (Vec<f64>, DMatrix<f64>) {
    let chol = m.clone().cholesky().expect("M is SPD");
    let l = chol.l();
    let y = l.solve_lower_triangular(k).expect("triangular");
    let c = l
        .solve_lower_triangular(&y.transpose())
        .expect("triangular");
    let c = (&c + c.transpose()) * 0.5;
    let dim = c.nrows();
    let eig = c.symmetric_eigen();
    let mut idx: Vec<usize> = (0..eig.eigenvalues.len()).collect();
    idx.sort_by(|&a, &b| eig.eigenvalues[a].total_cmp(&eig.eigenvalues[b]));
    let omega: Vec<f64> = idx[..MODES]
        .iter()
        .map(|&i| eig.eigenvalues[i].max(0.0).sqrt())
        .collect();
    let z = DMatrix::from_fn(dim, MODES, |r, j| eig.eigenvectors[(r, idx[j])]);
    let x = l
        .transpose()
        .solve_upper_triangular(&z)
        .expect("triangular");
    (omega, x)
}

fn bench_modal(c: &mut Criterion) {
    let mut grp = c.benchmark_group("modal_first5");
    for &n in &[3usize, 10, 100, 1000] {
        let link = platen(n);
        let (k, m) = dense_km(&link);
        // Sanity (untimed): the three solvers agree on ω1 where the baseline is accurate.
        let wd = solve_dense(&link, Some(MODES)).expect("dense").omega[0];
        let wb = solve_banded(&link, MODES).expect("banded").omega[0];
        assert!(((wd - wb) / wd).abs() < 1e-9, "dense vs banded at n = {n}");
        if n >= 1000 {
            grp.sample_size(10)
                .measurement_time(Duration::from_secs(3))
                .warm_up_time(Duration::from_millis(300));
        } else if n >= 100 {
            grp.sample_size(20)
                .measurement_time(Duration::from_secs(2))
                .warm_up_time(Duration::from_millis(300));
        } else {
            grp.sample_size(50)
                .measurement_time(Duration::from_secs(2))
                .warm_up_time(Duration::from_millis(300));
        }
        grp.bench_with_input(BenchmarkId::new("dense", n), &link, |b, l| {
            b.iter(|| black_box(solve_dense(black_box(l), Some(MODES))))
        });
        grp.bench_with_input(BenchmarkId::new("banded", n), &link, |b, l| {
            b.iter(|| black_box(solve_banded(black_box(l), MODES)))
        });
        // Every mode (the full faer decomposition), for comparison with scipy's full `eigh`.
        if n >= 1000 {
            grp.measurement_time(Duration::from_secs(15))
                .warm_up_time(Duration::from_millis(1));
        }
        grp.bench_with_input(BenchmarkId::new("dense_all_modes", n), &link, |b, l| {
            b.iter(|| black_box(solve_dense(black_box(l), None)))
        });
        // nalgebra's SymmetricEigen of a 2000 × 2000 matrix takes tens of seconds per call:
        // measured up to n = 100 only (keeps `cargo bench` within its budget).
        if n <= 100 {
            let (wn, _) = nalgebra_baseline(&k, &m);
            assert!(
                ((wn[0] - wd) / wd).abs() < 1e-6,
                "baseline vs dense at n = {n}"
            );
            grp.bench_with_input(
                BenchmarkId::new("baseline_nalgebra_cholesky_symeig", n),
                &(k, m),
                |b, (k, m)| b.iter(|| black_box(nalgebra_baseline(black_box(k), black_box(m)))),
            );
        }
    }
    let link = platen(10_000);
    grp.sample_size(10)
        .measurement_time(Duration::from_secs(3))
        .warm_up_time(Duration::from_millis(300));
    grp.bench_with_input(BenchmarkId::new("banded", 10_000), &link, |b, l| {
        b.iter(|| black_box(solve_banded(black_box(l), MODES)))
    });
    grp.finish();
}

criterion_group!(modal, bench_modal);
criterion_main!(modal);
