"""Scenario files: the shipped ones load and convert; every malformed input ends in one
InvalidInputError naming the file and the key (and nothing else escapes)."""

import copy
import math
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from dcm_drake.core import terrain as core_terrain
from dcm_drake.errors import InvalidInputError
from dcm_drake.scenario.files import (
    SCENARIO_DIR,
    dump_scenario,
    load_scenario,
    resolve_scenario_path,
    scenario_from_data,
    shipped_scenarios,
)
from dcm_drake.scenario.pip import load_pip_scenario
from dcm_drake.scenario.schema import Footholds, Scenario, StraightWalk, TerrainSteps, Velocity, WalkTo
from dcm_drake.scenario.setup import walk_setup
from dcm_drake.scenario.yaml_io import apply_override, parse_override, read_yaml

REPO = Path(__file__).resolve().parent.parent
WALKS = sorted(n for n in shipped_scenarios() if n != "pip")


def test_the_issue_s_scenarios_are_shipped_and_the_repo_folder_is_the_package_folder():
    names = set(shipped_scenarios())
    assert {"flat", "stairs", "rough", "fig9", "push", "long_steps", "pip"} <= names
    repo = REPO / "scenarios"
    assert repo.is_dir()
    assert sorted(p.name for p in repo.glob("*.yaml")) == sorted(p.name for p in SCENARIO_DIR.glob("*.yaml"))
    assert repo.resolve() == SCENARIO_DIR.resolve()


@pytest.mark.parametrize("name", WALKS)
def test_every_shipped_walk_scenario_loads_converts_and_round_trips(name, tmp_path):
    scenario = load_scenario(shipped_scenarios()[name])
    assert scenario.name == name
    setup = walk_setup(scenario)
    # The plan and the run's length are the file's: one foothold per step (per tread or
    # block column on a terrain), plus one to bring the feet together; the run lasts the
    # wait, the initial transfer, every step and the settling time.
    spec = scenario.plan
    if isinstance(spec, (WalkTo, Velocity)):  # planned: the last two feet side by side at the goal stance
        goal = np.array(spec.goal if isinstance(spec, WalkTo) else _twist_end(
            spec.velocity, round(spec.duration / scenario.timing.t_step) * scenario.timing.t_step))
        ends = {f.side.value: f for f in setup.plan.steps[-2:]}
        for side, sign in (("left", 1.0), ("right", -1.0)):
            want = goal[:2] + sign * spec.step_width / 2 * np.array([-math.sin(goal[2]), math.cos(goal[2])])
            np.testing.assert_allclose(ends[side].position[:2], want, atol=1e-6)
            assert math.remainder(ends[side].yaw - goal[2], 2 * math.pi) == pytest.approx(0.0, abs=1e-9)
    else:
        if isinstance(spec, StraightWalk):
            expected = spec.n_steps
        else:
            expected = (len(scenario.terrain.height_differences) if hasattr(scenario.terrain, "height_differences")
                        else scenario.terrain.n_columns)
        assert setup.plan.n_steps == expected + int(spec.close_feet)
    t = scenario.timing
    np.testing.assert_allclose(setup.plan.step_durations, t.t_step)
    expected_duration = (scenario.simulation.duration if scenario.simulation.duration is not None else
                         scenario.controller.start_time + t.t_initial_transfer + setup.plan.n_steps * t.t_step
                         + scenario.simulation.settle)
    assert setup.duration == pytest.approx(expected_duration, abs=1e-12)
    assert setup.settings.generator == scenario.controller.generator
    # The dump holds every key and reads back to the same scenario.
    path = tmp_path / f"{name}.yaml"
    path.write_text(dump_scenario(scenario))
    assert load_scenario(path) == scenario
    # Nulls too, where the default is not null (all previewed steps, not 4).
    nulls = load_scenario(shipped_scenarios()[name], [("controller.n_preview", None)])
    path.write_text(dump_scenario(nulls))
    assert load_scenario(path) == nulls and nulls.controller.n_preview is None


def _twist_end(v, t):
    """Closed form of the pose reached from the origin with the body-frame twist ``v`` in time ``t``."""
    vx, vy, w = v
    if w == 0:
        return [vx * t, vy * t, 0.0]
    a = w * t
    return [(vx * math.sin(a) - vy * (1 - math.cos(a))) / w, (vx * (1 - math.cos(a)) + vy * math.sin(a)) / w, a]


def _same_plan(a, b) -> bool:
    feet = lambda p: [(f.position.tolist(), f.yaw, f.side) for f in (p.initial_left, p.initial_right, *p.steps)]
    return (feet(a) == feet(b) and a.step_durations == b.step_durations and a.t_ds == b.t_ds
            and a.t_initial_transfer == b.t_initial_transfer and a.alpha_ds_ini == b.alpha_ds_ini
            and a.alpha_ht == b.alpha_ht and a.foot == b.foot and a.limits == b.limits)


def test_shipped_scenarios_match_the_demo_scripts():
    from dcm_drake.experiments.terrain_walks import FIG17_STAIRS, ROUGH_BLOCKS, STAIRS_SETTINGS

    stairs = walk_setup(load_scenario(resolve_scenario_path("stairs")))
    assert stairs.terrain == FIG17_STAIRS
    assert _same_plan(stairs.plan, FIG17_STAIRS.plan(t_step=0.8, t_ds=0.2))
    assert stairs.settings.delta_z_vrp == STAIRS_SETTINGS["delta_z_vrp"]
    assert stairs.settings.swing_clearance == STAIRS_SETTINGS["swing_clearance"]
    rough = walk_setup(load_scenario(resolve_scenario_path("rough")))
    assert np.array_equal(rough.terrain.heights, ROUGH_BLOCKS.heights)
    assert _same_plan(rough.plan, ROUGH_BLOCKS.plan(t_step=0.8, t_ds=0.2))
    flat = walk_setup(load_scenario(resolve_scenario_path("flat")))
    from dcm_drake.core.footstep_plan import straight_walk

    assert _same_plan(flat.plan, straight_walk(10, 0.3, 0.19, t_step=0.8, t_ds=0.2, t_initial_transfer=0.8))
    assert flat.terrain is None and flat.pushes == ()
    push = walk_setup(load_scenario(resolve_scenario_path("push")))
    assert len(push.pushes) == 1 and push.pushes[0].t_start + push.pushes[0].duration < push.duration


def test_the_shipped_pip_scenario_is_the_paper_s():
    from dcm_drake.experiments.pip import PipScenarioParams

    name, params = load_pip_scenario(shipped_scenarios()["pip"])
    assert name == "pip" and params == PipScenarioParams()


def test_defaults_are_a_flat_walk_and_resolve_by_name():
    scenario = scenario_from_data({}, where="empty")
    assert isinstance(scenario.plan, StraightWalk) and scenario.name == "scenario"
    assert resolve_scenario_path("stairs") == resolve_scenario_path("stairs.yaml") == shipped_scenarios()["stairs"]
    with pytest.raises(InvalidInputError, match="scenario file not found"):
        resolve_scenario_path("no_such_scenario")


def test_explicit_footholds_with_durations_on_stairs():
    data = {
        "terrain": {"_tag": "!Staircase", "height_differences": [0.1, 0.1], "tread_depth": 0.3,
                    "first_tread_x": 0.3},
        "plan": {"_tag": "!Footholds",
                 "initial_left": {"position": [0, 0.095, 0]}, "initial_right": {"position": [0, -0.095, 0]},
                 "steps": [{"side": "right", "position": [0.3, -0.095, 0.1], "duration": 1.0},
                           {"side": "left", "position": [0.6, 0.095, 0.2]},
                           {"side": "right", "position": [0.6, -0.095, 0.2], "yaw": 0.1}]},
        "timing": {"t_step": 0.9},
    }
    setup = walk_setup(scenario_from_data(data, where="x.yaml"))
    assert setup.plan.step_durations == (1.0, 0.9, 0.9)
    assert isinstance(setup.terrain, core_terrain.Staircase)
    assert setup.plan.steps[2].yaw == pytest.approx(0.1)
    # A foothold off the surface names its key.
    bad = copy.deepcopy(data)
    bad["plan"]["steps"][1]["position"][2] = 0.1
    with pytest.raises(InvalidInputError) as info:
        scenario_from_data(bad, where="x.yaml")
    assert info.value.field == "x.yaml: plan.steps[1].position" and "surface" in info.value.bound


def test_a_straight_walk_on_a_terrain_stands_on_it_and_the_seed_draws_the_blocks():
    data = {"terrain": {"_tag": "!BlockField", "n_columns": 4, "height_range": 0.04, "seed": 1},
            "plan": {"_tag": "!TerrainSteps"}}
    a = walk_setup(scenario_from_data(data))
    data["terrain"]["seed"] = 2
    b = walk_setup(scenario_from_data(data))
    assert not np.array_equal(a.terrain.heights, b.terrain.heights)
    assert core_terrain.terrain_heights_ok(b.terrain, b.plan)


def _field(data, where="bad.yaml"):
    with pytest.raises(InvalidInputError) as info:
        scenario_from_data(data, where=where)
    assert info.value.field.startswith(f"{where}: ") or info.value.field == where
    return info.value


@pytest.mark.parametrize("data, key, words", [
    ({"plan": {"n_stepz": 3}}, "plan.n_stepz", "unknown key"),
    ({"controler": {}}, "controler", "unknown key"),
    ({"controller": {"k_xi": "fast"}}, "controller.k_xi", "must be a number"),
    ({"controller": {"k_xi": math.nan}}, "controller.k_xi", "finite"),
    ({"controller": {"k_xi": -1.0}}, "controller.k_xi", "> 0"),
    ({"controller": {"k_xi": 0}}, "controller.k_xi", "> 0"),
    ({"controller": {"delta_z_vrp": 0.0}}, "controller.delta_z_vrp", "> 0"),
    ({"controller": {"generator": "zmp"}}, "controller.generator", "one of"),
    ({"controller": {"swing_travel": [0.9, 0.1]}}, "controller.swing_travel", "start < end"),
    ({"gains": {"swing_kp": 0.0}}, "gains.swing_kp", "> 0"),
    ({"weights": {"posture": -1.0}}, "weights.posture", ">= 0"),
    ({"timing": {"t_step": -0.8}}, "timing.t_step", "> 0"),
    ({"timing": {"t_ds": 0.0}}, "timing.t_ds", "double support"),
    ({"timing": {"t_ds": 0.9}}, "timing.t_ds", "< timing.t_step"),
    ({"simulation": {"duration": -1.0}}, "simulation.duration", "> 0"),
    ({"simulation": {"duration": math.inf}}, "simulation.duration", "finite"),
    ({"simulation": {"mu": 3.0}}, "simulation.mu", "(0, 2]"),
    ({"simulation": {"mu": 0.0}}, "simulation.mu", "(0, 2]"),
    ({"perturbations": {"pushes": [{"t_start": 50.0, "duration": 0.1, "force": [0, 10, 0]}]}},
     "perturbations.pushes[0].t_start", "within the run"),
    ({"simulation": {"duration": 2.0},
      "perturbations": {"pushes": [{"t_start": 1.95, "duration": 0.1, "force": [0, 10, 0]}]}},
     "perturbations.pushes[0].t_start", "within the run"),
    ({"perturbations": {"pushes": [{"t_start": -1.0, "duration": 0.1, "force": [0, 10, 0]}]}},
     "perturbations.pushes[0].t_start", ">= 0"),
    ({"perturbations": {"pushes": [{"t_start": 1.0, "duration": 0.1}]}},
     "perturbations.pushes[0].force", "missing key"),
    ({"perturbations": {"pushes": [{"t_start": 1.0, "duration": 0.1, "force": [1, 2]}]}},
     "perturbations.pushes[0].force", "3 components"),
    ({"perturbations": {"force_windows": [{"t_start": 2.0, "t_end": 1.0, "force": [0, 1, 0]}]}},
     "perturbations.force_windows[0].t_end", "> t_start"),
    ({"plan": {"_tag": "!Spiral"}}, "plan", "unknown type tag"),
    ({"plan": {"_tag": "!TerrainSteps"}}, "plan", "terrain"),
    ({"plan": {"step_length": 2.0}}, "plan", "max_step_length"),
    ({"plan": {"n_steps": -1}}, "plan.n_steps", "integer"),
    ({"plan": {"n_steps": 10 ** 9}}, "plan.n_steps", "integer"),
    ({"plan": {"n_steps": 2.5}}, "plan.n_steps", "integer"),
    ({"plan": {"close_feet": "yes please"}}, "plan.close_feet", "true or false"),
    ({"plan": {"first_foot": "middle"}}, "plan.first_foot", "left, right"),
    ({"limits": {"max_step_length": 0.1}}, "plan", "limits.max_step_length"),
    ({"foot": {"length": -0.2}}, "foot.length", "> 0"),
    ({"terrain": {"_tag": "!Staircase", "tread_depth": 0.0}}, "terrain.tread_depth", "> 0"),
    ({"terrain": {"_tag": "!BlockField", "seed": -1}}, "terrain.seed", "integer"),
    ({"robot": "no_robot.yaml"}, "robot", "not found"),
    ({"timing": {"_tag": "!Timing"}}, "timing", "tag"),
    ({"name": 3}, "name", "string"),
    ({"pip": {}}, "pip", "PIP"),
])
def test_malformed_scenarios_name_the_key_and_the_bound(data, key, words):
    error = _field(data)
    assert error.field == f"bad.yaml: {key}" or error.field.startswith(f"bad.yaml: {key}")
    assert words in str(error)
    assert "\n" not in str(error)


def test_files_missing_syntax_errors_and_non_mappings(tmp_path):
    with pytest.raises(InvalidInputError, match="file not found"):
        load_scenario(tmp_path / "missing.yaml")
    broken = tmp_path / "broken.yaml"
    broken.write_text("plan: {n_steps: 3\n")
    with pytest.raises(InvalidInputError) as info:
        load_scenario(broken)
    assert info.value.field == str(broken) and "cannot parse YAML" in info.value.bound
    listed = tmp_path / "list.yaml"
    listed.write_text("- 1\n- 2\n")
    with pytest.raises(InvalidInputError, match="must be a mapping"):
        load_scenario(listed)
    empty = tmp_path / "empty.yaml"
    empty.write_text("")
    assert load_scenario(empty).name == "empty"
    nan = tmp_path / "nan.yaml"
    nan.write_text("controller:\n  k_xi: .nan\n")
    with pytest.raises(InvalidInputError) as info:
        load_scenario(nan)
    assert info.value.field == f"{nan}: controller.k_xi"


def test_the_robot_path_is_relative_to_the_scenario_file(tmp_path):
    robot = REPO / "models" / "humanoid" / "humanoid.yaml"
    path = tmp_path / "s.yaml"
    path.write_text(f"robot: {robot}\nplan: {{n_steps: 2}}\n")
    assert load_scenario(path).robot == str(robot)
    path.write_text("robot: humanoid.yaml\n")
    with pytest.raises(InvalidInputError) as info:
        load_scenario(path)
    assert info.value.field == f"{path}: robot" and str(tmp_path) in str(info.value)


def test_overrides():
    assert parse_override("controller.k_xi=3") == ("controller.k_xi", 3)
    assert parse_override("perturbations.pushes=[{t_start: 1, duration: 0.1, force: [0, 1, 0]}]")[1][0]["t_start"] == 1
    key, value = parse_override("plan=!Footholds {steps: []}")
    assert value["_tag"] == "!Footholds"
    for bad in ("k_xi", "=3", "a..b=1", "a=[1"):
        with pytest.raises(InvalidInputError):
            parse_override(bad)
    data = apply_override({"plan": {"n_steps": 3}}, "plan.n_steps", 1)
    assert data == {"plan": {"n_steps": 1}}
    data = apply_override({}, "controller.k_xi", 2.0)
    assert data == {"controller": {"k_xi": 2.0}}
    data = apply_override({"perturbations": {"pushes": [{"t_start": 1}]}}, "perturbations.pushes[0].t_start", 2)
    assert data["perturbations"]["pushes"][0]["t_start"] == 2
    with pytest.raises(InvalidInputError, match="no such list item"):
        apply_override({"perturbations": {"pushes": []}}, "perturbations.pushes[0].t_start", 2)
    with pytest.raises(InvalidInputError, match="must be a mapping"):
        apply_override({"controller": 3}, "controller.k_xi", 2)


def test_pip_scenarios(tmp_path):
    path = tmp_path / "p.yaml"
    path.write_text("pip:\n  k_xi: 3\n  force_window: [1.0, 2.0]\n  terrain: flat\n")
    name, params = load_pip_scenario(path)
    assert name == "p" and params.k_xi == 3.0 and params.force_window == (1.0, 2.0) and params.terrain == "flat"
    for text, key in (("pip:\n  k_xii: 3\n", "pip.k_xii"), ("pip:\n  k_xi: fast\n", "pip.k_xi"),
                      ("pip:\n  k_xi: -3\n", "pip.k_xi"), ("pip:\n  force_window: [1.0]\n", "pip.force_window"),
                      ("pip:\n  n_steps: 2.5\n", "pip.n_steps"), ("pip:\n  terrain: nowhere.yaml\n", "pip.terrain"),
                      ("plan: {}\n", "plan"), ("pip: [1]\n", "pip")):
        path.write_text(text)
        with pytest.raises(InvalidInputError) as info:
            load_pip_scenario(path)
        assert info.value.field == f"{path}: {key}", text


@pytest.mark.parametrize("text, key, words", [
    ("pip:\n  step_adjustment: 3\n", "pip.step_adjustment", "true or false"),
    ("pip:\n  force_direction: [0, 1, x]\n", "pip.force_direction[2]", "must be a number"),
    ("pip:\n  force_direction: [0, 1]\n", "pip.force_direction", "must have 3 items"),
    ("pip:\n  n_steps: 10000000\n", "pip.n_steps", "[-1e6, 1e6]"),
    ("pip:\n  k_xi: .inf\n", "pip.k_xi", "finite"),  # inf only where the field allows it
    ("pip:\n  t_settle: .inf\n", "pip.t_settle", "finite"),
    ("pip:\n  replan_tolerance: .nan\n", "pip.replan_tolerance", "NaN"),
    ("pip:\n  replan_tolerance: -.inf\n", "pip.replan_tolerance", "> 0"),
    ("name: 3\npip: {}\n", "name", "string"),
])
def test_a_pip_file_with_a_bad_value_names_the_field(tmp_path, text, key, words):
    """The PIP files go through the scenario's checker (formats/yaml_types.check_schema) with
    the rules of each field."""
    path = tmp_path / "p.yaml"
    path.write_text(text)
    with pytest.raises(InvalidInputError) as info:
        load_pip_scenario(path)
    assert info.value.field == f"{path}: {key}" and words in str(info.value)


def test_a_pip_file_may_set_replan_tolerance_to_inf(tmp_path):
    """``replan_tolerance: .inf`` (adjust once per step, the paper) is the one float a PIP file
    may set to inf; the loaded value is the float inf (through yaml_load_typed)."""
    path = tmp_path / "p.yaml"
    path.write_text("pip:\n  replan_tolerance: .inf\n  k_xi: 3\n")
    _, params = load_pip_scenario(path)
    assert params.replan_tolerance == math.inf and isinstance(params.k_xi, float) and params.k_xi == 3.0


def test_a_scenario_number_is_never_inf():
    error = _field({"controller": {"k_xi": math.inf}})
    assert error.field == "bad.yaml: controller.k_xi" and "finite" in str(error)


# ---------------------------------------------------------------------------------------------
# Property-based: malformed scenario dictionaries
# ---------------------------------------------------------------------------------------------
BASES = {name: read_yaml(shipped_scenarios()[name]) for name in WALKS}
JUNK = st.one_of(
    st.none(), st.booleans(), st.integers(-10 ** 20, 10 ** 20),
    st.floats(allow_nan=True, allow_infinity=True), st.sampled_from([math.nan, math.inf, -math.inf, -1.0, 0.0]),
    st.text(max_size=6), st.lists(st.floats(allow_nan=True), max_size=4),
    st.lists(st.integers(-5, 5), min_size=3, max_size=3),
    st.dictionaries(st.text(max_size=4), st.integers(), max_size=2),
    st.sampled_from(["!StraightWalk", "!Footholds", "!TerrainSteps", "!Staircase", "!BlockField", "!Nope"]),
)


def _paths(node, prefix=()):
    """Every path to a value (dict keys and list indices) in ``node``."""
    out = []
    if isinstance(node, dict):
        for key, value in node.items():
            out.append(prefix + (key,))
            out += _paths(value, prefix + (key,))
    elif isinstance(node, list):
        for i, value in enumerate(node):
            out.append(prefix + (i,))
            out += _paths(value, prefix + (i,))
    return out


def _parent(data, path):
    node = data
    for part in path[:-1]:
        node = node[part]
    return node


@st.composite
def malformed(draw):
    """A shipped scenario's data with 0-3 mutations (a value replaced by junk, a key removed,
    a number negated), then maybe one that must be refused (an unknown key added, a number
    made NaN or inf). Returns (data, must_fail)."""
    data = copy.deepcopy(BASES[draw(st.sampled_from(sorted(BASES)))])
    for _ in range(draw(st.integers(0, 3))):
        paths = _paths(data)
        if not paths:
            break
        path = draw(st.sampled_from(paths))
        parent = _parent(data, path)
        kind = draw(st.sampled_from(["junk", "delete", "negate"]))
        if kind == "delete":
            del parent[path[-1]]
        elif kind == "junk":
            parent[path[-1]] = draw(JUNK)
        else:
            value = parent[path[-1]]
            if isinstance(value, (int, float)) and not isinstance(value, bool):
                parent[path[-1]] = -abs(value) - 1
    last = draw(st.sampled_from(["none", "unknown", "nonfinite"]))
    paths = _paths(data)
    if last == "unknown":
        dicts = [()] + [p for p in paths if isinstance(_parent(data, p + ("x",)), dict)]
        node = _parent(data, draw(st.sampled_from(dicts)) + ("x",))
        node[draw(st.sampled_from(["nonsense", "kxi", "t_stepp", "Pushes"]))] = draw(JUNK)
        return data, True
    floats = [p for p in paths if type(_parent(data, p)[p[-1]]) is float]
    if last == "nonfinite" and floats:
        path = draw(st.sampled_from(floats))
        _parent(data, path)[path[-1]] = draw(st.sampled_from([math.nan, math.inf, -math.inf]))
        return data, True
    return data, False


@settings(max_examples=80, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(malformed())
def test_malformed_scenario_dicts_raise_only_invalid_input_error(case):
    data, must_fail = case
    try:
        scenario = scenario_from_data(data, where="h.yaml")
    except InvalidInputError as error:
        assert error.field.startswith("h.yaml")
        assert "\n" not in str(error)
        return
    assert not must_fail, f"accepted {data}"
    assert isinstance(scenario, Scenario)
    assert isinstance(scenario.plan, (StraightWalk, TerrainSteps, Footholds, WalkTo, Velocity))


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow,
                                                                 HealthCheck.function_scoped_fixture])
@given(malformed())
def test_malformed_scenario_files_raise_only_invalid_input_error(tmp_path, case):
    import yaml

    data, must_fail = case
    path = tmp_path / "m.yaml"
    path.write_text(yaml.safe_dump(data))  # a variant's tag as a "_tag" key, which reads back the same
    try:
        load_scenario(path)
    except InvalidInputError as error:
        assert error.field.startswith(str(path))
        return
    assert not must_fail


YAML_VALUES = st.recursive(
    st.one_of(st.none(), st.booleans(), st.integers(-10 ** 6, 10 ** 6), st.floats(allow_nan=True),
              st.text(max_size=5)),
    lambda children: st.one_of(st.lists(children, max_size=3),
                               st.dictionaries(st.sampled_from(["n_steps", "t_start", "force", "_tag", "x",
                                                                "k_xi", "steps", "position"]), children,
                                               max_size=3)),
    max_leaves=8)
SECTIONS = st.sampled_from(["plan", "terrain", "timing", "controller", "gains", "weights", "perturbations",
                            "simulation", "foot", "limits", "robot", "name", "unknown"])


@settings(max_examples=80, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.one_of(YAML_VALUES, st.dictionaries(SECTIONS, YAML_VALUES, max_size=4)))
def test_arbitrary_yaml_data_raises_only_invalid_input_error(data):
    try:
        scenario_from_data(data, where="r.yaml")
    except InvalidInputError as error:
        assert error.field.startswith("r.yaml")


@pytest.mark.parametrize("terrain", ["hills: [1, 2\n", "- 1\n- 2\n", "hills: 3\n", "hills: []\nmesh: [1]\n",
                                     "hills: [{height: 0.1}]\n", b"\xff\xfe hills"])
def test_a_bad_pip_terrain_file_is_bad_input(tmp_path, terrain):
    path = tmp_path / "p.yaml"
    (tmp_path / "t.yaml").write_bytes(terrain if isinstance(terrain, bytes) else terrain.encode())
    path.write_text("pip:\n  terrain: t.yaml\n")
    with pytest.raises(InvalidInputError) as info:
        load_pip_scenario(path)
    assert info.value.field == f"{path}: pip" and "t.yaml" in str(info.value)


def test_an_internal_error_of_the_pip_loader_is_not_bad_input(tmp_path, monkeypatch):
    """Only bad input is an InvalidInputError (exit 2); a bug raises as itself (exit 3)."""
    from dcm_drake.experiments.pip import PipScenarioParams

    def bug(self):
        raise RuntimeError("a bug, not bad input")
    monkeypatch.setattr(PipScenarioParams, "load_terrain", bug)
    path = tmp_path / "p.yaml"
    path.write_text("pip:\n  k_xi: 3\n")
    with pytest.raises(RuntimeError, match="a bug"):
        load_pip_scenario(path)
