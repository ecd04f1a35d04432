"""A bounded fuzz suite over every public entry point of the package and the config
parser: adversarial scalars (NaN, infinities, 1e308, 5e-324, negative and 2^64-sized integers,
strings, None), arrays of wrong dtypes and shapes, and plausible values mixed in. For every call
it asserts: no panic (pyo3's PanicException is no FlexkinError), no abort (the process would
die), only the package's exceptions, and finite results. Hangs are bounded by the caps the calls
enforce (mesh size, iterations, simulation work) and by a generous per-example deadline that only
a call running seconds instead of milliseconds can miss.

Budget: ``EXAMPLES`` examples per test (``FLEXKIN_FUZZ_EXAMPLES`` overrides it), derandomised so
that CI runs the same cases every time.
"""

from __future__ import annotations

import math
import os
from collections.abc import Callable, Mapping
from datetime import timedelta
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from hypothesis import HealthCheck, Phase, given, settings
from hypothesis import strategies as st

import flexkin as fk

EXAMPLES = int(os.environ.get("FLEXKIN_FUZZ_EXAMPLES", "400"))
FUZZ = settings(
    max_examples=EXAMPLES,
    deadline=timedelta(seconds=10),
    derandomize=True,
    database=None,
    # No shrinking: a failure is reported as found (shrinking a slow case took minutes).
    phases=[Phase.explicit, Phase.generate],
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much],
)

EDGE_FLOATS = [
    math.nan,
    math.inf,
    -math.inf,
    0.0,
    -0.0,
    5e-324,
    1e-300,
    1e-12,
    1e308,
    -1e308,
    1.7976931348623157e308,
]
EDGE_INTS = [-(2**63), -1, 0, 1, 2, 3, 7, 2**31, 2**62, 2**64 - 1, 2**64, 10**30]


def floats(lo: float, hi: float) -> st.SearchStrategy[Any]:
    """Plausible floats in [lo, hi] mixed with the edge values."""
    return st.one_of(
        st.floats(lo, hi, allow_nan=False, allow_infinity=False),
        st.sampled_from(EDGE_FLOATS),
    )


def ints(lo: int, hi: int) -> st.SearchStrategy[Any]:
    return st.one_of(st.integers(lo, hi), st.sampled_from(EDGE_INTS))


JUNK = st.sampled_from(["x", "", None, b"\xff", [], {}, object()])


def scalar(lo: float, hi: float) -> st.SearchStrategy[Any]:
    """A float argument: mostly plausible, sometimes an edge value or the wrong type."""
    return st.one_of(floats(lo, hi), floats(lo, hi), ints(-3, 3), JUNK)


def integer(lo: int, hi: int) -> st.SearchStrategy[Any]:
    return st.one_of(ints(lo, hi), ints(lo, hi), st.sampled_from([1.5, math.nan]), JUNK)


def arrays(shape: tuple[int, ...], lo: float, hi: float) -> st.SearchStrategy[Any]:
    """An array argument of `shape`: float64 values (plausible or edge), a wrong shape, a wrong
    dtype, or junk."""
    n = int(np.prod(shape))
    good = st.lists(floats(lo, hi), min_size=n, max_size=n).map(
        lambda v: np.array(v, dtype=np.float64).reshape(shape)
    )
    plausible = st.lists(
        st.floats(lo, hi, allow_nan=False, allow_infinity=False), min_size=n, max_size=n
    ).map(lambda v: np.array(v, dtype=np.float64).reshape(shape))
    wrong_shape = st.lists(floats(lo, hi), min_size=0, max_size=7).map(np.array)
    wrong_dtype = st.sampled_from(
        [np.zeros(shape, dtype=np.int64), np.zeros(shape, dtype=np.float32), np.zeros(shape, bool)]
    )
    return st.one_of(plausible, plausible, good, wrong_shape, wrong_dtype, JUNK)


def check_finite(value: Any, where: str) -> None:
    """Every float in a result (numbers, arrays, dicts, tuples, lists) is finite."""
    if isinstance(value, (bool, int, str)) or value is None:
        return
    if isinstance(value, float):
        assert math.isfinite(value), f"{where}: {value}"
    elif isinstance(value, np.ndarray):
        if value.dtype.kind in "fc":
            assert np.all(np.isfinite(value)), f"{where}: {value}"
    elif isinstance(value, Mapping):
        for k, v in value.items():
            check_finite(v, f"{where}[{k!r}]")
    elif isinstance(value, (list, tuple)):
        for i, v in enumerate(value):
            check_finite(v, f"{where}[{i}]")
    elif isinstance(value, np.generic):
        check_finite(value.item(), where)


def call(f: Callable[..., Any], *args: Any, **kwargs: Any) -> Any:
    """Calls `f`: a FlexkinError is fine (returns None), any other exception fails the test,
    a result must be finite."""
    try:
        out = f(*args, **kwargs)
    except fk.FlexkinError as e:
        assert str(e), f"{f}: empty message"
        return None
    check_finite(out, getattr(f, "__qualname__", str(f)))
    return out


PAPER = fk.Delta.paper()


@FUZZ
@given(
    st.tuples(scalar(0.01, 1.0), scalar(0.01, 1.0), scalar(0.01, 2.0), scalar(0.0, 0.5)),
    st.one_of(st.none(), arrays((3,), -7.0, 7.0)),
    scalar(1e-9, 0.9),
)
def test_delta_constructors(dims: tuple[Any, ...], beta: Any, tol: Any) -> None:
    call(fk.Delta, *dims, beta=beta, singular_tolerance=tol)
    call(fk.Delta.paper, singular_tolerance=tol)


@FUZZ
@given(arrays((3,), -4.0, 4.0), arrays((3,), -0.05, 0.05), arrays((3,), -1.0, 1.0))
def test_delta_kinematics(q: Any, delta: Any, p: Any) -> None:
    d = PAPER
    call(d.forward, q)
    call(d.forward_flexible, q, delta)
    call(d.inverse, p)
    call(d.inverse, p, delta, branch="elbow-in")
    call(d.passive_angles, q)
    call(d.passive_angles, q, delta, p)
    call(d.jacobian, q)
    call(d.jacobian, q, delta)
    call(d.jacobian_delta, q, delta)
    call(d.singularity, q, delta)
    call(d.tcp_velocity, q, delta, q, delta)
    call(d.tcp_acceleration, q, delta, q, delta, q, delta)


@FUZZ
@given(
    arrays((3,), -1.0, 1.0),
    arrays((3,), -0.05, 0.05),
    integer(0, 60),
    scalar(1e-14, 1e-3),
)
def test_delta_newton(q: Any, delta: Any, iterations: Any, tol: Any) -> None:
    call(PAPER.forward_flexible_newton, q, delta, max_iterations=iterations, step_tolerance=tol)


@FUZZ
@given(
    st.tuples(scalar(0.01, 2.0), scalar(1e6, 3e11), scalar(10.0, 2e4), scalar(1e-3, 0.1)),
    scalar(1e-4, 0.01),
    integer(1, 40),
    st.one_of(
        st.none(),
        st.sampled_from(["clamped-free", "pinned-pinned", "free-free", "pinned-free", "bad"]),
        st.lists(ints(-2, 90), max_size=4),
    ),
    scalar(0.0, 1.0),
    integer(1, 8),
)
def test_link_model(
    dims: tuple[Any, ...], thickness: Any, n: Any, bc: Any, tip: Any, k: Any
) -> None:
    m = call(fk.LinkModel, *dims, thickness, n, bc=bc, tip_mass=tip)
    call(fk.LinkModel.from_section, dims[0], dims[1], dims[2], n, bc=bc, tip_inertia=tip)
    if m is None:
        return
    call(m.frequencies_hz, k)
    call(m.omega, k)
    call(m.mode_shapes, k, reference=st.sampled_from)  # wrong type on purpose
    call(m.mode_shapes, k, reference="chord")
    call(m.mass_matrix, reduced=True)
    call(m.stiffness_matrix)


LINK = fk.LinkModel(0.4, 71e9, 2740.0, 0.015, 0.003, 12)


@FUZZ
@given(
    st.one_of(integer(1, 3), st.lists(ints(-1, 4), max_size=3)),
    st.one_of(
        st.sampled_from(["tip_slope", "nonsense", ("tip_slope",), ("tip_deflection",)]),
        st.tuples(st.sampled_from(["slope", "deflection", "deflection_at", "strain"]), floats(-1, 20)).map(
            lambda t: (t,)
        ),
    ),
    arrays((1,), -0.1, 0.1),
    arrays((20,), -0.1, 0.1),
)
def test_virtual_sensor(modes: Any, sensors: Any, y: Any, series: Any) -> None:
    s = call(fk.VirtualSensor, LINK, modes=modes, sensors=sensors)
    if s is None:
        return
    call(s.estimate, y, y, y)
    call(s.estimate_batch, series, series, series, nodal=False)


@FUZZ
@given(
    integer(1, 2**20),
    scalar(1.0, 1e5),
    scalar(0.0, 10.0),
    integer(0, 2**64 - 1),
    arrays((8,), -100.0, 100.0),
)
def test_encoder(cpr: Any, rate: Any, noise: Any, seed: Any, angle: Any) -> None:
    e = call(fk.Encoder, cpr, rate, noise_counts=noise, seed=seed)
    if e is None:
        return
    counts = call(e.read, angle)
    call(e.quantise, angle)
    if counts is not None:
        call(e.angle, counts)
    call(fk.Differentiator.for_encoder, e, window=cpr, order=seed, lag=cpr)
    call(fk.ModalObserver.for_encoder, e, [noise, rate], accel_noise=rate, damping=noise)


@FUZZ
@given(
    scalar(1e-7, 0.1),
    scalar(1.0, 1e5),
    integer(2, 16),
    integer(1, 5),
    st.one_of(st.none(), integer(0, 16)),
    integer(0, 3),
    scalar(0.0, 1e4),
    st.lists(ints(-(2**40), 2**40), min_size=0, max_size=40),
)
def test_differentiator(
    q: Any, rate: Any, window: Any, order: Any, lag: Any, d: Any, omega: Any, counts: list[int]
) -> None:
    s = call(fk.Differentiator, q, rate, window=window, order=order, lag=lag)
    if s is None:
        return
    call(s.coefficients, d)
    call(s.response_error, d, omega)
    call(s.bandwidth, d, omega)
    call(s.noise_gains, criterion="worst-case")
    call(s.differentiate, np.array(counts, dtype=np.int64))
    call(fk.required_resolution, omega, s, deflection=q, rate=rate, acceleration=omega)


@FUZZ
@given(
    st.lists(floats(0.0, 200.0), min_size=0, max_size=3),
    scalar(1e-7, 0.1),
    scalar(100.0, 1e5),
    st.one_of(scalar(1e-3, 1e5), st.lists(floats(1e-3, 1e5), max_size=3)),
    st.one_of(st.none(), scalar(0.0, 0.5)),
    scalar(0.0, 5.0),
    st.lists(ints(-(2**30), 2**30), min_size=0, max_size=30),
)
def test_modal_observer(
    freqs: list[float], q: Any, rate: Any, accel: Any, damping: Any, noise: Any, counts: list[int]
) -> None:
    o = call(
        fk.ModalObserver, freqs, q, rate, accel_noise=accel, damping=damping, noise_counts=noise
    )
    if o is None:
        return
    call(o.settling_samples, noise)
    call(o.response_error, 1, rate)
    call(o.noise_gains)
    call(o.differentiate, np.array(counts, dtype=np.int64))
    call(fk.required_resolution, 0.3, o, rate=q)


@FUZZ
@given(
    st.sampled_from(["A", "B", "C", "D", "E", "x"]),
    integer(1, 2),
    st.one_of(st.none(), integer(1, 30)),
    st.one_of(st.none(), scalar(1e-14, 1e-3)),
    arrays((3,), -1.0, 1.0),
    arrays((3,), -1.0, 1.0),
    st.one_of(st.none(), st.sampled_from([1.0, 1e150, 1e308, math.nan])),
)
def test_loop_sensor(
    arrangement: str, modes: Any, iters: Any, tol: Any, q: Any, r: Any, scale: Any
) -> None:
    s = call(
        fk.LoopSensor, arrangement, modes, max_iterations=iters, position_tolerance=tol
    )
    if s is None:
        return
    rates = None if scale is None else {"motor": [scale, -scale, scale]}
    for _ in range(2):  # a warm start after the first cycle
        call(
            s.estimate,
            q,
            platform=r,
            elbow=r,
            tip_slope=r,
            platform_rotation=r,
            rates=rates,
            accelerations=rates,
        )
    call(s.estimate_run, np.tile(q, (3, 1)) if isinstance(q, np.ndarray) else q, tip_slope=r)


CONFIG_KEYS = [
    "duration",
    "dt",
    "substeps",
    "nodes",
    "segments",
    "sample_rate",
    "damping_ratio",
    "encoder_counts_per_rev",
    "link.length",
    "link.youngs_modulus",
    "gravity",
    "amplitude",
    "frequency_hz",
    "pgs_iterations",
    "geometry.base_radius",
    "unknown_key",
]


@FUZZ
@given(
    st.sampled_from(["paper", "hub", "cantilever"]),
    st.dictionaries(
        st.sampled_from(CONFIG_KEYS),
        st.one_of(scalar(1e-6, 1e4), integer(0, 10**6), st.booleans(), st.lists(floats(0, 1))),
        max_size=4,
    ),
)
def test_config_parser(preset: str, overrides: dict[str, Any]) -> None:
    call(fk.validate_config, preset, **overrides)
    call(fk.validate_config, dict(call(fk.preset, preset) or {}, **overrides))


@FUZZ
@given(
    st.one_of(
        st.text(max_size=60),
        st.binary(max_size=60).map(lambda b: b.decode("latin-1")),
        st.sampled_from(
            [
                'scenario = "hub"\nduration = nan\n',
                'scenario = "hub"\nnodes = -1\n',
                'scenario = "hub"\nsubsteps = 18446744073709551616\n',
                'scenario = "delta"\n[geometry]\nbase_radius = 1e308\n',
                "[[[",
            ]
        ),
    ),
    st.sampled_from([".toml", ".json"]),
    st.booleans(),
)
def test_config_files(tmp_path_factory: pytest.TempPathFactory, text: str, suffix: str, override: bool) -> None:
    path = tmp_path_factory.mktemp("cfg") / f"c{suffix}"
    path.write_text(text, encoding="utf-8", errors="surrogateescape")
    kwargs = {"duration": 0.01} if override else {}
    call(fk.validate_config, str(path), **kwargs)
    call(fk.validate_config, path)


@settings(FUZZ, max_examples=max(5, EXAMPLES // 30))
@given(
    st.dictionaries(
        st.sampled_from(["duration", "segments", "dt", "nodes", "substeps"]),
        st.one_of(scalar(1e-4, 0.01), integer(0, 5)),
        max_size=3,
    )
)
def test_simulate(overrides: dict[str, Any]) -> None:
    overrides.setdefault("duration", 0.002)
    call(fk.simulate, "hub", progress=False, **overrides)


@FUZZ
@given(
    st.text(max_size=12),
    st.lists(st.sampled_from(["t", "x", "l1_a", "l2_a", "tcp_x"]), min_size=1, max_size=4),
)
def test_record_save_and_load(tmp_path_factory: pytest.TempPathFactory, stem: str, names: list[str]) -> None:
    out = tmp_path_factory.mktemp("rec")
    rec = call(fk.Record, names, np.zeros((2, len(names))), {})
    if rec is None:
        return  # duplicate names
    saved = call(rec.save, out, stem=stem)
    if saved is not None:
        back = call(fk.load_run, out, stem=stem)
        assert back is not None and back.columns == rec.columns
        assert Path(saved[0]).parent == out
