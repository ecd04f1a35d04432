//! Experiment for issue 20 point 1 (BENCHMARKS.md (g7)): what computing the three arms in
//! lanes (one `[f64; 4]` per quantity, lane `i` = arm `i`, lane 3 padding) would buy over the
//! structured cycle's loop over the arms. The kernel is the per-arm 3 × 3 chain of the
//! residual path of `closed_loop/linearize.rs` (`r0 = root Rz(α)`, the tip-joint rotation
//! `Ry(−θ) Rz(ψ)` from its sines and cosines, `m = platᵀ r0 bm`, the position gap and
//! `vee(skew(m))`), the same arithmetic in both forms; the inputs are arbitrary numbers (the
//! cost does not depend on them), and the two forms must agree bit for bit (checked first).
//! The sines and cosines, the tip quadrature and the pivoted LU are not in it.
//!
//! Run: `cargo bench --bench arm_lanes` (the portable x86-64 build: SSE2, two lanes) and
//! `RUSTFLAGS="-C target-feature=+avx2,+fma" cargo bench --bench arm_lanes --target-dir
//! target/avx2` (four lanes, fused multiply-adds). Instructions per call:
//! `FLEXKIN_CALLGRIND=scalar|lanes` under
//! `valgrind --tool=callgrind --toggle-collect='*counted*'` (the count / 10 000).
#![allow(clippy::needless_range_loop)]

use criterion::{Criterion, criterion_group};
use std::hint::black_box;
use std::ops::{Add, Mul, Neg, Sub};

/// Row-major 3 × 3.
type M3 = [[f64; 3]; 3];

/// One arm's inputs: `(sin, cos)` of α, ψ and `−θ_tip`, the tip `(X, Z)`, the root frame
/// `F_i Ry(q_a + q_na)`, the platform joint frame and the elbow's offset from the platform joint.
#[derive(Clone, Copy)]
struct Arm {
    sa: f64,
    ca: f64,
    sp: f64,
    cp: f64,
    ss: f64,
    cs: f64,
    tx: f64,
    tz: f64,
    root: M3,
    plat: M3,
    off: [f64; 3],
}

#[inline(always)]
fn mul(a: &M3, b: &M3) -> M3 {
    let mut c = [[0.0; 3]; 3];
    for i in 0..3 {
        for j in 0..3 {
            c[i][j] = a[i][0] * b[0][j] + a[i][1] * b[1][j] + a[i][2] * b[2][j];
        }
    }
    c
}

#[inline(always)]
fn mul_tn(a: &M3, b: &M3) -> M3 {
    let mut c = [[0.0; 3]; 3];
    for i in 0..3 {
        for j in 0..3 {
            c[i][j] = a[0][i] * b[0][j] + a[1][i] * b[1][j] + a[2][i] * b[2][j];
        }
    }
    c
}

/// The loop over the arms (today's form).
#[inline(never)]
fn counted_scalar(x: &[Arm; 3], out: &mut [[f64; 6]; 3]) {
    for i in 0..3 {
        let a = &x[i];
        let mut r0 = [[0.0; 3]; 3];
        for k in 0..3 {
            r0[k][0] = a.root[k][0] * a.ca + a.root[k][1] * a.sa;
            r0[k][1] = a.root[k][1] * a.ca - a.root[k][0] * a.sa;
            r0[k][2] = a.root[k][2];
        }
        let bm = [
            [a.cs * a.cp, -(a.cs * a.sp), a.ss],
            [a.sp, a.cp, 0.0],
            [-(a.ss * a.cp), a.ss * a.sp, a.cs],
        ];
        let m = mul_tn(&a.plat, &mul(&r0, &bm));
        for k in 0..3 {
            out[i][k] = a.off[k] + r0[k][0] * a.tx + r0[k][2] * a.tz;
        }
        out[i][3] = 0.5 * (m[2][1] - m[1][2]);
        out[i][4] = 0.5 * (m[0][2] - m[2][0]);
        out[i][5] = 0.5 * (m[1][0] - m[0][1]);
    }
}

/// Three arms in lanes.
#[derive(Clone, Copy)]
struct L([f64; 4]);

macro_rules! lanewise {
    ($tr:ident, $f:ident, $op:tt) => {
        impl $tr for L {
            type Output = L;
            #[inline(always)]
            fn $f(self, o: L) -> L {
                let mut r = [0.0; 4];
                for l in 0..4 {
                    r[l] = self.0[l] $op o.0[l];
                }
                L(r)
            }
        }
    };
}
lanewise!(Add, add, +);
lanewise!(Sub, sub, -);
lanewise!(Mul, mul, *);

impl Neg for L {
    type Output = L;
    #[inline(always)]
    fn neg(self) -> L {
        L(self.0.map(|v| -v))
    }
}

const Z: L = L([0.0; 4]);
type ML = [[L; 3]; 3];

/// [`Arm`] with every quantity in lanes.
#[derive(Clone, Copy)]
struct Arms {
    sa: L,
    ca: L,
    sp: L,
    cp: L,
    ss: L,
    cs: L,
    tx: L,
    tz: L,
    root: ML,
    plat: ML,
    off: [L; 3],
}

#[inline(always)]
fn mul_l(a: &ML, b: &ML) -> ML {
    let mut c = [[Z; 3]; 3];
    for i in 0..3 {
        for j in 0..3 {
            c[i][j] = a[i][0] * b[0][j] + a[i][1] * b[1][j] + a[i][2] * b[2][j];
        }
    }
    c
}

#[inline(always)]
fn mul_tn_l(a: &ML, b: &ML) -> ML {
    let mut c = [[Z; 3]; 3];
    for i in 0..3 {
        for j in 0..3 {
            c[i][j] = a[0][i] * b[0][j] + a[1][i] * b[1][j] + a[2][i] * b[2][j];
        }
    }
    c
}

#[inline(never)]
fn counted_lanes(a: &Arms, out: &mut [L; 6]) {
    let mut r0 = [[Z; 3]; 3];
    for k in 0..3 {
        r0[k][0] = a.root[k][0] * a.ca + a.root[k][1] * a.sa;
        r0[k][1] = a.root[k][1] * a.ca - a.root[k][0] * a.sa;
        r0[k][2] = a.root[k][2];
    }
    let bm = [
        [a.cs * a.cp, -(a.cs * a.sp), a.ss],
        [a.sp, a.cp, Z],
        [-(a.ss * a.cp), a.ss * a.sp, a.cs],
    ];
    let m = mul_tn_l(&a.plat, &mul_l(&r0, &bm));
    let h = L([0.5; 4]);
    for k in 0..3 {
        out[k] = a.off[k] + r0[k][0] * a.tx + r0[k][2] * a.tz;
    }
    out[3] = h * (m[2][1] - m[1][2]);
    out[4] = h * (m[0][2] - m[2][0]);
    out[5] = h * (m[1][0] - m[0][1]);
}

fn inputs() -> ([Arm; 3], Arms) {
    let f = |i: usize, k: usize| ((i * 41 + k * 3) as f64 * 0.1).sin();
    let x: [Arm; 3] = core::array::from_fn(|i| Arm {
        sa: f(i, 1),
        ca: f(i, 2),
        sp: f(i, 3),
        cp: f(i, 4),
        ss: f(i, 5),
        cs: f(i, 6),
        tx: f(i, 7),
        tz: f(i, 8),
        root: core::array::from_fn(|r| core::array::from_fn(|c| f(i, 10 + 3 * r + c))),
        plat: core::array::from_fn(|r| core::array::from_fn(|c| f(i, 20 + 3 * r + c))),
        off: core::array::from_fn(|k| f(i, 30 + k)),
    });
    let lane = |g: &dyn Fn(&Arm) -> f64| L([g(&x[0]), g(&x[1]), g(&x[2]), 0.0]);
    let m3 = |g: &dyn Fn(&Arm, usize, usize) -> f64| -> ML {
        core::array::from_fn(|r| core::array::from_fn(|c| lane(&|a| g(a, r, c))))
    };
    let y = Arms {
        sa: lane(&|a| a.sa),
        ca: lane(&|a| a.ca),
        sp: lane(&|a| a.sp),
        cp: lane(&|a| a.cp),
        ss: lane(&|a| a.ss),
        cs: lane(&|a| a.cs),
        tx: lane(&|a| a.tx),
        tz: lane(&|a| a.tz),
        root: m3(&|a, r, c| a.root[r][c]),
        plat: m3(&|a, r, c| a.plat[r][c]),
        off: core::array::from_fn(|k| lane(&|a| a.off[k])),
    };
    // Both forms, bit for bit (the same operations in the same order per arm).
    let (mut o1, mut o2) = ([[0.0; 6]; 3], [Z; 6]);
    counted_scalar(&x, &mut o1);
    counted_lanes(&y, &mut o2);
    for i in 0..3 {
        for k in 0..6 {
            assert_eq!(o1[i][k].to_bits(), o2[k].0[i].to_bits(), "arm {i} row {k}");
        }
    }
    (x, y)
}

fn bench(c: &mut Criterion) {
    let (x, y) = inputs();
    c.bench_function(
        "arm_lanes/three arms' residual geometry, loop over the arms",
        |b| {
            let mut o = [[0.0; 6]; 3];
            b.iter(|| {
                counted_scalar(black_box(&x), &mut o);
                black_box(o[2][5])
            })
        },
    );
    c.bench_function(
        "arm_lanes/three arms' residual geometry, arms in lanes",
        |b| {
            let mut o = [Z; 6];
            b.iter(|| {
                counted_lanes(black_box(&y), &mut o);
                black_box(o[5].0[2])
            })
        },
    );
}

criterion_group! {
    name = benches;
    config = Criterion::default();
    targets = bench
}

/// `FLEXKIN_CALLGRIND=scalar|lanes`: 10 000 calls of that form, for callgrind (module docs).
fn main() {
    if let Ok(v) = std::env::var("FLEXKIN_CALLGRIND") {
        let (x, y) = inputs();
        let (mut o1, mut o2) = ([[0.0; 6]; 3], [Z; 6]);
        for _ in 0..10_000 {
            match v.as_str() {
                "scalar" => counted_scalar(black_box(&x), &mut o1),
                "lanes" => counted_lanes(black_box(&y), &mut o2),
                other => panic!("FLEXKIN_CALLGRIND: unknown form {other}"),
            }
        }
        println!("{v}: {} {}", o1[2][5], o2[5].0[2]);
        return;
    }
    benches();
    Criterion::default().configure_from_args().final_summary();
}
