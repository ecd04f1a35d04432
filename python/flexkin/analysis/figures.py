"""The paper's figures (Bengoa et al. 2017, Fig. 8, 10–13) drawn with matplotlib.

Every function takes plain float64 arrays and an output path, writes a PNG atomically (a
temporary file in the same directory, then a rename, so an interrupted run never leaves a file
that looks complete) and returns the path. They use matplotlib's object API on the Agg canvas,
so they work headless whatever ``MPLBACKEND`` says and never open a window.

Shapes: ``t`` (samples,) in s; per-link series (samples, links) or (samples,); TCP series
(samples, 3) in m, world frame.
"""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

import numpy as np
import numpy.typing as npt
from matplotlib.axes import Axes
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

FloatArray = npt.NDArray[np.float64]

AXES = ("x", "y", "z")


def _as_2d(name: str, a: npt.ArrayLike, samples: int) -> FloatArray:
    arr = np.asarray(a, dtype=np.float64)
    if arr.ndim == 1:
        arr = arr[:, None]
    if arr.ndim != 2 or arr.shape[0] != samples:
        raise ValueError(f"{name} must have shape ({samples},) or ({samples}, k), got {arr.shape}")
    return arr


def _time(t: npt.ArrayLike) -> FloatArray:
    arr = np.asarray(t, dtype=np.float64)
    if arr.ndim != 1 or arr.size < 2:
        raise ValueError(f"t must have shape (samples,) with samples >= 2, got {arr.shape}")
    return arr


def save_figure_atomic(fig: Figure, path: str | os.PathLike[str], dpi: int = 120) -> Path:
    """Writes ``fig`` as PNG to ``path`` via a temporary file and ``os.replace``."""
    out = Path(path)
    out.parent.mkdir(parents=True, exist_ok=True)
    FigureCanvasAgg(fig)
    fd, tmp = tempfile.mkstemp(prefix=f".{out.name}.", suffix=".tmp", dir=out.parent)
    try:
        with os.fdopen(fd, "wb") as f:
            fig.savefig(f, format="png", dpi=dpi)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, out)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise
    return out


def _grid(rows: int, cols: int = 1, height: float = 2.2) -> tuple[Figure, list[Axes]]:
    fig = Figure(figsize=(8.0, 0.8 + height * rows), layout="constrained")
    axes = [fig.add_subplot(rows, cols, i + 1) for i in range(rows * cols)]
    return fig, axes


def plot_tcp_trajectory(
    t: npt.ArrayLike,
    tcp: npt.ArrayLike,
    path: str | os.PathLike[str],
    tcp_estimate: npt.ArrayLike | None = None,
) -> Path:
    """Fig. 8: the TCP trajectory, in 3-D and as x, y, z against time (m, world frame).

    Args:
        t: sample times, s, (samples,).
        tcp: reference TCP, m, (samples, 3).
        path: output PNG.
        tcp_estimate: optional estimated TCP, m, (samples, 3), drawn dashed.
    """
    tt = _time(t)
    p = _as_2d("tcp", tcp, tt.size)
    est = None if tcp_estimate is None else _as_2d("tcp_estimate", tcp_estimate, tt.size)
    fig = Figure(figsize=(12.0, 6.0), layout="constrained")
    gs = fig.add_gridspec(3, 2, width_ratios=[1.1, 1.0], wspace=0.08)
    ax3 = fig.add_subplot(gs[:, 0], projection="3d")
    ax3.plot(p[:, 0], p[:, 1], p[:, 2], lw=0.8, label="reference")
    if est is not None:
        ax3.plot(est[:, 0], est[:, 1], est[:, 2], "--", lw=0.8, label="estimate")
    ax3.set_xlabel("x [m]")
    ax3.set_ylabel("y [m]")
    ax3.set_zlabel("z [m]", labelpad=8)
    ax3.set_title("TCP trajectory (Fig. 8)")
    ax3.legend(loc="upper left")
    for k in range(3):
        ax = fig.add_subplot(gs[k, 1])
        ax.plot(tt, p[:, k], lw=0.8, label="reference")
        if est is not None:
            ax.plot(tt, est[:, k], "--", lw=0.8, label="estimate")
        ax.set_ylabel(f"TCP {AXES[k]} [m]")
        ax.grid(True, alpha=0.3)
        if k == 2:
            ax.set_xlabel("t [s]")
    return save_figure_atomic(fig, path)


def plot_tip_deflection(
    t: npt.ArrayLike,
    reference: npt.ArrayLike,
    estimate: npt.ArrayLike,
    path: str | os.PathLike[str],
) -> Path:
    """Fig. 10: tip deflection of each link, estimate against reference, and the error (mm).

    Args:
        t: sample times, s, (samples,).
        reference: reference tip deflection δ, m, (samples, links) or (samples,).
        estimate: virtual-sensor estimate δ̂, m, same shape.
        path: output PNG.
    """
    tt = _time(t)
    ref = _as_2d("reference", reference, tt.size)
    est = _as_2d("estimate", estimate, tt.size)
    if est.shape != ref.shape:
        raise ValueError(f"estimate shape {est.shape} differs from reference {ref.shape}")
    links = ref.shape[1]
    fig, axes = _grid(links, 2)
    for i in range(links):
        a, b = axes[2 * i], axes[2 * i + 1]
        a.plot(tt, 1e3 * ref[:, i], lw=0.9, label="reference")
        a.plot(tt, 1e3 * est[:, i], "--", lw=0.9, label="estimate")
        a.set_ylabel(f"link {i + 1} δ [mm]")
        b.plot(tt, 1e3 * (est[:, i] - ref[:, i]), lw=0.8, color="C3")
        b.set_ylabel("δ̂ − δ [mm]")
        for ax in (a, b):
            ax.grid(True, alpha=0.3)
    axes[0].legend(loc="upper right")
    axes[0].set_title("Tip deflection (Fig. 10)")
    axes[1].set_title("Estimation error")
    axes[-2].set_xlabel("t [s]")
    axes[-1].set_xlabel("t [s]")
    return save_figure_atomic(fig, path)


def plot_rate_acc_errors(
    t: npt.ArrayLike,
    rate_reference: npt.ArrayLike,
    rate_estimate: npt.ArrayLike,
    acc_reference: npt.ArrayLike,
    acc_estimate: npt.ArrayLike,
    path: str | os.PathLike[str],
) -> Path:
    """Fig. 11: errors of the estimated tip deflection velocity (m/s) and acceleration (m/s²).

    All series (samples, links) or (samples,); each panel also states the error as a percentage
    of the reference's peak magnitude (the metric of docs/design.md §5).
    """
    tt = _time(t)
    vr = _as_2d("rate_reference", rate_reference, tt.size)
    ve = _as_2d("rate_estimate", rate_estimate, tt.size)
    ar = _as_2d("acc_reference", acc_reference, tt.size)
    ae = _as_2d("acc_estimate", acc_estimate, tt.size)
    for name, x in (("rate_estimate", ve), ("acc_reference", ar), ("acc_estimate", ae)):
        if x.shape != vr.shape:
            raise ValueError(f"{name} shape {x.shape} differs from rate_reference {vr.shape}")
    fig, axes = _grid(2)
    for ax, ref, est, label, unit in (
        (axes[0], vr, ve, "velocity error", "m/s"),
        (axes[1], ar, ae, "acceleration error", "m/s²"),
    ):
        for i in range(ref.shape[1]):
            err = est[:, i] - ref[:, i]
            peak = float(np.max(np.abs(ref[:, i])))
            rel = 100.0 * float(np.max(np.abs(err))) / peak if peak > 0 else float("nan")
            ax.plot(tt, err, lw=0.8, label=f"link {i + 1}: max {np.max(np.abs(err)):.3g} {unit} ({rel:.2f}%)")
        ax.set_ylabel(f"{label} [{unit}]")
        ax.grid(True, alpha=0.3)
        ax.legend(loc="upper right", fontsize="small")
    axes[0].set_title("Tip deflection velocity and acceleration errors (Fig. 11)")
    axes[1].set_xlabel("t [s]")
    return save_figure_atomic(fig, path)


def plot_tcp_estimate(
    t: npt.ArrayLike,
    tcp_reference: npt.ArrayLike,
    tcp_estimate: npt.ArrayLike,
    path: str | os.PathLike[str],
) -> Path:
    """Fig. 12: estimated TCP x, y, z against the reference (m, world frame), (samples, 3)."""
    tt = _time(t)
    ref = _as_2d("tcp_reference", tcp_reference, tt.size)
    est = _as_2d("tcp_estimate", tcp_estimate, tt.size)
    fig, axes = _grid(3)
    for k in range(3):
        axes[k].plot(tt, ref[:, k], lw=0.9, label="reference")
        axes[k].plot(tt, est[:, k], "--", lw=0.9, label="estimate")
        axes[k].set_ylabel(f"TCP {AXES[k]} [m]")
        axes[k].grid(True, alpha=0.3)
    axes[0].legend(loc="upper right")
    axes[0].set_title("TCP position, estimate vs reference (Fig. 12)")
    axes[2].set_xlabel("t [s]")
    return save_figure_atomic(fig, path)


def plot_tcp_error(
    t: npt.ArrayLike,
    tcp_reference: npt.ArrayLike,
    tcp_estimate: npt.ArrayLike,
    path: str | os.PathLike[str],
) -> Path:
    """Fig. 13: TCP estimation error per axis (m), with max |error| and its percentage of the
    axis's range of motion (docs/design.md §5)."""
    tt = _time(t)
    ref = _as_2d("tcp_reference", tcp_reference, tt.size)
    est = _as_2d("tcp_estimate", tcp_estimate, tt.size)
    fig, axes = _grid(3)
    for k in range(3):
        err = est[:, k] - ref[:, k]
        rng = float(np.max(ref[:, k]) - np.min(ref[:, k]))
        mx = float(np.max(np.abs(err)))
        rel = 100.0 * mx / rng if rng > 0 else float("nan")
        axes[k].plot(tt, err, lw=0.8, color="C3")
        axes[k].set_ylabel(f"{AXES[k]} error [m]")
        axes[k].set_title(f"max |error| {mx:.3g} m = {rel:.3g}% of range {rng:.3g} m", fontsize="small")
        axes[k].grid(True, alpha=0.3)
    axes[2].set_xlabel("t [s]")
    fig.suptitle("TCP estimation error (Fig. 13)")
    return save_figure_atomic(fig, path)
