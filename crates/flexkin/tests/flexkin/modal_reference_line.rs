//! Mode shapes re-described relative to the root tangent or the chord (docs/design.md §4, §6).
//!
//! Independent truth: the exact first pinned-pinned mode `w = A sin(πx/L)` has end slopes
//! `θ(0) = Aπ/L`, `θ(L) = −Aπ/L`. Seen from its root tangent the tip deflection is
//! `0 − θ(0)·L = −Aπ` and the tip slope `θ(L) − θ(0) = −2Aπ/L`, so their ratio is `L/2`; seen from
//! the chord nothing changes (both ends
//! already lie on it). A clamped-free mode is its own root-tangent description.

use flexkin::fem::{Boundary, Link, Section};
use flexkin::modal::{ReferenceLine, solve_dense};

fn platen(n: usize, bc: Boundary) -> Link {
    let s = Section::rectangular(71e9, 2740.0, 0.015, 0.003).unwrap();
    Link::uniform(0.4, s, n, bc).unwrap()
}

#[test]
fn pinned_pinned_seen_from_root_tangent_has_ratio_half_length() {
    let m = solve_dense(&platen(40, Boundary::PinnedPinned), Some(2)).unwrap();
    let r = m.relative_to(ReferenceLine::RootTangent);
    let n = m.n_nodes() - 1;
    let ratio = r.deflection(0, n) / r.slope(0, n);
    assert!((ratio - 0.2).abs() < 1e-6, "ratio {ratio}");
    // Root quantities vanish by construction.
    assert_eq!(r.deflection(0, 0), 0.0);
    assert_eq!(r.slope(0, 0), 0.0);
    // The chord of a pinned-pinned link is its undeformed axis.
    let c = m.relative_to(ReferenceLine::Chord);
    for (a, b) in c.shape(0).iter().zip(m.shape(0)) {
        assert!((a - b).abs() <= 1e-12 * b.abs().max(1.0));
    }
}

#[test]
fn clamped_free_is_its_own_root_tangent_description() {
    let m = solve_dense(&platen(3, Boundary::ClampedFree), None).unwrap();
    assert_eq!(m.relative_to(ReferenceLine::RootTangent), m);
    // Seen from the chord, the clamped-free tip deflection is zero and the tip slope drops by
    // the chord angle w_n / L.
    let c = m.relative_to(ReferenceLine::Chord);
    let n = m.n_nodes() - 1;
    assert!(c.deflection(0, n).abs() < 1e-15);
    let expected = m.slope(0, n) - m.deflection(0, n) / 0.4;
    assert!((c.slope(0, n) - expected).abs() < 1e-12 * expected.abs());
}
