//! Clamped-free beam with a tip mass `m_t` and tip rotary inertia `J` against the roots of its
//! exact frequency equation.
//!
//! Derivation. Euler–Bernoulli, `EI w'''' = ρA ω² w`, `β⁴ = ρA ω² / EI`. The clamped root
//! (`w(0) = w'(0) = 0`) leaves `w = A (cosh βx − cos βx) + B (sinh βx − sin βx)`. Hamilton's
//! principle with the extra kinetic energy `½ m_t ẇ(L)² + ½ J ẇ'(L)²` gives the natural
//! conditions at the tip: moment `EI w''(L) = J ω² w'(L)` and shear `EI w'''(L) = −m_t ω² w(L)`.
//! Non-trivial (A, B) require
//!
//! ```text
//! | (ch + c) − j λ³ (sh + s)    (sh + s) − j λ³ (ch − c) |
//! | (sh − s) + μ λ (ch − c)     (ch + c) + μ λ (sh − s)  | = 0,
//! ```
//!
//! with `λ = βL`, `μ = m_t/(ρAL)`, `j = J/(ρAL³)`, `ch = cosh λ`, etc. Expanded this is the form
//! tabulated by Blevins (*Formulas for Natural Frequency and Mode Shape*, Table 8-1, cantilever
//! with tip mass) and by Laura, Pombo & Susemihl (J. Sound Vib. 37 (1974) 161):
//! `1 + c·ch + μλ (c·sh − s·ch) − jλ³ (ch·s + sh·c) + μ j λ⁴ (1 − c·ch) = 0`; for μ = j = 0 it
//! reduces to `cos λ cosh λ = −1`. The test finds its roots by bisection on the determinant
//! (scaled by 1/cosh² λ) and compares the FEM at n = 50.

use flexkin::fem::{Boundary, Link, Section};
use flexkin::modal::{solve_banded, solve_dense};

const EI: f64 = 2.396_25;
const RHO_A: f64 = 0.1233;
const LEN: f64 = 0.4;

fn det(lam: f64, mu: f64, j: f64) -> f64 {
    // Every entry divided by cosh λ (the determinant by cosh² λ) so large λ does not overflow.
    let ch = 1.0;
    let sh = lam.tanh();
    let c = lam.cos() / lam.cosh();
    let s = lam.sin() / lam.cosh();
    let l3 = lam * lam * lam;
    let a11 = (ch + c) - j * l3 * (sh + s);
    let a12 = (sh + s) - j * l3 * (ch - c);
    let a21 = (sh - s) + mu * lam * (ch - c);
    let a22 = (ch + c) + mu * lam * (sh - s);
    a11 * a22 - a12 * a21
}

fn expanded(lam: f64, mu: f64, j: f64) -> f64 {
    let (c, s, ch, sh) = (lam.cos(), lam.sin(), lam.cosh(), lam.sinh());
    (1.0 + c * ch + mu * lam * (c * sh - s * ch) - j * lam.powi(3) * (ch * s + sh * c)
        + mu * j * lam.powi(4) * (1.0 - c * ch))
        / (ch * ch)
}

/// First `count` roots λ of the frequency equation, by a sign scan and bisection.
fn roots(mu: f64, j: f64, count: usize) -> Vec<f64> {
    let mut out = Vec::new();
    let h = 1e-3;
    let mut a = 1e-3;
    let mut fa = det(a, mu, j);
    while out.len() < count {
        let b = a + h;
        let fb = det(b, mu, j);
        if fa * fb < 0.0 {
            let (mut lo, mut hi, mut flo) = (a, b, fa);
            for _ in 0..100 {
                let m = 0.5 * (lo + hi);
                let fm = det(m, mu, j);
                if flo * fm <= 0.0 {
                    hi = m;
                } else {
                    lo = m;
                    flo = fm;
                }
            }
            out.push(0.5 * (lo + hi));
        }
        a = b;
        fa = fb;
    }
    out
}

fn omega(lam: f64) -> f64 {
    lam * lam * (EI / (RHO_A * LEN.powi(4))).sqrt()
}

#[test]
fn determinant_matches_the_textbook_expansion() {
    // 2 (1 + c ch) is the bare cantilever; the expanded equation is det/2 (both scaled by ch²).
    for &(mu, j) in &[(0.0, 0.0), (1.0, 0.0), (0.5, 0.02), (3.0, 0.1)] {
        for i in 1..50 {
            let lam = 0.3 * i as f64;
            let d = det(lam, mu, j);
            let e = 2.0 * expanded(lam, mu, j);
            assert!(
                (d - e).abs() < 1e-9 * (1.0 + e.abs()),
                "λ={lam}: {d} vs {e}"
            );
        }
    }
    let r = roots(0.0, 0.0, 3);
    for (x, t) in r.iter().zip([1.87510407, 4.69409113, 7.85475744]) {
        assert!((x - t).abs() < 1e-8);
    }
}

#[test]
fn tip_mass_and_rotary_inertia_match_the_exact_frequency_equation() {
    let m_link = RHO_A * LEN;
    for mu in [0.5, 1.0, 3.0] {
        for jr in [0.0, 0.05] {
            // J = jr · m_t L² (a tip body of gyration radius √jr · L).
            let mt = mu * m_link;
            let jj = jr * mt * LEN * LEN;
            let exact = roots(mu, jj / (RHO_A * LEN.powi(3)), 3);
            let mut link = Link::uniform(
                LEN,
                Section::new(EI, RHO_A).unwrap(),
                50,
                Boundary::ClampedFree,
            )
            .unwrap();
            link.add_point_mass(50, mt, jj).unwrap();
            for m in [
                solve_dense(&link, Some(3)).unwrap(),
                solve_banded(&link, 3).unwrap(),
            ] {
                for (i, lam) in exact.iter().enumerate() {
                    let e = m.omega[i] / omega(*lam) - 1.0;
                    assert!(e.abs() < 1e-4, "μ={mu} J={jj}: mode {i} rel err {e:e}");
                    assert!(e > -1e-12, "FEM bounds from above: {e:e}");
                }
            }
        }
    }
}

#[test]
fn tip_mass_lowers_f1_and_changes_the_sensor_ratio() {
    // docs/design.md §6: a third of the platform (≈ 0.043 kg) on each link roughly halves f1, and the
    // mode-1 ratio tip deflection / tip slope moves towards the static-load value 2L/3.
    let sec = Section::rectangular(71e9, 2740.0, 0.015, 0.003).unwrap();
    let bare = Link::uniform(0.4, sec, 20, Boundary::ClampedFree).unwrap();
    let mut loaded = bare.clone();
    loaded.add_point_mass(20, 0.1278 / 3.0, 0.0).unwrap();
    let a = solve_banded(&bare, 2).unwrap();
    let b = solve_banded(&loaded, 2).unwrap();
    let f = (a.frequencies_hz()[0], b.frequencies_hz()[0]);
    assert!(f.1 / f.0 > 0.4 && f.1 / f.0 < 0.6, "{f:?}");
    let ra = a.deflection(0, 20) / a.slope(0, 20) / 0.4;
    let rb = b.deflection(0, 20) / b.slope(0, 20) / 0.4;
    assert!((ra - 0.7265).abs() < 1e-3);
    assert!(rb < ra && rb > 2.0 / 3.0, "{ra} {rb}");
}
