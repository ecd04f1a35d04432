//! FEM building blocks against independent truth: polynomial reproduction of the Hermite shape
//! functions, element matrices against Gauss quadrature of the shape functions, rigid-body null
//! spaces, exact static cantilever solutions, and typed errors for bad input.

use flexkin::fem::{
    Boundary, Element, FemError, Link, Section, element_mass, element_stiffness, hermite_shape,
};

/// 5-point Gauss–Legendre on [0, l] (exact for degree ≤ 9: products of two cubics are degree 6).
fn gauss(l: f64, f: impl Fn(f64) -> f64) -> f64 {
    let x = [
        0.0,
        -0.538_469_310_105_683,
        0.538_469_310_105_683,
        -0.906_179_845_938_664,
        0.906_179_845_938_664,
    ];
    let w = [
        0.568_888_888_888_889,
        0.478_628_670_499_366,
        0.478_628_670_499_366,
        0.236_926_885_056_189,
        0.236_926_885_056_189,
    ];
    x.iter()
        .zip(w)
        .map(|(xi, wi)| wi * f(0.5 * l * (1.0 + xi)))
        .sum::<f64>()
        * 0.5
        * l
}

#[test]
fn shape_functions_reproduce_cubics_and_their_derivatives() {
    // Any cubic is represented exactly by its end values and slopes.
    let l = 0.37;
    let p = |x: f64| 0.3 - 1.2 * x + 2.5 * x * x - 4.0 * x * x * x;
    let dp = |x: f64| -1.2 + 5.0 * x - 12.0 * x * x;
    let ddp = |x: f64| 5.0 - 24.0 * x;
    let q = [p(0.0), dp(0.0), p(l), dp(l)];
    for i in 0..=10 {
        let s = l * i as f64 / 10.0;
        let (f, df, ddf) = hermite_shape(s, l);
        let ev = |g: [f64; 4]| g.iter().zip(&q).map(|(a, b)| a * b).sum::<f64>();
        assert!((ev(f) - p(s)).abs() < 1e-14, "w at {s}");
        assert!((ev(df) - dp(s)).abs() < 1e-13, "w' at {s}");
        assert!((ev(ddf) - ddp(s)).abs() < 1e-12, "w'' at {s}");
    }
}

#[test]
fn element_matrices_equal_quadrature_of_shape_functions() {
    // K_ab = ∫ EI φa'' φb'' dx, M_ab = ∫ ρA φa φb dx (paper eq. 14–23): an independent route
    // that would expose the printed φ2/φ4 (eq. 8) or the printed scaling of eq. 16/36.
    let (ei, rho_a, l) = (2.396_25, 0.1233, 0.4 / 3.0);
    let k = element_stiffness(ei, l);
    let m = element_mass(rho_a, l);
    for a in 0..4 {
        for b in 0..4 {
            let kq = gauss(l, |s| {
                ei * hermite_shape(s, l).2[a] * hermite_shape(s, l).2[b]
            });
            let mq = gauss(l, |s| {
                rho_a * hermite_shape(s, l).0[a] * hermite_shape(s, l).0[b]
            });
            assert!(
                (k[a][b] - kq).abs() <= 1e-12 * k[0][0].abs(),
                "K[{a}][{b}] {} vs {kq}",
                k[a][b]
            );
            assert!(
                (m[a][b] - mq).abs() <= 1e-12 * m[0][0].abs(),
                "M[{a}][{b}] {} vs {mq}",
                m[a][b]
            );
        }
    }
}

#[test]
fn rigid_motions_are_strain_free_and_carry_the_right_mass() {
    let l = 0.25;
    let k = element_stiffness(3.0, l);
    let m = element_mass(2.0, l);
    let trans = [1.0, 0.0, 1.0, 0.0];
    let rot = [0.0, 1.0, l, 1.0];
    for row in &k {
        let t: f64 = row.iter().zip(&trans).map(|(a, b)| a * b).sum();
        let r: f64 = row.iter().zip(&rot).map(|(a, b)| a * b).sum();
        assert!(t.abs() < 1e-9 && r.abs() < 1e-9);
    }
    // Translation: kinetic mass ρA l; rotation about node 0: ρA l³ / 3.
    let quad = |v: &[f64; 4]| -> f64 {
        (0..4)
            .map(|a| (0..4).map(|b| v[a] * m[a][b] * v[b]).sum::<f64>())
            .sum()
    };
    assert!((quad(&trans) - 2.0 * l).abs() < 1e-14);
    assert!((quad(&rot) - 2.0 * l * l * l / 3.0).abs() < 1e-14);
}

/// Dense Gaussian elimination with partial pivoting (tests only).
fn solve(mut a: Vec<f64>, mut b: Vec<f64>) -> Vec<f64> {
    let n = b.len();
    for c in 0..n {
        let p = (c..n)
            .max_by(|&i, &j| a[i * n + c].abs().total_cmp(&a[j * n + c].abs()))
            .unwrap();
        for j in 0..n {
            a.swap(c * n + j, p * n + j);
        }
        b.swap(c, p);
        for r in c + 1..n {
            let f = a[r * n + c] / a[c * n + c];
            for j in c..n {
                a[r * n + j] -= f * a[c * n + j];
            }
            b[r] -= f * b[c];
        }
    }
    for r in (0..n).rev() {
        let s: f64 = (r + 1..n).map(|j| a[r * n + j] * b[j]).sum();
        b[r] = (b[r] - s) / a[r * n + r];
    }
    b
}

fn static_cantilever(link: &Link, force: f64, moment: f64) -> Vec<f64> {
    let (k, _, free) = link.reduced();
    let n = free.len();
    let mut f = vec![0.0; n];
    let tip = link.n_dofs() - 2;
    f[free.iter().position(|&d| d == tip).unwrap()] = force;
    f[free.iter().position(|&d| d == tip + 1).unwrap()] = moment;
    let x = solve(k.to_dense(), f);
    let mut full = vec![0.0; link.n_dofs()];
    for (&g, v) in free.iter().zip(x) {
        full[g] = v;
    }
    full
}

#[test]
fn cantilever_static_deflection_is_exact_at_every_node() {
    // Hermite elements are nodally exact for end loads: w(x) = P x² (3L − x) / (6 EI),
    // θ = P x (2L − x) / (2 EI); tip moment: w = C x² / (2 EI). Catches any EI/lᵖ misscaling
    // (the printed eq. 36 uses EI/l).
    let sec = Section::rectangular(71e9, 2740.0, 0.015, 0.003).unwrap();
    for n in [1, 3, 7] {
        let link = Link::uniform(0.4, sec, n, Boundary::ClampedFree).unwrap();
        let (p, len, ei) = (0.7, 0.4f64, sec.ei());
        let u = static_cantilever(&link, p, 0.0);
        for (j, &x) in link.node_x().iter().enumerate() {
            let w = p * x * x * (3.0 * len - x) / (6.0 * ei);
            let th = p * x * (2.0 * len - x) / (2.0 * ei);
            assert!(
                (u[2 * j] - w).abs() < 1e-12 * (p * len.powi(3) / ei),
                "n={n} w{j}"
            );
            assert!((u[2 * j + 1] - th).abs() < 1e-12 * (p * len * len / ei));
        }
        let c = 0.05;
        let u = static_cantilever(&link, 0.0, c);
        let tip = link.n_nodes() - 1;
        assert!((u[2 * tip] - c * len * len / (2.0 * ei)).abs() < 1e-12 * c * len * len / ei);
    }
}

#[test]
fn non_uniform_links_assemble_per_element_sections() {
    // A stepped cantilever: tip deflection under a unit tip load by the unit-load method,
    // δ = ∫ (L − x)² / EI dx = Σ_e [(L − x_e)³ − (L − x_{e+1})³] / (3 EI_e).
    let s1 = Section::new(2.0, 0.1).unwrap();
    let s2 = Section::new(0.5, 0.1).unwrap();
    let els = vec![
        Element {
            length: 0.3,
            section: s1,
        },
        Element {
            length: 0.1,
            section: s2,
        },
        Element {
            length: 0.2,
            section: s1,
        },
    ];
    let link = Link::from_elements(els, Boundary::ClampedFree).unwrap();
    assert!((link.length() - 0.6).abs() < 1e-15);
    let u = static_cantilever(&link, 1.0, 0.0);
    let lt = 0.6f64;
    let seg = |a: f64, b: f64, ei: f64| ((lt - a).powi(3) - (lt - b).powi(3)) / (3.0 * ei);
    let exact = seg(0.0, 0.3, 2.0) + seg(0.3, 0.4, 0.5) + seg(0.4, 0.6, 2.0);
    assert!((u[6] - exact).abs() < 1e-12 * exact, "{} vs {exact}", u[6]);
}

#[test]
fn point_masses_springs_and_deformation_form_agree_with_assembly() {
    let sec = Section::new(1.5, 0.2).unwrap();
    let mut link = Link::uniform(0.8, sec, 4, Boundary::FreeFree).unwrap();
    link.add_point_mass(4, 0.3, 0.01).unwrap();
    link.add_spring(2, 100.0, 5.0).unwrap();
    let m = link.mass();
    assert!((m.get(8, 8) - (156.0 * 0.2 * 0.2 / 420.0 + 0.3)).abs() < 1e-15);
    assert!((m.get(9, 9) - (4.0 * 0.2 * 0.2f64.powi(3) / 420.0 + 0.01)).abs() < 1e-15);
    // Total translational mass = ρA L + point mass.
    let ones: Vec<f64> = (0..10)
        .map(|d| if d % 2 == 0 { 1.0 } else { 0.0 })
        .collect();
    let mut mo = vec![0.0; 10];
    m.mul_vec(&ones, &mut mo);
    let tm: f64 = ones.iter().zip(&mo).map(|(a, b)| a * b).sum();
    assert!((tm - (0.2 * 0.8 + 0.3)).abs() < 1e-14);
    assert!((link.total_mass() - tm).abs() < 1e-14);
    // energy_form / apply_stiffness equal the assembled K (with the springs).
    let k = link.stiffness();
    let a: Vec<f64> = (0..10).map(|i| (i as f64 * 0.7).sin()).collect();
    let b: Vec<f64> = (0..10).map(|i| (i as f64 * 1.3).cos()).collect();
    let mut kb = vec![0.0; 10];
    k.mul_vec(&b, &mut kb);
    let akb: f64 = a.iter().zip(&kb).map(|(x, y)| x * y).sum();
    assert!((link.energy_form(&a, &b).unwrap() - akb).abs() < 1e-12 * akb.abs().max(1.0));
    let mut kb2 = vec![0.0; 10];
    link.apply_stiffness(&b, &mut kb2).unwrap();
    assert!(link.apply_stiffness(&b[1..], &mut kb2).is_err());
    assert!(link.energy_form(&a, &b[2..]).is_err());
    for (x, y) in kb.iter().zip(&kb2) {
        assert!((x - y).abs() < 1e-10 * k.get(0, 0));
    }
    assert!((k.get(4, 4) - (24.0 * 1.5 / 0.2f64.powi(3) + 100.0)).abs() < 1e-9);
    assert!((k.get(5, 5) - (8.0 * 1.5 / 0.2 + 5.0)).abs() < 1e-9);
}

#[test]
fn interpolate_gives_deflection_slope_and_curvature_of_the_mesh_field() {
    // Nodal values of a global cubic are reproduced exactly between nodes by the element cubics.
    let sec = Section::new(1.0, 1.0).unwrap();
    let link = Link::uniform(1.2, sec, 5, Boundary::ClampedFree).unwrap();
    let p = |x: f64| x * x * (0.4 - 0.3 * x);
    let dp = |x: f64| 0.8 * x - 0.9 * x * x;
    let ddp = |x: f64| 0.8 - 1.8 * x;
    let dofs: Vec<f64> = link.node_x().iter().flat_map(|&x| [p(x), dp(x)]).collect();
    for i in 0..=24 {
        let x = 1.2 * i as f64 / 24.0;
        let (w, dw, ddw) = link.interpolate(&dofs, x).unwrap();
        assert!((w - p(x)).abs() < 1e-14 && (dw - dp(x)).abs() < 1e-13);
        assert!((ddw - ddp(x)).abs() < 1e-12, "x={x}: {ddw} vs {}", ddp(x));
    }
    assert!(matches!(
        link.interpolate(&dofs, 1.3),
        Err(FemError::OutsideLink { .. })
    ));
    assert!(matches!(
        link.interpolate(&dofs, f64::NAN),
        Err(FemError::OutsideLink { .. })
    ));
    assert!(matches!(
        link.interpolate(&dofs[1..], 0.5),
        Err(FemError::WrongLength { .. })
    ));
}

#[test]
fn sections_from_material_and_validation() {
    // docs/design.md §3: I = b h³/12 = 3.375e-11 m⁴, EI ≈ 2.396 N m², ρA ≈ 0.1233 kg/m.
    let s = Section::rectangular(71e9, 2740.0, 0.015, 0.003).unwrap();
    assert!((s.ei() - 71e9 * 3.375e-11).abs() < 1e-12);
    assert!((s.rho_a() - 2740.0 * 0.015 * 0.003).abs() < 1e-15);
    for bad in [0.0, -1.0, f64::NAN, f64::INFINITY] {
        assert!(matches!(
            Section::new(bad, 1.0),
            Err(FemError::InvalidParameter { what: "EI", .. })
        ));
        assert!(Section::new(1.0, bad).is_err());
        assert!(Section::rectangular(bad, 1.0, 1.0, 1.0).is_err());
        assert!(Section::rectangular(1.0, bad, 1.0, 1.0).is_err());
        assert!(Section::rectangular(1.0, 1.0, bad, 1.0).is_err());
        assert!(Section::rectangular(1.0, 1.0, 1.0, bad).is_err());
        assert!(Link::uniform(bad, s, 3, Boundary::ClampedFree).is_err());
        assert!(Section::massless(bad).is_err());
    }
    assert_eq!(
        Link::uniform(1.0, s, 0, Boundary::ClampedFree),
        Err(FemError::NoElements)
    );
    assert_eq!(
        Link::from_elements(vec![], Boundary::ClampedFree),
        Err(FemError::NoElements)
    );
    let bad_el = Element {
        length: -0.1,
        section: s,
    };
    assert!(Link::from_elements(vec![bad_el], Boundary::FreeFree).is_err());
    let mut link = Link::uniform(1.0, s, 3, Boundary::ClampedFree).unwrap();
    assert_eq!(
        link.add_point_mass(4, 1.0, 0.0).err(),
        Some(FemError::NodeOutOfRange {
            node: 4,
            n_nodes: 4
        })
    );
    assert!(link.add_point_mass(3, -1.0, 0.0).is_err());
    assert!(link.add_point_mass(3, 1.0, f64::NAN).is_err());
    assert!(link.add_spring(3, -1.0, 0.0).is_err());
    assert!(link.add_spring(9, 1.0, 0.0).is_err());
    assert_eq!(
        link.set_boundary(Boundary::Dofs(vec![0, 8])).err(),
        Some(FemError::DofOutOfRange { dof: 8, n_dofs: 8 })
    );
    assert!(Link::uniform(1.0, s, 3, Boundary::Dofs(vec![100])).is_err());
    let e = FemError::DofOutOfRange { dof: 8, n_dofs: 8 };
    assert!(e.to_string().contains("DOF 8"));
}

#[test]
fn boundary_names_parse_and_map_to_dofs() {
    let cases = [
        ("clamped-free", vec![0, 1]),
        ("Pinned_Pinned", vec![0, 6]),
        ("clamped pinned", vec![0, 1, 6]),
        ("clamped-clamped", vec![0, 1, 6, 7]),
        ("free-free", vec![]),
        ("pinned-free", vec![0]),
    ];
    for (name, dofs) in cases {
        let b: Boundary = name.parse().unwrap();
        assert_eq!(b.constrained_dofs(4).unwrap(), dofs, "{name}");
        assert_eq!(b.to_string().parse::<Boundary>().unwrap(), b);
    }
    assert!(matches!(
        "clamped-sliding".parse::<Boundary>(),
        Err(FemError::UnknownBoundary(_))
    ));
    assert_eq!(
        Boundary::ClampedFree.constrained_dofs(0),
        Err(FemError::NoElements)
    );
    let custom = Boundary::Dofs(vec![3, 0, 3]);
    assert_eq!(custom.constrained_dofs(4).unwrap(), vec![0, 3]);
    let sec = Section::new(1.0, 1.0).unwrap();
    let link = Link::uniform(1.0, sec, 3, Boundary::ClampedPinned).unwrap();
    assert_eq!(link.free_dofs(), vec![2, 3, 4, 5, 7]);
}
