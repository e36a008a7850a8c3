"""The MuJoCo engine (systems/mujoco_plant.py, engines/mujoco_model.py) against Drake's own
computations: the state maps, free fall, the contact wrenches of the robot standing.
Skipped where the ``mujoco`` extra is not installed."""

import numpy as np
import pytest
from pydrake.geometry import Meshcat
from pydrake.multibody.plant import AddMultibodyPlant, MultibodyPlantConfig
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource

from dcm_drake.builders.humanoid_walk import build_humanoid_walk
from dcm_drake.core.footstep_plan import straight_walk
from dcm_drake.core.settings import WalkSettings
from dcm_drake.robots.config import load_robot_config
from dcm_drake.robots.model import RobotModel, sole_poses
from dcm_drake.robots.plant_setup import add_ground, add_robot
from dcm_drake.runtime.walk import run_walk

mujoco = pytest.importorskip("mujoco")

from dcm_drake.systems.mujoco_plant import MujocoPlant

H = 1e-3


def _drake_and_mujoco(robot=None):
    """A diagram with the humanoid in Drake's discrete plant and in a MujocoPlant made
    from it, both with zero torque."""
    config = load_robot_config() if robot is None else load_robot_config(robot)
    builder = DiagramBuilder()
    plant, scene_graph = AddMultibodyPlant(MultibodyPlantConfig(
        time_step=H, discrete_contact_approximation="sap", contact_model="point"), builder)
    instance = add_robot(plant, config)
    add_ground(plant, scene_graph, config, instance)
    plant.Finalize()
    model = RobotModel.build(plant, config, instance)
    mj = builder.AddSystem(MujocoPlant(plant, scene_graph, model, H))
    zero = builder.AddSystem(ConstantVectorSource(np.zeros(model.nu)))
    builder.Connect(zero.get_output_port(), plant.get_actuation_input_port(instance))
    builder.Connect(zero.get_output_port(), mj.GetInputPort("actuation"))
    return builder.Build(), plant, model, mj


@pytest.fixture(scope="module")
def humanoid():
    return _drake_and_mujoco()


def _random_state(plant, model, rng, z=None):
    q = plant.GetPositions(plant.CreateDefaultContext()).copy()
    lo, hi = np.clip(model.actuated_q_lower, -3, 3), np.clip(model.actuated_q_upper, -3, 3)
    q[model.actuated_q_indices] = rng.uniform(lo, hi)
    quat = rng.normal(size=4)
    q[model.floating_q_start:model.floating_q_start + 4] = quat / np.linalg.norm(quat)
    q[model.floating_q_start + 4:model.floating_q_start + 7] = rng.normal(size=3) if z is None else [0.1, -0.2, z]
    v = rng.normal(size=plant.num_velocities())
    return np.concatenate([q, v])


def _body_errors(plant, model, mj, ctx, data) -> float:
    """Largest difference of any body's pose and spatial velocity (at its origin, world
    frame) between Drake's context and MuJoCo's data."""
    worst = 0.0
    for index in plant.GetBodyIndices(model.instance):
        body = plant.get_body(index)
        i = mujoco.mj_name2id(mj.mj_model, mujoco.mjtObj.mjOBJ_BODY, body.name())
        X, V = plant.EvalBodyPoseInWorld(ctx, body), plant.EvalBodySpatialVelocityInWorld(ctx, body)
        velocity = np.zeros(6)  # [w, v] at the body's centre of mass, world frame
        mujoco.mj_objectVelocity(mj.mj_model, data, mujoco.mjtObj.mjOBJ_BODY, i, velocity, 0)
        v_origin = velocity[3:] + np.cross(velocity[:3], data.xpos[i] - data.xipos[i])
        worst = max(worst, np.abs(X.translation() - data.xpos[i]).max(),
                    np.abs(X.rotation().matrix() - data.xmat[i].reshape(3, 3)).max(),
                    np.abs(V.rotational() - velocity[:3]).max(), np.abs(V.translational() - v_origin).max())
    return worst


def test_model_is_drakes(humanoid):
    """Same mass, degrees of freedom, actuators (order, effort limits) and contact spheres."""
    _, plant, model, mj = humanoid
    m = mj.mj_model
    assert (m.nq, m.nv, m.nu) == (plant.num_positions(), plant.num_velocities(), model.nu)
    assert np.isclose(m.body_mass.sum(), plant.CalcTotalMass(plant.CreateDefaultContext()), rtol=1e-12)
    names = [mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_ACTUATOR, k) for k in range(m.nu)]
    assert names == list(model.actuated_joint_names)
    np.testing.assert_array_equal(m.actuator_ctrlrange[:, 1], model.torque_limits)
    spheres = [s for s in mj.robot.shapes if s.kind == "sphere" and s.body == model.left_foot.body.name()]
    assert len(spheres) == len(model.left_foot.contact_points)
    assert mj.robot.contact_friction == pytest.approx(model.mu)


def test_state_mapping_random_states_both_ways(humanoid):
    """Drake -> MuJoCo: every body's pose and spatial velocity agree (Drake's kinematics
    against MuJoCo's); MuJoCo -> Drake: the same from random qpos/qvel; and the round
    trips are the identity. Measured: 2.4e-15 (poses, velocities), 8.9e-16 (round trips)."""
    _, plant, model, mj = humanoid
    rng = np.random.default_rng(24)
    ctx, data = plant.CreateDefaultContext(), mujoco.MjData(mj.mj_model)
    for _ in range(10):
        x = _random_state(plant, model, rng)
        qpos, qvel = mj.map.to_mujoco(x)
        data.qpos[:], data.qvel[:] = qpos, qvel
        mujoco.mj_forward(mj.mj_model, data)
        plant.SetPositionsAndVelocities(ctx, x)
        assert _body_errors(plant, model, mj, ctx, data) < 7.5e-15
        np.testing.assert_allclose(mj.map.from_mujoco(qpos, qvel), x, rtol=0, atol=3e-15)
        # MuJoCo -> Drake, from a MuJoCo state not made by to_mujoco
        data.qpos[:] = qpos + np.r_[np.zeros(7), rng.uniform(-0.1, 0.1, mj.mj_model.nq - 7)]
        data.qvel[:] = rng.normal(size=mj.mj_model.nv)
        mujoco.mj_forward(mj.mj_model, data)
        x2 = mj.map.from_mujoco(data.qpos.copy(), data.qvel.copy())
        plant.SetPositionsAndVelocities(ctx, x2)
        assert _body_errors(plant, model, mj, ctx, data) < 7.5e-15
        back = mj.map.to_mujoco(x2)
        np.testing.assert_allclose(back[0], data.qpos, rtol=0, atol=3e-15)
        np.testing.assert_allclose(back[1], data.qvel, rtol=0, atol=3e-15)


def test_free_fall_matches_drake(humanoid):
    """Zero torque, 2 m above the ground (no contact within 0.2 s), turning and with every
    joint moving: Drake's discrete plant and MuJoCo (both semi-implicit Euler at 1 ms) agree.

    Velocities, base position and joint angles agree to 1e-9 or better (measured: 1e-9
    velocity, 1e-11 m, 1e-16 rad: the two integrators are the same scheme up to rounding).
    The base quaternion differs in its norm only: Drake advances it by q + h qdot (its norm
    grows by (h |w| / 2)^2 / 2 per step, h |w|^2 T / 8 = 2.4e-5 over T = 0.2 s for
    |w| = 0.99 rad/s), MuJoCo by the exact rotation (norm 1). Normalised, the two
    quaternions agree to 1.5e-8 (measured 5.4e-9); the norm drift is the closed form's to 10 %."""
    diagram, plant, model, mj = humanoid
    context = diagram.CreateDefaultContext()
    plant_context = plant.GetMyMutableContextFromRoot(context)
    rng = np.random.default_rng(1)
    q = plant.GetPositions(plant_context).copy()
    q[model.posture_q_indices] = model.nominal_posture
    q[model.actuated_q_indices] = np.clip(q[model.actuated_q_indices] + rng.uniform(-0.05, 0.05, model.nu),
                                          model.actuated_q_lower + 0.05, model.actuated_q_upper - 0.05)
    quat = np.array([0.9, 0.1, -0.2, 0.3])
    q[0:4], q[4:7] = quat / np.linalg.norm(quat), [0.1, -0.2, 2.0]
    v = np.zeros(plant.num_velocities())
    v[0:3], v[3:6] = [0.5, -0.3, 0.8], [0.2, 0.1, 0.5]
    v[model.actuated_v_indices] = rng.uniform(-0.5, 0.5, model.nu)
    x0 = np.concatenate([q, v])
    plant.SetPositionsAndVelocities(plant_context, x0)
    mj_context = mj.GetMyMutableContextFromRoot(context)
    mj.SetPlantState(mj_context, x0)
    simulator = Simulator(diagram, context)
    simulator.Initialize()
    nq = plant.num_positions()
    worst = dict(v=0.0, p=0.0, joints=0.0, quat=0.0)
    for k in range(1, 201):
        simulator.AdvanceTo(k * H)
        xd, xm = plant.GetPositionsAndVelocities(plant_context), mj.GetPlantState(mj_context)
        worst["v"] = max(worst["v"], np.abs(xd[nq:] - xm[nq:]).max())
        worst["p"] = max(worst["p"], np.abs(xd[4:7] - xm[4:7]).max())
        worst["joints"] = max(worst["joints"], np.abs(xd[7:nq] - xm[7:nq]).max())
        worst["quat"] = max(worst["quat"], np.abs(xd[:4] / np.linalg.norm(xd[:4]) - xm[:4]).max())
    assert xd[6] > 1.7  # still falling, no contact
    assert not np.any(mj.GetOutputPort("foot_forces").Eval(mj_context))
    assert worst["v"] < 3e-9 and worst["p"] < 3e-11 and worst["joints"] < 1e-12 and worst["quat"] < 1.5e-8, worst
    w = np.linalg.norm(v[0:3])
    drift = np.linalg.norm(xd[:4]) - 1.0
    assert drift == pytest.approx(H * w ** 2 * 0.2 / 8, rel=0.1)


def test_reset_repeats_the_run(humanoid):
    """The whole MuJoCo state (with the solver's warm start) is in the context: the same
    context stepped twice, through contact, gives the same state bit for bit."""
    diagram, plant, model, mj = humanoid
    context = diagram.CreateDefaultContext()
    x0 = _random_state(plant, model, np.random.default_rng(3), z=0.95)
    x0[plant.num_positions():] *= 0.1
    mj.SetPlantState(mj.GetMyMutableContextFromRoot(context), x0)
    start = context.Clone()
    runs = []
    for _ in range(2):
        simulator = Simulator(diagram, start.Clone())
        simulator.AdvanceTo(0.15)
        runs.append(mj.GetMyContextFromRoot(simulator.get_context()).get_discrete_state_vector().value().copy())
    np.testing.assert_array_equal(runs[0], runs[1])


@pytest.fixture(scope="module")
def short_walk():
    """One step on MuJoCo: stands 0.5 s, shifts its weight (0.4 s), steps (0.6 s), stops."""
    plan = straight_walk(1, 0.2, t_step=0.6, t_initial_transfer=0.4)
    return run_walk(plan, WalkSettings(engine="mujoco"), settle=0.2, progress=False)


def test_contact_wrenches_against_weight_standing(short_walk):
    """Standing (0.3-0.5 s, before the walk starts), the feet carry m g: the logged foot
    forces sum to the weight within 1.5e-4 (measured 4.6e-5); at 0.4 s of a fresh run the
    vertical forces of foot_wrenches (sole frames) sum to it within 5e-5 (measured 1.5e-5),
    each foot's centre of pressure lies inside its sole (measured 1.2 mm ahead of its
    centre), and the sole-frame forces are the world-frame foot_forces (sole frames level,
    yaw 0) within 3e-5 of the weight (measured 9e-6)."""
    walk = short_walk.walk
    mj = walk.mujoco
    assert mj is not None and short_walk.summary["engine"] == "mujoco"
    t, forces = short_walk.logs["foot_forces"]
    standing = (t > 0.3) & (t < 0.5)
    weight = walk.mass * 9.81
    total = forces[standing][:, [2, 5]].sum(axis=1)
    assert np.abs(total / weight - 1.0).max() < 1.5e-4
    # foot_wrenches at the end of the run (standing again, on the last footholds)
    context = walk.diagram.CreateDefaultContext()
    walk.set_initial_state(context)
    simulator = Simulator(walk.diagram, context)
    simulator.AdvanceTo(0.4)
    mj_context = mj.GetMyContextFromRoot(context)
    wrenches = mj.GetOutputPort("foot_wrenches").Eval(mj_context)
    world = mj.GetOutputPort("foot_forces").Eval(mj_context)
    assert wrenches[5] + wrenches[11] == pytest.approx(weight, rel=5e-5)
    for k, foot in enumerate(walk.model.feet):
        tau, f = wrenches[6 * k:6 * k + 3], wrenches[6 * k + 3:6 * k + 6]
        np.testing.assert_allclose(f, world[3 * k:3 * k + 3], atol=3e-5 * weight)
        cop = np.array([-tau[1], tau[0]]) / f[2]
        assert abs(cop[0]) < foot.length / 2 and abs(cop[1]) < foot.width / 2


def test_short_walk_on_mujoco(short_walk):
    """The one-step walk on MuJoCo: no fall, the step made, no QP failure, the foothold
    within 0.45 mm of the plan (measured 0.15 mm)."""
    s = short_walk.summary
    assert not s["fell"] and s["steps_completed"] == 1 and s["qp_failures"] == 0
    assert s["foothold_error_max"] < 4.5e-4


def test_meshcat_shows_the_mujoco_state():
    """With the MuJoCo engine, Meshcat poses the MultibodyPlant's geometry from the MuJoCo
    state: the pelvis drawn where the MuJoCo state puts it (not where Drake's plant would)."""
    msgpack = pytest.importorskip("msgpack")
    meshcat = Meshcat()
    walk = build_humanoid_walk(straight_walk(1, 0.2), settings=WalkSettings(engine="mujoco"), meshcat=meshcat)
    context = walk.diagram.CreateDefaultContext()
    walk.set_initial_state(context)
    x = np.concatenate([walk.q0, np.zeros(walk.model.nv)])
    x[4:7] += [0.1, -0.05, 0.3]
    walk.mujoco.SetPlantState(walk.mujoco.GetMyMutableContextFromRoot(context), x)
    walk.diagram.ForcedPublish(context)
    message = msgpack.unpackb(meshcat._GetPackedTransform("/drake/illustration/humanoid/pelvis"))
    X = np.array(message["matrix"]).reshape(4, 4).T  # column-major
    np.testing.assert_allclose(X[:3, 3], x[4:7], atol=1e-12)


def _sole_heights(result, t0, t1):
    walk, (t, x) = result.walk, result.logs["state"]
    context = walk.plant.CreateDefaultContext()
    heights = []
    for i in np.where((t > t0) & (t < t1))[0]:
        walk.plant.SetPositionsAndVelocities(context, walk.model.instance, x[i])
        heights.append([X.translation()[2] for X in sole_poses(walk.plant, walk.model, context)])
    return np.array(heights)


@pytest.mark.slow
def test_standing_soles_sink_as_far_on_both_engines(short_walk):
    """README: standing still, the soles sink 0.176 mm into the ground on MuJoCo (its default
    impedance, time constant 8.7 ms) and 0.175 mm on Drake's point contact (settled, 1.5-2 s
    of a stand), to the printed digits."""
    mujoco = _sole_heights(short_walk, 0.3, 0.5)
    assert np.abs(mujoco + 0.176e-3).max() < 0.5e-6
    drake = run_walk(straight_walk(1, 0.3, 0.19), WalkSettings(start_time=100.0), duration=2.0, progress=False)
    assert np.abs(_sole_heights(drake, 1.5, 2.0) + 0.175e-3).max() < 0.5e-6
