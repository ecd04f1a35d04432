"""The error hierarchy, and that bad arguments raise FlexkinError subclasses naming them."""

import numpy as np
import pytest

import flexkin

ARG_ERRORS = [
    flexkin.InvalidParameterError,
    flexkin.ShapeError,
    flexkin.DtypeError,
    flexkin.NonFiniteError,
    flexkin.UnreachableError,
    flexkin.SingularError,
]


@pytest.mark.parametrize("cls", ARG_ERRORS)
def test_argument_errors_are_value_errors(cls: type) -> None:
    assert issubclass(cls, flexkin.FlexkinError)
    assert issubclass(cls, ValueError)
    assert cls.__module__ == "flexkin"


@pytest.mark.parametrize("cls", [flexkin.ConvergenceError, flexkin.SimulationError])
def test_runtime_errors(cls: type) -> None:
    assert issubclass(cls, flexkin.FlexkinError)
    assert issubclass(cls, RuntimeError)
    assert not issubclass(cls, ValueError)


def test_dtype_error_is_also_type_error() -> None:
    assert issubclass(flexkin.DtypeError, TypeError)


@pytest.fixture(scope="module")
def delta() -> flexkin.Delta:
    return flexkin.Delta.paper()


@pytest.mark.parametrize(
    "bad",
    [
        np.zeros(3, dtype=np.int64),
        np.zeros(3, dtype=np.float32),
        np.zeros(3, dtype=bool),
        np.zeros(3, dtype=np.complex128),
        np.array([0.0, 0.0, 0.0], dtype=object),
    ],
    ids=["int64", "float32", "bool", "complex", "object"],
)
def test_wrong_dtype_names_the_argument(delta: flexkin.Delta, bad: np.ndarray) -> None:
    with pytest.raises(flexkin.DtypeError, match=r"argument 'q' must be a float64 array"):
        delta.forward(bad)


def test_not_numbers_names_the_argument(delta: flexkin.Delta) -> None:
    with pytest.raises(flexkin.DtypeError, match=r"argument 'p'"):
        delta.inverse(["a", "b", "c"])
    with pytest.raises(flexkin.DtypeError, match=r"argument 'delta'"):
        delta.forward_flexible(np.zeros(3), {"x": 1})  # type: ignore[arg-type]


def test_sequences_are_converted(delta: flexkin.Delta) -> None:
    np.testing.assert_array_equal(delta.forward([0, 0, 0]), delta.forward(np.zeros(3)))
    np.testing.assert_array_equal(delta.forward((0.1, 0.2, 0.3)), delta.forward(np.array([0.1, 0.2, 0.3])))


def test_non_contiguous_input_is_accepted(delta: flexkin.Delta) -> None:
    q = np.random.default_rng(1).uniform(-0.3, 0.3, size=(50, 6))
    strided = q[:, ::2]
    assert not strided.flags.c_contiguous
    np.testing.assert_array_equal(delta.forward(strided), delta.forward(np.ascontiguousarray(strided)))
    fortran = np.asfortranarray(q[:, :3])
    np.testing.assert_array_equal(delta.forward(fortran), delta.forward(np.ascontiguousarray(fortran)))


@pytest.mark.parametrize("shape", [(2,), (4,), (2, 2), (5, 4), (2, 3, 3), ()])
def test_wrong_shape_names_the_argument(delta: flexkin.Delta, shape: tuple[int, ...]) -> None:
    with pytest.raises(flexkin.ShapeError, match=r"argument 'q' must have shape \(3,\) or \(N, 3\)"):
        delta.forward(np.zeros(shape))


def test_mismatched_batches_name_both(delta: flexkin.Delta) -> None:
    with pytest.raises(flexkin.ShapeError, match=r"'q' and 'delta'"):
        delta.forward_flexible(np.zeros((4, 3)), np.zeros((5, 3)))


@pytest.mark.parametrize("value", [np.nan, np.inf, -np.inf])
def test_non_finite_names_the_argument_and_index(delta: flexkin.Delta, value: float) -> None:
    q = np.zeros((3, 3))
    q[1, 2] = value
    with pytest.raises(flexkin.NonFiniteError, match=r"argument 'q' .* flat index 5"):
        delta.forward(q)
    d = np.zeros(3)
    d[0] = value
    with pytest.raises(flexkin.NonFiniteError, match=r"argument 'delta'"):
        delta.forward_flexible(np.zeros(3), d)
    with pytest.raises(flexkin.NonFiniteError, match=r"argument 'qdot'"):
        delta.tcp_velocity(np.zeros(3), d)


@pytest.mark.parametrize(
    "kwargs, name",
    [
        ({"base_radius": -0.1}, "base_radius"),
        ({"upper_arm": 0.0}, "upper_arm"),
        ({"lower_arm": float("nan")}, "lower_arm"),
        ({"platform_radius": float("inf")}, "platform_radius"),
        ({"beta": [0.0, 0.0, 1.0]}, "beta"),
        ({"singular_tolerance": 2.0}, "singular_tolerance"),
    ],
)
def test_invalid_geometry_names_the_parameter(kwargs: dict[str, object], name: str) -> None:
    args: dict[str, object] = dict(base_radius=0.1, upper_arm=0.15, lower_arm=0.4, platform_radius=0.04)
    args.update(kwargs)
    with pytest.raises(flexkin.InvalidParameterError, match=name):
        flexkin.Delta(**args)  # type: ignore[arg-type]


def test_unreachable_names_the_row_and_arm(delta: flexkin.Delta) -> None:
    p = np.array([[0.0, 0.0, -0.3], [0.0, 0.0, -0.3], [0.0, 0.0, -2.0]])
    with pytest.raises(flexkin.UnreachableError, match=r"Delta\.inverse: row 2: .*arm 0"):
        delta.inverse(p)
    short = flexkin.Delta(0.1, 0.15, 0.05, 0.04)  # lower links too short to meet
    with pytest.raises(flexkin.UnreachableError, match=r"Delta\.forward_flexible: no assembly"):
        short.forward_flexible(np.zeros(3), np.zeros(3))


def test_bad_branch_and_newton_options(delta: flexkin.Delta) -> None:
    with pytest.raises(flexkin.InvalidParameterError, match="branch"):
        delta.inverse(np.array([0.0, 0.0, -0.3]), branch="sideways")
    with pytest.raises(flexkin.InvalidParameterError, match="step_tolerance"):
        delta.forward_flexible_newton(np.zeros(3), np.zeros(3), step_tolerance=-1.0)
    with pytest.raises(flexkin.InvalidParameterError, match="max_iterations"):
        delta.forward_flexible_newton(np.zeros(3), np.zeros(3), max_iterations=0)
    with pytest.raises(flexkin.ConvergenceError):
        delta.forward_flexible_newton(np.zeros(3), np.full(3, 0.05), max_iterations=1, step_tolerance=1e-300)
