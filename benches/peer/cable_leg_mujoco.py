#!/usr/bin/env python3
"""The cable leg's passive mode (scenarios/cable_leg_passive.toml) in Python over MuJoCo.

A peer of `rehabsim run scenarios/cable_leg_passive.toml`, written as a researcher would
write it without rehabsim: the same 2-DOF leg as an MJCF model built here from
urdf/cable_leg.urdf (masses, inertias, COMs, lengths, joint limits, damping, springs, cuffs and
anchors), the four cables as MuJoCo spatial tendons pulled by motors (tension only, along the
current cuff -> anchor line, re-evaluated at every RK4 stage), RK4 at the scenario's dt, and
the paper's switching impedance controller (Rezvani et al., section 4) at the scenario's control
period with its cable tension distribution (cases 1-4, Eqs. 27-31, f_min / f_max / delta f_max
of Table 3), its torque meters (16)-(18) with the one-step delay, and the forward differences
(20) of the path (35). The gains, the path, the limits, dt, T and the duration come from the
scenario file.

It prints the wall time of the simulation loop and of the whole process, and the steady-state
RMS tracking errors (from metrics.steady_state_from_s on, sampled after every physics step as
rehabsim's metrics are), so that the work is seen to be the same.

Usage: cable_leg_mujoco.py [--repeat N] [--scenario FILE] [--urdf FILE]
"""

import time

T_PROCESS = time.perf_counter()

import argparse
import math
import os
import statistics
import sys
import tomllib
import xml.etree.ElementTree as ET

import mujoco

HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.normpath(os.path.join(HERE, "..", ".."))


def process_elapsed_s():
    """Wall time since the process started (Linux: /proc/self/stat), else since the script."""
    try:
        with open("/proc/self/stat") as f:
            start_ticks = int(f.read().rsplit(")", 1)[1].split()[19])
        with open("/proc/uptime") as f:
            uptime = float(f.read().split()[0])
        return uptime - start_ticks / os.sysconf("SC_CLK_TCK")
    except (OSError, ValueError, IndexError):
        return time.perf_counter() - T_PROCESS


# ---------------------------------------------------------------------------------------------
# The leg from the URDF
# ---------------------------------------------------------------------------------------------

RS = "{urn:rehabsim}"


def floats(s):
    return [float(x) for x in s.split()]


def read_urdf(path):
    """Joints, links and fixed frames of urdf/cable_leg.urdf, in SI units."""
    root = ET.parse(path).getroot()
    links = {}
    for link in root.findall("link"):
        inertial = link.find("inertial")
        if inertial is None:
            continue
        origin = inertial.find("origin")
        if origin is not None and any(floats(origin.get("rpy", "0 0 0"))):
            sys.exit(f"{path}: link '{link.get('name')}': a rotated inertial frame is not handled")
        i = inertial.find("inertia")
        links[link.get("name")] = {
            "com": floats(origin.get("xyz")) if origin is not None else [0.0, 0.0, 0.0],
            "mass": float(inertial.find("mass").get("value")),
            "inertia": [float(i.get(k, "0")) for k in ("ixx", "iyy", "izz", "ixy", "ixz", "iyz")],
        }
    joints = {}
    for j in root.findall("joint"):
        origin = j.find("origin")
        if origin is not None and any(floats(origin.get("rpy", "0 0 0"))):
            sys.exit(f"{path}: joint '{j.get('name')}': a rotated joint frame is not handled")
        entry = {
            "type": j.get("type"),
            "parent": j.find("parent").get("link"),
            "child": j.find("child").get("link"),
            "xyz": floats(origin.get("xyz")) if origin is not None else [0.0, 0.0, 0.0],
        }
        if entry["type"] == "revolute":
            lim, dyn, spring = j.find("limit"), j.find("dynamics"), j.find(RS + "spring")
            entry.update(
                axis=floats(j.find("axis").get("xyz")),
                lower=float(lim.get("lower")),
                upper=float(lim.get("upper")),
                damping=float(dyn.get("damping", "0")) if dyn is not None else 0.0,
                stiffness=float(spring.get("stiffness")) if spring is not None else 0.0,
                springref=float(spring.get("reference", "0")) if spring is not None else 0.0,
            )
        joints[j.get("name")] = entry
    return links, joints


def frame_of(joints, name):
    """(link, xyz in that link) of a massless frame on a fixed joint."""
    for j in joints.values():
        if j["type"] == "fixed" and j["child"] == name:
            return j["parent"], j["xyz"]
    sys.exit(f"no fixed frame '{name}' in the URDF")


def mjcf(links, joints, cables, dt, gravity):
    """The leg as MJCF: hinge hip -> thigh -> hinge knee -> shank, four tendon cables."""
    hip, knee = joints["hip"], joints["knee"]

    def v(xs):
        return " ".join(repr(x) for x in xs)

    def body(name, joint_name, inner=""):
        j, link = joints[joint_name], links[joints[joint_name]["child"]]
        ixx, iyy, izz, ixy, ixz, iyz = link["inertia"]
        sites = "".join(
            f'<site name="{c["attachment"]}" pos="{v(c["at"])}"/>'
            for c in cables
            if c["link"] == j["child"]
        )
        return (
            f'<body name="{j["child"]}" pos="{v(j["xyz"])}">'
            f'<joint name="{joint_name}" type="hinge" axis="{v(j["axis"])}" limited="true"'
            f' range="{j["lower"]!r} {j["upper"]!r}" damping="{j["damping"]!r}"'
            f' stiffness="{j["stiffness"]!r}" springref="{j["springref"]!r}"/>'
            f'<inertial pos="{v(link["com"])}" mass="{link["mass"]!r}"'
            f' fullinertia="{v([ixx, iyy, izz, ixy, ixz, iyz])}"/>'
            f"{sites}{inner}</body>"
        )

    assert hip["parent"] == "world" and knee["parent"] == hip["child"]
    anchors = "".join(f'<site name="{c["anchor"]}" pos="{v(c["anchor_at"])}"/>' for c in cables)
    tendons = "".join(
        f'<spatial name="{c["name"]}"><site site="{c["attachment"]}"/><site site="{c["anchor"]}"/></spatial>'
        for c in cables
    )
    # gear -1: a positive control is a tension, pulling the cuff towards the anchor.
    motors = "".join(
        f'<motor name="{c["name"]}" tendon="{c["name"]}" gear="-1" ctrllimited="false"/>'
        for c in cables
    )
    return (
        '<mujoco model="cable_leg">'
        '<compiler angle="radian" inertiafromgeom="false"/>'
        f'<option timestep="{dt!r}" integrator="RK4" gravity="0 0 {-gravity!r}">'
        '<flag contact="disable"/></option>'
        f"<worldbody>{anchors}{body('thigh', 'hip', body('shank', 'knee'))}</worldbody>"
        f"<tendon>{tendons}</tendon><actuator>{motors}</actuator>"
        "</mujoco>"
    )


# ---------------------------------------------------------------------------------------------
# The paper's model (section 2), in its coordinates: x down, y backwards, hip at the origin
# ---------------------------------------------------------------------------------------------


class LegModel:
    """Eqs. (3)-(14) derived from the energies: what the controller and the torque meters use."""

    def __init__(self, links, joints, cables, gravity):
        thigh, shank = links[joints["hip"]["child"]], links[joints["knee"]["child"]]
        self.m1, self.m2 = thigh["mass"], shank["mass"]
        self.c1, self.c2 = -thigh["com"][2], -shank["com"][2]
        self.i1, self.i2 = thigh["inertia"][1], shank["inertia"][1]
        self.l1 = -joints["knee"]["xyz"][2]
        self.k = (joints["hip"]["stiffness"], joints["knee"]["stiffness"])
        self.c = (joints["hip"]["damping"], joints["knee"]["damping"])
        self.g = gravity
        hip_at = joints["hip"]["xyz"]
        # Cuff (d along the segment, w across it, w > 0 behind) and anchor (Px, Py):
        # x_urdf = -y_paper, z_urdf = -x_paper.
        self.cables = [
            (
                c["link"] == joints["knee"]["child"],
                -c["at"][2],
                -c["at"][0],
                -(c["anchor_at"][2] - hip_at[2]),
                -(c["anchor_at"][0] - hip_at[0]),
            )
            for c in cables
        ]

    def mass_matrix(self, q):
        cos2 = math.cos(q[1])
        m22 = self.m2 * self.c2 * self.c2 + self.i2
        m12 = m22 + self.m2 * self.l1 * self.c2 * cos2
        m11 = (
            self.m1 * self.c1 * self.c1
            + self.i1
            + self.m2 * self.l1 * self.l1
            + m22
            + 2.0 * self.m2 * self.l1 * self.c2 * cos2
        )
        return m11, m12, m22

    def coriolis(self, q, qd):
        h = self.m2 * self.l1 * self.c2 * math.sin(q[1])
        return -h * (2.0 * qd[0] * qd[1] + qd[1] * qd[1]), h * qd[0] * qd[0]

    def passive(self, q, qd):
        """Gravity + springs + damping, the generalised forces the leg's own structure takes."""
        s3 = math.sin(q[0] + q[1])
        g2 = self.m2 * self.c2 * self.g * s3
        g1 = (self.m1 * self.c1 + self.m2 * self.l1) * self.g * math.sin(q[0]) + g2
        return (
            g1 + self.k[0] * q[0] + self.c[0] * qd[0],
            g2 + self.k[1] * q[1] + self.c[1] * qd[1],
        )

    def cable_jacobian(self, q):
        """Moment arms B (2 x 4, as columns): generalised force per newton of each tension."""
        cols = []
        e1, n1 = (math.cos(q[0]), math.sin(q[0])), (-math.sin(q[0]), math.cos(q[0]))
        t3 = q[0] + q[1]
        e3, n3 = (math.cos(t3), math.sin(t3)), (-math.sin(t3), math.cos(t3))
        for on_shank, d, w, px, py in self.cables:
            if on_shank:
                ax = self.l1 * e1[0] + d * e3[0] + w * n3[0]
                ay = self.l1 * e1[1] + d * e3[1] + w * n3[1]
                da2 = (d * n3[0] - w * e3[0], d * n3[1] - w * e3[1])
                da1 = (self.l1 * n1[0] + da2[0], self.l1 * n1[1] + da2[1])
            else:
                ax, ay = d * e1[0] + w * n1[0], d * e1[1] + w * n1[1]
                da1, da2 = (d * n1[0] - w * e1[0], d * n1[1] - w * e1[1]), (0.0, 0.0)
            ux, uy = px - ax, py - ay
            length = math.hypot(ux, uy)
            ux, uy = ux / length, uy / length
            cols.append((ux * da1[0] + uy * da1[1], ux * da2[0] + uy * da2[1]))
        return cols


# ---------------------------------------------------------------------------------------------
# Natural resistive torques, Appendix A (Tables ): zero inside the pain-threshold band
# ---------------------------------------------------------------------------------------------

D = math.radians
# (theta_min, theta_L, theta_H, theta_max) of theta1, theta2, theta3 = theta1 + theta2.
BANDS = [(D(-90), D(-80), D(10), D(20)), (D(-5), D(0), D(110), D(120)), (D(-60), D(-45), D(100), D(120))]
# (K = C, a) per joint of its own angle, and of the absolute shank angle.
OWN = [(1e-3, 4.0), (1e-2, 4.5)]
SHANK = [(1e-3, 4.0), (1e-3, 4.0)]


def resistive_branch(k, a, band, x):
    lo_min, lo, hi, hi_max = band
    if x < lo:
        thr, span = lo, lo_min - lo
    elif x > hi:
        thr, span = hi, hi_max - hi
    else:
        return 0.0, 0.0
    grow = math.exp(a * ((x - thr) / span) ** 2)
    return -k * grow * (x - thr), k * grow * abs(x - thr)


def resistive(q, qd, scale):
    t3, td3 = q[0] + q[1], qd[0] + qd[1]
    out = []
    for j in (0, 1):
        ko, co = resistive_branch(scale * OWN[j][0], OWN[j][1], BANDS[j], q[j])
        ks, cs = resistive_branch(scale * SHANK[j][0], SHANK[j][1], BANDS[2], t3)
        out.append(ko + ks - co * qd[j] - cs * td3)
    return out


# ---------------------------------------------------------------------------------------------
# Switching impedance control, section 4
# ---------------------------------------------------------------------------------------------

CASES = [(0, 2), (0, 3), (1, 2), (1, 3)]  # (active thigh cable, active shank cable), Eq. (27)


def active_forces(case, req, b, limits):
    """Eq. (27): the two active tensions of `case`, the others at f_min (None: singular)."""
    r0, r1 = req
    for i, (f_min, _, _) in enumerate(limits):
        if i not in case:
            r0 -= b[i][0] * f_min
            r1 -= b[i][1] * f_min
    (a00, a10), (a01, a11) = b[case[0]], b[case[1]]
    det = a00 * a11 - a01 * a10
    if not math.isfinite(det) or abs(det) < 1e-12:
        return None
    return (a11 * r0 - a01 * r1) / det, (a00 * r1 - a10 * r0) / det


def allocate(req, b, prev_f, prev_case, limits):
    """Step 2: the case and the tensions for requested generalised forces `req`."""
    candidates = []
    for case in CASES:
        f = active_forces(case, req, b, limits)
        if f is None:
            continue
        # Acceptable: positive active forces, and every cable it releases already near f_min
        # (Eq. 31 drops it to f_min at once, which must stay within delta f_max).
        releasable = all(
            i in case
            or (prev_case is not None and i not in prev_case)
            or prev_f[i] <= limits[i][0] + limits[i][2]
            for i in range(4)
        )
        if f[0] > 0.0 and f[1] > 0.0 and releasable:
            candidates.append((case, f))

    def changed(c):
        return 0 if prev_case is None else (c[0] != prev_case[0]) + (c[1] != prev_case[1])

    chosen = next((cf for cf in candidates if cf[0] == prev_case), None)
    if chosen is None and candidates:
        chosen = min(candidates, key=lambda cf: (changed(cf[0]), cf[1][0] + cf[1][1]))
    if chosen is None:  # none acceptable: keep the case, (29) ramps its forces
        case = prev_case or CASES[0]
        chosen = (case, active_forces(case, req, b, limits) or (0.0, 0.0))
    case, f = chosen
    forces = []
    for i, (f_min, f_max, df_max) in enumerate(limits):
        if i in case:
            want = f[case.index(i)]
            # Eq. (29): within [f_min, f_max] and within delta f_max of the previous tension.
            forces.append(max(max(min(min(want, f_max), prev_f[i] + df_max), f_min), prev_f[i] - df_max))
        else:
            forces.append(f_min)  # Eq. (31)
    return forces, case


class Controller:
    """Impedance law (21) M_d e'' + C_d e' + K_d e = 0 through the model, body torques (18)."""

    def __init__(self, model, gains, amplitude, omega, period, forward_difference, limits, f0):
        self.m, self.gains, self.limits = model, gains, limits
        self.amplitude, self.omega, self.period = amplitude, omega, period
        self.forward_difference = forward_difference
        self.forces, self.case = list(f0), None
        self.prev_q, self.prev_qd = (0.0, 0.0), (0.0, 0.0)

    def path(self, t):
        c = 1.0 - math.cos(self.omega * t)
        return self.amplitude[0] * c, self.amplitude[1] * c

    def desired(self, t):
        if self.forward_difference:  # Eq. (20)
            T = self.period
            a, b, c = self.path(t), self.path(t + T), self.path(t + 2.0 * T)
            return a, [(b[j] - a[j]) / T for j in (0, 1)], [(c[j] - 2.0 * b[j] + a[j]) / (T * T) for j in (0, 1)]
        w, s, co = self.omega, math.sin(self.omega * t), math.cos(self.omega * t)
        return self.path(t), [A * w * s for A in self.amplitude], [A * w * w * co for A in self.amplitude]

    def update(self, t, q, qd, meter):
        m = self.m
        if meter is None:
            tau_hat = (0.0, 0.0)
        else:  # Eq. (18), from the previous instant's meters, state and tensions
            p = m.passive(self.prev_q, self.prev_qd)
            b = m.cable_jacobian(self.prev_q)
            tau_hat = tuple(
                meter[j] + p[j] - sum(b[i][j] * self.forces[i] for i in range(4)) for j in (0, 1)
            )
        (md, cd, kd) = self.gains
        d, dv, da = self.desired(t)
        acc = [da[j] + (cd[j] * (dv[j] - qd[j]) + kd[j] * (d[j] - q[j])) / md[j] for j in (0, 1)]
        m11, m12, m22 = m.mass_matrix(q)
        cor, p = m.coriolis(q, qd), m.passive(q, qd)
        req = (
            m11 * acc[0] + m12 * acc[1] + cor[0] + p[0] - tau_hat[0],
            m12 * acc[0] + m22 * acc[1] + cor[1] + p[1] - tau_hat[1],
        )
        self.forces, self.case = allocate(req, m.cable_jacobian(q), self.forces, self.case, self.limits)
        self.prev_q, self.prev_qd = q, qd
        return self.forces


# ---------------------------------------------------------------------------------------------
# The run
# ---------------------------------------------------------------------------------------------


def per_joint(x):
    return list(x) if isinstance(x, list) else [x, x]


def load(scenario_path, urdf_path):
    with open(scenario_path, "rb") as f:
        s = tomllib.load(f)
    if s.get("exercise", {}).get("mode", "passive") != "passive":
        sys.exit(f"{scenario_path}: exercise.mode: only the passive mode is ported")
    c = s["controller"]
    for key in ("hold_compensation", "estimate_extrapolation"):
        if c.get(key, False):
            sys.exit(f"{scenario_path}: controller.{key} is not ported")
    if c.get("estimate_filter_s", 0.0) or c.get("model_parameter_error", 0.0):
        sys.exit(f"{scenario_path}: controller.estimate_filter_s / model_parameter_error are not ported")
    if any(s.get("sensors", {}).get(k, 0.0) for k in ("angle_noise_rad", "rate_noise_radps", "torque_noise_nm")):
        sys.exit(f"{scenario_path}: [sensors] noise is not ported")
    if urdf_path is None:
        urdf_path = os.path.join(os.path.dirname(os.path.abspath(scenario_path)), s["model"]["urdf"])
    links, joints = read_urdf(urdf_path)
    cables = []
    for cs in s["cables"]:
        link, at = frame_of(joints, cs["attachment"])
        anchor_link, anchor_at = frame_of(joints, cs["anchor"])
        assert anchor_link == "world"
        cables.append(dict(cs, link=link, at=at, anchor_at=anchor_at))
    phys = s.get("physics", {})
    dt, g = phys.get("dt_s", 0.001), phys.get("gravity_mps2", 9.81)
    tr = s["trajectory"]
    res = s.get("resistive", {})
    init = s.get("initial", {})
    return {
        "xml": mjcf(links, joints, cables, dt, g),
        "leg": LegModel(links, joints, cables, g),
        "dt": dt,
        "steps": round(s["scenario"]["duration_s"] / dt),
        "spc": round(c["period_s"] / dt),
        "period": c["period_s"],
        "gains": (per_joint(c["md"]), per_joint(c["cd"]), per_joint(c["kd"])),
        "forward_difference": c.get("derivatives", "forward_difference") == "forward_difference",
        "limits": [(cs["f_min_n"], cs["f_max_n"], cs["df_max_n"]) for cs in s["cables"]],
        "f0": [init.get("cable_force_n", 0.1)] * 4,
        "q0": (math.radians(init.get("hip_deg", 0.0)), math.radians(init.get("knee_deg", 0.0))),
        "amplitude": (math.radians(tr["hip_amplitude_deg"]), math.radians(tr["knee_amplitude_deg"])),
        "omega": 2.0 * math.pi / tr["period_s"],
        "resistive_scale": res.get("scale", 1.0) if res.get("enabled", False) else None,
        "ss_from": s.get("metrics", {}).get("steady_state_from_s", 2.0),
    }


def simulate(cfg):
    """One run: returns (loop wall time, figures): the RMS and the largest steady-state errors
    of hip, knee and absolute shank angle (deg), the case switches and the peak tensions (N)."""
    model = mujoco.MjModel.from_xml_string(cfg["xml"])
    data = mujoco.MjData(model)
    leg = cfg["leg"]
    ctrl = Controller(
        leg, cfg["gains"], cfg["amplitude"], cfg["omega"], cfg["period"],
        cfg["forward_difference"], cfg["limits"], cfg["f0"],
    )
    data.qpos[:] = cfg["q0"]
    mujoco.mj_forward(model, data)
    dt, spc, scale, ss_from = cfg["dt"], cfg["spc"], cfg["resistive_scale"], cfg["ss_from"]
    A, w = cfg["amplitude"], cfg["omega"]
    qpos, qvel, applied = data.qpos, data.qvel, data.qfrc_applied
    meter = None
    sum_sq, max_abs, n = [0.0, 0.0, 0.0], [0.0, 0.0, 0.0], 0
    switches, peak, case = 0, [0.0] * 4, None
    start = time.perf_counter()
    for step in range(cfg["steps"]):
        q, qd = (qpos[0], qpos[1]), (qvel[0], qvel[1])
        first = step % spc == 0
        if first:
            data.ctrl[:] = forces = ctrl.update(step * dt, q, qd, meter)
            switches += case is not None and ctrl.case != case
            case = ctrl.case
            peak = [max(a, b) for a, b in zip(peak, forces)]
        if scale is not None:
            applied[:] = resistive(q, qd, scale)
        mujoco.mj_step(model, data)
        if first:
            # Torque meters (16): tau_net = M theta'' + C' theta' over the period's first step,
            # read by the controller at the next instant.
            m11, m12, m22 = leg.mass_matrix(q)
            a0, a1 = (qvel[0] - qd[0]) / dt, (qvel[1] - qd[1]) / dt
            cor = leg.coriolis(q, qd)
            meter = (m11 * a0 + m12 * a1 + cor[0], m12 * a0 + m22 * a1 + cor[1])
        t = (step + 1) * dt
        if t >= ss_from - 1e-12:
            c = 1.0 - math.cos(w * t)
            e0, e1 = A[0] * c - qpos[0], A[1] * c - qpos[1]
            for j, e in enumerate((e0, e1, e0 + e1)):
                sum_sq[j] += e * e
                max_abs[j] = max(max_abs[j], abs(e))
            n += 1
    wall = time.perf_counter() - start
    return wall, {
        "rms": [math.degrees(math.sqrt(x / n)) for x in sum_sq],
        "ss_max": [math.degrees(x) for x in max_abs],
        "switches": switches,
        "peak": peak,
    }


def floor(cfg, repeat):
    """The engine alone: the same model, steps and held tensions (f_min), no controller, no
    metrics; from a Python loop and in one call (C only). Least of `repeat`, s."""
    model = mujoco.MjModel.from_xml_string(cfg["xml"])
    python_loop, one_call = [], []
    for _ in range(repeat):
        data = mujoco.MjData(model)
        data.ctrl[:] = [lim[0] for lim in cfg["limits"]]
        start = time.perf_counter()
        for _ in range(cfg["steps"]):
            mujoco.mj_step(model, data)
        python_loop.append(time.perf_counter() - start)
        data = mujoco.MjData(model)
        data.ctrl[:] = [lim[0] for lim in cfg["limits"]]
        start = time.perf_counter()
        mujoco.mj_step(model, data, nstep=cfg["steps"])
        one_call.append(time.perf_counter() - start)
    return min(python_loop), min(one_call)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--repeat", type=int, default=1, help="runs; report least / median (default 1)")
    ap.add_argument("--scenario", default=os.path.join(REPO, "scenarios", "cable_leg_passive.toml"))
    ap.add_argument("--urdf", default=None, help="default: the scenario's model.urdf")
    ap.add_argument("--floor", action="store_true",
                    help="also time the bare engine: mj_step alone, from Python and in one call")
    ap.add_argument("--print-mjcf", action="store_true", help="print the model and exit")
    args = ap.parse_args()
    cfg = load(args.scenario, args.urdf)
    if args.print_mjcf:
        print(cfg["xml"])
        return
    walls = []
    for _ in range(max(1, args.repeat)):
        wall, fig = simulate(cfg)
        walls.append(wall)
    sim_s = cfg["steps"] * cfg["dt"]
    print(f"mujoco {mujoco.__version__}, python {sys.version.split()[0]}: {sim_s:g} s simulated, "
          f"{cfg['steps']} RK4 steps of {cfg['dt'] * 1e3:g} ms, control every {cfg['period'] * 1e3:g} ms")
    if len(walls) > 1:
        print(f"simulation loop: least {min(walls) * 1e3:.1f} ms, median {statistics.median(walls) * 1e3:.1f} ms "
              f"of {len(walls)}")
    else:
        print(f"simulation loop: {walls[0] * 1e3:.1f} ms")
    # The names and units of rehabsim's metrics (steady state: from metrics.steady_state_from_s).
    for what, key in (("ss_max_abs_err", "ss_max"), ("rms_err", "rms")):
        for j, name in enumerate(("thigh", "knee", "shank_abs")):
            print(f"{what}_{name}_deg = {fig[key][j]:.4f}")
    print(f"case_switches = {fig['switches']}")
    for i, f in enumerate(fig["peak"]):
        print(f"peak_force_n.cable{i + 1} = {f:.4f}")
    if args.floor:
        py, c = floor(cfg, max(1, args.repeat))
        print(f"engine alone (least of {max(1, args.repeat)}): {cfg['steps']} mj_step from a Python loop "
              f"{py * 1e3:.1f} ms, mj_step(nstep={cfg['steps']}) {c * 1e3:.1f} ms")
    print(f"whole process: {process_elapsed_s() * 1e3:.0f} ms")


if __name__ == "__main__":
    main()
