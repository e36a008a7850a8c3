"""Step location and timing adjustment on the humanoid (push recovery): the closed-form
QP against Drake's QP solver, its prediction against integrating the DCM dynamics, the
limits, the terrain, the swing retarget, and the walk it is built into."""

import math

import numpy as np
import pytest
from pydrake.solvers import MathematicalProgram, Solve
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder

from dcm_drake.core.footstep_plan import Foothold, Side, straight_walk
from dcm_drake.core.generators import make_generator
from dcm_drake.core.preview import preview_window
from dcm_drake.core.step_adjustment.one_step import adjust_step
from dcm_drake.core.step_adjustment.params import StepAdjustmentParams, StepProblem
from dcm_drake.core.step_adjustment.targets import next_single_support_grid, step_targets, terrain_regions
from dcm_drake.core.swing_retarget import RetargetedSwing
from dcm_drake.core.swing_trajectory import SwingTrajectory
from dcm_drake.core.terrain import Staircase
from dcm_drake.core.walking_phases import Phase
from dcm_drake.errors import InvalidInputError
from dcm_drake.systems.footstep_source import FootstepSource, StepAdjustment
from dcm_drake.systems.walking_state_machine import WalkingStateMachine
from tests.meshcat_page import visible

DZ, G = 0.85, 9.81
HALF_SOLE = (0.11, 0.05)


@pytest.fixture(scope="module")
def setup():
    plan = straight_walk(6, 0.3, 0.19, t_step=0.8, t_ds=0.2, t_initial_transfer=0.8)
    gen = make_generator("cds", DZ, G)
    return plan, gen, step_targets(plan, gen, 4)


def problem(plan, gen, targets, k, t, dcm_offset=(0.0, 0.0, 0.0)):
    """SS_k of ``plan``, ``t`` s into it, the DCM ``dcm_offset`` off the reference."""
    w = preview_window(plan, k, 4)
    ss = gen.step_reference(w).single_support(0)
    xi = ss.evaluate(t)[0] + np.asarray(dcm_offset)
    T = ss.end_time - t
    nxt = plan.steps[k] if k < plan.n_steps else None
    return StepProblem(xi, w.feet[0], targets[k - 1], T, T, nxt, gen.omega, HALF_SOLE), ss


def test_touchdown_map_matches_the_generator_for_a_moved_foothold(setup):
    plan, gen, targets = setup
    k = 3
    moved = plan.with_step(k - 1, Foothold(plan.steps[k - 1].position + [0.07, -0.04, 0.0], 0.0,
                                           plan.steps[k - 1].side))
    ss = gen.step_reference(preview_window(moved, k, 4)).single_support(0)
    tgt = targets[k - 1]
    u, s = moved.steps[k - 1].position, preview_window(moved, k, 4).feet[0].position
    np.testing.assert_allclose(tgt.a * u + tgt.a_stance * s + tgt.c0, ss.evaluate(ss.end_time)[0], atol=1e-12)


@pytest.mark.parametrize("t", [0.05, 0.3, 0.55])
def test_on_the_reference_nothing_changes(setup, t):
    plan, gen, targets = setup
    for k in range(1, plan.n_steps + 1):
        prob, _ = problem(plan, gen, targets, k, t)
        r = adjust_step(prob, StepAdjustmentParams(), plan.limits, terrain_regions(None, 0.22, 0.1, 0.01))
        assert r.nominal
        np.testing.assert_allclose(r.position, plan.steps[k - 1].position, atol=1e-12)
        assert r.remaining == pytest.approx(prob.remaining_nominal, abs=1e-9)


def test_small_errors_are_left_to_the_ankle(setup):
    plan, gen, targets = setup
    prob, _ = problem(plan, gen, targets, 3, 0.2, (0.01, -0.008, 0.0))
    r = adjust_step(prob, StepAdjustmentParams(), plan.limits, terrain_regions(None, 0.22, 0.1, 0.01))
    assert r.nominal and np.all(np.abs(r.ankle) < 0.5 * np.asarray(HALF_SOLE))


def test_prediction_is_the_integrated_dcm_dynamics(setup):
    plan, gen, targets = setup
    prob, _ = problem(plan, gen, targets, 2, 0.1, (0.05, 0.2, 0.0))
    r = adjust_step(prob, StepAdjustmentParams(), plan.limits, terrain_regions(None, 0.22, 0.1, 0.01))
    # xi' = omega (xi - r_vrp), the VRP's footprint at the stance sole plus the ankle's offset
    r_vrp = prob.stance.position[:2] + r.ankle
    xi = prob.dcm[:2].copy()
    n = 20000
    dt = r.remaining / n
    for _ in range(n):  # midpoint rule
        k1 = gen.omega * (xi - r_vrp)
        xi = xi + dt * gen.omega * (xi + 0.5 * dt * k1 - r_vrp)
    np.testing.assert_allclose(r.dcm_touchdown, xi, atol=1e-6)


def test_a_large_push_moves_the_step_within_the_limits(setup):
    plan, gen, targets = setup
    params = StepAdjustmentParams()
    k = 3  # the right foot swings, the left one stands
    for offset in [(0.0, 0.25, 0.0), (0.0, -0.25, 0.0), (0.4, 0.0, 0.0), (-0.3, 0.0, 0.0)]:
        prob, _ = problem(plan, gen, targets, k, 0.1, offset)
        r = adjust_step(prob, params, plan.limits, terrain_regions(None, 0.22, 0.1, 0.01))
        lateral = prob.stance.position[1] - r.position[1]
        assert lateral >= params.min_lateral_distance - 1e-12
        assert lateral <= plan.limits.max_step_width + 1e-12
        assert abs(r.position[0] - prob.stance.position[0]) <= plan.limits.max_step_length + 1e-12
        assert min(params.min_remaining_time, prob.remaining_nominal) - 1e-9 <= r.remaining
        assert r.remaining <= prob.remaining_nominal + params.max_delay + 1e-9
        assert not r.nominal
    # pushed outwards (to the right): the right foot steps out to the right
    prob, _ = problem(plan, gen, targets, k, 0.1, (0.0, -0.25, 0.0))
    assert adjust_step(prob, params, plan.limits, terrain_regions(None, 0.22, 0.1, 0.01)).position[1] \
        < plan.steps[k - 1].position[1] - 0.1
    # pushed forwards: a longer step
    prob, _ = problem(plan, gen, targets, k, 0.1, (0.3, 0.0, 0.0))
    assert adjust_step(prob, params, plan.limits, terrain_regions(None, 0.22, 0.1, 0.01)).position[0] \
        > plan.steps[k - 1].position[0] + 0.1


def test_on_stairs_the_foot_lands_inside_a_tread():
    terrain = Staircase()
    plan = terrain.plan()
    gen = make_generator("ht", DZ, G)
    targets = step_targets(plan, gen, 4)
    params = StepAdjustmentParams()
    regions = terrain_regions(terrain, 0.22, 0.1, params.edge_margin)
    hl, hw = 0.11, 0.05
    for k in (2, 3, 5):
        for offset in [(0.08, 0.0, 0.0), (0.15, 0.1, 0.0), (-0.1, -0.1, 0.0), (0.25, 0.0, 0.0)]:
            prob, _ = problem(plan, gen, targets, k, 0.1, offset)
            r = adjust_step(prob, params, plan.limits, regions, terrain, plan.limits.max_step_height)
            x, y, z = r.position
            for dx in (-hl - params.edge_margin, hl + params.edge_margin):
                for dy in (-hw - params.edge_margin, hw + params.edge_margin):
                    assert terrain.height(x + dx, y + dy) == pytest.approx(z)  # the whole sole on one tread
            assert z == pytest.approx(terrain.height(x, y))


def test_retargeted_swing_is_continuous_and_lands_at_rest():
    base = SwingTrajectory([0.0, -0.1, 0.0], [0.3, -0.1, 0.0], 0.0, 0.0, 1.0, 0.6, 0.06)
    for t_r in (1.05, 1.2, 1.45):
        p, v, a = base.evaluate(t_r).position, base.evaluate(t_r).velocity, base.evaluate(t_r).acceleration
        new = RetargetedSwing(t_r, p, v, a, [0.45, -0.25, 0.0], 1.5, 0.06, 1.0)
        q, w, b = new.evaluate(t_r)
        np.testing.assert_allclose(q, p, atol=1e-12)
        np.testing.assert_allclose(w, v, atol=1e-9)
        np.testing.assert_allclose(b, a, atol=1e-7)
        q, w, b = new.evaluate(1.5)
        np.testing.assert_allclose(q, [0.45, -0.25, 0.0], atol=1e-12)
        np.testing.assert_allclose(w, 0.0, atol=1e-9)
        np.testing.assert_allclose(b, 0.0, atol=1e-7)
        # velocity and acceleration are the derivatives of the position (finite differences)
        h = 1e-6
        for t in np.linspace(t_r + 1e-3, 1.5 - 1e-3, 25):
            (q0, _, _), (q1, w1, b1), (q2, _, _) = new.evaluate(t - h), new.evaluate(t), new.evaluate(t + h)
            np.testing.assert_allclose((q2 - q0) / (2 * h), w1, atol=1e-5)
            w0, w2 = new.evaluate(t - h)[1], new.evaluate(t + h)[1]
            np.testing.assert_allclose((w2 - w0) / (2 * h), b1, atol=1e-3)
        if t_r < 1.5 - 0.35 * 0.5:  # retargeted before the descent: it keeps the clearance
            zs = [new.evaluate(t)[0][2] for t in np.linspace(t_r, 1.5, 200)]
            assert max(zs) >= 0.06 - 1e-9


# ---- the step after: a two-step plan ----------------------------------------------------------
@pytest.fixture(scope="module")
def two_step_setup():
    plan = straight_walk(6, 0.3, 0.19, t_step=0.8, t_ds=0.2, t_initial_transfer=0.8)
    gen = make_generator("cds", DZ, G)
    return plan, gen, step_targets(plan, gen, 4, next_single_support_grid(StepAdjustmentParams()))


def two_step_problem(plan, gen, targets, k, t, dcm_offset):
    prob, ss = problem(plan, gen, targets, k, t, dcm_offset)
    after = plan.steps[k + 1] if k + 1 < plan.n_steps else None
    return StepProblem(prob.dcm, prob.stance, prob.target, prob.remaining_nominal, prob.remaining_current,
                       prob.next_step, prob.omega, prob.half_sole, after), ss


def retimed(plan, k, u, v, ss_next):
    """``plan`` with step k at ``u``, step k + 1 at ``v`` and its single support ``ss_next``."""
    out = plan.with_step(k - 1, Foothold(u, 0.0, plan.steps[k - 1].side))
    out = out.with_step(k, Foothold(v, 0.0, plan.steps[k].side))
    durations = list(out.step_durations)
    durations[k] = out.t_ds + ss_next
    return out.replace(step_durations=tuple(durations))


def test_follower_maps_match_the_generator_for_a_moved_and_retimed_step_after(two_step_setup):
    plan, gen, targets = two_step_setup
    k = 3
    tgt = targets[k - 1]
    assert len(tgt.followers) == StepAdjustmentParams().n_next_timings
    assert tgt.followers[-1].single_support == pytest.approx(tgt.next_single_support)
    assert tgt.followers[0].single_support == pytest.approx(StepAdjustmentParams().min_next_single_support)
    for f in tgt.followers:
        u = plan.steps[k - 1].position + [0.07, -0.04, 0.0]
        v = plan.steps[k].position + [-0.1, 0.2, 0.0]
        moved = retimed(plan, k, u, v, f.single_support)
        w = preview_window(moved, k, 4)
        ss = gen.step_reference(w).single_support(0)
        np.testing.assert_allclose(f.a * u + f.a_next * v + f.a_stance * w.feet[0].position + f.c0,
                                   ss.evaluate(ss.end_time)[0], atol=1e-12)
    # a shorter single support of the step after gives its foothold more weight (eq. 21)
    assert tgt.followers[0].a_next[1] > tgt.followers[-1].a_next[1] > 0.0


def drake_two_step(prob, params, limits, follower, tau_bounds, c):
    """The two-step QP in (u, v, tau) for one follower map, solved by Drake (yaw 0)."""
    tgt = prob.target
    s = prob.stance.position[:2]
    xi = prob.dcm[:2] - s
    n, n2 = tgt.foothold.position[:2] - s, tgt.next_foothold.position[:2] - s
    a, a2 = follower.a[0], follower.a_next[0]
    const = follower.a_stance[:2] * s + follower.c0[:2] + (a + a2 - 1.0) * s
    tau_nom = math.exp(prob.omega * prob.remaining_nominal)
    mp = MathematicalProgram()
    u = mp.NewContinuousVariables(2, "u")
    v = mp.NewContinuousVariables(2, "v")
    tau = mp.NewContinuousVariables(1, "tau")[0]
    d = xi - c
    res = [c[i] + tau * d[i] - a * u[i] - a2 * v[i] - const[i] for i in range(2)]
    w, wv = params.w_step, params.w_next_step
    mp.AddQuadraticCost(w * ((u[0] - n[0]) ** 2 + (u[1] - n[1]) ** 2) + wv * ((v[0] - n2[0]) ** 2 + (v[1] - n2[1]) ** 2)
                        + params.w_offset * (res[0] ** 2 + res[1] ** 2) + params.w_time * (tau - tau_nom) ** 2)
    side = tgt.foothold.side.sign
    L, W, lat = limits.max_step_length, limits.max_step_width, params.min_lateral_distance
    # u: the step's own box (no crossing of the stance foot)
    mp.AddBoundingBoxConstraint([-L, lat if side > 0 else -W], [L, W if side > 0 else -lat], u)
    # v - u: the step after on the other side of u, within the limits
    lo_d = [-L, -W if side > 0 else lat]
    hi_d = [L, -lat if side > 0 else W]
    for i in range(2):
        mp.AddLinearConstraint(v[i] - u[i] >= lo_d[i])
        mp.AddLinearConstraint(v[i] - u[i] <= hi_d[i])
    m = prob.after_next.position[:2] - s
    mp.AddBoundingBoxConstraint([m[0] - L, m[1] - W if side > 0 else m[1] + lat],
                                [m[0] + L, m[1] - lat if side > 0 else m[1] + W], v)
    mp.AddBoundingBoxConstraint(*tau_bounds, tau)
    result = Solve(mp)
    assert result.is_success()
    extra = params.w_next_time * (follower.single_support - tgt.next_single_support) ** 2
    return (result.GetSolution(u) + s, result.GetSolution(v) + s, result.GetSolution(tau),
            result.get_optimal_cost() + extra)


def reference_end(plan, gen, k, res, ss_next_nominal):
    """The end of SS_k's reference of the plan ``res`` leaves (the generator on the
    adjusted footholds and durations): where the walk wants the DCM at touchdown."""
    nxt = res.next_position if res.next_position is not None else plan.steps[k].position
    ss_next = res.next_single_support if res.next_single_support is not None else ss_next_nominal
    moved = retimed(plan, k, res.position, nxt, ss_next)
    ss = gen.step_reference(preview_window(moved, k, 4)).single_support(0)
    return ss.evaluate(ss.end_time)[0][:2]


@pytest.mark.parametrize("t, offset", [(0.1, (0.0, 0.04, 0.0)), (0.3, (0.0, 0.06, 0.0)), (0.1, (0.03, 0.04, 0.0)),
                                       (0.05, (-0.02, 0.05, 0.0)), (0.1, (0.0, 0.12, 0.0))])
def test_a_push_towards_the_stance_foot_plans_the_step_after(two_step_setup, t, offset):
    """SS_3 (the left foot stands, the right one swings), the DCM pushed to the left: the
    right foot may not cross (it stops 0.13 m right of the stance foot), so the step after
    (the left foot, from the right one's foothold) steps out to the left. The result is
    the exact optimum of the two-step QP (Drake's solver, the best over the follower
    durations), no dearer than the step alone (whose optimum it contains), within the
    limits; the predicted touchdown DCM is eq. (20)."""
    plan, gen, targets = two_step_setup
    params = StepAdjustmentParams()
    prob, _ = two_step_problem(plan, gen, targets, 3, t, offset)
    regions = terrain_regions(None, 0.22, 0.1, 0.01)
    one = adjust_step(prob, StepAdjustmentParams(two_step=False), plan.limits, regions)
    r = adjust_step(prob, params, plan.limits, regions)
    assert one.limited and r.limited and r.next_position is not None
    assert r.cost <= one.cost
    stance = prob.stance.position
    assert stance[1] - r.position[1] >= params.min_lateral_distance - 1e-9  # no crossing
    lateral_after = r.next_position[1] - r.position[1]
    assert params.min_lateral_distance - 1e-9 <= lateral_after <= plan.limits.max_step_width + 1e-9
    assert r.next_position[1] > plan.steps[3].position[1] + 0.02  # out in the push direction
    moved = retimed(plan, 3, r.position, r.next_position, r.next_single_support)  # a valid plan
    assert moved.step_durations[3] == pytest.approx(plan.t_ds + r.next_single_support)
    # the exact optimum: Drake's QP, the best of the follower durations
    T_nom = prob.remaining_nominal
    bounds = (math.exp(prob.omega * min(params.min_remaining_time, T_nom)),
              math.exp(prob.omega * (T_nom + params.max_delay)))
    best = min((drake_two_step(prob, params, plan.limits, f, bounds, r.ankle) + (f,) for f in prob.target.followers),
               key=lambda x: x[3])
    u, v, tau, cost, f = best
    assert r.cost == pytest.approx(cost, rel=1e-5, abs=1e-9)
    assert r.next_single_support == pytest.approx(f.single_support)
    np.testing.assert_allclose(r.position[:2], u, atol=1e-4)
    np.testing.assert_allclose(r.next_position[:2], v, atol=1e-4)
    assert r.tau == pytest.approx(tau, rel=1e-4)
    # eq. (20): the predicted touchdown DCM with the VRP at the stance sole plus the ankle
    np.testing.assert_allclose(r.dcm_touchdown, stance[:2] + r.ankle + r.tau * (prob.dcm[:2] - stance[:2] - r.ankle),
                               atol=1e-12)


@pytest.mark.parametrize("t, dy", [(0.2, 0.035), (0.3, 0.04)])
def test_with_the_step_after_the_dcm_reaches_the_adjusted_plan(two_step_setup, t, dy):
    """The capture condition: pushed sideways towards the stance foot, the step alone
    (stopped by the crossing bound) leaves the touchdown DCM centimetres off the
    reference; with the step after nearly free (``w_next_step`` small) and retimed, the
    DCM predicted by eq. (20) at touchdown is the end of the single-support reference the
    generator makes from the adjusted plan (to 1 mm), so from there on the DCM follows
    that plan. (Larger pushes meet the limits: the step after may not go farther than
    max_step_width from the planned step after it.)"""
    plan, gen, targets = two_step_setup
    prob, _ = two_step_problem(plan, gen, targets, 3, t, (0.0, dy, 0.0))
    regions = terrain_regions(None, 0.22, 0.1, 0.01)
    nominal_ss = prob.target.next_single_support
    one = adjust_step(prob, StepAdjustmentParams(two_step=False), plan.limits, regions)
    assert np.linalg.norm(reference_end(plan, gen, 3, one, nominal_ss) - one.dcm_touchdown) > 0.015
    r = adjust_step(prob, StepAdjustmentParams(w_next_step=1e-4), plan.limits, regions)
    assert r.next_position is not None and r.next_single_support < nominal_ss
    assert np.linalg.norm(reference_end(plan, gen, 3, r, nominal_ss) - r.dcm_touchdown) < 1e-3


def test_the_step_after_is_planned_only_when_the_step_is_limited(two_step_setup):
    plan, gen, targets = two_step_setup
    regions = terrain_regions(None, 0.22, 0.1, 0.01)
    for k, t in [(2, 0.1), (3, 0.3), (5, 0.5)]:  # on the reference: the nominal, nothing else
        prob, _ = two_step_problem(plan, gen, targets, k, t, (0.0, 0.0, 0.0))
        r = adjust_step(prob, StepAdjustmentParams(), plan.limits, regions)
        assert r.nominal and not r.limited and r.next_position is None
    # a forward push the step's box absorbs: one step
    prob, _ = two_step_problem(plan, gen, targets, 3, 0.1, (0.1, 0.0, 0.0))
    r = adjust_step(prob, StepAdjustmentParams(), plan.limits, regions)
    assert not r.nominal and not r.limited and r.next_position is None


def test_the_source_applies_a_two_step_request():
    plan = straight_walk(3, 0.3, t_step=0.8, t_ds=0.2, t_initial_transfer=0.0)
    b = DiagramBuilder()
    source = b.AddSystem(FootstepSource(plan))
    b.ExportInput(source.GetInputPort("step_adjustment"), "adjust")
    d = b.Build()
    sim = Simulator(d)
    ctx = sim.get_mutable_context()
    u = Foothold([0.1, -0.035, 0.0], 0.0, Side.RIGHT)
    v = Foothold([0.3, 0.4, 0.0], 0.0, Side.LEFT)
    d.get_input_port(0).FixValue(ctx, StepAdjustment(0, u, 0.5, v, 0.45))
    sim.AdvanceTo(0.002)
    new = source.get_plan(source.GetMyContextFromRoot(ctx))
    np.testing.assert_allclose(new.steps[0].position, u.position)
    np.testing.assert_allclose(new.steps[1].position, v.position)
    assert new.step_durations[:3] == pytest.approx((0.5, 0.45, plan.step_durations[2]))
    np.testing.assert_allclose(new.steps[2].position, plan.steps[2].position)


def test_params_reject_bad_values():
    with pytest.raises(InvalidInputError, match="ankle_fraction"):
        StepAdjustmentParams(ankle_fraction=1.5)
    with pytest.raises(InvalidInputError, match="freeze_time"):
        StepAdjustmentParams(freeze_time=0.3, min_remaining_time=0.2)
    with pytest.raises(InvalidInputError, match="w_step"):
        StepAdjustmentParams(w_step=0.0)


def test_timing_adjustment_moves_the_contact_switch():
    """A new step duration sent in SS_1 ends SS_1 at the adjusted time, and the window
    follows mid-step (the state machine re-previews it)."""
    plan = straight_walk(3, 0.3, t_step=0.8, t_ds=0.2, t_initial_transfer=0.0)
    b = DiagramBuilder()
    source = b.AddSystem(FootstepSource(plan))
    sm = b.AddSystem(WalkingStateMachine(plan, follow_plan_in_single_support=True))
    b.Connect(source.get_output_port(), sm.GetInputPort("footstep_plan"))
    b.ExportInput(source.GetInputPort("step_adjustment"), "adjust")
    d = b.Build()
    sim = Simulator(d)
    ctx = sim.get_mutable_context()
    d.get_input_port(0).FixValue(ctx, None)
    sim.AdvanceTo(0.2)
    moved = Foothold([0.4, -0.2, 0.0], 0.0, Side.RIGHT)
    d.get_input_port(0).FixValue(ctx, StepAdjustment(0, moved, 0.65))  # SS_1: 0.45 s instead of 0.6 s
    sim.AdvanceTo(0.3)
    s = sm.get_walking_state(sm.GetMyContextFromRoot(ctx))
    assert s.phase is Phase.SINGLE_SUPPORT and s.duration == pytest.approx(0.45)
    np.testing.assert_allclose(s.window.feet[1].position, moved.position)
    sim.AdvanceTo(0.451)
    s = sm.get_walking_state(sm.GetMyContextFromRoot(ctx))
    assert s.phase is Phase.DOUBLE_SUPPORT and s.phase_start == pytest.approx(0.45, abs=1.5e-3)
    np.testing.assert_allclose(s.right.position, moved.position)


# ---- on the humanoid ---------------------------------------------------------------------------
@pytest.mark.slow
def test_without_a_push_the_adjusting_walk_is_the_plain_walk():
    """Nothing to adjust: the walk with the adjuster is the walk without it, tick for tick."""
    from dcm_drake.core.settings import WalkSettings
    from dcm_drake.runtime.walk import run_walk

    plan = straight_walk(3, 0.3, 0.19, t_step=0.8, t_ds=0.2)
    plain = run_walk(plan, WalkSettings(generator="cds"), progress=False)
    adjusting = run_walk(plan, WalkSettings(generator="cds", step_adjustment=True), progress=False)
    assert adjusting.summary["steps_adjusted"] == 0 and adjusting.summary["max_foothold_adjustment"] == 0.0
    for name in ("state", "dcm", "dcm_desired", "foot_forces"):
        np.testing.assert_allclose(adjusting.logs[name][1], plain.logs[name][1], rtol=0, atol=1e-9, err_msg=name)
    assert adjusting.summary["min_foot_distance"] > 0.05  # side by side: 0.19 - 0.10 m apart


@pytest.mark.slow
def test_a_lateral_push_that_topples_the_plain_walk_is_recovered_by_stepping():
    """25 N s to the left in the middle of a single support (10 x 0.3 m, [0, 250, 0] N for
    0.1 s at 3.95 s): without step adjustment the robot falls; with it, it walks on, the
    footholds come back to the plan and it stops where planned."""
    from dcm_drake.core.settings import WalkSettings
    from dcm_drake.runtime.summary import touchdowns
    from dcm_drake.runtime.walk import run_walk
    from dcm_drake.systems.pushes import Push

    plan = straight_walk(10, 0.3, 0.19, t_step=0.8, t_ds=0.2, t_initial_transfer=0.8)
    push = (Push(3.95, 0.1, (0.0, 250.0, 0.0)),)
    plain = run_walk(plan, WalkSettings(generator="cds"), pushes=push, progress=False)
    assert plain.summary["fell"]
    r = run_walk(plan, WalkSettings(generator="cds", step_adjustment=True), pushes=push, progress=False)
    s = r.summary
    assert not s["fell"] and s["steps_completed"] == 10 and s["qp_failures"] == 0
    assert s["steps_adjusted"] >= 1 and s["max_foothold_adjustment"] > 0.05
    assert s["min_foot_distance"] > 0.0 and s["final_position_error"] < 0.05
    # The plan the walk ended with: the last steps are the original ones again.
    t, a = r.logs["step_adjustment"]
    adjusted = sorted({int(k) for k, moved in zip(a[:, 0], np.linalg.norm(a[:, 1:4], axis=1)) if moved > 0.02})
    assert adjusted and max(adjusted) <= adjusted[0] + 2  # back within 2 cm of the plan within 3 steps
    assert len(touchdowns(r.logs)) == 10


def test_recordings_show_adjusted_footholds_next_to_the_planned_ones():
    """The markers draw a step the current plan moved (amber box at its new place) and
    hide it while the step is as planned."""
    from pydrake.common.value import AbstractValue
    from pydrake.geometry import Meshcat
    from pydrake.systems.primitives import ConstantValueSource, ConstantVectorSource

    from dcm_drake.visualization.walk_markers import COLORS, PATHS, WalkMarkers, foothold_names

    plan = straight_walk(3, 0.3, 0.19)
    moved = plan.with_step(1, Foothold(plan.steps[1].position + [0.05, 0.12, 0.0], 0.0, plan.steps[1].side))
    meshcat = Meshcat()
    builder = DiagramBuilder()
    markers = builder.AddSystem(WalkMarkers(meshcat, plan, 0.8, trail_period=None))
    for name in ("dcm_desired", "dcm", "vrp_desired", "ecmp_command", "ecmp_desired"):
        builder.Connect(builder.AddSystem(ConstantVectorSource([0.0, 0.0, 0.8])).get_output_port(),
                        markers.GetInputPort(name))
    plan_source = builder.AddSystem(ConstantValueSource(AbstractValue.Make(moved)))
    builder.Connect(plan_source.get_output_port(), markers.GetInputPort("footstep_plan"))
    Simulator(builder.Build()).AdvanceTo(0.1)
    names = foothold_names(plan)[2:]
    assert all(meshcat.HasPath(f"{PATHS['adjusted']}/{n}") for n in names)
    # what the page shows: the adjusted marker of the moved step only
    page = visible(meshcat.StaticHtml())
    shown = {i for i, n in enumerate(names) if page.get(f"{PATHS['adjusted']}/{n}", True)}
    assert shown == {1}  # only the moved step
    assert COLORS["adjusted"] != COLORS["left"] and COLORS["adjusted"] != COLORS["right"]


def test_the_humanoid_adjuster_counts_the_adjustments_the_plan_refuses():
    """An adjustment the plan's limits refuse is dropped and counted, one per control tick
    (as the PIP adjuster's ``n_rejected``), in ``adjustment_log[6]`` and the walk summary's
    ``n_rejected_adjustments``; an accepted one is not counted. Here the stance foot stands
    5 cm ahead of its planned foothold (as after a slip): the adjuster's box is measured from
    the stance foot, the plan's ``max_step_length`` = 0.45 m from the planned one, so a
    forward push moves the step beyond the plan's limit. (This test used to rely on a step
    exactly at the limit, which the plan refused only by a rounding: the adjuster now keeps
    1 um inside the length and width limits and such a step is accepted.)"""
    from dcm_drake.core.footstep_plan import PlanLimits
    from dcm_drake.runtime.summary import SUMMARY_KEYS, rejected_adjustments
    from dcm_drake.systems.humanoid_step_adjuster import HumanoidStepAdjuster
    from dcm_drake.systems.walking_state_machine import SupportState

    plan = straight_walk(6, 0.3, 0.19, t_step=0.8, t_ds=0.2, t_initial_transfer=0.8,
                         limits=PlanLimits(max_step_length=0.45))
    gen = make_generator("cds", DZ, G)
    k, period = 3, 1e-3  # SS_3: the right foot swings to steps[2], the left one stands on steps[1]
    ss = gen.step_reference(preview_window(plan, k, 4)).single_support(0)
    slipped = Foothold(plan.steps[1].position + [0.05, 0.0, 0.0], plan.steps[1].yaw, plan.steps[1].side)
    support = SupportState(Phase.SINGLE_SUPPORT, k, slipped, plan.steps[0], True, False, Side.RIGHT,
                           plan.steps[2], 0.0, ss.end_time)
    adjuster = HumanoidStepAdjuster(plan, delta_z_vrp=DZ, period=period,
                                    params=StepAdjustmentParams(two_step=False))
    for offset, rejected in (((0.2, 0.0, 0.0), True), ((-0.1, 0.0, 0.0), False)):
        request, refused = adjuster.solve(0.1, ss.evaluate(0.1)[0] + np.asarray(offset), support, plan)
        assert refused is rejected and (request is None) is rejected
    # Ten ticks of a push the plan refuses: ten rejections, logged.
    sim = Simulator(adjuster)
    ctx = sim.get_mutable_context()
    ctx.SetTime(0.1)
    adjuster.GetInputPort("dcm").FixValue(ctx, ss.evaluate(0.1)[0] + np.array([0.2, 0.0, 0.0]))
    adjuster.GetInputPort("support").FixValue(ctx, support)
    adjuster.GetInputPort("footstep_plan").FixValue(ctx, plan)
    sim.Initialize()
    sim.AdvanceTo(0.1 + 10 * period - 1e-9)
    log = adjuster.GetOutputPort("adjustment_log").Eval(ctx)
    assert log[6] == 10 and adjuster.GetOutputPort("step_adjustment").Eval(ctx) is None
    assert "n_rejected_adjustments" in SUMMARY_KEYS
    assert rejected_adjustments({"step_adjustment": (np.zeros(2), np.array([np.r_[log[:6], 3], log]))}) == 10


FIG9_FIRST_ADJUSTED_DCM_AHEAD_MM = {2: 40.0, 3: 40.8, 4: 40.3}  # README (cds, measured)


@pytest.mark.slow
def test_the_undisturbed_fig9_walk_adjusts_because_its_dcm_runs_ahead(tmp_path):
    """README: with the default step adjustment the undisturbed Fig. 9 walk (cds) adjusts 3 of
    its 4 steps, 14.5 mm DCM error rms, footholds within 8.1 mm of the plan: the DCM runs 40.0,
    40.8 and 40.3 mm ahead of its reference where steps 2-4 are first adjusted (the printed
    digits: the walk is deterministic). Through ``dcm-walk walk fig9 --generator cds --log``."""
    import json

    from dcm_drake.cli import main
    from dcm_drake.core.walking_phases import Phase

    out = tmp_path / "out"
    assert main(["walk", "fig9", "--generator", "cds", "--out", str(out), "--log", str(out / "log.npz"),
                 "--quiet"]) == 0
    s = json.loads((out / "walk_summary.json").read_text())
    assert s["steps_adjusted"] == 3 and s["steps_completed"] == 4 and s["qp_failures"] == 0
    assert round(1e3 * s["dcm_error_rms"], 1) == 14.5
    assert round(1e3 * s["foothold_error_max"], 1) == 8.1
    log = np.load(out / "log.npz")
    ahead = log["dcm"][:, 0] - log["dcm_desired"][:, 0]
    phase, step, adjusting = log["phase"][:, 0], log["step_index"][:, 0], log["step_adjustment"][:, 5]
    for k in (1, 2, 3, 4):
        ss = np.flatnonzero((phase == Phase.SINGLE_SUPPORT) & (step == k) & (adjusting > 0))
        if k == 1:
            assert len(ss) == 0
        else:
            assert round(1e3 * ahead[ss[0]], 1) == FIG9_FIRST_ADJUSTED_DCM_AHEAD_MM[k], k
