"""FMI co-simulation with a real client (FMPy): the FMUs that `rehabsim fmu` writes for the
cable leg, ROMRES, the six-bar and a device (described by its URDF) pass `fmpy.validate_fmu`,
and controllers written in Python put on rehabsim's physics reproduce the built-in runs.

Needs the rehabsim binary and the FMU's cdylib beside it (`cargo build --release -p rehabsim
-p rehabsim-fmu`), found in $CARGO_TARGET_DIR/release (default target/release).
Prints 'N passed, M failed' and exits non-zero on a failure.
"""

import csv
import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np
from fmpy import simulate_fmu
from fmpy.validation import validate_fmu

sys.path.insert(0, str(Path(__file__).parent))
import fmu_cable_leg  # noqa: E402
import fmu_device  # noqa: E402
import fmu_sixbar  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
BIN = Path(os.environ.get("CARGO_TARGET_DIR", ROOT / "target")) / "release" / "rehabsim"
TMP = Path(tempfile.mkdtemp(prefix="rehabsim-fmu-"))
RESULTS = []


def check(name, ok, detail):
    RESULTS.append(ok)
    print(f"{'ok  ' if ok else 'FAIL'} {name}: {detail}")


def rehabsim(*args):
    subprocess.run([str(BIN), *map(str, args)], check=True, stdout=subprocess.DEVNULL)


def export(scenario, name, *extra):
    out = TMP / f"{name}.fmu"
    rehabsim("fmu", ROOT / "scenarios" / scenario, "--out", out, *extra)
    return out


def builtin_csv(scenario):
    path = TMP / f"{Path(scenario).stem}.csv"
    rehabsim("run", ROOT / "scenarios" / scenario, "--no-rrd", "--csv", path)
    with open(path) as f:
        rows = list(csv.DictReader(f))
    return {k: np.array([float(r[k]) for r in rows]) for k in rows[0]}


def test_validate(fmus):
    for name, path in fmus.items():
        problems = validate_fmu(str(path))
        check(f"validate_fmu {name}", problems == [], problems or "no problem")


def test_cable_leg(path):
    ref = builtin_csv("cable_leg_passive.toml")
    rrd = TMP / "cable_leg_fmu.rrd"
    t, q = fmu_cable_leg.run(str(path), 20.0, rrd=str(rrd))
    k = np.round(ref["t_s"] / fmu_cable_leg.PERIOD_S).astype(int)
    err = np.max(np.abs(q[k] - np.stack([ref["thigh_actual_deg"], ref["knee_actual_deg"]], 1)), 0)
    check("cable leg: NumPy controller through the FMU vs the built-in passive run (20 s)",
          bool(np.all(err < 0.05)), f"max |dθ| hip {err[0]:.2e} deg, knee {err[1]:.2e} deg (bound 0.05)")
    check("cable leg: the FMU writes its .rrd (parameter rrd)", rrd.is_file() and rrd.stat().st_size > 10000,
          f"{rrd.name}: {rrd.stat().st_size if rrd.is_file() else 0} bytes")


def test_romres_inside(path):
    ref = builtin_csv("romres_passive.toml")
    res = simulate_fmu(str(path), stop_time=20.0, output_interval=0.02,
                       output=["truth.limb.q", "truth.pulley1.q", "truth.pulley2.q"])
    n = len(res)
    limb = np.degrees(res["truth.limb.q"])
    err_limb = np.max(np.abs(limb - ref["limb_actual_deg"][:n]))
    err_pulley = max(np.max(np.abs(res[f"truth.pulley{i}.q"] - ref[f"pulley{i}_actual_rad"][:n])) for i in (1, 2))
    check("ROMRES passive, controller inside (fmpy.simulate_fmu, 20 s) vs built-in",
          bool(err_limb < 0.05 and err_pulley < 1e-6),
          f"{n} samples, max |dθ_limb| {err_limb:.2e} deg, max |dθ_pulley| {err_pulley:.2e} rad")


def test_sixbar(path):
    report = TMP / "sixbar.json"
    rehabsim("run", ROOT / "scenarios" / "sixbar_passive.toml", "--no-rrd", "--json", report)
    builtin = json.loads(report.read_text())["metrics"]["crank_speed_mean_rad_s"]
    x = fmu_sixbar.run(str(path), speed=2.95, duration_s=20.0)
    w = fmu_sixbar.mean_speed(x, 5.0)
    rel = abs(w - builtin) / builtin
    check("six-bar: Python crank-speed PD through the FMU at the built-in speed",
          rel < 0.01, f"mean {w:.4f} rad/s vs built-in {builtin:.4f} rad/s ({100 * rel:.3f} %, bound 1 %)")


def test_device_inside(path):
    ref = builtin_csv("device_reaching_passive.toml")
    _, urdf = fmu_device.resources(str(path))
    tree = fmu_device.Tree(urdf)
    res = simulate_fmu(str(path), stop_time=24.0, output_interval=0.02,
                       output=[f"truth.{j}.q" for j in tree.moving])
    handle = np.array([fmu_device.forward_kinematics(tree, {j: r[f"truth.{j}.q"] for j in tree.moving}, "handle")
                       for r in res]) * 1000.0
    k = np.searchsorted(ref["t_s"], res["time"] - 1e-9)
    ok = (k < len(ref["t_s"])) & (np.abs(ref["t_s"][np.minimum(k, len(ref["t_s"]) - 1)] - res["time"]) < 1e-9)
    k = k[ok]
    err = np.max(np.abs(handle[ok] - np.stack([ref["x_actual_mm"][k], ref["z_actual_mm"][k]], 1)))
    check("device (five-bar reaching, human arm), controller inside (simulate_fmu, 24 s) vs built-in",
          bool(err < 0.05 and ok.sum() > 1000),
          f"{ok.sum()} samples, handle from the truth joints: max |dx| {err:.2e} mm (bound 0.05 mm)")


def test_device_python(path):
    report, table = TMP / "device_arm.json", TMP / "device_arm.csv"
    rehabsim("run", ROOT / "scenarios" / "device_arm.toml", "--no-rrd", "--json", report, "--csv", table)
    metrics = json.loads(report.read_text())["metrics"]
    with open(table) as f:
        rows = list(csv.DictReader(f))
    ref = {k: np.array([float(r[k]) for r in rows]) for k in rows[0]}
    t, desired, truth, _ = fmu_device.run(str(path))
    rms = fmu_device.rms_error_deg(desired, truth)
    builtin = np.array([metrics["rms_err_shoulder_deg"], metrics["rms_err_elbow_deg"]])
    k = np.round(ref["t_s"] / (t[1] - t[0])).astype(int)
    dq = np.max(np.abs(np.degrees(truth[k]) - np.stack([ref["shoulder_actual_deg"], ref["elbow_actual_deg"]], 1)))
    rel = np.max(np.abs(rms - builtin) / builtin)
    check("device arm: Python joint impedance (URDF model, gravity and inverse dynamics) through the FMU",
          bool(rel < 0.01 and dq < 0.05 and np.all(rms < 0.5)),
          f"RMS error shoulder {rms[0]:.4f} deg, elbow {rms[1]:.4f} deg vs built-in {builtin[0]:.4f}, "
          f"{builtin[1]:.4f} ({100 * rel:.2g} %, bound 1 %; figure bound 0.5 deg); max |dθ| vs built-in {dq:.1e} deg")


def main():
    fmus = {
        "cable_leg": export("cable_leg_passive.toml", "cable_leg"),
        "romres (controller inside)": export("romres_passive.toml", "romres", "--controller-inside"),
        "sixbar": export("sixbar_passive.toml", "sixbar"),
        "cable_leg (controller inside)": export("cable_leg_passive.toml", "cable_leg_inside", "--controller-inside"),
        "device (five-bar reaching)": export("device_reaching_passive.toml", "device_reaching"),
        "device (five-bar reaching, controller inside)": export("device_reaching_passive.toml", "device_reaching_inside",
                                                                "--controller-inside"),
        "device (two-link arm)": export("device_arm.toml", "device_arm"),
    }
    test_validate(fmus)
    test_cable_leg(fmus["cable_leg"])
    test_romres_inside(fmus["romres (controller inside)"])
    test_sixbar(fmus["sixbar"])
    test_device_inside(fmus["device (five-bar reaching, controller inside)"])
    test_device_python(fmus["device (two-link arm)"])
    failed = RESULTS.count(False)
    print(f"{len(RESULTS) - failed} passed, {failed} failed")
    sys.exit(1 if failed else 0)


if __name__ == "__main__":
    main()
