//! The closed-loop Delta held still under gravity settles to the static
//! shape an independent solution predicts for each link.
//!
//! Independent solution used (the core FEM had not landed when this was written): each lower
//! link at the symmetric home pose (motors at 0, so α = 0) is a beam pinned at both ends in its
//! bending plane — the elbow joint q_na and the platform joint both turn freely about the
//! bending axis — under the transverse and axial components of its own weight, with the axial
//! force set by the platform's weight. The beam-column equation
//! `EI w'''' − (N(x) w')' = q_z`, `w = w'' = 0` at both ends, with tension
//! `N(x) = N_tip + q_x (l − x)`, is solved by second-order finite differences on a fine grid.
//! The end forces follow from statics alone: the transverse tip reaction is `−q_z l / 2`
//! (moment balance about the elbow pin), and the platform (plus the three platform-joint
//! crosses) hangs from the three links, which fixes `N_tip` from the vertical force balance.

use flexkin_sim::geometry::DeltaKinematics;
use flexkin_sim::{Config, DeltaConfig, GRAVITY, MotorProfile, simulate};

/// Solves the pinned-pinned beam-column problem on `m` intervals; returns w at the grid points.
fn beam_column(l: f64, ei: f64, q_z: f64, n_at: impl Fn(f64) -> f64, m: usize) -> Vec<f64> {
    let h = l / m as f64;
    let nu = m - 1; // unknowns w_1..w_{m-1}
    let mut a = vec![vec![0.0; nu]; nu];
    let mut b = vec![q_z; nu];
    // index helper with ghost points: w_0 = w_m = 0, w_{-1} = −w_1, w_{m+1} = −w_{m−1}
    let mut add = |row: usize, k: isize, c: f64| {
        let (k, s) = if k < 0 {
            (-k, -1.0)
        } else if k > m as isize {
            (2 * m as isize - k, -1.0)
        } else {
            (k, 1.0)
        };
        if k >= 1 && k <= nu as isize {
            a[row][k as usize - 1] += s * c;
        }
    };
    for i in 1..=nu {
        let r = i - 1;
        let ii = i as isize;
        let c4 = ei / h.powi(4);
        for (d, c) in [(-2, 1.0), (-1, -4.0), (0, 6.0), (1, -4.0), (2, 1.0)] {
            add(r, ii + d, c4 * c);
        }
        let x = i as f64 * h;
        let (np, nm) = (n_at(x + 0.5 * h), n_at(x - 0.5 * h));
        let c2 = 1.0 / (h * h);
        add(r, ii + 1, -np * c2);
        add(r, ii, (np + nm) * c2);
        add(r, ii - 1, -nm * c2);
    }
    // Gaussian elimination with partial pivoting
    for col in 0..nu {
        let p = (col..nu)
            .max_by(|&i, &j| a[i][col].abs().total_cmp(&a[j][col].abs()))
            .unwrap();
        a.swap(col, p);
        b.swap(col, p);
        for row in col + 1..nu {
            let f = a[row][col] / a[col][col];
            if f != 0.0 {
                let pivot_row = a[col].clone();
                for (x, p) in a[row][col..].iter_mut().zip(&pivot_row[col..]) {
                    *x -= f * p;
                }
                b[row] -= f * b[col];
            }
        }
    }
    let mut w = vec![0.0; nu];
    for row in (0..nu).rev() {
        let s: f64 = (row + 1..nu).map(|k| a[row][k] * w[k]).sum();
        w[row] = (b[row] - s) / a[row][row];
    }
    let mut out = vec![0.0];
    out.extend(w);
    out.push(0.0);
    out
}

#[test]
fn delta_held_still_under_gravity_matches_static_beam_solution() {
    let c = DeltaConfig {
        duration: 0.6,
        dt: 1e-3,
        substeps: 8,
        damping_ratio: 1.0,
        nodes: 4,
        motors: [0, 1, 2].map(|_| MotorProfile::Constant { angle: 0.0 }),
        ..Default::default()
    };
    let r = simulate(&Config::Delta(c.clone())).unwrap();
    let l = c.link.length;
    let (ei, rho_a) = (c.link.ei(), c.link.rho_a());
    let kin = DeltaKinematics::new(&c.geometry, l);
    let pose = kin.inverse_passive([0.0; 3]).unwrap();
    // link direction in the arm plane (arm 0; the others are rotated copies): u = Ry(θ) x̂,
    // base z = Ry(θ) ẑ with θ = q_a + q_na
    let th = pose.q_na[0];
    let (ux_z, ez_z) = (-th.sin(), th.cos()); // z components of ê_x and ê_z
    let q_z = -rho_a * GRAVITY * ez_z; // transverse load along ê_z, N/m
    let q_x = -rho_a * GRAVITY * ux_z; // axial load toward the tip, N/m
    let r_z = -q_z * l / 2.0;
    let m_s = c.geometry.platform_mass + 3.0 * c.geometry.joint_cross_mass;
    let n_tip = (-m_s * GRAVITY / 3.0 - r_z * ez_z) / ux_z;
    let m = 800;
    let w = beam_column(l, ei, q_z, |x| n_tip + q_x * (l - x), m);
    let h = l / m as f64;
    let slope0 = (-3.0 * w[0] + 4.0 * w[1] - w[2]) / (2.0 * h);
    let wmax = w.iter().fold(0.0f64, |a, b| a.max(b.abs()));
    eprintln!(
        "analytic: q_z = {q_z:.4} N/m, N_tip = {n_tip:.4} N, max |w| = {wmax:.4e} m, root slope {slope0:.4e}"
    );
    let last = r.len() - 1;
    for i in 1..=3 {
        let rate = r.get(&format!("l{i}_w_chord_2_rate")).unwrap()[last];
        assert!(rate.abs() < 1e-7, "not settled: {rate}");
        for j in 1..=3 {
            let sim = r.get(&format!("l{i}_w_chord_{j}")).unwrap()[last];
            let ana = w[j * m / 4];
            eprintln!(
                "link {i} node {j}: chord deflection sim {sim:.5e}, analytic {ana:.5e}, rel {:+.3e}",
                sim / ana - 1.0
            );
            assert!((sim - ana).abs() < 0.01 * wmax);
        }
        // tip deflection in the base (root tangent) frame: δ = −l tan(w'(0)) for a pinned tip
        let delta = r.get(&format!("l{i}_tip_deflection")).unwrap()[last];
        let delta_ana = -l * slope0.tan();
        eprintln!(
            "link {i}: tip deflection (base frame) sim {delta:.5e}, analytic {delta_ana:.5e}, rel {:+.3e}",
            delta / delta_ana - 1.0
        );
        assert!((delta / delta_ana - 1.0).abs() < 0.01);
    }
}
