#!/usr/bin/env python3
"""Side-by-side baselines for BENCHMARKS.md, every ratio measured in this one run.

1. Modal analysis of the paper platen (docs/design.md §3: AW5083, 0.400 x 0.015 x 0.003 m,
   clamped-free), n = 3, 10, 100, 1000 Hermite elements, first 5 modes:
   ``scipy.linalg.eigh(K, M)`` (dense, all modes, and ``subset_by_index`` for 5),
   ``scipy.sparse.linalg.eigsh`` (shift-invert about 0, 5 modes), and flexkin's Python API on
   the same link (``flexkin.LinkModel(...).omega(5)``) when the package is importable.
   K and M are assembled here from the textbook element matrices (independent of the Rust
   code); flexkin's own ``stiffness_matrix``/``mass_matrix`` are compared with them when present.
2. The estimator (paper eq. 3-4, one mode, tip slope -> nodal DOFs through the gain column
   ``G = X_1 / X_1[tip slope]``) for 10^6 samples x 3 links with rates and accelerations:
   plain numpy per sample, numpy vectorised, and ``flexkin.VirtualSensor.estimate_batch``.

Run from the repository root:  python3 benches/python/compare.py [--quick]
Prints a Markdown table; machine, load and the BLAS kernel in use come first.
"""

from __future__ import annotations

import argparse
import os
import platform
import statistics
import sys
import time

import numpy as np
import scipy
import scipy.linalg
import scipy.sparse
import scipy.sparse.linalg

try:
    import flexkin  # type: ignore[import-not-found]
except ImportError:  # the Python package is optional for this script
    flexkin = None

E, RHO, B, H, L = 71e9, 2740.0, 0.015, 0.003, 0.400
EI = E * B * H**3 / 12.0
RHO_A = RHO * B * H
# Euler-Bernoulli clamped-free ω1 = (β1 L)² √(EI / (ρA L⁴)), β1 L = 1.87510407 (rad/s).
W1_EXACT = 1.87510407**2 * np.sqrt(EI / (RHO_A * L**4))


def machine() -> str:
    cpu = "unknown"
    with open("/proc/cpuinfo", encoding="utf-8") as f:
        for line in f:
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    try:
        from threadpoolctl import threadpool_info

        blas = "; ".join(
            f"{i.get('internal_api')} {i.get('version')} core={i.get('architecture')} "
            f"threads={i.get('num_threads')}"
            for i in threadpool_info()
            if i.get("user_api") == "blas"
        )
    except ImportError:
        blas = "threadpoolctl not installed"
    env = {k: os.environ.get(k) for k in ("OPENBLAS_CORETYPE", "OPENBLAS_L2_SIZE")}
    return (
        f"CPU: {cpu}, {os.cpu_count()} cores; load {os.getloadavg()[0]:.2f}; "
        f"python {platform.python_version()}, numpy {np.__version__}, scipy {scipy.__version__}; "
        f"BLAS: {blas}; env {env}"
    )


def assemble(n: int):
    """Reduced sparse K, M of a uniform clamped-free Hermite beam, n elements (DOFs 0, 1 removed)."""
    le = L / n
    k = EI / le**3 * np.array(
        [
            [12, 6 * le, -12, 6 * le],
            [6 * le, 4 * le**2, -6 * le, 2 * le**2],
            [-12, -6 * le, 12, -6 * le],
            [6 * le, 2 * le**2, -6 * le, 4 * le**2],
        ]
    )
    m = RHO_A * le / 420.0 * np.array(
        [
            [156, 22 * le, 54, -13 * le],
            [22 * le, 4 * le**2, 13 * le, -3 * le**2],
            [54, 13 * le, 156, -22 * le],
            [-13 * le, -3 * le**2, -22 * le, 4 * le**2],
        ]
    )
    nd = 2 * (n + 1)
    rows, cols = np.meshgrid(np.arange(4), np.arange(4), indexing="ij")
    base = 2 * np.arange(n)[:, None, None]
    r = (base + rows).ravel()
    c = (base + cols).ravel()
    kg = scipy.sparse.coo_matrix((np.tile(k.ravel(), n), (r, c)), shape=(nd, nd)).tocsc()
    mg = scipy.sparse.coo_matrix((np.tile(m.ravel(), n), (r, c)), shape=(nd, nd)).tocsc()
    return kg[2:, 2:], mg[2:, 2:]


def timeit(fn, min_time: float, max_reps: int = 1000) -> float:
    """Median wall time of one call in s (at least 3 calls, until min_time has passed)."""
    fn()  # warm-up
    times = []
    start = time.perf_counter()
    while len(times) < 3 or (time.perf_counter() - start < min_time and len(times) < max_reps):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def timeit_blas(fn, min_time: float, max_reps: int = 1000) -> float:
    """As :func:`timeit`, the better of OpenBLAS on all cores and on one thread: on a loaded
    machine OpenBLAS's spinning worker threads can slow it by orders of magnitude."""
    try:
        from threadpoolctl import threadpool_limits
    except ImportError:
        return timeit(fn, min_time, max_reps)
    t_multi = timeit(fn, min_time, max_reps)
    with threadpool_limits(limits=1, user_api="blas"):
        t_one = timeit(fn, min_time, max_reps)
    return min(t_multi, t_one)


def fmt(t: float) -> str:
    if t != t:
        return "-"
    for unit, s in (("s", 1.0), ("ms", 1e-3), ("µs", 1e-6), ("ns", 1e-9)):
        if t >= s:
            return f"{t / s:.3g} {unit}"
    return f"{t:.3g} s"


def criterion_median(group: str, bench: str, n: int) -> float | None:
    """Median (s) of a criterion result under target/criterion, if `cargo bench` wrote one."""
    import json

    path = os.path.join("target", "criterion", group, bench, str(n), "new", "estimates.json")
    try:
        with open(path, encoding="utf-8") as f:
            return json.load(f)["median"]["point_estimate"] * 1e-9
    except (OSError, KeyError, ValueError):
        return None


def modal(sizes: list[int], min_time: float) -> None:
    print("\n## Modal analysis, platen clamped-free, first 5 modes (median wall time)\n")
    print("scipy columns: the better of OpenBLAS multi-threaded and single-threaded.\n")
    print(
        "Rust columns: medians from the last `cargo bench --bench modal` "
        "(target/criterion), run just before this script.\n"
    )
    cols = ["n", "scipy eigsh ω1 rel. err", "scipy eigh all", "scipy eigh 5", "scipy eigsh SI 5"]
    cols += [
        "Rust dense 5",
        "Rust dense all",
        "Rust banded 5",
        "eigh-5 / Rust dense",
        "eigh-all / Rust dense-all",
        "eigsh / Rust banded",
    ]
    if flexkin is not None:
        cols += [
            "flexkin LinkModel.omega(5)",
            "eigh-5 / flexkin",
            "eigsh / flexkin",
        ]
    print("| " + " | ".join(cols) + " |")
    print("|" + "---|" * len(cols))
    for n in sizes:
        ks, ms = assemble(n)
        nev = min(5, ks.shape[0] - 2)
        t_si = timeit_blas(
            lambda: scipy.sparse.linalg.eigsh(ks, k=nev, M=ms, sigma=0.0, which="LM"),
            min_time,
        )
        w_ref = np.sqrt(
            np.sort(scipy.sparse.linalg.eigsh(ks, k=nev, M=ms, sigma=0.0, which="LM")[0])
        )
        if n <= 1000:
            k, m = ks.toarray(), ms.toarray()
            reps = 200 if n < 1000 else 3
            t_all = timeit_blas(lambda: scipy.linalg.eigh(k, m), min_time, reps)
            t_5 = timeit_blas(
                lambda: scipy.linalg.eigh(k, m, subset_by_index=[0, 4]), min_time, reps
            )
        else:
            t_all = t_5 = float("nan")
        row = [str(n), f"{w_ref[0] / W1_EXACT - 1:.1e}", fmt(t_all), fmt(t_5), fmt(t_si)]
        rd = criterion_median("modal_first5", "dense", n)
        rb = criterion_median("modal_first5", "banded", n)
        ra = criterion_median("modal_first5", "dense_all_modes", n)
        ratio = lambda a, b: f"{a / b:.1f}x" if b and a == a else "-"  # noqa: E731
        row += [
            fmt(rd) if rd else "-",
            fmt(ra) if ra else "-",
            fmt(rb) if rb else "-",
            ratio(t_5, rd),
            ratio(t_all, ra),
            ratio(t_si, rb),
        ]
        if flexkin is not None:
            link = flexkin.LinkModel(L, E, RHO, B, H, n, "clamped-free")
            kf = link.stiffness_matrix(reduced=True)
            mf = link.mass_matrix(reduced=True)
            if n <= 1000:
                assert np.allclose(kf, k, rtol=1e-12, atol=1e-12 * abs(k).max()), "K differs"
                assert np.allclose(mf, m, rtol=1e-12, atol=1e-12 * abs(m).max()), "M differs"
            w = link.omega(5)
            # Coarse meshes: same discrete problem as scipy; fine meshes: the analytic ω1 (scipy's
            # own ω1 loses digits there, see its error column).
            w_check = w_ref[0] if n < 100 else W1_EXACT
            assert abs(w[0] / w_check - 1) < 1e-8, (w[0], w_check)
            t_fk = timeit(
                lambda: flexkin.LinkModel(L, E, RHO, B, H, n, "clamped-free").omega(5), min_time
            )
            row += [fmt(t_fk), ratio(t_5, t_fk), ratio(t_si, t_fk)]
        print("| " + " | ".join(row) + " |")
        sys.stdout.flush()


def estimator(samples: int, min_time: float) -> None:
    # Gain column from an independent dense solve of the 3-element platen (scipy).
    k, m = assemble(3)
    _, x = scipy.linalg.eigh(k.toarray(), m.toarray(), subset_by_index=[0, 0])
    x1 = np.concatenate([[0.0, 0.0], x[:, 0]])
    g = x1 / x1[-1]  # G = X_1 / X_1[tip slope]: nodal DOFs per rad of tip slope
    rng = np.random.default_rng(1)
    y = rng.standard_normal((samples, 3)) * 3e-3
    yd = rng.standard_normal((samples, 3)) * 0.3
    ydd = rng.standard_normal((samples, 3)) * 30.0

    def per_sample(n_take: int):
        out = np.empty((n_take, 3, 3, g.size))
        for s in range(n_take):
            for j in range(3):
                out[s, j, 0] = g * y[s, j]
                out[s, j, 1] = g * yd[s, j]
                out[s, j, 2] = g * ydd[s, j]
        return out

    def vectorised():
        return (
            y[..., None] * g,
            yd[..., None] * g,
            ydd[..., None] * g,
        )

    print(f"\n## Estimator, {samples:.0e} samples x 3 links, position + rate + acceleration\n")
    sub = min(samples, 20000)
    t_loop = timeit(lambda: per_sample(sub), min_time, 3) * samples / sub
    t_vec = timeit(vectorised, min_time, 20)
    rows = [
        ("numpy per sample (loop, extrapolated from %d)" % sub, t_loop),
        ("numpy vectorised", t_vec),
    ]
    if flexkin is not None:
        link = flexkin.LinkModel(L, E, RHO, B, H, 3, "clamped-free")
        vs = flexkin.VirtualSensor(link)
        res = vs.estimate_batch(y, yd, ydd)
        assert np.allclose(res["tip_deflection"], y * g[-2], rtol=1e-9), "tip gains differ"
        t_fb = timeit(lambda: vs.estimate_batch(y, yd, ydd), min_time, 20)
        t_fb_tip = timeit(lambda: vs.estimate_batch(y, yd, ydd, nodal=False), min_time, 20)
        rows += [
            ("flexkin estimate_batch (nodal)", t_fb),
            ("flexkin estimate_batch (tip only, nodal=False)", t_fb_tip),
        ]
    print("| method | total | per sample x link | loop / this | vectorised / this |")
    print("|---|---|---|---|---|")
    for name, t in rows:
        print(
            f"| {name} | {fmt(t)} | {fmt(t / samples / 3)} | {t_loop / t:.1f}x | "
            f"{t_vec / t:.2f}x |"
        )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="small sizes, short timings")
    ap.add_argument("--skip-modal", action="store_true")
    ap.add_argument("--skip-estimator", action="store_true")
    args = ap.parse_args()
    print(machine())
    print(f"flexkin Python package: {'imported' if flexkin else 'not importable (columns left out)'}")
    min_time = 0.2 if args.quick else 1.0
    if not args.skip_modal:
        modal([3, 10, 100] if args.quick else [3, 10, 100, 1000, 10000], min_time)
    if not args.skip_estimator:
        estimator(10**5 if args.quick else 10**6, min_time)


if __name__ == "__main__":
    main()
