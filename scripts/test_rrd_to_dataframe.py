#!/usr/bin/env python3
"""Test of scripts/rrd_to_dataframe.py (run by .ci/run in its venv): the bundled passive run,
recorded to .rrd and CSV by the release binary, loads into two DataFrames whose thigh and knee
angle columns agree to the recording's float precision, at the same times.

    python scripts/test_rrd_to_dataframe.py   (the binary: $REHABSIM_BIN, else
                                               $CARGO_TARGET_DIR/release/rehabsim, else target/)
"""

from __future__ import annotations

import os
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
from rrd_to_dataframe import load  # noqa: E402

REPO = HERE.parent


def binary() -> Path:
    if "REHABSIM_BIN" in os.environ:
        return Path(os.environ["REHABSIM_BIN"])
    target = Path(os.environ.get("CARGO_TARGET_DIR", REPO / "target"))
    return target / "release" / "rehabsim"


def main() -> int:
    with tempfile.TemporaryDirectory() as d:
        rrd, csv = Path(d) / "passive.rrd", Path(d) / "passive.csv"
        subprocess.run(
            [str(binary()), "run", str(REPO / "scenarios/cable_leg_passive.toml"), "--rrd", str(rrd), "--csv", str(csv)],
            check=True,
            stdout=subprocess.DEVNULL,
        )
        from_rrd, from_csv = load(rrd), load(csv)
    assert len(from_rrd) == len(from_csv) > 1000, (len(from_rrd), len(from_csv))
    assert np.array_equal(from_rrd.index.to_numpy(), from_csv.index.to_numpy()) or np.max(
        np.abs(from_rrd.index.to_numpy() - from_csv.index.to_numpy())
    ) < 1e-9, "the same sample times"
    for legend, column in [
        ("thigh actual [angle_deg]", "thigh_actual_deg"),
        ("knee actual [angle_deg]", "knee_actual_deg"),
        ("thigh desired [angle_deg]", "thigh_desired_deg"),
    ]:
        a, b = from_rrd[legend].to_numpy(), from_csv[column].to_numpy()
        worst = float(np.max(np.abs(a - b) / np.maximum(1.0, np.abs(b))))
        assert worst < 1e-12, f"{legend} vs {column}: {worst}"
        assert np.ptp(b) > 1.0, f"{column} moves"
    print(f"ok: {len(from_rrd)} rows, {len(from_rrd.columns)} series; thigh and knee agree with the CSV")
    return 0


if __name__ == "__main__":
    sys.exit(main())
