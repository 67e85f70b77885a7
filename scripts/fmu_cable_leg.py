"""The cable leg's switching impedance controller (section 4 of the paper, as rehabsim's
src/robots/cable_leg/controller implements it in its passive mode: forward-difference desired
derivatives, no hold compensation, no extrapolation), written again in NumPy, driving the cable
leg's FMU through FMPy's low-level API.

    python scripts/fmu_cable_leg.py cable_leg.fmu [--rrd run.rrd]

prints the hip and knee angles every second. The controller reads only the FMU's outputs (the
encoders, the torque meters' previous sample) and its model estimate (the FMU's calculated
parameters `estimate.*`); the gains, limits and path are the scenario's (cable_leg_passive.toml).
"""

import argparse

import numpy as np
from fmu_client import open_fmu

PERIOD_S = 0.01  # controller.period_s
MD, CD, KD = np.array([1.0, 1.0]), np.array([12.0, 12.0]), np.array([25.0, 25.0])
F_MIN, F_MAX, DF_MAX = 0.1, 100.0, 2.0  # every cable (Table 3)
AMPLITUDE = np.radians([-30.0, 22.5])  # Eq. (35)
OMEGA = 2 * np.pi / 2.0
CASES = [(0, 2), (0, 3), (1, 2), (1, 3)]  # (thigh cable, shank cable), 0-based


class Leg:
    """The controller's model of the leg (Eqs. 7-14), from the FMU's `estimate.*`."""

    def __init__(self, e):
        self.m, self.c, self.i = e["mass"], e["com"], e["inertia"]
        self.l1, self.k, self.d, self.g = e["length"], e["stiffness"], e["damping"], e["gravity"]
        self.cables = e["cables"]  # (segment, d, w, px, py)

    def mass_matrix(self, q):
        m1, m2 = self.m
        c1, c2 = self.c
        m22 = m2 * c2 * c2 + self.i[1]
        m12 = m22 + m2 * self.l1 * c2 * np.cos(q[1])
        m11 = m1 * c1 * c1 + self.i[0] + m2 * self.l1**2 + m22 + 2 * m2 * self.l1 * c2 * np.cos(q[1])
        return np.array([[m11, m12], [m12, m22]])

    def coriolis(self, q, qd):
        h = self.m[1] * self.l1 * self.c[1] * np.sin(q[1])
        return np.array([-h * (2 * qd[0] * qd[1] + qd[1] ** 2), h * qd[0] ** 2])

    def gravity(self, q):
        (m1, m2), (c1, c2) = self.m, self.c
        s3 = np.sin(q[0] + q[1])
        return np.array([(m1 * c1 + m2 * self.l1) * self.g * np.sin(q[0]) + m2 * c2 * self.g * s3,
                         m2 * c2 * self.g * s3])

    def passive(self, q, qd):
        return self.d * qd + self.k * q + self.gravity(q)

    def jacobian(self, q):
        e = lambda a: np.array([np.cos(a), np.sin(a)])
        n = lambda a: np.array([-np.sin(a), np.cos(a)])
        b = np.zeros((2, 4))
        for i, (seg, d, w, px, py) in enumerate(self.cables):
            if seg == 0:
                a = d * e(q[0]) + w * n(q[0])
            else:
                a = self.l1 * e(q[0]) + d * e(q[0] + q[1]) + w * n(q[0] + q[1])
            u = np.array([px, py]) - a
            if np.linalg.norm(u) <= 0:
                continue
            u /= np.linalg.norm(u)
            if seg == 0:
                b[0, i] = u @ (d * n(q[0]) - w * e(q[0]))
            else:
                da2 = d * n(q[0] + q[1]) - w * e(q[0] + q[1])
                b[0, i], b[1, i] = u @ (self.l1 * n(q[0]) + da2), u @ da2
        return b


def allocate(q_req, b, prev_f, prev_case):
    """Eqs. (27)-(31): one active cable per segment, the case kept while acceptable."""
    def active(case):
        rhs = q_req - sum(b[:, i] * F_MIN for i in range(4) if i not in case)
        a = b[:, list(case)]
        det = np.linalg.det(a)
        return None if not np.isfinite(det) or abs(det) < 1e-12 else np.linalg.solve(a, rhs)
    candidates = []
    for case in CASES:
        f = active(case)
        if f is None:
            continue
        release = all(i in case or (prev_case is not None and i not in prev_case)
                      or prev_f[i] <= F_MIN + DF_MAX for i in range(4))
        if f[0] > 0 and f[1] > 0 and release:
            candidates.append((case, f))
    changed = lambda c: 0 if prev_case is None else (c[0] != prev_case[0]) + (c[1] != prev_case[1])
    chosen = next((x for x in candidates if x[0] == prev_case), None)
    if chosen is None and candidates:
        chosen = min(candidates, key=lambda x: (changed(x[0]), x[1][0] + x[1][1]))
    if chosen is None:
        case = prev_case or CASES[0]
        f = active(case)
        chosen = (case, np.zeros(2) if f is None else f)
    case, want = chosen
    forces = np.full(4, F_MIN)
    for j, i in enumerate(case):
        forces[i] = max(min(want[j], F_MAX, prev_f[i] + DF_MAX), F_MIN, prev_f[i] - DF_MAX)
    return forces, case


class SwitchingImpedance:
    """Section 4's law: the error follows M_d ë + C_d ė + K_d e = 0 (Eq. 21)."""

    def __init__(self, leg, f0):
        self.leg, self.f, self.case = leg, np.array(f0), None
        self.q_prev = self.qd_prev = np.zeros(2)

    def update(self, t, q, qd, meter):
        leg = self.leg
        tau_hat = np.zeros(2)
        if meter is not None:  # Eq. (18), from the previous instant
            tau_hat = meter + leg.passive(self.q_prev, self.qd_prev) - leg.jacobian(self.q_prev) @ self.f
        path = lambda s: AMPLITUDE * (1 - np.cos(OMEGA * s))
        a, b, c = path(t), path(t + PERIOD_S), path(t + 2 * PERIOD_S)  # Eq. (20)
        v, acc_d = (b - a) / PERIOD_S, (c - 2 * b + a) / PERIOD_S**2
        acc = acc_d + (CD * (v - qd) + KD * (a - q)) / MD
        q_req = leg.mass_matrix(q) @ acc + leg.coriolis(q, qd) + leg.passive(q, qd) - tau_hat
        self.f, self.case = allocate(q_req, leg.jacobian(q), self.f, self.case)
        self.q_prev, self.qd_prev = q, qd
        return self.f


def estimate(fmu, vr):
    get = lambda name: fmu.getReal([vr[f"estimate.{name}"]])[0]
    return {
        "mass": np.array([get("thigh.mass"), get("shank.mass")]),
        "com": np.array([get("thigh.com"), get("shank.com")]),
        "inertia": np.array([get("thigh.inertia"), get("shank.inertia")]),
        "length": get("thigh.length"),
        "stiffness": np.array([get("hip.stiffness"), get("knee.stiffness")]),
        "damping": np.array([get("hip.damping"), get("knee.damping")]),
        "gravity": get("gravity"),
        "cables": [tuple(get(f"cable{i}.{k}") for k in ("segment", "d", "w", "anchor_x", "anchor_y"))
                   for i in range(1, 5)],
    }


def run(path, duration_s=20.0, rrd=None, name="cable_leg"):
    """Runs the FMU for `duration_s` with the NumPy controller; returns (t, θ) of the engine's
    truth at each control instant, θ in degrees (hip, knee)."""
    fmu, vr, _ = open_fmu(path, name, duration_s, rrd)
    ctrl = SwitchingImpedance(Leg(estimate(fmu, vr)), [F_MIN] * 4)
    outputs = [vr[n] for n in ("encoder.hip.angle", "encoder.knee.angle", "encoder.hip.rate",
                               "encoder.knee.rate", "torque_meter.hip", "torque_meter.knee",
                               "torque_meter.valid")]
    truth = [vr["truth.hip.q"], vr["truth.knee.q"]]
    inputs = [vr[f"cable{i}.tension"] for i in range(1, 5)]
    steps = int(round(duration_s / PERIOD_S))
    ts, angles = [], []
    for k in range(steps + 1):
        t = k * PERIOD_S
        y = np.array(fmu.getReal(outputs))
        ts.append(t)
        angles.append(np.degrees(fmu.getReal(truth)))
        if k == steps:
            break
        forces = ctrl.update(t, y[0:2], y[2:4], y[4:6] if y[6] > 0.5 else None)
        fmu.setReal(inputs, list(forces))
        fmu.doStep(currentCommunicationPoint=t, communicationStepSize=PERIOD_S)
    fmu.terminate()
    fmu.freeInstance()
    return np.array(ts), np.array(angles)


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("fmu")
    ap.add_argument("--duration", type=float, default=20.0)
    ap.add_argument("--rrd")
    a = ap.parse_args()
    t, q = run(a.fmu, a.duration, a.rrd)
    for k in range(0, len(t), int(round(1.0 / PERIOD_S))):
        print(f"t = {t[k]:5.2f} s  hip = {q[k, 0]:8.3f} deg  knee = {q[k, 1]:8.3f} deg")
