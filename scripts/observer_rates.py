"""The observer in the loop at any sample rate and encoder resolution, on a recorded run.

`reproduce`'s sensor guide evaluates `closed_loop::LoopObserver` (B2 with a mode observer per
link and mode) at the record's 1 kHz only. This script runs the same observer (`flexkin.ModeObserver`,
one per link and mode) with the measurement variance of `closed_loop::amplitude_variances`
(quantisation through the sensor) and the forcing-noise choice of `flexkin-eval` (innovation
likelihood on the run's own readings) written out here, on a record simulated at any rate (on the
64-substep gravity-off paper run at 1 kHz, 2^20 counts, it gives 1.58 / 18.14 % against the
guide's 1.59 / 18.16 %; the difference: the tip deflection here is the first-order
`−π a₁ − 2π a₂`, the paper link's parameters are written in). Positions come from `flexkin.LoopSensor("B", 2)` on the quantised
joint angles; errors are the worst link's max |error| / max |truth| after the first 0.2 s.

    flexkin simulate --config run.json --out DIR      # e.g. sample_rate 5000, substeps 64
    python scripts/observer_rates.py DIR/simulation.csv 24
"""

import sys, csv, numpy as np, flexkin
if len(sys.argv) != 3:
    sys.exit('usage: observer_rates.py RECORD.csv BITS')
path, bits = sys.argv[1], int(sys.argv[2])
with open(path) as f:
    rd = csv.reader(f); hdr = next(rd); data = np.array([[float(x) for x in r] for r in rd])
col = lambda n: data[:, hdr.index(n)]
L3 = lambda n: np.stack([col(f'l{i}_{n}') for i in (1, 2, 3)], 1)
t = col('t'); fs = 1.0 / (t[1] - t[0]); h = 1 / fs
enc = flexkin.Encoder(2**bits, fs)
x = {k: enc.quantise(L3(c)) for k, c in [('motor', 'motor_angle'), ('platform', 'platform_joint_y'), ('elbow', 'elbow_q_na')]}
amp = flexkin.LoopSensor('B', 2).estimate_run(x['motor'], platform=x['platform'], elbow=x['elbow'], on_failure='hold')['amplitudes']
q = 2 * np.pi / 2**bits
var = np.zeros((3, 2))
for ch in ['motor', 'platform', 'elbow']:
    for i in range(3):
        u = np.zeros(3); u[i] = 1.0
        e = flexkin.LoopSensor('B', 2).estimate(x['motor'][0], platform=x['platform'][0], elbow=x['elbow'][0], rates={ch: u})
        var += np.asarray(e['amplitude_rates'])**2
var *= q * q / 12
L = 0.4; EI = 71e9 * 0.015 * 0.003**3 / 12; rA = 2740 * 0.015 * 0.003; c = np.sqrt(EI / rA) / L**2
om = np.array([np.pi**2 * c, 4 * np.pi**2 * c]); zeta = 0.005 * om / (1.875104068711961**2 * c)


def observe(y: np.ndarray, m: int, r: float, qi: float) -> tuple[dict, float]:
    o = flexkin.ModeObserver(om[m], zeta[m], fs, r, qi)
    return o.run(y), o.innovation_variance


skip = int(0.2 * fs)
grid = [1e6, 3.16e6, 1e7, 3.16e7, 1e8, 3.16e8, 1e9, 3.16e9, 1e10, 3.16e10, 1e11]
qs = []
for m in range(2):
    best = None
    for qi in grid:
        nll = 0.0
        for i in range(3):
            out, S = observe(amp[:, i, m], m, var[i, m], qi)
            nll += 0.5 * float(np.sum(out["innovation"][skip:] ** 2 / S + np.log(S)))
        if best is None or nll < best[0]:
            best = (nll, qi)
    qs.append(best[1])
worst = [0.0, 0.0]
for i in range(3):
    rate = np.zeros(len(t)); acc = np.zeros(len(t))
    for m in range(2):
        out, _ = observe(amp[:, i, m], m, var[i, m], qs[m])
        # δ ≈ −π a₁ − 2π a₂ (pinned-pinned modes seen from the root tangent, first order)
        rate += -np.pi * (m + 1) * out["rate"]; acc += -np.pi * (m + 1) * out["acceleration"]
    tr = L3('tip_deflection_rate')[:, i]; ta = L3('tip_deflection_acc')[:, i]
    worst = [max(worst[0], abs(rate - tr)[skip:].max() / abs(tr).max()), max(worst[1], abs(acc - ta)[skip:].max() / abs(ta).max())]
print(f'{path} {fs:.0f} Hz 2^{bits}: forcing noise {qs}, worst-link velocity {100*worst[0]:.2f} %, acceleration {100*worst[1]:.2f} %')
