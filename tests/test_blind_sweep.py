"""``dcm-walk sweep blind`` (issue 22): its grid, its bad input, and a cell of it against a
direct ``dcm-walk walk`` of the same scenario."""

from __future__ import annotations

import pytest

from dcm_drake.cli import main
from dcm_drake.core.terrain import BlockField, FlatGround, Step
from dcm_drake.experiments.sweeps import blind
from dcm_drake.formats import strict_json
from dcm_drake.scenario.files import load_scenario, shipped_scenarios
from dcm_drake.scenario.setup import walk_setup
from dcm_drake.scenario.yaml_io import parse_override


def test_default_grid_is_the_issues():
    runs = blind.blind_runs()
    steps = sorted({round(100 * r.value) for r in runs if r.kind == "step"})
    assert steps == [-12, -10, -8, -5, -3, 2, 4, 5, 6]
    blocks = {(round(100 * r.value), r.seed, r.touchdown_detection) for r in runs if r.kind == "blocks"}
    assert blocks == {(c, s, td) for c in (2, 3, 4, 5) for s in range(10) for td in (True, False)}
    assert len(runs) == 2 * 9 + 2 * 40


@pytest.mark.parametrize("run", [blind.BlindRun("step", -0.08, True), blind.BlindRun("step", 0.04, False),
                                 blind.BlindRun("blocks", 0.03, True, 7, n_steps=4)])
def test_each_run_is_the_shipped_blind_scenario_on_its_world(run):
    """The world is the unseen terrain, the map flat, the plan 0.3 m steps on the map."""
    overrides = [parse_override(s) for s in run.overrides()]
    setup = walk_setup(load_scenario(shipped_scenarios()["blind_step_down"], overrides))
    expected = Step(edge_x=1.05, rise=run.value) if run.kind == "step" else BlockField(height_range=run.value,
                                                                                         seed=run.seed)
    assert setup.terrain == expected
    assert setup.terrain_map == FlatGround()
    assert setup.settings.touchdown_detection is run.touchdown_detection
    assert setup.plan.n_steps == run.n_steps
    assert all(s.position[2] == 0.0 for s in setup.plan.steps)


@pytest.mark.parametrize("argv, option", [
    (["--step-heights=0"], "--step-heights"), (["--step-heights=-40"], "--step-heights"),
    (["--step-heights=nan"], "--step-heights"), (["--step-heights=2,x"], "--step-heights"),
    (["--block-ranges=-2"], "--block-ranges"), (["--block-seeds", "0"], "--block-seeds"),
    (["--walk-steps", "3"], "--walk-steps"), (["--walk-steps", "0", "--step-heights="], "--walk-steps"),
    (["--runs", "5"], "--runs"), (["--backend", "dask"], "--backend"),
    (["--step-heights=", "--block-ranges="], "--step-heights")])
def test_blind_sweep_bad_input_exits_2_naming_the_option(argv, option, capsys, tmp_path):
    assert main(["sweep", "blind", *argv, "--out", str(tmp_path / "o")]) == 2
    assert option in capsys.readouterr().err
    assert not (tmp_path / "o").exists()  # refused before anything ran


@pytest.mark.slow
def test_a_sweep_cell_is_the_direct_walk_of_its_scenario(tmp_path, capsys):
    """One cell of the sweep (blocks +/-5 cm, seed 0, detection on, one step: the right foot
    lands on the unseen block of column 0, 2.3 cm below the flat map) against ``dcm-walk walk
    blind_step_down --set ...`` run on its own; resumed from its sweep.json, the sweep runs
    nothing again."""
    out = tmp_path / "sweep"
    argv = ["sweep", "blind", "--step-heights=", "--block-ranges=5", "--block-seeds", "1", "--detection", "on",
            "--walk-steps", "1", "--out", str(out)]
    assert main(argv) == 0
    text = capsys.readouterr().out
    assert "1/1 blocks +/-5 cm seed 0, detection on" in text and "wrote" in text and (out / "sweep.png").is_file()
    sweep = strict_json.loads((out / "sweep.json").read_text())
    (run,) = sweep["runs"]
    walk = ["walk", "blind_step_down", "--quiet", "--out", str(tmp_path / "walk")]
    for s in run["set"]:
        walk += ["--set", s]
    assert main(walk) == 0
    direct = strict_json.loads((tmp_path / "walk" / "walk_summary.json").read_text())
    for key in blind.RUN_KEYS:
        assert run["outcome"][key] == direct[key], key
    assert run["outcome"]["walked"] is (not direct["fell"] and direct["steps_completed"] == 1)
    block = BlockField(height_range=0.05, seed=0).heights[0, 1]  # column 0, the right lane (lane 1)
    assert block == pytest.approx(-0.023, abs=1e-3)
    assert direct["late_touchdowns"] == 1
    assert direct["max_touchdown_height_error"] == pytest.approx(block, abs=2e-3)  # the sole on the block's top
    (cell,) = sweep["table"]
    assert (cell["kind"], cell["value_m"], cell["touchdown_detection"], cell["runs"]) == ("blocks", 0.05, True, 1)
    assert main(argv) == 0
    assert "(in sweep.json)" in capsys.readouterr().out


@pytest.mark.slow
def test_an_unseen_4_cm_step_up_is_walked_with_detection_and_not_without(tmp_path, capsys):
    """README (blind walks): the sweep's +4 cm cell on a 5-step walk (the step lies between the
    3rd and 4th footholds): with touchdown detection the robot walks it (0 QP failures; the
    foot lands early on the step and the plan is re-anchored, measured 2.5 mm DCM error rms);
    on timed phases it falls (measured at 4.85 s, 249 QP failures). (~60 CPU-s: 2 walks
    through the CLI.)"""
    out = tmp_path / "sweep"
    assert main(["sweep", "blind", "--step-heights=4", "--block-ranges=", "--detection", "both", "--walk-steps", "5",
                 "--out", str(out), "--quiet"]) == 0
    sweep = strict_json.loads((out / "sweep.json").read_text())
    cells = {c["touchdown_detection"]: c for c in sweep["table"]}
    assert cells[True]["walked"] == 1 and cells[True]["qp_failures_total"] == 0
    assert cells[True]["dcm_error_rms_median"] < 7.5e-3  # 3 x the measured 2.5 mm
    (on,) = [r for r in sweep["runs"] if r["outcome"]["walked"]]
    assert on["outcome"]["early_touchdowns"] >= 1  # the foot meets the step before its planned touchdown
    assert cells[False]["walked"] == 0
    (off,) = [r for r in sweep["runs"] if not r["outcome"]["walked"]]
    assert off["outcome"]["fell"] and off["outcome"]["fall_time"] < 6.0
