"""The six-bar gait trainer's FMU turned by a crank-speed PD written in Python (FMPy's
low-level API): the crank angle follows the integral of a speed reference that ramps to
`speed` rad/s over `ramp` s (the scenario's controller.speed_radps and ramp_s), the speed
estimate is the encoder's difference through a first-order low-pass (sensors.speed_filter_s).

    python scripts/fmu_sixbar.py sixbar.fmu [--speed 2.95] [--duration 20]

prints the crank's mean speed over the last 15 s (from the FMU's truth output).
"""

import argparse
import math

import numpy as np
from fmu_client import open_fmu

KP, KD = 400.0, 20.0  # N·m/rad, N·m·s/rad
FILTER_S = 0.005


def run(path, speed=2.95, ramp=1.0, duration_s=20.0, rrd=None):
    """Returns (t, crank angle, crank rate) of the engine's truth at each communication point."""
    fmu, vr, md = open_fmu(path, "sixbar", duration_s, rrd)
    h = float(md.defaultExperiment.stepSize)
    enc, tq = vr["encoder.crank.angle"], vr["crank.torque"]
    truth = [vr["truth.crank_joint.q"], vr["truth.crank_joint.qd"]]
    steps = int(round(duration_s / h))
    a = 1.0 - math.exp(-h / FILTER_S)
    last = fmu.getReal([enc])[0]
    theta = theta_ref = last
    w_hat = 0.0
    out = []
    for k in range(steps + 1):
        t = k * h
        raw = fmu.getReal([enc])[0]
        d = (raw - last + math.pi) % (2 * math.pi) - math.pi  # the encoder wraps once a turn
        last, theta = raw, theta + d
        if k > 0:
            w_hat += a * (d / h - w_hat)
        out.append([t] + list(fmu.getReal(truth)))
        if k == steps:
            break
        w_ref = speed * min(t / ramp, 1.0)
        fmu.setReal([tq], [KP * (theta_ref - theta) + KD * (w_ref - w_hat)])
        fmu.doStep(currentCommunicationPoint=t, communicationStepSize=h)
        theta_ref += w_ref * h
    fmu.terminate()
    fmu.freeInstance()
    return np.array(out)


def mean_speed(x, from_s):
    """The crank's mean speed after `from_s`: its angle travelled over the time."""
    k = np.searchsorted(x[:, 0], from_s)
    return (x[-1, 1] - x[k, 1]) / (x[-1, 0] - x[k, 0])


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("fmu")
    ap.add_argument("--speed", type=float, default=2.95)
    ap.add_argument("--duration", type=float, default=20.0)
    ap.add_argument("--rrd")
    a = ap.parse_args()
    x = run(a.fmu, a.speed, duration_s=a.duration, rrd=a.rrd)
    print(f"crank mean speed over the last {a.duration - 5:.0f} s: {mean_speed(x, 5.0):.4f} rad/s")
