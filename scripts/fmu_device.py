"""A device's FMU (`rehabsim fmu` of a `robot = "device"` scenario) driven from Python with
FMPy's low-level API: the library's joint impedance ported to NumPy,

    τ = ĝ(q) + K (q_d − q) + D (q̇_d − q̇) [+ M̂(q) q̈_d + Ĉ(q, q̇) q̇ with inverse_dynamics],

following the scenario's minimum-jerk trajectory, with the device's model read from the URDF
in the FMU's resources (a planar serial chain of revolute joints: the plane is URDF x-z,
axes 0 -1 0 counter-clockwise positive; the rotor inertias folded into their links). The
controller reads only the FMU's sensed outputs (`sensed.<joint>.q`, `.qd`: the encoders'
quantised angles and the rates) and writes one effort per motor (`motor.<joint>.effort`).

    python scripts/fmu_device.py device_arm.fmu [--rrd run.rrd]

prints each joint's RMS tracking error. `forward_kinematics` places any frame of a planar
tree (loops left open) from joint coordinates, e.g. the FMU's truth outputs.
"""

import argparse
import math
import posixpath
import tomllib
import xml.etree.ElementTree as ET
import zipfile

import numpy as np
from fmu_client import open_fmu

NS = "{urn:rehabsim}"


def resources(path):
    """The FMU's scenario (as TOML, without the export's --set overrides) and its URDF text."""
    with zipfile.ZipFile(path) as z:
        manifest = tomllib.loads(z.read("resources/fmu.toml").decode())
        scenario_path = posixpath.join("resources", manifest["scenario"])
        scenario = tomllib.loads(z.read(scenario_path).decode())
        urdf = posixpath.normpath(posixpath.join(posixpath.dirname(scenario_path), scenario["model"]["urdf"]))
        return scenario, z.read(urdf).decode()


def _xz(element, attr="xyz"):
    v = [0.0, 0.0, 0.0] if element is None else [float(a) for a in element.get(attr, "0 0 0").split()]
    return np.array([v[0], v[2]])


def _rot(a):
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, -s], [s, c]])


def _perp(v):
    return np.array([-v[1], v[0]])


def _cross(a, b):
    return a[0] * b[1] - a[1] * b[0]


class Tree:
    """The URDF's planar tree: joints by child link, the links' inertials."""

    def __init__(self, text):
        root = ET.fromstring(text)
        self.by_child = {}
        self.moving = []
        for j in root.findall("joint"):
            origin = j.find("origin")
            if origin is not None and any(float(a) != 0.0 for a in origin.get("rpy", "0 0 0").split()):
                raise ValueError(f"joint '{j.get('name')}': a rotated origin is not ported here")
            kind = j.get("type")
            if kind in ("revolute", "continuous"):
                sign = -float(j.find("axis").get("xyz").split()[1])  # 0 -1 0: counter-clockwise
                self.moving.append(j.get("name"))
            elif kind == "fixed":
                sign = 0.0
            else:
                raise ValueError(f"joint '{j.get('name')}': type {kind} is not ported here")
            if j.find("dynamics") is not None or j.find(f"{NS}spring") is not None:
                raise ValueError(f"joint '{j.get('name')}': passive springs and damping are not ported here")
            self.by_child[j.find("child").get("link")] = {
                "name": j.get("name"), "parent": j.find("parent").get("link"),
                "origin": _xz(origin), "sign": sign}
        self.inertial = {}
        for link in root.findall("link"):
            i = link.find("inertial")
            if i is not None:
                self.inertial[link.get("name")] = [float(i.find("mass").get("value")), _xz(i.find("origin")),
                                                   float(i.find("inertia").get("iyy"))]
        self.motors = [m.get("joint") for m in root.findall(f"{NS}motor")]
        child = {v["name"]: k for k, v in self.by_child.items()}
        for m in root.findall(f"{NS}motor"):
            self.inertial[child[m.get("joint")]][2] += float(m.get("rotor_inertia", "0"))

    def pose(self, link, q):
        """Position (x, z) and angle of `link`'s frame at joint coordinates `q` (by name)."""
        j = self.by_child.get(link)
        if j is None:
            return np.zeros(2), 0.0
        p, a = self.pose(j["parent"], q)
        return p + _rot(a) @ j["origin"], a + j["sign"] * q.get(j["name"], 0.0)

    def chain(self):
        """The moving joints as a serial chain from the root: (sign, origin in the previous
        link, mass, centre of mass, inertia about it) each."""
        links = {v["name"]: k for k, v in self.by_child.items()}
        out = []
        for k, name in enumerate(self.moving):
            j = self.by_child[links[name]]
            if k > 0 and j["parent"] != links[self.moving[k - 1]]:
                raise ValueError(f"joint '{name}': not a serial chain; the port covers serial chains")
            m, c, i = self.inertial.get(links[name], [0.0, np.zeros(2), 0.0])
            out.append((j["sign"], j["origin"], m, c, i))
        return out

    def rnea(self, q, qd, qdd, g):
        """Inverse dynamics of the serial chain: the joint torques for q̈ at (q, q̇), gravity g
        along −z (Newton-Euler in the plane)."""
        ch = self.chain()
        n = len(ch)
        sign = np.array([s for s, *_ in ch])
        phi, w, al = np.cumsum(sign * q), np.cumsum(sign * qd), np.cumsum(sign * qdd)
        grav = np.array([0.0, -g])
        a_joint, r, c, a_com = np.zeros(2), [], [], []
        for i in range(n):
            ci = _rot(phi[i]) @ ch[i][3]
            ri = _rot(phi[i]) @ ch[i + 1][1] if i + 1 < n else np.zeros(2)
            a_com.append(a_joint + al[i] * _perp(ci) - w[i] ** 2 * ci)
            a_joint = a_joint + al[i] * _perp(ri) - w[i] ** 2 * ri
            r.append(ri)
            c.append(ci)
        tau = np.zeros(n)
        f, moment = np.zeros(2), 0.0
        for i in reversed(range(n)):
            force = ch[i][2] * (a_com[i] - grav)
            moment = ch[i][4] * al[i] + _cross(c[i], force) + moment + _cross(r[i], f)
            f = force + f
            tau[i] = sign[i] * moment
        return tau


def forward_kinematics(tree, q, frame):
    """Where `frame` (a link of the URDF) is at joint coordinates `q` (by joint name), m."""
    return tree.pose(frame, q)[0]


def minimum_jerk(points, move_s, hold_s, t):
    """The library's minimum-jerk trajectory through `points`: (x, ẋ, ẍ) at t."""
    cycle = move_s + hold_s
    k = min(max(math.floor(t / cycle), 0), max(len(points) - 1, 1) - 1)
    tau = min(max((t - k * cycle) / move_s, 0.0), 1.0)
    t2, t3 = tau * tau, tau ** 3
    s = 10 * t3 - 15 * t3 * tau + 6 * t3 * t2
    ds = 30 * t2 - 60 * t3 + 30 * t3 * tau
    dds = 60 * tau - 180 * t2 + 120 * t3
    a, b = points[k], points[min(k + 1, len(points) - 1)]
    span = b - a
    return a + span * s, span * ds / move_s, span * dds / move_s ** 2


def run(path, duration_s=None, rrd=None):
    """Drives the FMU at `path` with the ported joint impedance. Returns (t, desired, truth q,
    effort) per control instant, radians and N·m."""
    scenario, urdf = resources(path)
    tree = Tree(urdf)
    c, traj = scenario["controller"], scenario["trajectory"]
    if c["kind"] != "joint_impedance" or traj["kind"] != "minimum_jerk":
        raise ValueError("the port covers controller.kind = joint_impedance on a minimum_jerk trajectory")
    if c.get("model_error", 0.0) != 0.0:
        raise ValueError("the port reads the URDF's masses as they are (controller.model_error = 0)")
    joints = c.get("joints") or tree.motors
    if joints != tree.moving or tree.motors != tree.moving:
        raise ValueError("the port covers every joint controlled and driven by its own motor")
    start = np.radians([scenario["initial"][f"{j}_deg"] for j in joints])
    points = [start] + [np.radians(p) for p in traj["points_deg"]]
    move_s, hold_s = traj["move_s"], traj.get("hold_s", 0.0)
    duration_s = duration_s or scenario["scenario"]["duration_s"]
    fmu, vr, md = open_fmu(path, "device", duration_s, rrd)
    h = float(md.defaultExperiment.stepSize)
    g = next(float(v.start) for v in md.modelVariables if v.name == "physics.gravity_mps2")
    k_gain, d_gain = c["stiffness"], c["damping"]
    gravity = g if c.get("gravity_compensation", True) else 0.0
    sensed_q = [vr[f"sensed.{j}.q"] for j in joints]
    sensed_qd = [vr[f"sensed.{j}.qd"] for j in joints]
    truth = [vr[f"truth.{j}.q"] for j in joints]
    effort = [vr[f"motor.{j}.effort"] for j in tree.motors]
    out = []
    steps = int(round(duration_s / h))
    for k in range(steps + 1):
        t = k * h
        q, qd = np.array(fmu.getReal(sensed_q)), np.array(fmu.getReal(sensed_qd))
        x, xd, xdd = minimum_jerk(points, move_s, hold_s, t)
        tau = k_gain * (x - q) + d_gain * (xd - qd)
        if c.get("inverse_dynamics", False):
            tau += tree.rnea(q, qd, xdd, gravity)
        elif gravity:
            tau += tree.rnea(q, 0 * q, 0 * q, gravity)
        out.append(np.concatenate([[t], x, fmu.getReal(truth), tau]))
        if k == steps:
            break
        fmu.setReal(effort, list(tau))
        fmu.doStep(currentCommunicationPoint=t, communicationStepSize=h)
    fmu.terminate()
    fmu.freeInstance()
    a, n = np.array(out), len(joints)
    return a[:, 0], a[:, 1:1 + n], a[:, 1 + n:1 + 2 * n], a[:, 1 + 2 * n:]


def rms_error_deg(desired, truth):
    """Each joint's RMS tracking error as the built-in run measures it: the reference of a
    control instant against the engine's angle one control period later, deg."""
    e = np.degrees(desired[:-1] - truth[1:])
    return np.sqrt(np.mean(e ** 2, 0))


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("fmu")
    ap.add_argument("--rrd")
    a = ap.parse_args()
    t, desired, truth, _ = run(a.fmu, rrd=a.rrd)
    print("RMS tracking error, deg:", ", ".join(f"{e:.4f}" for e in rms_error_deg(desired, truth)))
