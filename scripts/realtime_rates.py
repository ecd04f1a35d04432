"""What sample rate and encoder resolution would let the closed-loop sensor (B2) meet velocity
< 3 % and acceleration < 6 % in real time? (README, "Which sensors a flexible Delta needs".)

Simulates the paper preset (gravity on and off) recorded at each sample rate, quantises every
joint angle to the encoder resolution, differentiates each channel with the undelayed endpoint
Savitzky–Golay fit (order 4) over a window of the given time span, runs `LoopSensor("B", 2)` on
the newest readings and the fit's rates and prints the worst link's max |error| / max |truth| (docs/design.md §5) of the tip
deflection, its rate and acceleration against the truth at the newest sample.

    python scripts/realtime_rates.py --backend rapier --rates 1000,5000 --spans-ms 7,3,1.4 --bits 20,24,30

Only the public Python API is used. A rapier run at 5 kHz takes ≈ 30 s on this machine.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

import flexkin

CHANNELS = {"motor_angle": "motor", "platform_joint_y": "platform", "elbow_q_na": "elbow"}


def worst_errors(rec: flexkin.Record, run: dict[str, np.ndarray], index: np.ndarray) -> list[float]:
    out = []
    for suffix, key in (("", "deflection"), ("_rate", "deflection_rate"), ("_acc", "deflection_acc")):
        w = 0.0
        for i in range(3):
            truth = rec.column(f"l{i + 1}_tip_deflection{suffix}")[index]
            w = max(w, float(np.max(np.abs(run[key][:, i] - truth)) / np.max(np.abs(truth))))
        out.append(100.0 * w)
    return out


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--backend", default="rapier", choices=["rapier", "reduced"])
    p.add_argument("--rates", default="1000,5000", help="sample rates, Hz (comma-separated)")
    p.add_argument("--spans-ms", default="7,3,1.4", help="differentiator window spans, ms")
    p.add_argument("--bits", default="20", help="encoder resolutions, bits per revolution")
    a = p.parse_args()
    for gravity in (True, False):
        for fs in (int(x) for x in a.rates.split(",")):
            cfg = flexkin.preset("paper")
            cfg.update(backend=a.backend, gravity=gravity, sample_rate=float(fs))
            if a.backend == "reduced" or fs > 5000:
                cfg["dt"] = 1e-4  # 1 / (dt · sample_rate) must be whole
            t0 = time.time()
            rec = flexkin.simulate(cfg, progress=False)
            sim_s = time.time() - t0
            for bits in (int(b) for b in a.bits.split(",")):
                q = 2 * np.pi / 2**bits
                for span in (float(s) for s in a.spans_ms.split(",")):
                    window = max(7, min(64, int(round(span * 1e-3 * fs)) | 1))
                    d = flexkin.Differentiator(q, float(fs), window=window, order=4, lag=0)
                    out, angle = {}, {}
                    for col in CHANNELS:
                        x = np.stack([rec.column(f"l{i}_{col}") for i in (1, 2, 3)], axis=1)
                        counts = np.round(x / q).astype(np.int64)
                        out[col] = d.differentiate(counts)
                        # The newest reading itself (as flexkin-eval and a controller use it),
                        # the fit's rates.
                        angle[col] = counts[out[col]["index"]] * q
                    run = flexkin.LoopSensor("B", 2).estimate_run(
                        angle["motor_angle"],
                        angle["platform_joint_y"],
                        angle["elbow_q_na"],
                        rates={CHANNELS[c]: out[c]["rate"] for c in CHANNELS},
                        accelerations={CHANNELS[c]: out[c]["acc"] for c in CHANNELS},
                        on_failure="hold",
                    )
                    e = worst_errors(rec, run, out["motor_angle"]["index"])
                    print(
                        f"{a.backend} gravity {'on ' if gravity else 'off'} {fs:5d} Hz, window "
                        f"{window:2d} ({window / fs * 1e3:.1f} ms), 2^{bits}: deflection {e[0]:.2f} %, "
                        f"velocity {e[1]:.2f} %, acceleration {e[2]:.2f} % (simulation {sim_s:.1f} s)",
                        flush=True,
                    )


if __name__ == "__main__":
    main()
