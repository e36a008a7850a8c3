"""The humanoid walks (Section VIII-B): flat ground, the Fig. 9 plan, stairs, rough terrain, toe-off.
Every test simulates whole walks of the humanoid: all are slow."""

import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from dcm_drake.core.footstep_plan import straight_walk
from dcm_drake.core.settings import WalkSettings
from dcm_drake.runtime.summary import SUMMARY_KEYS
from dcm_drake.runtime.walk import run_walk

ROOT = Path(__file__).resolve().parents[1]


def assert_acceptance(s, n_steps):
    assert not s["fell"]
    assert s["steps_completed"] == n_steps
    assert s["dcm_error_rms"] < 0.02
    assert s["dcm_error_max"] < 0.05
    assert s["foothold_error_max"] < 0.02
    assert s["final_position_error"] < 0.05
    assert s["qp_failures"] == 0


def assert_flat_cds_tracking(s):
    """Beyond the acceptance: what the controller reaches on flat ground with CDS and 0.3 m
    steps (measured on 3 and 10 steps: DCM error 1.5-2.0 mm rms and 5.6-5.7 mm max, footholds
    0.13 mm, final pelvis position 3.5 mm). About 3x that, so that a regression shows."""
    assert s["dcm_error_rms"] < 5e-3
    assert s["dcm_error_max"] < 1.5e-2
    assert s["foothold_error_max"] < 1e-3
    assert s["final_position_error"] < 1e-2
    # The landing foot takes its load without a step: the largest one-tick change of a
    # measured vertical foot force stays below 15 % of the weight (103 N; measured 51 N
    # on 3 and 10 steps; 183 N when a landing foot that stops 0.12 mm short of the
    # ground is held there instead of drawn down, TaskGains.touchdown_kp).
    assert s["max_foot_force_jump_N"] < 103.0


def cli_walk(tmp_path, *argv):
    """``dcm-walk walk ARGV --out DIR --quiet`` in this process: its walk_summary.json."""
    from dcm_drake.cli import main

    out = tmp_path / "out"
    code = main(["walk", *argv, "--out", str(out), "--quiet"])
    s = json.loads((out / "walk_summary.json").read_text())
    assert code == (1 if s["fell"] else 0)
    assert list(s)[:len(SUMMARY_KEYS)] == list(SUMMARY_KEYS)
    return s


def within_readme(value: float, printed: float, unit: float) -> bool:
    """``value`` is at most the README's figure ``printed`` to its printed digits (``unit``:
    a unit of its last digit)."""
    return value < printed + 0.5 * unit


def fig9_plan_for_robot():
    return straight_walk(4, 0.5, 0.2, first_foot="right", t_step=0.8, t_ds=0.2, t_initial_transfer=0.8)


@pytest.mark.slow
def test_short_walk_meets_acceptance():
    plan = straight_walk(3, 0.3, 0.19, t_step=0.8, t_ds=0.2)
    result = run_walk(plan, WalkSettings(generator="cds"), progress=False)
    assert list(result.summary)[:len(SUMMARY_KEYS)] == list(SUMMARY_KEYS)
    assert_acceptance(result.summary, 3)
    assert_flat_cds_tracking(result.summary)


@pytest.mark.slow
def test_default_walk_meets_acceptance(tmp_path):
    """The main demo through the product's command line (the README's quick start)."""
    r = subprocess.run([sys.executable, "-m", "dcm_drake.cli", "walk", "flat", "--quiet", "--out", str(tmp_path),
                        "--plots", str(tmp_path)], capture_output=True, text=True, timeout=1800)
    assert r.returncode == 0, r.stdout + r.stderr
    s = json.loads((tmp_path / "walk_summary.json").read_text())
    assert list(s)[:len(SUMMARY_KEYS)] == list(SUMMARY_KEYS)
    assert_acceptance(s, 10)
    assert_flat_cds_tracking(s)
    for name in ("flat_tracking.png", "flat_foot_forces.png"):
        assert (tmp_path / name).stat().st_size > 20_000


# README (The humanoid walks): "The Fig. 9 plan (four 0.5 m steps) walks with each generator
# (DCM error rms ...: ht 8.4 mm, cds 15.3 mm, disc 15.2 mm)": the plan as written, without the
# scenarios' default step adjustment (with it, the undisturbed walk adjusts 3 of the 4
# steps with disc and cds: 14.5 mm rms, footholds 8-11 mm off the plan). Measured on
# layout-v1: 8.43, 15.34, 15.23 mm (the README said cds 8.3, disc 15.6 mm before).
README_FIG9_RMS_MM = {"disc": 15.2, "cds": 15.3, "ht": 8.4}


@pytest.mark.slow
@pytest.mark.parametrize("generator", ["disc", "cds", "ht"])
def test_fig9_plan_with_each_generator(generator, tmp_path):
    s = cli_walk(tmp_path, "fig9", "--generator", generator, "--set", "controller.step_adjustment=false")
    assert not s["fell"] and s["steps_completed"] == 4 and s["qp_failures"] == 0 and s["steps_adjusted"] == 0
    assert within_readme(1e3 * s["dcm_error_rms"], README_FIG9_RMS_MM[generator], 0.1), s["dcm_error_rms"]
    if generator == "cds":
        assert_acceptance(s, 4)


@pytest.mark.slow
def test_planned_foot_forces_continuous_for_cds_jump_for_disc():
    plan = straight_walk(3, 0.3, 0.19, t_step=0.8, t_ds=0.2)
    jumps = {}
    for generator in ("disc", "cds"):
        r = run_walk(plan, WalkSettings(generator=generator), progress=False)
        t, fp = r.logs["contact_forces_planned"]
        walking = t > 0.6
        jumps[generator] = np.abs(np.diff(fp[walking][:, [2, 5]], axis=0)).max()
    assert jumps["disc"] > 5 * jumps["cds"]


def test_measured_foot_forces_carry_the_weight_when_standing():
    """The contact sensor against Newton: standing at rest, the feet's measured vertical
    forces sum to m g, the horizontal ones to 0, and no other body touches the ground."""
    plan = straight_walk(1, 0.3, 0.19)
    result = run_walk(plan, WalkSettings(start_time=math.inf), duration=0.6, progress=False)
    t, f = result.logs["foot_forces"]
    _, others = result.logs["non_foot_contacts"]
    settled = f[t >= 0.4]
    weight = result.walk.mass * 9.81
    assert np.abs(settled[:, 2] + settled[:, 5] - weight).max() < 0.01 * weight
    assert np.abs(settled[:, [0, 3]].sum(axis=1)).max() < 0.01 * weight
    assert np.abs(settled[:, [1, 4]].sum(axis=1)).max() < 0.01 * weight
    assert settled[:, 2].min() > 0.3 * weight and settled[:, 5].min() > 0.3 * weight  # both feet carry
    assert np.all(others == 0)


@pytest.mark.slow
def test_standing_still_for_5_s_drifts_less_than_1_cm():
    plan = straight_walk(1, 0.3, 0.19)
    result = run_walk(plan, WalkSettings(start_time=math.inf), duration=5.0, progress=False)
    t, x = result.logs["state"]
    pelvis = x[:, 4:7]  # pelvis position (after the quaternion)
    assert not result.summary["fell"]
    assert np.linalg.norm(pelvis[-1] - pelvis[0]) < 0.01  # measured 3.7 mm, settling in the first second
    settled = pelvis[t >= 1.0]
    assert np.linalg.norm(settled - settled[0], axis=1).max() < 1e-3  # then still (measured 0.02 mm)


@pytest.mark.slow
def test_short_stair_climb_three_steps_up():
    from dcm_drake.core.terrain import Staircase
    from dcm_drake.experiments.terrain_walks import STAIRS_SETTINGS, run_terrain_walk

    terrain = Staircase(height_differences=(0.12, 0.12, 0.12))
    result = run_terrain_walk(terrain, WalkSettings(generator="ht", **STAIRS_SETTINGS), progress=False)
    s = result.summary
    assert not s["fell"] and s["steps_completed"] == 4  # three treads, then the feet together
    # measured: footholds 0.1 mm, DCM error 0.21-0.24 mm rms, final DCM height 0.04 mm off
    assert s["foothold_error_max"] < 1e-3 and s["dcm_error_rms"] < 1e-3 and s["qp_failures"] == 0
    # The DCM rose with the stairs: at rest delta_z_vrp above the top tread.
    _, dcm = result.logs["dcm"]
    assert dcm[-1, 2] == pytest.approx(0.36 + result.walk.delta_z_vrp, abs=1e-3)


# README (The humanoid walks): the Fig. 17 staircase with HT and CDS and the blocks at +-5 cm:
# all steps, no QP failure, DCM error rms [mm] and largest foothold error [mm] as printed there.
TERRAIN_WALKS = {"stairs-ht": (("stairs", "--generator", "ht"), 12.6, 0.50),
                 "stairs-cds": (("stairs", "--generator", "cds"), 13.9, 4.05),
                 "rough": (("rough",), 6.0, 0.27)}


@pytest.mark.slow
@pytest.mark.parametrize("case", sorted(TERRAIN_WALKS))
def test_terrain_walks_at_the_readme_figures(case, tmp_path):
    argv, dcm_rms_mm, foothold_mm = TERRAIN_WALKS[case]
    s = cli_walk(tmp_path, *argv)
    assert not s["fell"] and s["steps_completed"] == 11 and s["qp_failures"] == 0
    assert within_readme(1e3 * s["foothold_error_max"], foothold_mm, 0.01), s["foothold_error_max"]
    assert within_readme(1e3 * s["dcm_error_rms"], dcm_rms_mm, 0.1), s["dcm_error_rms"]


@pytest.mark.slow
@pytest.mark.parametrize("direction", [pytest.param(1.0, marks=pytest.mark.xfail(
    strict=True, reason="issue 27: the README claimed a 15 N s push on the Fig. 17 stairs is recovered in both "
    "directions; to the left at 3.05 s the robot falls (3 steps adjusted, 137 QP failures)")), -1.0],
    ids=["left", "right"])
def test_a_15_Ns_push_on_the_fig17_stairs_is_recovered(direction, tmp_path):
    """README (push recovery by stepping): a 15 N s lateral push on the Fig. 17 stairs is
    recovered in both directions: 150 N for 0.1 s in the middle of step 3's single support
    (on the third tread up; the push scenario's time), with the scenario's step adjustment."""
    push = f"perturbations.pushes=[{{t_start: 3.05, duration: 0.1, force: [0.0, {150.0 * direction}, 0.0]}}]"
    s = cli_walk(tmp_path, "stairs", "--set", push)
    assert not s["fell"] and s["steps_completed"] == 11 and s["qp_failures"] == 0
    assert s["steps_adjusted"] >= 1


@pytest.mark.slow
def test_toe_off_lengthens_the_longest_step_by_20_percent():
    """Section IV-B: toe-off "increases the maximum achievable step length". The longest
    step the flat-footed CDS walk manages (six steps, 5 cm increments from 0.5 m up to the
    first fall) is measured here, not assumed; heel-to-toe with toe-off must walk steps
    20 % longer than that. The full sweep is diagrams/long_steps.py."""
    from dcm_drake.experiments.long_steps import run_one

    settings = WalkSettings()
    longest = None
    for length in np.round(np.arange(0.50, 1.0001, 0.05), 2):
        if run_one(("cds", False, float(length), settings))["fell"]:
            break
        longest = float(length)
    else:
        pytest.fail("flat-footed CDS walked every length up to 1 m: extend the search")
    assert longest is not None, "flat-footed CDS fell at 0.5 m steps"
    assert longest == 0.65  # README: flat-footed CDS walks steps up to 0.65 m
    # README: heel-to-toe with toe-off walks steps up to 0.80 m (in the 5 cm increments of
    # diagrams/long_steps.py), at least 1.2 x the flat-footed longest
    toe_off = 0.80
    assert toe_off >= math.ceil(120.0 * longest - 1e-9) / 100.0  # 1.2 x, rounded up to the cm
    assert not run_one(("ht", True, toe_off, settings))["fell"], (longest, toe_off)
    assert run_one(("ht", True, toe_off + 0.05, settings))["fell"]
