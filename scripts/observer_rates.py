"""The observer in the loop at any sample rate and encoder resolution, on a recorded run (needs
scipy).

`reproduce`'s sensor guide evaluates `closed_loop::LoopObserver` (B2 with a mode observer per
link and mode) at the record's 1 kHz only. This script re-implements the same observer in numpy
— the model of `crates/flexkin/src/encoder/mode_observer.rs` (`ä = −ω² a − 2ζω ȧ + f`, `f̈`
white), its Van Loan discretisation and steady-state gain, the measurement variance of
`closed_loop::amplitude_variances` (quantisation through the sensor) and the forcing-noise
choice of `flexkin-eval` (innovation likelihood on the run's own readings) — so that a record
simulated at another rate can be evaluated: a second implementation, checked against the first
(on the 64-substep gravity-off paper run at 1 kHz, 2^20 counts: 1.58 / 18.14 % against the
guide's 1.59 / 18.16 %). Positions come from `flexkin.LoopSensor("B", 2)` on the quantised
joint angles; errors are the worst link's max |error| / max |truth| after the first 0.2 s.

    flexkin simulate --config run.json --out DIR      # e.g. sample_rate 5000, substeps 64
    python scripts/observer_rates.py DIR/simulation.csv 24
"""

import sys, csv, numpy as np, flexkin
from scipy.linalg import expm, solve_discrete_are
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
G = np.array([[0], [0], [0], [1.]])
def design(w, z, qi, r):
    A = np.array([[0, 1, 0, 0], [-w * w, -2 * z * w, 1, 0], [0, 0, 0, 1], [0, 0, 0, 0.]])
    M = np.zeros((8, 8)); M[:4, :4] = -A; M[:4, 4:] = G @ G.T * qi; M[4:, 4:] = A.T
    F = expm(M * h); Phi = F[4:, 4:].T; Q = Phi @ F[:4, 4:]; H = np.zeros((1, 4)); H[0, 0] = 1
    P = solve_discrete_are(Phi.T, H.T, Q, np.array([[r]])); S = (H @ P @ H.T)[0, 0] + r
    return Phi, (P @ H.T / S)[:, 0], S
def filt(y, Phi, K):
    xs = np.zeros(4); xs[0] = y[0]; out = np.zeros((len(y), 4)); nu = np.zeros(len(y))
    for k in range(len(y)):
        if k: xs = Phi @ xs
        nu[k] = y[k] - xs[0]; xs = xs + K * nu[k]; out[k] = xs
    return out, nu
skip = int(0.2 * fs)
grid = [1e6, 3.16e6, 1e7, 3.16e7, 1e8, 3.16e8, 1e9, 3.16e9, 1e10, 3.16e10, 1e11]
qs = []
for m in range(2):
    best = None
    for qi in grid:
        nll = 0
        for i in range(3):
            Phi, K, S = design(om[m], zeta[m], qi, var[i, m]); _, nu = filt(amp[:, i, m], Phi, K)
            nll += 0.5 * np.sum(nu[skip:]**2 / S + np.log(S))
        if best is None or nll < best[0]: best = (nll, qi)
    qs.append(best[1])
worst = [0, 0]
for i in range(3):
    rate = np.zeros(len(t)); acc = np.zeros(len(t))
    for m in range(2):
        Phi, K, _ = design(om[m], zeta[m], qs[m], var[i, m]); xs, _ = filt(amp[:, i, m], Phi, K)
        rate += -np.pi * (m + 1) * xs[:, 1]; acc += -np.pi * (m + 1) * (-om[m]**2 * xs[:, 0] - 2 * zeta[m] * om[m] * xs[:, 1] + xs[:, 2])
    tr = L3('tip_deflection_rate')[:, i]; ta = L3('tip_deflection_acc')[:, i]
    worst = [max(worst[0], abs(rate - tr)[skip:].max() / abs(tr).max()), max(worst[1], abs(acc - ta)[skip:].max() / abs(ta).max())]
print(f'{path} {fs:.0f} Hz 2^{bits}: forcing noise {qs}, worst-link velocity {100*worst[0]:.2f} %, acceleration {100*worst[1]:.2f} %')
