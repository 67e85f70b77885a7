#!/usr/bin/env python3
"""Test of scripts/torch_to_rehabsim.py (run by .ci/run): a state_dict of an
nn.Sequential(Linear(4, 32), ReLU(), Linear(32, 1)) written as .npz with the documented keys,
converted, evaluated through the weights file's documented layout (src/nn.rs) in NumPy, gives
what the original network gives; a wrong shape is an error."""

from __future__ import annotations

import json
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent


def rehabsim_forward(w: dict, x: np.ndarray) -> np.ndarray:
    xs = (x - np.array(w["input_mean"])) / np.array(w["input_std"])
    a = np.maximum(0.0, xs @ np.array(w["w1"]).T + np.array(w["b1"]))
    return w["output_mean"] + w["output_std"] * (a @ np.array(w["w2"]) + w["b2"])


def main() -> int:
    rng = np.random.default_rng(1)
    state = {
        "0.weight": rng.normal(size=(32, 4)),
        "0.bias": rng.normal(size=32),
        "2.weight": rng.normal(size=(1, 32)),
        "2.bias": rng.normal(size=1),
    }
    norm = {"input_mean": [1.0, -2.0, 3.0, 0.5], "input_std": [10.0, 5.0, 1.8, 3.0], "output_mean": 0.7, "output_std": 2.5}
    x = rng.normal(size=(50, 4)) * 4.0
    xs = (x - np.array(norm["input_mean"])) / np.array(norm["input_std"])
    torch_like = np.maximum(0.0, xs @ state["0.weight"].T + state["0.bias"]) @ state["2.weight"].T + state["2.bias"]
    expected = norm["output_mean"] + norm["output_std"] * torch_like[:, 0]
    with tempfile.TemporaryDirectory() as d:
        npz, nj, out = Path(d) / "h.npz", Path(d) / "norm.json", Path(d) / "w.json"
        np.savez(npz, **state)
        nj.write_text(json.dumps(norm))
        run = [sys.executable, str(HERE / "torch_to_rehabsim.py"), str(npz), "--out", str(out), "--normalisation", str(nj)]
        subprocess.run(run, check=True, stdout=subprocess.DEVNULL)
        w = json.loads(out.read_text())
        assert w["format"] == "rehabsim-mlp/1" and w["hidden"] == 32 and len(w["w1"]) == 32 and len(w["w1"][0]) == 4
        got = rehabsim_forward(w, x)
        assert np.max(np.abs(got - expected)) < 1e-12, np.max(np.abs(got - expected))
        bad = dict(state, **{"2.weight": rng.normal(size=(2, 32))})
        np.savez(npz, **bad)
        r = subprocess.run(run, capture_output=True, text=True)
        assert r.returncode == 1 and "shapes" in r.stderr, r.stderr
    print("ok: the converted network gives the original's outputs; a wrong shape is an error")
    return 0


if __name__ == "__main__":
    sys.exit(main())
