"""A scenario and its robot: defaults from the robot config, the foot geometry checked
against the robot's sole, standing runs, ``--robot``, ``dcm-walk robot init``; the public
robots' walks (slow)."""

import json
import math
from pathlib import Path

import numpy as np
import pytest
from test_robot_loader import require_example_robot_data

from dcm_drake.cli import main
from dcm_drake.errors import InvalidInputError
from dcm_drake.robots.config import DEFAULT_CONFIG_PATH, SHIPPED_ROBOTS, load_robot_config
from dcm_drake.scenario.files import load_scenario, resolve_scenario_path, scenario_from_data, use_robot
from dcm_drake.scenario.setup import STANDING_DURATION, walk_setup

ROOT = Path(__file__).resolve().parent.parent
EXAMPLE_ROBOTS = "cmeel.prefix/share/example-robot-data/robots"


def _robot_with_defaults(tmp_path, defaults: str, name="robot.yaml"):
    text = DEFAULT_CONFIG_PATH.read_text().replace("model: humanoid.urdf",
                                                   f"model: {DEFAULT_CONFIG_PATH.parent / 'humanoid.urdf'}")
    path = tmp_path / name
    path.write_text(text + "\n" + defaults)
    return path


# ----------------------------------------------------------------------------
# 8. Foot geometry from the robot, checked against it; per-robot defaults
# ----------------------------------------------------------------------------


def test_foot_geometry_defaults_from_the_robot(tmp_path):
    robot = _robot_with_defaults(tmp_path, "")
    robot.write_text(robot.read_text().replace("length: 0.22", "length: 0.24").replace("width: 0.10", "width: 0.12")
                     .replace("[0.11, ", "[0.12, ").replace("[-0.11, ", "[-0.12, "))
    scenario = scenario_from_data({"robot": str(robot)})
    assert (scenario.foot.length, scenario.foot.width) == (0.24, 0.12)
    humanoid = scenario_from_data({})
    assert (humanoid.foot.length, humanoid.foot.width) == (0.22, 0.10)  # unchanged for the humanoid


def test_foot_geometry_checked_against_the_robot(tmp_path):
    with pytest.raises(InvalidInputError, match="robot's sole length 0.22") as info:
        scenario_from_data({"foot": {"length": 0.26}}, where="s.yaml")
    assert info.value.field == "s.yaml: foot.length"
    with pytest.raises(InvalidInputError, match="robot's sole width") as info:
        scenario_from_data({"foot": {"width": 0.2}}, where="s.yaml")
    assert info.value.field == "s.yaml: foot.width"
    # An eCMP offset outside the robot's sole (the sole is 0.22 m: |offset| <= 0.11 m).
    with pytest.raises(InvalidInputError, match="length/2|inside the robot's sole") as info:
        scenario_from_data({"foot": {"toe_ecmp_offset": 0.12}}, where="s.yaml")
    assert info.value.field.startswith("s.yaml: foot.")


def test_robot_defaults_under_the_file_and_over_it_with_robot(tmp_path):
    robot = _robot_with_defaults(tmp_path, "scenario_defaults:\n  timing: {t_step: 1.1}\n"
                                 "  controller: {delta_z_vrp: 0.8, k_xi: 3.5}\n  plan: {step_length: 0.25}\n")
    # In the file: the robot's defaults where the file is silent.
    path = tmp_path / "s.yaml"
    path.write_text(f"robot: {robot}\ntiming: {{t_step: 0.9}}\n")
    s = load_scenario(path)
    assert s.timing.t_step == 0.9 and s.controller.delta_z_vrp == 0.8 and s.controller.k_xi == 3.5
    assert s.plan.step_length == 0.25
    # --robot: over the file's keys, under --set.
    flat = resolve_scenario_path("flat")
    s = load_scenario(flat, robot=str(robot), overrides=[("controller.k_xi", 2.5)])
    assert s.timing.t_step == 1.1 and s.plan.step_length == 0.25 and s.controller.k_xi == 2.5
    # A variant section of another kind is left alone (stairs plan: !TerrainSteps).
    s = load_scenario(resolve_scenario_path("stairs"), robot=str(robot))
    assert type(s.plan).__name__ == "TerrainSteps" and s.timing.t_step == 1.1


def test_robot_defaults_are_checked(tmp_path):
    bad = _robot_with_defaults(tmp_path, "scenario_defaults:\n  timing: {t_stp: 1.1}\n")
    with pytest.raises(InvalidInputError, match="t_stp") as info:
        scenario_from_data({"robot": str(bad)})
    assert str(bad) in info.value.field
    bad = _robot_with_defaults(tmp_path, "scenario_defaults:\n  robot: other.yaml\n")
    with pytest.raises(InvalidInputError, match="a robot sets only"):
        scenario_from_data({"robot": str(bad)})


def test_shipped_robot_configs_defaults():
    require_example_robot_data()
    talos = load_scenario(resolve_scenario_path("flat"), robot="talos")
    assert talos.timing.t_step == 1.0 and talos.plan.step_width == 0.17 and talos.foot.length == 0.18
    g1 = load_scenario(resolve_scenario_path("flat"), robot="g1")
    assert g1.plan.step_length == 0.2 and g1.foot.length == 0.17 and g1.foot.width == 0.06
    with pytest.raises(InvalidInputError, match="must be one of"):
        use_robot({}, "atlas")  # neither a shipped name nor a .yaml


# ----------------------------------------------------------------------------
# 9. Standing: a plan of zero steps
# ----------------------------------------------------------------------------


def test_zero_steps_is_a_standing_plan():
    s = scenario_from_data({"plan": {"n_steps": 0}})
    setup = walk_setup(s)
    assert setup.duration == STANDING_DURATION and setup.settings.start_time > setup.duration
    s = scenario_from_data({"plan": {"n_steps": 0}, "simulation": {"duration": 2.0}})
    assert walk_setup(s).duration == 2.0
    with pytest.raises(InvalidInputError, match="integer"):
        scenario_from_data({"plan": {"n_steps": -1}})


@pytest.mark.slow
def test_standing_summary_means_something():
    s = scenario_from_data({"plan": {"n_steps": 0}, "simulation": {"duration": 2.0}})
    result = walk_setup(s).run(progress=False)
    summary = result.summary
    assert summary["standing"] and not summary["fell"] and summary["steps_completed"] == 0
    assert 0.0 < summary["dcm_error_rms"] < 0.01  # measured over the run, not an empty window
    assert summary["com_drift_max"] < 0.01
    assert summary["foot_force_share_left"] == pytest.approx(0.5, abs=0.1)
    assert summary["foot_force_share_right"] == pytest.approx(0.5, abs=0.1)
    assert summary["foot_force_total_over_weight"] == pytest.approx(1.0, abs=0.02)
    assert summary["qp_failures"] == 0 and math.isfinite(summary["final_position_error"])


# ----------------------------------------------------------------------------
# CLI
# ----------------------------------------------------------------------------


def test_cli_loader_failures_exit_2(tmp_path, capsys):
    robot = _robot_with_defaults(tmp_path, "")
    broken = tmp_path / "broken.urdf"
    broken.write_text("<robot name='x'><link name='a'></robot>")
    robot.write_text(robot.read_text().replace(f"model: {DEFAULT_CONFIG_PATH.parent / 'humanoid.urdf'}",
                                               f"model: {broken}"))
    assert main(["walk", "flat", "--robot", str(robot), "--duration", "0.1", "--quiet"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and str(broken) in err[0] and "Traceback" not in err[0]
    assert main(["walk", "flat", "--robot", "atlas"]) == 2
    assert "must be one of" in capsys.readouterr().err


def test_cli_robot_init_errors(tmp_path, capsys):
    assert main(["robot", "init", str(tmp_path / "none.urdf"), "--out", str(tmp_path / "a.yaml")]) == 2
    assert "URDF file not found" in capsys.readouterr().err
    out = tmp_path / "a.yaml"
    out.write_text("x")
    assert main(["robot", "init", str(ROOT / "models" / "humanoid" / "humanoid.urdf"), "--out", str(out)]) == 2
    assert "does not overwrite" in capsys.readouterr().err
    assert main(["robot", "init", str(ROOT / "models" / "humanoid" / "humanoid.urdf")]) == 2  # --out required


def test_robot_init_drafts_the_humanoid(tmp_path, capsys):
    out = tmp_path / "draft.yaml"
    assert main(["robot", "init", str(ROOT / "models" / "humanoid" / "humanoid.urdf"), "--out", str(out)]) == 0
    draft = load_robot_config(out)
    shipped = load_robot_config()
    for side in ("left", "right"):
        a, b = draft.foot(side), shipped.foot(side)
        assert (a.body, a.sole_frame, a.leg_joints) == (b.body, b.sole_frame, b.leg_joints)
        np.testing.assert_allclose(sorted(map(tuple, a.contact_points)), sorted(map(tuple, b.contact_points)), atol=1e-9)
        assert (a.length, a.width) == pytest.approx((b.length, b.width))
    assert (draft.floating_base, draft.torso_body) == (shipped.floating_base, shipped.torso_body)
    assert draft.knee_joints == shipped.knee_joints
    assert sorted(draft.actuated_joints) == sorted(shipped.posture_joints)
    assert draft.foot_contact.source == "model"
    assert "CHECK BY HAND" in out.read_text()


def test_robot_init_drafts_talos_and_g1(tmp_path):
    require_example_robot_data()
    from importlib import metadata

    robots = Path(metadata.distribution("example-robot-data").locate_file(EXAMPLE_ROBOTS))
    talos = tmp_path / "talos.yaml"
    assert main(["robot", "init", str(robots / "talos_data/robots/talos_reduced.urdf"), "--srdf",
                 str(robots / "talos_data/srdf/talos.srdf"), "--out", str(talos)]) == 0
    draft = load_robot_config(talos)
    assert draft.model.endswith("talos_reduced.urdf") and "example-robot-data" in draft.packages
    assert draft.packages["example-robot-data"].distribution == "example-robot-data"
    assert draft.left_foot.body == "leg_left_6_link" and draft.left_foot.sole_frame == "left_sole_link"
    assert draft.foot_contact.source == "config"  # Talos's foot collision is an STL mesh
    assert draft.torso_body == "torso_2_link" and draft.knee_joints.left == "leg_left_4_joint"
    assert len(draft.actuated_joints) == 32
    assert draft.nominal_posture["leg_left_4_joint"] == pytest.approx(0.859395)  # the SRDF's half_sitting
    g1 = tmp_path / "g1.yaml"
    assert main(["robot", "init", str(robots / "g1_description/urdf/g1_29dof_rev_1_0.urdf"), "--out", str(g1)]) == 0
    draft = load_robot_config(g1)
    shipped = load_robot_config(SHIPPED_ROBOTS["g1"])
    assert draft.left_foot.sole_offset == pytest.approx(shipped.left_foot.sole_offset)
    np.testing.assert_allclose(sorted(map(tuple, draft.left_foot.contact_points)),
                               sorted(map(tuple, shipped.left_foot.contact_points)), atol=1e-9)
    assert draft.foot_contact.source == "model" and draft.torso_body == "torso_link"
    assert len(draft.actuated_joints) == 29 and not any(draft.nominal_posture.values())  # no SRDF: zeros


# ----------------------------------------------------------------------------
# Acceptance walks (slow): the public robots from the installed package
# ----------------------------------------------------------------------------


def _walk_cli(tmp_path, *args):
    out = tmp_path / "out"
    status = main(["walk", *args, "--out", str(out), "--quiet"])
    summary = json.loads((out / "walk_summary.json").read_text())
    return status, summary


# README (Your own robot): DCM error rms and max, largest foothold error [mm] of each command.
README_ROBOT_WALKS = {"talos": (0.35, 1.99, 0.08), "g1": (2.04, 5.51, 0.07), "talos-stairs": (8.44, 39.2, 0.37)}


def _accept(summary, mass, n_steps, readme=None):
    """Walked every step without a QP failure or a landing harder than 3 m g, the DCM error
    and the footholds within 3 x the README's figures of the ``readme`` row; without one (a
    ``robot init`` draft, for which the README claims only that it walks) within 1 cm."""
    dcm_rms_mm, dcm_max_mm, foothold_mm = README_ROBOT_WALKS[readme] if readme else (10.0 / 3, None, 10.0 / 3)
    assert not summary["fell"] and summary["steps_completed"] == n_steps
    assert 1e3 * summary["dcm_error_rms"] < 3 * dcm_rms_mm, summary["dcm_error_rms"]
    if dcm_max_mm is not None:
        assert 1e3 * summary["dcm_error_max"] < 3 * dcm_max_mm, summary["dcm_error_max"]
    assert 1e3 * summary["foothold_error_max"] < 3 * foothold_mm, summary["foothold_error_max"]
    assert summary["qp_failures"] == 0
    assert summary["max_foot_force_jump_N"] < 3 * mass * 9.81


@pytest.mark.slow
@pytest.mark.parametrize("robot, mass", [("talos", 90.27), ("g1", 33.34)])
def test_public_robots_walk_flat(tmp_path, robot, mass):
    require_example_robot_data()
    status, summary = _walk_cli(tmp_path, "flat", "--robot", robot)
    assert status == 0
    _accept(summary, mass, 10, robot)


@pytest.mark.slow
def test_talos_walks_the_fig17_stairs(tmp_path):
    require_example_robot_data()
    # The stairs file's delta_z_vrp (0.78 m) is the humanoid's; Talos steps down the last,
    # 18 cm lower tread without a hard landing with its CoM at 0.72 m (README).
    status, summary = _walk_cli(tmp_path, "stairs", "--robot", "talos", "--set", "controller.delta_z_vrp=0.72")
    assert status == 0
    _accept(summary, 90.27, 11, "talos-stairs")


def _robot_init_draft(tmp_path, name: str, urdf: str, srdf: str | None = None) -> Path:
    """``dcm-walk robot init`` on an example-robot-data model (paths inside that package)."""
    require_example_robot_data()
    from importlib import metadata

    robots = Path(metadata.distribution("example-robot-data").locate_file(EXAMPLE_ROBOTS))
    draft = tmp_path / f"{name}.yaml"
    srdf_args = [] if srdf is None else ["--srdf", str(robots / srdf)]
    assert main(["robot", "init", str(robots / urdf), *srdf_args, "--out", str(draft)]) == 0
    return draft


@pytest.mark.slow
def test_g1_draft_walks_after_the_readme_edits(tmp_path):
    """robot init on G1, then the README's hand edit (a bent-knee nominal posture: no SRDF)."""
    draft = _robot_init_draft(tmp_path, "g1", "g1_description/urdf/g1_29dof_rev_1_0.urdf")
    text = draft.read_text()
    for side in ("left", "right"):
        for joint, angle in ((f"{side}_hip_pitch_joint", -0.35), (f"{side}_knee_joint", 0.7),
                             (f"{side}_ankle_pitch_joint", -0.35)):
            assert f"  {joint}: 0.0\n" in text
            text = text.replace(f"  {joint}: 0.0\n", f"  {joint}: {angle}\n")
    draft.write_text(text)
    status, summary = _walk_cli(tmp_path, "flat", "--robot", str(draft), "--set", "plan.n_steps=6",
                                "--set", "plan.step_length=0.2")
    assert status == 0
    _accept(summary, 33.34, 6)


@pytest.mark.slow
def test_talos_draft_walks_as_written(tmp_path):
    """robot init on Talos with its SRDF: no hand edit needed (README, "Your own robot")."""
    draft = _robot_init_draft(tmp_path, "talos", "talos_data/robots/talos_reduced.urdf", "talos_data/srdf/talos.srdf")
    status, summary = _walk_cli(tmp_path, "flat", "--robot", str(draft), "--set", "plan.n_steps=6",
                                "--set", "plan.step_length=0.2")
    assert status == 0
    _accept(summary, 90.27, 6)


def _box_mesh(size, scale=1.0):
    """Vertices (8, 3) and triangles (12, 3) of a box of ``size`` centred at the origin, in
    units of ``scale`` m."""
    h = 0.5 * np.asarray(size, float) / scale
    v = np.array([[sx * h[0], sy * h[1], sz * h[2]] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)])
    faces = [(0, 1, 3), (0, 3, 2), (4, 6, 7), (4, 7, 5), (0, 4, 5), (0, 5, 1), (2, 3, 7), (2, 7, 6),
             (0, 2, 6), (0, 6, 4), (1, 5, 7), (1, 7, 3)]
    return v, np.array(faces)


def _write_mesh(path: Path, size, scale):
    v, f = _box_mesh(size, scale)
    if path.suffix == ".obj":
        path.write_text("o foot\n" + "".join(f"v {x:.9g} {y:.9g} {z:.9g}\n" for x, y, z in v)
                        + "".join(f"f {a + 1} {b + 1} {c + 1}\n" for a, b, c in f))
    else:  # binary STL
        records = np.zeros(len(f), dtype=np.dtype([("normal", "<f4", 3), ("v", "<f4", (3, 3)), ("attr", "<u2")]))
        records["v"] = v[f]
        path.write_bytes(b"\0" * 80 + np.uint32(len(f)).tobytes() + records.tobytes())


@pytest.mark.parametrize("suffix, scale", [(".obj", 1.0), (".stl", 1e-3)])
def test_robot_init_drafts_the_sole_from_a_visual_mesh(tmp_path, suffix, scale):
    """Feet with a visual mesh and no collision geometry (as several public robots): the sole
    is drafted from the mesh's lowest points and marked as estimated. The humanoid's feet
    here: a 0.24 x 0.10 x 0.02 m box mesh (an OBJ in m, a binary STL in mm with a URDF scale),
    its bottom at the sole frame (0.015, 0, -0.08) of the foot: contact points at its corners."""
    import re

    text = (ROOT / "models" / "humanoid" / "humanoid.urdf").read_text()
    _write_mesh(tmp_path / f"foot{suffix}", (0.24, 0.10, 0.02), scale)
    for side in ("l", "r"):
        start = text.index(f'<link name="{side}_foot">')
        end = text.index("</link>", start)
        body = text[start:end]
        body = re.sub(r"\s*<visual.*?</visual>", "", body, flags=re.S)
        body = re.sub(r"\s*<collision.*?</collision>", "", body, flags=re.S)
        body += (f'<visual><origin xyz="0.015 0 -0.07" rpy="0 0 0"/><geometry><mesh filename="foot{suffix}" '
                 f'scale="{scale} {scale} {scale}"/></geometry></visual>\n  ')
        text = text[:start] + body + text[end:]
    urdf = tmp_path / "humanoid_visual_feet.urdf"
    urdf.write_text(text)
    out = tmp_path / "draft.yaml"
    assert main(["robot", "init", str(urdf), "--out", str(out)]) == 0
    draft = load_robot_config(out)
    written = out.read_text()
    for side in ("left", "right"):
        foot = draft.foot(side)
        assert foot.sole_frame == f"{side[0]}_sole"
        np.testing.assert_allclose(sorted(map(tuple, foot.contact_points)),
                                   sorted((x, y, 0.0) for x in (-0.12, 0.12) for y in (-0.05, 0.05)), atol=1e-6)
        assert (foot.length, foot.width) == pytest.approx((0.24, 0.10), abs=1e-6)
    assert draft.foot_contact.source == "config"
    assert written.count("# ESTIMATED from the visual mesh") == 6  # contact_points, length, width per foot
    assert "5. the keys marked ESTIMATED" in written
    # Without any mesh left: the refusal names what is missing.
    urdf.write_text(text.replace(f'<mesh filename="foot{suffix}"', '<mesh filename="foot.dae"'))
    (tmp_path / "foot.dae").write_text("")
    out2 = tmp_path / "draft2.yaml"
    assert main(["robot", "init", str(urdf), "--out", str(out2)]) == 2


def test_read_mesh_vertices_reads_obj_and_stl(tmp_path):
    from dcm_drake.robots.loader import read_mesh_vertices

    v, _ = _box_mesh((0.3, 0.2, 0.1))
    for suffix in (".obj", ".stl"):
        _write_mesh(tmp_path / f"b{suffix}", (0.3, 0.2, 0.1), 1.0)
        got = np.unique(np.round(read_mesh_vertices(tmp_path / f"b{suffix}"), 6), axis=0)
        np.testing.assert_allclose(got, np.unique(np.round(v, 6), axis=0), atol=1e-7)
    (tmp_path / "bad.obj").write_text("v 1 2\n")
    with pytest.raises(InvalidInputError, match="OBJ"):
        read_mesh_vertices(tmp_path / "bad.obj")
