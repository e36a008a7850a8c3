"""The reduced closed loop walking the Fig. 9 plan (diagrams/reduced_walk.py): exact
DCM tracking without perturbations, and a Section VI effect (CoM offset, eq. 40) on a walk."""

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from dcm_drake.builders.reduced_model import Perturbations
from dcm_drake.experiments.reduced_walk import run_walk

ROOT = Path(__file__).resolve().parents[1]


def test_script_tracks_fig9_walk_and_writes_outputs(tmp_path):
    out = tmp_path / "walk"
    r = subprocess.run([sys.executable, str(ROOT / "diagrams" / "reduced_walk.py"), "--generator", "cds",
                        "--out", str(out)], capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    assert "max |xi - xi_d|" in r.stdout and "cds" in r.stdout
    data = json.loads((out / "reduced_walk.json").read_text())
    assert set(data) == {"cds"}
    s = data["cds"]
    assert 0.0 < s["dcm_error_max"] < 1e-6
    assert 0.0 < s["vrp_error_max"] < 1e-6
    assert s["duration_s"] == pytest.approx(5.0, abs=1e-9)  # the walk comes to rest at 4 s, plus 1 s
    # the simulated time per wall-clock second of the run it reports (no bound on the speed)
    assert s["real_time_factor"] == pytest.approx(s["duration_s"] / s["wall_time_s"], rel=1e-12)
    assert (out / "reduced_walk_cds.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert not (out / "reduced_walk_disc.png").exists()


def test_com_offset_on_a_walk_gives_the_stationary_error_of_eq40():
    # (39) with a constant CoM offset: e_dot = -k_xi (e + delta_x) whatever the reference does,
    # so from e(0) = 0 the true DCM error is -delta_x (1 - exp(-k_xi t)) through the whole walk.
    dx, k = np.array([0.02, -0.01, 0.0]), 3.0
    run = run_walk("disc", k_xi=k, perturbations=Perturbations(com_offset=tuple(dx)), accuracy=1e-8)
    e = run.data["dcm"] - run.data["dcm_desired"]
    expected = -dx[None, :] * (1.0 - np.exp(-k * run.times))[:, None]
    assert np.abs(e - expected).max() < 1e-6
    np.testing.assert_allclose(e[-1], -dx, atol=1e-6)
    assert run.dcm_error_max == pytest.approx(0.02, abs=1e-6)
