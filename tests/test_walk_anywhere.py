"""Walking anywhere on the humanoid: !WalkTo / !Velocity scenarios, the strict JSON summary,
and the acceptance walks (slow)."""

import json
import math

import numpy as np
import pytest

from dcm_drake.errors import InvalidInputError
from dcm_drake.scenario.files import load_scenario, resolve_scenario_path, scenario_from_data
from dcm_drake.scenario.setup import walk_setup


def strict_loads(text: str):
    """json.loads that refuses NaN / Infinity (as JSON.parse does)."""
    def refuse(name):
        raise ValueError(f"not strict JSON: {name}")
    return json.loads(text, parse_constant=refuse)


def scenario(plan: dict, **extra):
    return scenario_from_data({"plan": plan, **extra}, where="s.yaml")


# ---- scenario tags ------------------------------------------------------------------------------
def test_walk_to_tag_makes_the_planner_s_plan():
    from dcm_drake.core.footstep_planner import StepOptions, walk_to

    s = scenario({"_tag": "!WalkTo", "goal": [1.0, 1.0, math.pi / 2], "path": "arc", "step_length": 0.2},
                 timing={"t_step": 0.9})
    plan = walk_setup(s).plan
    want = walk_to((1.0, 1.0, math.pi / 2), options=StepOptions(path="arc", step_length=0.2), t_step=0.9)
    assert [f.position.tolist() for f in plan.steps] == [f.position.tolist() for f in want.steps]
    assert set(plan.step_durations) == {0.9}


def test_velocity_tag_makes_the_planner_s_plan():
    s = scenario({"_tag": "!Velocity", "velocity": [0.3, 0.0, 0.0], "duration": 4.0})
    plan = walk_setup(s).plan
    assert plan.n_steps == 5 + 1  # 4 s / 0.8 s, then the closing step
    assert plan.steps[-1].position[0] == pytest.approx(5 * 0.24)


def test_walk_to_on_a_terrain_lifts_the_footholds():
    s = scenario({"_tag": "!WalkTo", "goal": [1.2, 0.0, 0.0]},
                 terrain={"_tag": "!Staircase", "height_differences": [0.05, 0.05], "tread_depth": 0.5,
                          "first_tread_x": 0.6, "width": 2.0})
    setup = walk_setup(s)
    for f in setup.plan.steps:
        assert f.position[2] == pytest.approx(setup.terrain.height(*f.position[:2]))
    assert max(f.position[2] for f in setup.plan.steps) == pytest.approx(0.1)


@pytest.mark.parametrize("plan, key", [
    ({"_tag": "!WalkTo"}, "s.yaml: plan.goal"),
    ({"_tag": "!WalkTo", "goal": [1, 0]}, "s.yaml: plan.goal"),
    ({"_tag": "!WalkTo", "goal": [0, 0, 0]}, "s.yaml: plan.goal"),
    ({"_tag": "!WalkTo", "goal": [1, 0, 0], "path": "zigzag"}, "s.yaml: plan.path"),
    ({"_tag": "!WalkTo", "goal": [1, 0, 0], "step_length": -0.1}, "s.yaml: plan.step_length"),
    ({"_tag": "!WalkTo", "goal": [1, 0, 0], "turn_per_step": 3.0}, "s.yaml: plan.turn_per_step"),
    ({"_tag": "!WalkTo", "goal": [1, 0, 0], "speed": 1.0}, "s.yaml: plan.speed"),
    ({"_tag": "!Velocity"}, "s.yaml: plan.velocity"),
    ({"_tag": "!Velocity", "velocity": [0, 0, 0]}, "s.yaml: plan.velocity"),
    ({"_tag": "!Velocity", "velocity": [3.0, 0, 0]}, "s.yaml: plan.velocity"),
    ({"_tag": "!Velocity", "velocity": [0.3, 0, 0], "duration": 0}, "s.yaml: plan.duration"),
])
def test_bad_planner_keys_are_named(plan, key):
    with pytest.raises(InvalidInputError) as e:
        scenario(plan)
    assert e.value.field == key, str(e.value)


@pytest.mark.parametrize("name, goal", [("turn_in_place", (0, 0, math.pi)), ("arc", (1, 1, math.pi / 2)),
                                        ("behind_side", (-1, 0.5, 0))])
def test_shipped_walk_anywhere_scenarios_end_at_their_goals(name, goal):
    plan = walk_setup(load_scenario(resolve_scenario_path(name))).plan
    x, y, yaw = goal
    n = np.array([-math.sin(yaw), math.cos(yaw)])
    ends = {f.side.value: f for f in plan.steps[-2:]}
    np.testing.assert_allclose(ends["left"].position[:2], np.array([x, y]) + 0.095 * n, atol=1e-6)
    np.testing.assert_allclose(ends["right"].position[:2], np.array([x, y]) - 0.095 * n, atol=1e-6)


# ---- strict JSON summary ----------------------------------------------------------------------------
def test_summary_with_nan_is_written_as_strict_json(tmp_path):
    from dcm_drake.runtime.summary import SUMMARY_KEYS, write_summary

    summary = {k: 0.0 for k in SUMMARY_KEYS}
    summary.update(fell=True, final_position_error=math.nan, real_time_factor=math.inf, extra=[1.0, math.nan],
                   null_reasons={"final_position_error": "the robot fell at t = 1.000 s: it has no final stance"})
    path = tmp_path / "walk_summary.json"
    write_summary(summary, path)
    text = path.read_text()
    with pytest.raises(ValueError):
        strict_loads('{"a": NaN}')  # the checker refuses what JSON.parse refuses
    data = strict_loads(text)
    assert list(data)[:len(SUMMARY_KEYS)] == list(SUMMARY_KEYS)
    assert data["final_position_error"] is None and data["real_time_factor"] is None and data["extra"][1] is None
    assert "fell" in data["null_reasons"]["final_position_error"]
    assert set(data["null_reasons"]) == {"final_position_error", "real_time_factor", "extra[1]"}


def test_a_fall_writes_null_and_the_reason(tmp_path):
    """A real fall (a 600 N shove for 0.3 s while standing) writes strict JSON."""
    from dcm_drake.core.footstep_plan import straight_walk
    from dcm_drake.runtime.summary import write_summary
    from dcm_drake.runtime.walk import run_walk
    from dcm_drake.systems.pushes import Push

    plan = straight_walk(2, 0.3, 0.19)
    result = run_walk(plan, duration=3.0, pushes=(Push(0.3, 0.3, (0.0, 600.0, 0.0)),), progress=False)
    assert result.summary["fell"]
    assert math.isnan(result.summary["final_position_error"])
    write_summary(result.summary, tmp_path / "walk_summary.json")
    data = strict_loads((tmp_path / "walk_summary.json").read_text())
    assert data["final_position_error"] is None
    assert data["null_reasons"]["final_position_error"].startswith("the robot fell at t = ")


# ---- acceptance walks (the humanoid) --------------------------------------------------------------
GOALS = [(2, 0, 0), (1, 1, math.pi / 2), (0, 0, math.pi), (-1, 0.5, 0), (0, 1, 0)]
# The README's table (Walking anywhere): steps, final feet vs the goal stance [mm, mrad], DCM
# error rms [mm]; each figure is checked to its printed digits (an upper bound: the figure
# plus half a unit of its last digit). Footholds at touchdown: within 0.13 mm, 0.12 mrad.
README_WALK_TO = {(2, 0, 0): (9, 0.08, 0.15, 0.23),  # after issue 28: 0.148 mrad (before: 0.083 mm, 0.134 mrad, 0.229 mm)
                  (1, 1, math.pi / 2): (8, 0.25, 0.52, 0.22),
                  (0, 0, math.pi): (12, 0.18, 0.78, 0.12), (-1, 0.5, 0): (8, 0.14, 0.29, 0.16),  # 0.135 mm after issue 28
                  (0, 1, 0): (14, 0.16, 0.21, 0.14)}


@pytest.mark.slow
@pytest.mark.parametrize("goal", GOALS, ids=[f"goal{g}" for g in range(len(GOALS))])
def test_walk_to_goal_acceptance(goal):
    from dcm_drake.core.footstep_planner import walk_to
    from dcm_drake.experiments.walk_anywhere import final_stance_error, sole_poses
    from dcm_drake.runtime.walk import run_walk

    steps, feet_mm, feet_mrad, rms_mm = README_WALK_TO[goal]
    plan = walk_to(goal)
    assert plan.n_steps == steps
    result = run_walk(plan, progress=False)
    s = result.summary
    assert not s["fell"] and s["steps_completed"] == plan.n_steps and s["qp_failures"] == 0
    assert s["dcm_error_rms"] < (rms_mm + 0.005) * 1e-3
    assert s["foothold_error_max"] < 0.135e-3 and s["foothold_yaw_error_max"] < 0.125e-3
    # The soles at the end against the goal stance computed here (goal +- half the stance
    # width along the goal's normal, the goal's yaw) ...
    _, x = result.logs["state"]
    poses = sole_poses(result.walk, x[-1, :result.walk.control_model.nq])
    gx, gy, gyaw = goal
    normal = np.array([-math.sin(gyaw), math.cos(gyaw)])
    for side, (p, yaw) in poses.items():
        want = np.array([gx, gy]) + side.sign * 0.095 * normal
        assert np.linalg.norm(p[:2] - want) < (feet_mm + 0.005) * 1e-3
        assert abs(math.remainder(yaw - gyaw, 2 * math.pi)) < (feet_mrad + 0.005) * 1e-3
    # ... and the plan's final stance (the README's figure)
    position, yaw = final_stance_error(result.walk, result.logs)
    assert position < (feet_mm + 0.005) * 1e-3 and yaw < (feet_mrad + 0.005) * 1e-3


VELOCITIES = [(0.3, 0, 0), (0, 0.1, 0), (0.2, 0, 0.3)]


@pytest.mark.slow
@pytest.mark.parametrize("command", VELOCITIES, ids=["forward", "sideways", "arc"])
def test_velocity_acceptance(command):
    """8 s of the command: the pelvis's mean velocity in its heading frame between the
    touchdowns of the command's second and last steps (4 whole gait cycles) within 10 % of
    the command: the translation |(vx, vy) - command| <= 0.1 |command (vx, vy)|, the yaw rate
    within 10 % of its command; a part not commanded (zero) below 0.01 m/s or rad/s."""
    from dcm_drake.core.footstep_planner import velocity_walk
    from dcm_drake.experiments.walk_anywhere import mean_body_velocity, pelvis_track, touchdown_times
    from dcm_drake.runtime.walk import run_walk

    plan = velocity_walk(command, 8.0)
    result = run_walk(plan, progress=False)
    assert not result.summary["fell"] and result.summary["qp_failures"] == 0
    td = touchdown_times(result.logs)
    n = round(8.0 / 0.8)
    mean = mean_body_velocity(pelvis_track(result.walk, result.logs), td[1], td[n - 1])
    v, got_v = np.array(command[:2], float), mean[:2]
    if np.linalg.norm(v) > 0:
        assert np.linalg.norm(got_v - v) <= 0.1 * np.linalg.norm(v), (command, mean)
    else:
        assert np.linalg.norm(got_v) < 0.01, (command, mean)
    if command[2]:
        assert abs(mean[2] - command[2]) <= 0.1 * abs(command[2]), (command, mean)
    else:
        assert abs(mean[2]) < 0.01, (command, mean)


# ---- dcm-walk walk --steer ------------------------------------------------------------------------
def test_cli_steer_stands_at_zero_command_and_writes_strict_json(tmp_path, capsys):
    from dcm_drake.cli import main

    out, record = tmp_path / "out", tmp_path / "steer.html"
    code = main(["walk", "--steer", "--duration", "1.0", "--quiet", "--out", str(out), "--record", str(record)])
    stdout, err = capsys.readouterr()
    assert code == 0, err
    assert "Meshcat: http" in stdout and "Stop walking" in stdout and "stopped by duration" in stdout
    data = strict_loads((out / "walk_summary.json").read_text())
    assert data["fell"] is False and data["steered_steps"] == 0 and data["stopped_by"] == "duration"
    assert data["steps_completed"] == 0 and data["foothold_error_max"] is None
    assert data["null_reasons"]["foothold_error_max"] == "no step was completed"
    assert record.is_file() and record.stat().st_size > 100_000


def test_cli_steer_rejects_a_bad_duration(capsys):
    from dcm_drake.cli import main

    assert main(["walk", "--steer", "--duration", "-1"]) == 2
    assert "--duration" in capsys.readouterr().err


@pytest.mark.parametrize("robot, width", [(None, 0.19), ("talos", 0.17), ("g1", 0.237)])
def test_cli_steer_stands_with_the_robots_step_width(robot, width):
    """``dcm-walk walk --steer [--robot R]`` builds its stance with the robot's step width
    (the scenario's stance, with the robot's defaults), not a fixed 0.19 m."""
    from dcm_drake.cli.walk import steering_options
    from dcm_drake.runtime.steering import stance_plan

    setup = walk_setup(load_scenario(resolve_scenario_path("flat"), robot=robot))
    options = steering_options(setup)
    assert options.step_width == pytest.approx(width, abs=1e-12)
    plan = stance_plan(step_width=options.step_width, **options.timing())
    assert np.linalg.norm(plan.initial_left.position - plan.initial_right.position) == pytest.approx(width, abs=1e-12)
    assert options.t_step == setup.plan.step_durations[0] and options.foot == setup.plan.foot
