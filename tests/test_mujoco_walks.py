"""The scenario set on MuJoCo (the issue's acceptance): standing 5 s, the flat walk, the
Fig. 17 stairs, the shipped push, turn_in_place, Talos and G1 flat, each with 0 QP
failures; and compare-engines on one of them. Whole walks: all slow. Skipped without the
``mujoco`` extra (and Talos/G1 without the ``robots`` extra)."""

import json

import pytest
from test_robot_loader import require_example_robot_data

from dcm_drake.cli import main
from dcm_drake.experiments.engine_comparison import Entry, entry_setup

pytest.importorskip("mujoco")

#: entry -> (largest DCM error rms [m], largest foothold error [m]) accepted on MuJoCo: about
#: 3x what it reaches (measured with dcm-walk compare-engines, README "Two physics engines").
SCENARIOS = {  # measured on MuJoCo: DCM error rms, foothold error max
    "flat,plan.n_steps=0,simulation.duration=5": (2.5e-4, None),  # 0.069 mm
    "flat": (8e-3, 4.5e-4),  # 2.61 mm, 0.14 mm
    "stairs": (3.8e-2, 6.5e-3),  # 12.65 mm, 2.13 mm
    "push": (1.5e-2, None),  # 5.04 mm (its footholds are adjusted: 57 mm from the plan on both engines)
    "turn_in_place": (1.1e-3, 4e-4),  # 0.35 mm, 0.12 mm
    "flat@talos": (2.3e-3, 3e-4),  # 0.74 mm, 0.10 mm
    "flat@g1": (9e-3, 2.6e-4),  # 2.98 mm, 0.086 mm
}


@pytest.mark.slow
@pytest.mark.parametrize("text", list(SCENARIOS))
def test_the_scenario_walks_on_mujoco(text):
    entry = Entry.parse(text)
    if entry.robot:
        require_example_robot_data()
    setup = entry_setup(entry, "mujoco")
    result = setup.run(progress=False)
    s = result.summary
    rms, foothold = SCENARIOS[text]
    assert s["engine"] == "mujoco"
    assert not s["fell"], result.fall_cause
    assert s["steps_completed"] == (0 if s.get("standing") else setup.plan.n_steps)
    assert s["qp_failures"] == 0
    assert s["dcm_error_rms"] < rms
    if foothold is not None:
        assert s["foothold_error_max"] < foothold


@pytest.mark.slow
def test_compare_engines_writes_one_table(tmp_path, capsys):
    """Both engines on a short standing run: one row each, the markdown table printed and
    written, the JSON strict."""
    code = main(["compare-engines", "flat,plan.n_steps=0,simulation.duration=1", "--out", str(tmp_path), "--quiet"])
    out = capsys.readouterr().out
    assert code == 0
    data = json.loads((tmp_path / "compare_engines.json").read_text())
    assert [r["engine"] for r in data["rows"]] == ["drake", "mujoco"]
    assert all(r["walked"] and r["qp_failures"] == 0 for r in data["rows"])
    table = (tmp_path / "compare_engines.md").read_text()
    assert table.strip() in out and table.count("\n") == 4


#: The first runs of the 200-run humanoid push sweep without step adjustment (seed 0), as the
#: README's MuJoCo sweep reports them: whether each recovered. The same runs on Drake give the
#: same outcomes (README, "Two physics engines"); the sample's own figure is checked too.
PUSH_SAMPLE = 10
PUSH_SAMPLE_RECOVERED = 7  # README: 7 of the first 10 on each engine (Wilson 95 % 39.7-89.2 %)


@pytest.mark.slow
def test_the_push_sweep_sample_agrees_run_by_run_on_both_engines(tmp_path):
    outcomes = {}
    for engine in ("drake", "mujoco"):
        out = tmp_path / engine
        code = main(["sweep", "pushes", "--runs", str(PUSH_SAMPLE), "--step-adjustment", "off", "--engine", engine,
                     "--quiet", "--out", str(out)])
        assert code == 0
        sweep = json.loads((out / "sweep.json").read_text())
        outcomes[engine] = [r["outcome"]["success"] for r in sweep["variants"]["humanoid"]["runs"]]
    assert len(outcomes["mujoco"]) == PUSH_SAMPLE
    assert outcomes["mujoco"] == outcomes["drake"]
    assert sum(outcomes["mujoco"]) == PUSH_SAMPLE_RECOVERED
