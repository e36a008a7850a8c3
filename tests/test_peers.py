"""The TSID peer of the force-mapping QP (optional extra ``peers``): skipped without TSID."""

import numpy as np
import pytest

from dcm_drake.experiments.peers.tsid_qp import tsid_available

pytestmark = pytest.mark.skipif(not tsid_available(), reason="TSID not installed (optional extra 'peers')")

G = 9.81


@pytest.fixture(scope="module")
def robot(standing_robot):
    from dcm_drake.experiments.peers.tsid_qp import TsidQP

    return dict(standing_robot, tsid=TsidQP(standing_robot["model"]))


def ours(robot, support):
    from dcm_drake.systems.force_mapping_qp import ForceMappingQP

    plan, m = robot["plan"], robot["mass"]
    qp = ForceMappingQP(robot["plant"], robot["model"], plan.foot)
    ctx = qp.CreateDefaultContext()
    qp.GetInputPort("plant_state").FixValue(ctx, robot["x0"])
    qp.GetInputPort("force_external_desired").FixValue(ctx, np.array([0.0, 0.0, m * G]))
    qp.GetInputPort("ecmp_desired").FixValue(ctx, 0.5 * (plan.initial_left.position + plan.initial_right.position))
    qp.GetInputPort("com_position").FixValue(ctx, robot["com"])
    qp.GetInputPort("support").FixValue(ctx, support)
    qp.GetInputPort("swing_reference").FixValue(ctx, None)
    tau = qp.EvalUniquePeriodicDiscreteUpdate(ctx).get_vector(0).value()  # the torque group
    return tau, qp.gather(ctx)


def stance(plan):
    from dcm_drake.core.walking_phases import Phase
    from dcm_drake.systems.walking_state_machine import SupportState
    return SupportState(Phase.STANCE, 0, plan.initial_left, plan.initial_right, True, True, None, None, 0.0, np.inf)


def test_pinocchio_model_has_drakes_dynamics(robot):
    from dcm_drake.experiments.peers.tsid_qp import dynamics_mismatch

    t = robot["tsid"]
    rng = np.random.default_rng(3)
    x = robot["x0"].copy()
    quat = rng.standard_normal(4)
    x[:4] = quat / np.linalg.norm(quat)
    x[7:robot["model"].nq] += 0.3 * rng.standard_normal(robot["model"].nu)
    x[robot["model"].nq:] = rng.standard_normal(robot["model"].nv)
    d = dynamics_mismatch(robot["plant"], robot["model"], t.pin_model, t.map, x)
    assert d["mass_matrix"] < 1e-9 * d["mass_matrix_scale"]  # the reflected inertia is the armature
    assert d["gravity"] < 1e-8 and d["bias"] < 1e-8 and d["com"] < 1e-12
    assert t.pin_model.armature[6:] == pytest.approx(np.asarray(robot["model"].reflected_inertia))


def test_both_give_finite_torques_standing(robot):
    from dcm_drake.experiments.peers.tsid_qp import TsidReferences

    tau_ours, data = ours(robot, stance(robot["plan"]))
    t = robot["tsid"]
    refs = TsidReferences.from_qp_input(data)
    assert refs.contact == (0, 1)
    form, q, v = t.prepare(refs, robot["x0"])
    tau, sol = t.solve(form, t.compute(form, q, v))
    limits = np.asarray(robot["model"].torque_limits)
    for torques in (tau_ours, tau):
        assert torques is not None and np.all(np.isfinite(torques))
        assert np.all(np.abs(torques) <= limits + 1e-6)
    # Same robot, same task: static standing needs about the same knee torques.
    knees = [robot["model"].actuated_joint_names.index(n) for n in ("l_knee", "r_knee")]
    np.testing.assert_allclose(tau[knees], tau_ours[knees], rtol=0.1)
    forces = t.contact_forces(form, sol)
    np.testing.assert_allclose(forces[0] + forces[1], [0.0, 0.0, robot["mass"] * G], atol=0.01 * robot["mass"] * G)
    assert forces[0][2] == pytest.approx(forces[1][2], rel=0.05)


def test_tsid_single_support_loads_the_stance_foot(robot):
    from dcm_drake.core.force_mapping import SwingTask
    from dcm_drake.experiments.peers.tsid_qp import TsidReferences

    t, m = robot["tsid"], robot["mass"]
    plant, model = robot["plant"], robot["model"]
    ctx = plant.CreateDefaultContext()
    plant.SetPositions(ctx, robot["x0"][:model.nq])
    p_right = model.feet[1].sole_frame.CalcPoseInWorld(ctx).translation()
    swing = SwingTask(1, p_right + [0.0, 0.0, 0.02], np.zeros(3), np.zeros(3), np.eye(3), np.zeros(3),
                      np.zeros(3))
    refs = TsidReferences((0,), np.array([0.0, 0.0, m * G]), None, swing)
    form, q, v = t.prepare(refs, robot["x0"])
    tau, sol = t.solve(form, t.compute(form, q, v))
    assert tau is not None and np.all(np.isfinite(tau))
    forces = t.contact_forces(form, sol)
    assert set(forces) == {0}
    assert forces[0][2] == pytest.approx(m * G, rel=0.02)


def test_benchmark_returns_the_keys():
    from dcm_drake.experiments.peers.bench_qp import CLASSES, TIMING_KEYS, bench_qp_vs_tsid, format_table

    # 1.5 s: standing, the initial transfer and the first 0.2 s of single support.
    r = bench_qp_vs_tsid(n_states=8, repeats=1, duration=1.5)
    assert not r["walk"]["fell"]
    for name in CLASSES:
        cls = r[name]
        assert cls["n_states"] == 8
        for key in TIMING_KEYS:
            assert set(cls[key]) >= {"median", "p99"}
            assert 0.0 < cls[key]["median"] <= cls[key]["p99"]
            assert set(cls["thread_cpu"][key]) >= {"median", "p99"}
        assert cls["ours_failures"] == 0 and cls["tsid_failures"] == 0
    table = format_table(r)
    assert "TSID" in table and "double support" in table and "p99" in table
