"""flexkin.LinkModel against independent truth: scipy's generalised eigensolver on the same
matrices, analytic Euler–Bernoulli frequencies, the paper's platen (docs/design.md §2)."""

import math

import numpy as np
import pytest
import scipy.linalg

import flexkin

PLATEN = dict(length=0.4, youngs_modulus=71e9, density=2740.0, width=0.015, thickness=0.003)
BETA_L = [1.87510407, 4.69409113, 7.85475744]  # clamped-free


def platen(n: int = 3, bc: str = "clamped-free", **kw: float) -> flexkin.LinkModel:
    return flexkin.LinkModel(n_elements=n, bc=bc, **PLATEN, **kw)


def test_paper_platen_frequencies() -> None:
    f = platen().frequencies_hz(2)
    assert f.shape == (2,) and f.dtype == np.float64
    # docs/design.md §2: f1 ≈ 15.42 Hz; 3-element f2 ≈ 96.94 Hz (paper Table 2 prints these).
    np.testing.assert_allclose(f, [15.42, 96.94], atol=0.01)


def test_section_properties() -> None:
    m = platen()
    assert m.ei == pytest.approx(71e9 * 0.015 * 0.003**3 / 12, rel=1e-15)
    assert m.rho_a == pytest.approx(2740 * 0.015 * 0.003, rel=1e-15)
    assert m.total_mass == pytest.approx(m.rho_a * 0.4, rel=1e-14)
    np.testing.assert_allclose(m.node_x, [0, 0.4 / 3, 0.8 / 3, 0.4], rtol=1e-15)
    assert (m.n_nodes, m.n_dofs, m.bc) == (4, 8, "clamped-free")
    assert m.constrained_dofs == [0, 1] and m.free_dofs == list(range(2, 8))


@pytest.mark.parametrize("bc", ["clamped-free", "pinned-pinned", "clamped-pinned", "clamped-clamped"])
@pytest.mark.parametrize("n", [3, 8])
def test_frequencies_and_shapes_match_scipy_eigh(bc: str, n: int) -> None:
    m = platen(n, bc, tip_mass=0.02, tip_inertia=1e-5)
    k_red, m_red = m.stiffness_matrix(reduced=True), m.mass_matrix(reduced=True)
    np.testing.assert_array_equal(k_red, k_red.T)
    w2, vecs = scipy.linalg.eigh(k_red, m_red)
    kk = min(4, len(m.free_dofs))
    f_scipy = np.sqrt(w2[:kk]) / (2 * math.pi)
    np.testing.assert_allclose(m.frequencies_hz(kk), f_scipy, rtol=1e-9)
    # Mode shapes: M-orthonormal with the full mass matrix, constrained DOFs zero, and each
    # the same vector as scipy's up to sign.
    shapes = m.mode_shapes(kk)
    assert shapes.shape == (kk, n + 1, 2)
    x = shapes.reshape(kk, -1).T  # (n_dofs, k), DOF 2j deflection, 2j+1 slope
    np.testing.assert_allclose(x.T @ m.mass_matrix() @ x, np.eye(kk), atol=1e-10)
    np.testing.assert_array_equal(x[m.constrained_dofs], 0.0)
    for r in range(kk):
        ours = x[m.free_dofs, r]
        theirs = vecs[:, r]
        sign = np.sign(ours @ m_red @ theirs)
        np.testing.assert_allclose(ours, sign * theirs, atol=1e-8 * np.max(np.abs(theirs)))
    # Omega is 2π f.
    np.testing.assert_allclose(m.omega(kk), 2 * math.pi * m.frequencies_hz(kk), rtol=1e-15)


def test_matrices_are_assembled_from_element_matrices() -> None:
    # One element: the textbook Hermite matrices (docs/design.md §2, corrected eq. 16, 21–23).
    ei, rho_a, length = 2.0, 0.5, 0.8
    m = flexkin.LinkModel.from_section(length, ei, rho_a, 1, "free-free")
    l = length
    k_ref = ei / l**3 * np.array(
        [[12, 6 * l, -12, 6 * l], [6 * l, 4 * l * l, -6 * l, 2 * l * l], [-12, -6 * l, 12, -6 * l], [6 * l, 2 * l * l, -6 * l, 4 * l * l]]
    )
    m_ref = rho_a * l / 420 * np.array(
        [[156, 22 * l, 54, -13 * l], [22 * l, 4 * l * l, 13 * l, -3 * l * l], [54, 13 * l, 156, -22 * l], [-13 * l, -3 * l * l, -22 * l, 4 * l * l]]
    )
    np.testing.assert_allclose(m.stiffness_matrix(), k_ref, rtol=1e-14)
    np.testing.assert_allclose(m.mass_matrix(), m_ref, rtol=1e-14)
    # Free-free: two rigid-body modes at exactly 0 Hz.
    np.testing.assert_array_equal(m.frequencies_hz(2), [0.0, 0.0])


def test_converges_to_analytic_cantilever() -> None:
    ei, rho_a, length = 2.39625, 0.1233, 0.4
    exact = np.array([b**2 for b in BETA_L]) * math.sqrt(ei / (rho_a * length**4)) / (2 * math.pi)
    errors = []
    for n in (3, 6, 12):
        f = flexkin.LinkModel.from_section(length, ei, rho_a, n).frequencies_hz(3)
        errors.append(np.abs(f / exact - 1))
    # 3 elements: f1 +0.010%, f2 +0.33%, f3 +1.25% (docs/design.md §2's "first three within 0.3%"
    # holds for f1 only; f2 = 96.94 vs 96.6 Hz is the paper's own 0.35%).
    assert np.all(errors[0] < [2e-4, 4e-3, 1.5e-2])
    assert np.all(errors[1] < errors[0]) and np.all(errors[2] < errors[1])


def test_global_assembly_matches_numpy_assembly() -> None:
    # Independent assembly of the textbook Hermite matrices in numpy, clamped root removed.
    n, length, ei, rho_a = 5, 0.4, 2.39625, 0.1233
    l = length / n
    ke = ei / l**3 * np.array(
        [[12, 6 * l, -12, 6 * l], [6 * l, 4 * l * l, -6 * l, 2 * l * l], [-12, -6 * l, 12, -6 * l], [6 * l, 2 * l * l, -6 * l, 4 * l * l]]
    )
    me = rho_a * l / 420 * np.array(
        [[156, 22 * l, 54, -13 * l], [22 * l, 4 * l * l, 13 * l, -3 * l * l], [54, 13 * l, 156, -22 * l], [-13 * l, -3 * l * l, -22 * l, 4 * l * l]]
    )
    kg = np.zeros((2 * n + 2, 2 * n + 2))
    mg = np.zeros_like(kg)
    for e in range(n):
        kg[2 * e : 2 * e + 4, 2 * e : 2 * e + 4] += ke
        mg[2 * e : 2 * e + 4, 2 * e : 2 * e + 4] += me
    m = flexkin.LinkModel.from_section(length, ei, rho_a, n)
    np.testing.assert_allclose(m.stiffness_matrix(), kg, rtol=1e-13, atol=1e-12 * np.max(kg))
    np.testing.assert_allclose(m.mass_matrix(), mg, rtol=1e-13, atol=1e-15)
    w2 = scipy.linalg.eigh(kg[2:, 2:], mg[2:, 2:], eigvals_only=True)
    np.testing.assert_allclose(m.frequencies_hz(5), np.sqrt(w2[:5]) / (2 * math.pi), rtol=1e-9)


def test_tip_mass_lowers_f1() -> None:
    # A third of the platform on the tip (docs/design.md §6) roughly halves f1.
    f0 = platen(10).frequencies_hz(1)[0]
    f1 = platen(10, tip_mass=0.0426).frequencies_hz(1)[0]
    # Rayleigh estimate with the tip mass: f ≈ f0 / sqrt(1 + m_tip / (0.2427 m_link)).
    m_link = 0.1233 * 0.4
    assert f1 == pytest.approx(f0 / math.sqrt(1 + 0.0426 / (0.2427 * m_link)), rel=0.02)


def test_mode_shape_reference_lines() -> None:
    # Pinned-pinned first mode seen from the root tangent: tip deflection / tip slope = L/2
    # (docs/design.md §6), vs the clamped-free 0.7265 L.
    pp = platen(20, "pinned-pinned").mode_shapes(1, reference="root-tangent")[0]
    assert pp[-1, 0] / pp[-1, 1] == pytest.approx(0.2, rel=1e-3)
    np.testing.assert_allclose(pp[0], 0.0, atol=1e-15)
    cf = platen(3).mode_shapes(1)[0]
    assert cf[-1, 0] / cf[-1, 1] == pytest.approx(0.7265 * 0.4, rel=1e-3)
    np.testing.assert_array_equal(platen(3).mode_shapes(1, reference="root-tangent"), platen(3).mode_shapes(1))


def test_custom_dofs_bc() -> None:
    a = platen(3, "clamped-free")
    b = flexkin.LinkModel(n_elements=3, bc=[0, 1], **PLATEN)
    np.testing.assert_array_equal(a.frequencies_hz(3), b.frequencies_hz(3))


@pytest.mark.parametrize(
    "kw, name",
    [
        ({"length": -0.4}, "length"),
        ({"youngs_modulus": 0.0}, "youngs_modulus"),
        ({"density": float("nan")}, "density"),
        ({"width": float("inf")}, "width"),
        ({"thickness": -1.0}, "thickness"),
        ({"tip_mass": -0.1}, "tip_mass"),
        ({"tip_inertia": float("nan")}, "tip_inertia"),
        ({"n_elements": 0}, "n_elements"),
        ({"bc": "wobbly-free"}, "bc"),
        ({"bc": [0, 99]}, "DOF 99"),
    ],
)
def test_invalid_parameters_name_themselves(kw: dict[str, object], name: str) -> None:
    args: dict[str, object] = dict(PLATEN, n_elements=3, bc="clamped-free")
    args.update(kw)
    with pytest.raises(flexkin.InvalidParameterError, match=name):
        flexkin.LinkModel(**args)  # type: ignore[arg-type]


def test_invalid_section_and_mode_count() -> None:
    with pytest.raises(flexkin.InvalidParameterError, match="ei"):
        flexkin.LinkModel.from_section(0.4, -1.0, 0.1, 3)
    with pytest.raises(flexkin.InvalidParameterError, match="rho_a"):
        flexkin.LinkModel.from_section(0.4, 1.0, 0.0, 3)
    with pytest.raises(flexkin.InvalidParameterError, match=r"'k'.*1\.\.=6"):
        platen().frequencies_hz(7)
    with pytest.raises(flexkin.InvalidParameterError, match="'k'"):
        platen().mode_shapes(0)
    with pytest.raises(flexkin.InvalidParameterError, match="reference"):
        platen().mode_shapes(1, reference="sideways")
