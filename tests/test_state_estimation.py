"""The simulated sensors and the state estimator in the walking diagram (issue 23)."""

import dataclasses

import numpy as np
import pytest

from dcm_drake.builders.sensing import imu_frame_of
from dcm_drake.core.footstep_plan import straight_walk
from dcm_drake.core.sensing import SensorSettings, draw_bias, typical_sensors
from dcm_drake.core.settings import WalkSettings
from dcm_drake.core.state_estimation import (
    SLICES,
    EstimatorGains,
    exp_so3,
    leg_odometry,
    log_so3,
    matrix_from_quaternion,
    quaternion_from_matrix,
)
from dcm_drake.runtime.walk import run_walk
from dcm_drake.systems.state_estimator import StateEstimator, encoder_joints

pytestmark = pytest.mark.slow


def _stand(settings: WalkSettings, duration: float, **kwargs):
    """The robot stands for ``duration`` s (a one-step plan that never starts)."""
    plan = straight_walk(1, 0.3, 0.19)
    return run_walk(plan, dataclasses.replace(settings, start_time=duration + 1.0), duration=duration,
                    progress=False, **kwargs)


def _orientation_errors(walk, logs):
    _, x = logs["state"]
    _, xe = logs["estimated_state"]
    qs = walk.control_model.floating_q_start
    out = []
    for a, b in zip(x[1:, qs:qs + 4], xe[1:, qs:qs + 4]):
        out.append(log_so3(matrix_from_quaternion(a).T @ matrix_from_quaternion(b)))
    return np.array(out)


def test_force_torque_sensors_weigh_the_standing_robot():
    """Standing still, the soles' F/T sensors carry m g between them, and the ground's
    total moment about the CoM (the sole wrenches carried to it) vanishes horizontally
    (statics); with !Typical noise the mean differs from m g by the drawn biases."""
    result = _stand(WalkSettings(sensors=typical_sensors(seed=4)), 1.0)
    walk, logs = result.walk, result.logs
    t, w = logs["foot_wrenches_measured"]
    _, x = logs["state"]
    _, com = logs["com"]
    last = t >= 0.5
    weight = walk.mass * walk.settings.g
    bias = draw_bias(4, 4, np.tile(np.r_[np.full(3, 0.02), np.full(3, 1.0)], 2))
    fz = (w[:, 5] + w[:, 11])[last]
    # measured 0.012 N (the noise's standard error over these 500 ticks: 0.016 N)
    assert abs(fz.mean() - (bias[5] + bias[11]) - weight) < 0.05
    # Moments about the CoM from the ideal part of the measurement (bias removed), world frame.
    plant, ctx = walk.control_plant, walk.control_plant.CreateDefaultContext()
    worst = 0.0
    for i in np.flatnonzero(last)[::50]:
        plant.SetPositions(ctx, x[i, :walk.control_model.nq])
        total = np.zeros(3)
        for k, foot in enumerate(walk.control_model.feet):
            X = foot.sole_frame.CalcPoseInWorld(ctx)
            R = X.rotation().matrix()
            tau, f = w[i, 6 * k:6 * k + 3] - bias[6 * k:6 * k + 3], w[i, 6 * k + 3:6 * k + 6] - bias[6 * k + 3:6 * k + 6]
            total += R @ tau + np.cross(X.translation() - com[i], R @ f)
        worst = max(worst, float(np.abs(total[:2]).max()))
    assert worst < 1.0  # [N m] measured 0.73 (the robot still settling: a 1 mm CoP offset at m g)


def test_kinematic_base_velocity_matches_the_true_velocity_on_walk_states():
    """On the states of a recorded walk (true joint positions and velocities, true pelvis
    orientation and rate), leg odometry from the feet carrying load gives the pelvis
    velocity the plant has."""
    plan = straight_walk(1, 0.3, 0.19)
    result = run_walk(plan, WalkSettings(), duration=2.3, progress=False)
    walk, logs = result.walk, result.logs
    t, x = logs["state"]
    _, forces = logs["foot_forces"]
    plant, model = walk.control_plant, walk.control_model
    frame = imu_frame_of(plant, model.instance, model.config, SensorSettings())
    est = StateEstimator(plant, model, frame, 1e-3, walk.settings.g, x[1])
    joints = encoder_joints(plant, model.instance)
    jq = [j.position_start() for j in joints]
    jv = [model.nq + j.velocity_start() for j in joints]
    qs, vs = model.floating_q_start, model.nq + model.floating_v_start
    errors = []
    for i in range(100, len(t), 5):
        r_sf, rdot_sf, _, _ = est.leg_kinematics(x[i, jq], x[i, jv])
        R = matrix_from_quaternion(x[i, qs:qs + 4])
        fz = np.array([forces[i, 2], forces[i, 5]])
        weights = np.where(fz > 0.1 * walk.mass * 9.81, fz, 0.0)
        _, v = leg_odometry(np.zeros((2, 3)), weights / weights.sum(), R, x[i, vs:vs + 3], r_sf, rdot_sf)
        errors.append(np.linalg.norm(v - x[i, vs + 3:vs + 6]))
    errors = np.array(errors)
    # [m/s] measured 0.17 mm/s rms, 0.43 mm/s at most (the feet's slip and compliance), of a
    # pelvis moving at 0.14 m/s rms
    assert np.sqrt(np.mean(errors ** 2)) < 5e-4 and errors.max() < 1.3e-3


def test_standing_estimate_settles_without_bias():
    """Standing on !Typical sensors with the estimator started 10 mrad off in roll and
    5 mm off sideways: the tilt error decays at the filter's slow pole (the smaller root of
    s^2 + k_v s + k_attitude k_v: 1.13/s), from 3 s on it stays below 1 mrad, and over the
    last second the mean errors (the bias of the estimate) are below 0.3 mrad and 0.5 mm.
    Measured: 1.14 mrad at 2 s (closed form 1.04), at most 0.39 mrad after 3 s, means
    0.10 mrad and 0.18 mm."""

    def start_wrong(walk, simulator):
        est = walk.systems["state_estimator"]
        ctx = est.GetMyMutableContextFromRoot(simulator.get_mutable_context())
        xf = est.filter_state(ctx)
        R = matrix_from_quaternion(xf[SLICES["quaternion"]])
        xf[SLICES["quaternion"]] = quaternion_from_matrix(exp_so3(np.array([0.01, 0.0, 0.0])) @ R)
        xf[SLICES["position"]] += (0.0, 0.005, 0.0)
        est.set_filter_state(ctx, xf)

    result = _stand(WalkSettings(sensors=typical_sensors(), estimator="kinematic_imu"), 4.0,
                    before_simulation=start_wrong)
    walk, logs = result.walk, result.logs
    t = logs["state"][0][1:]
    rot = np.linalg.norm(_orientation_errors(walk, logs), axis=1)
    assert rot[0] > 0.009
    g = EstimatorGains()
    slow = (g.k_velocity - np.sqrt(g.k_velocity ** 2 - 4.0 * g.k_attitude * g.k_velocity)) / 2.0
    at_2s = rot[np.searchsorted(t, 2.0)]
    assert 0.7 < at_2s / (0.01 * np.exp(-slow * t[np.searchsorted(t, 2.0)])) < 1.4
    assert rot[t >= 3.0].max() < 1e-3
    last = t >= 3.0
    mean_rot = np.abs(_orientation_errors(walk, logs)[last].mean(axis=0)).max()
    _, x = logs["state"]
    _, xe = logs["estimated_state"]
    qs = walk.control_model.floating_q_start
    mean_pos = np.abs((xe[1:, qs + 4:qs + 7] - x[1:, qs + 4:qs + 7])[last].mean(axis=0)).max()
    assert mean_rot < 3e-4 and mean_pos < 5e-4


#: README, "Sensing and state estimation": the row the suite replays, ``dcm-walk walk
#: flat_sensed --set plan.n_steps=4`` (seed 0, deterministic: the printed digits). [mm, mrad, mm/s]
#: Re-measured after issue 28's load-share change (before it: 3.39 / 8.0, 3.07, 1.20, 0.77 mm, 0.18 mm).
FLAT_SENSED_4 = {"dcm_error_vs_truth_rms": "3.42", "dcm_error_vs_truth_max": "8.1", "dcm_error_vs_estimate_rms": "3.04",
                 "estimated_dcm_rms": "1.26", "estimated_dcm_max": "3.0", "base_position": "0.87",
                 "base_orientation": "0.19", "base_velocity": "2.0", "base_drift_per_step": "0.23"}


def test_the_readme_s_sensed_walk_row(tmp_path):
    """The 4-step flat walk on ``!Typical`` sensors with the estimator in the loop, through the
    CLI, to the README's printed digits (about 40 CPU-s; the README's 10-step rows take 77)."""
    import json

    from dcm_drake.cli import main

    out = tmp_path / "out"
    assert main(["walk", "flat_sensed", "--set", "plan.n_steps=4", "--out", str(out), "--quiet"]) == 0
    s = json.loads((out / "walk_summary.json").read_text())
    assert not s["fell"] and s["steps_completed"] == 4 and s["qp_failures"] == 0
    rms, peak = s["estimation_error_rms"], s["estimation_error_max"]
    got = {"dcm_error_vs_truth_rms": 1e3 * s["dcm_error_vs_truth_rms"],
           "dcm_error_vs_truth_max": 1e3 * s["dcm_error_vs_truth_max"],
           "dcm_error_vs_estimate_rms": 1e3 * s["dcm_error_vs_estimate_rms"],
           "estimated_dcm_rms": 1e3 * rms["dcm"], "estimated_dcm_max": 1e3 * peak["dcm"],
           "base_position": 1e3 * rms["base_position"], "base_orientation": 1e3 * rms["base_orientation"],
           "base_velocity": 1e3 * rms["base_velocity"], "base_drift_per_step": 1e3 * s["base_drift_per_step"]}
    for key, printed in FLAT_SENSED_4.items():
        assert f"{got[key]:.{len(printed.split('.')[1])}f}" == printed, (key, got[key])
