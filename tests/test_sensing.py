"""Simulated sensors and the state estimator's core (issue 23): checks against Drake's own
computations and closed forms."""

import math

import numpy as np
import pytest
from pydrake.common.eigen_geometry import AngleAxis
from pydrake.math import RollPitchYaw, RotationMatrix
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import Sine

from dcm_drake.builders.humanoid_walk import build_humanoid_walk
from dcm_drake.builders.sensing import sensor_chain
from dcm_drake.cli import main
from dcm_drake.core.sensing import SensorSettings, check_sensor_timing, quantize, typical_sensors
from dcm_drake.experiments.sweeps.sensing import _largest
from dcm_drake.core.state_estimation import (
    exp_so3,
    integrate_gyro,
    leg_odometry,
    log_so3,
    matrix_from_quaternion,
    quaternion_from_matrix,
)
from dcm_drake.errors import InvalidInputError
from dcm_drake.formats import strict_json
from dcm_drake.scenario.files import load_scenario, resolve_scenario_path
from dcm_drake.scenario.setup import walk_setup


def _rpy(t):
    return np.array([0.3 * np.sin(1.3 * t), 0.2 * np.sin(0.7 * t + 0.5), 0.9 * t])


def _rpy_dot(t):
    return np.array([0.3 * 1.3 * np.cos(1.3 * t), 0.2 * 0.7 * np.cos(0.7 * t + 0.5), 0.9])


def test_integrated_gyro_matches_drake_rotation_history():
    """A known orientation history R(t) = RollPitchYaw(rpy(t)); the gyro reads the body rate
    Drake computes from rpy and its derivative (at each 1 ms step's midpoint); integrating
    it ends at Drake's RotationMatrix of rpy(3 s)."""
    dt, n = 1e-3, 3000
    R = RollPitchYaw(_rpy(0.0)).ToRotationMatrix().matrix()
    for k in range(n):
        t = (k + 0.5) * dt
        omega_body = RollPitchYaw(_rpy(t)).CalcAngularVelocityInChildFromRpyDt(_rpy_dot(t))
        R = integrate_gyro(R, omega_body, dt)
    R_drake = RollPitchYaw(_rpy(n * dt)).ToRotationMatrix().matrix()
    error = np.linalg.norm(log_so3(R_drake.T @ R))
    assert error < 4e-8  # the midpoint rule's O(dt^2) error: 1.3e-8 rad after 3 s


def test_rotation_helpers_match_drake():
    rng = np.random.default_rng(3)
    for _ in range(20):
        phi = rng.normal(size=3)
        R = exp_so3(phi)
        angle = np.linalg.norm(phi)
        R_drake = RotationMatrix(AngleAxis(angle, phi / angle)).matrix()
        assert np.allclose(R, R_drake, atol=1e-14)
        q = quaternion_from_matrix(R)
        wxyz = RotationMatrix(R_drake).ToQuaternion().wxyz()
        assert np.allclose(q, wxyz * np.sign(wxyz[0]), atol=1e-12)
        assert np.allclose(matrix_from_quaternion(q), R, atol=1e-12)
        if angle < math.pi:
            assert np.allclose(log_so3(R), phi, atol=1e-9)


def test_leg_odometry_of_a_rigid_motion():
    """A rigid body (S) turning at w and translating at v with two points on it: the point
    velocities are v + w x r; leg odometry from points that stand still must return v when
    the points' velocities relative to S cancel theirs (closed form)."""
    rng = np.random.default_rng(1)
    R = exp_so3(rng.normal(size=3))
    omega_w = rng.normal(size=3)
    v_s = rng.normal(size=3)
    p_s = rng.normal(size=3)
    r_sf = rng.normal(size=(2, 3))
    # Feet fixed in the world: their velocity relative to S (in S) is -(v_S + w x R r)/R.
    lever = r_sf @ R.T
    rdot_sf = (-(v_s + np.cross(omega_w, lever))) @ R
    anchors = p_s + lever
    p, v = leg_odometry(anchors, np.array([0.3, 0.7]), R, omega_w, r_sf, rdot_sf)
    assert np.allclose(p, p_s, atol=1e-14) and np.allclose(v, v_s, atol=1e-14)


@pytest.mark.parametrize("delay_steps", [0, 1, 5, 20])
def test_a_delay_shifts_the_signal_by_exactly_d(delay_steps):
    """A sine through a sensor chain with delay d = n control periods: what a controller
    reads at each tick (the context before the tick's updates) is the sine at t - d."""
    period = 1e-3
    builder = DiagramBuilder()
    sine = builder.AddSystem(Sine(np.ones(2), np.array([3.0, 7.0]), np.array([0.1, 0.4]), 2))
    out = sensor_chain(builder, "test", sine.get_output_port(0), std=0.0, bias=0.0, rate=1000.0,
                       delay=delay_steps * period, period=period, seed=0, stream=0, sources=[])
    builder.ExportOutput(out, "y")
    diagram = builder.Build()
    sim = Simulator(diagram)
    ctx = sim.get_mutable_context()
    sim.Initialize()
    d = delay_steps * period
    worst = 0.0
    for k in range(1, 60):
        t = k * period
        sim.AdvanceTo(t)
        y = diagram.GetOutputPort("y").Eval(ctx)
        if t - d < 0.0:  # the buffer starts at zero
            assert np.all(y == 0.0)
            continue
        expected = np.sin(np.array([3.0, 7.0]) * (t - d) + np.array([0.1, 0.4]))
        worst = max(worst, float(np.abs(y - expected).max()))
    assert worst < 1e-12


def test_quantization_to_encoder_counts():
    step = 2 * math.pi / 2 ** 17
    x = np.array([0.0, 0.4 * step, 0.6 * step, -1.2345, 3.0])
    q = quantize(x, 17)
    assert np.all(np.abs(q - x) <= 0.5 * step + 1e-15)
    assert np.allclose(q / step, np.round(q / step), atol=1e-9)
    assert np.array_equal(quantize(x, 0), x)


def test_typical_preset_figures():
    s = typical_sensors()
    assert s.encoder_bits == 17 and s.delay == 1e-3
    assert s.gyro_noise_density == pytest.approx(0.09 * math.pi / 180 / 60)  # 0.09 deg/sqrt(h)
    assert s.gyro_bias == pytest.approx(0.8 * math.pi / 180 / 3600)  # 0.8 deg/h
    assert s.sensor_delay("imu") == 1e-3
    assert typical_sensors(imu_delay=0.004).sensor_delay("imu") == 0.004


@pytest.mark.parametrize("field, value", [("gyro_noise_density", -1.0), ("delay", -0.001), ("ft_delay", -1.0),
                                          ("imu_rate", 0.0), ("encoder_bits", 40), ("noise_scale", -2.0),
                                          ("accel_bias", math.nan)])
def test_bad_sensor_settings_are_refused_by_name(field, value):
    with pytest.raises(InvalidInputError) as error:
        SensorSettings(**{field: value})
    assert error.value.field == f"sensors.{field}"


def test_sensor_timing_must_fit_the_control_period():
    with pytest.raises(InvalidInputError, match="sensors.delay"):
        check_sensor_timing(SensorSettings(delay=0.0015), 1e-3)
    with pytest.raises(InvalidInputError, match="sensors.imu_rate"):
        check_sensor_timing(SensorSettings(imu_rate=2000.0), 1e-3)
    with pytest.raises(InvalidInputError, match="sensors.ft_rate"):
        check_sensor_timing(SensorSettings(ft_rate=300.0), 1e-3)
    check_sensor_timing(SensorSettings(imu_rate=500.0, delay=0.02), 1e-3)


# ---- the scenario section and the diagram ------------------------------------------------------
def _setup(name, overrides=()):
    return walk_setup(load_scenario(resolve_scenario_path(name), overrides))


def test_ideal_default_builds_no_sensor_systems():
    """``sensors: !Ideal {}`` (the default) leaves the diagram as it was: no sensor or
    estimator system, every controller system on the plant's state."""
    setup = _setup("flat", [("plan.n_steps", 1)])
    assert setup.settings.sensors is None and setup.settings.estimator == "ground_truth"
    walk = build_humanoid_walk(setup.plan, setup.robot, setup.settings)
    names = {walk.diagram.GetSystems()[i].get_name() for i in range(len(walk.diagram.GetSystems()))}
    assert not {n for n in names if n.startswith(("imu_", "encoder", "ft_", "joint_velocity", "state_estimator"))}
    assert walk.systems["state_estimator"] is None and "estimated_state" not in walk.log_columns


def test_flat_sensed_scenario_puts_the_estimator_in_the_loop():
    setup = _setup("flat_sensed", [("plan.n_steps", 1)])
    s = setup.settings
    assert s.estimator == "kinematic_imu" and s.sensors == typical_sensors(seed=0, delay=0.001)
    walk = build_humanoid_walk(setup.plan, setup.robot, s)
    estimated = walk.systems["state_estimator"].GetOutputPort("estimated_state")
    for system in ("swing_foot_trajectory", "force_mapping_qp", "centroidal_state_estimator"):
        port = walk.diagram.GetSubsystemByName(system).GetInputPort("plant_state")
        assert walk.diagram.connection_map()[(port.get_system(), port.get_index())] == (
            estimated.get_system(), estimated.get_index())
    # !Ideal with kinematic_imu: sensors without noise, bias or delay.
    ideal = _setup("flat", [("plan.n_steps", 1), ("controller.estimator", "kinematic_imu")]).settings
    assert ideal.sensors == SensorSettings()


@pytest.mark.parametrize("key, value, field", [
    ("sensors", {"_tag": "!Typical", "gyro_noise_density": -1.0}, "sensors.gyro_noise_density"),
    ("sensors", {"_tag": "!Typical", "delay": -0.002}, "sensors.delay"),
    ("sensors", {"_tag": "!Typical", "ft_delay": 0.0005}, "sensors.ft_delay"),
    ("sensors", {"_tag": "!Precise"}, "sensors"),
    ("controller.estimator", "ekf", "controller.estimator"),
])
def test_bad_sensing_input_is_refused_by_name(key, value, field):
    with pytest.raises(InvalidInputError) as error:
        _setup("flat", [(key, value)])
    assert error.value.field.endswith(field)


def test_unknown_imu_frame_is_refused_by_name():
    setup = _setup("flat", [("plan.n_steps", 1), ("sensors", {"_tag": "!Typical", "imu_frame": "no_such_frame"})])
    with pytest.raises(InvalidInputError) as error:
        build_humanoid_walk(setup.plan, setup.robot, setup.settings)
    assert error.value.field == "sensors.imu_frame"


@pytest.mark.parametrize("argv, option", [
    (["--delays", "1.5"], "--delays"),  # not a whole number of 1 ms control periods
    (["--delays=-2"], "--delays"),
    (["--delays", "5,5"], "--delays"),
    (["--delays", "x"], "--delays"),
    (["--noise-scales=-1"], "--noise-scales"),
    (["--noise-scales", "nan"], "--noise-scales"),
])
def test_sensing_sweep_grid_bad_input_exits_2_naming_the_option(argv, option, capsys, tmp_path):
    assert main(["sweep", "sensing", *argv, "--out", str(tmp_path / "o")]) == 2
    assert option in capsys.readouterr().err
    assert not (tmp_path / "o").exists()  # refused before anything ran


def test_largest_walking_cell_is_null_without_its_reference_row():
    """The sensing sweep's "largest delay at !Typical noise" needs the nominal noise in the
    grid and "largest noise without delay" needs the zero delay: otherwise null, not a
    value read from another row."""
    table = [[1.0, 1.0], [1.0, 0.0]]  # rows: delays, columns: noise scales
    assert _largest(table, (0.0, 0.01), (1.0, 3.0)) == {"delay_s_at_typical_noise": 0.01,
                                                        "noise_scale_without_delay": 3.0}
    assert _largest(table, (0.002, 0.01), (3.0, 10.0)) == {"delay_s_at_typical_noise": None,
                                                           "noise_scale_without_delay": None}


@pytest.mark.slow
def test_sensing_sweep_walks_at_20_ms_and_falls_at_40_ms(tmp_path, capsys):
    """README (the sensing sweep): at the grid's largest delay (20 ms, nominal noise) the
    walk and the 20 N s push both succeed, the walk's DCM error 20.5 mm rms in the README's
    table; beyond the grid, at 40 ms, the walk falls after 2 steps and the push is not
    recovered. (~68 CPU-s: 4 runs through the CLI.)"""
    out = tmp_path / "s"
    assert main(["sweep", "sensing", "--delays", "20,40", "--noise-scales", "1", "--out", str(out), "--quiet"]) == 0
    sweep = strict_json.loads((out / "sweep.json").read_text())
    cells = {(c["variant"], round(1e3 * c["delay_s"])): c["runs"][0]["outcome"] for c in sweep["cells"]}
    assert cells["walk", 20]["success"] and cells["push", 20]["success"]
    # The README's table ran on bcb3670 (20.5 mm); this code reaches 20.25 mm: 5 % is ~4x that gap.
    assert 1e3 * cells["walk", 20]["dcm_error_rms"] == pytest.approx(20.5, rel=0.05)
    assert cells["walk", 40]["fell"] and cells["walk", 40]["steps_completed"] == 2
    assert not cells["push", 40]["success"]
    assert sweep["largest_walking"]["delay_s_at_typical_noise"] == pytest.approx(0.02)
    assert (out / "sweep.png").is_file()
