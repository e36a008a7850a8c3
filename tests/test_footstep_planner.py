"""Footstep planning to a goal pose and from a velocity command (core/footstep_planner.py).

The checks recompute what they claim from the footholds with their own trigonometry
(stance-frame offsets, the closed-form arc of a constant twist), not with the planner's
SE(2) helpers.
"""

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from dcm_drake.core.footstep_plan import FootGeometry, Foothold, FootstepPlan, PlanLimits, Side
from dcm_drake.core.footstep_planner import (
    StepOptions,
    footprint,
    polygon_distance,
    se2_exp,
    se2_log,
    velocity_walk,
    walk_to,
)
from dcm_drake.core.terrain import Staircase
from dcm_drake.errors import InvalidInputError


def local(frame: Foothold, f: Foothold):
    """``f``'s sole centre and yaw in ``frame``'s yaw frame."""
    dx, dy = f.position[0] - frame.position[0], f.position[1] - frame.position[1]
    c, s = math.cos(frame.yaw), math.sin(frame.yaw)
    return c * dx + s * dy, -s * dx + c * dy, math.remainder(f.yaw - frame.yaw, 2 * math.pi)


def goal_feet(goal, width):
    x, y, yaw = goal
    n = np.array([-math.sin(yaw), math.cos(yaw)])
    return np.array([x, y]) + width / 2 * n, np.array([x, y]) - width / 2 * n


def final_feet(plan):
    feet = {f.side: f for f in plan.steps[-2:]}
    if len(feet) < 2:
        feet[plan.steps[-1].side.other] = plan.initial_foot(plan.steps[-1].side.other)
    return feet[Side.LEFT], feet[Side.RIGHT]


def check_walk(plan: FootstepPlan, options: StepOptions):
    """Alternation, no crossing (the lateral offset in the stance frame exceeds the foot
    width), the limits, and clear footprints, computed here."""
    lim, foot = plan.limits, plan.foot
    previous = plan.first_stance_foot
    for f in plan.steps:
        assert f.side is previous.side.other
        dx, dy, dyaw = local(previous, f)
        lateral = dy * f.side.sign
        assert lateral > foot.width, (f, previous)  # feet never cross (or touch side to side)
        assert lateral <= lim.max_step_width + 1e-12
        assert abs(dx) <= lim.max_step_length + 1e-12
        assert abs(dyaw) <= lim.max_yaw_change + 1e-12
        assert polygon_distance(footprint(f, foot), footprint(previous, foot)) >= options.foot_clearance - 1e-12
        previous = f


@pytest.mark.parametrize("goal", [(2, 0, 0), (1, 1, math.pi / 2), (0, 0, math.pi), (-1, 0.5, 0), (0, 1, 0)])
@pytest.mark.parametrize("path", ["auto", "arc", "turn_first"])
def test_acceptance_goals_end_side_by_side_at_the_goal(goal, path):
    o = StepOptions(path=path)
    plan = walk_to(goal, options=o)
    check_walk(plan, o)
    left, right = final_feet(plan)
    want_l, want_r = goal_feet(goal, o.step_width)
    np.testing.assert_allclose(left.position[:2], want_l, atol=1e-9)
    np.testing.assert_allclose(right.position[:2], want_r, atol=1e-9)
    for f in (left, right):
        assert abs(math.remainder(f.yaw - goal[2], 2 * math.pi)) < 1e-9


def test_straight_goal_walks_forward_in_nominal_steps():
    plan = walk_to((2, 0, 0), options=StepOptions(step_length=0.25))
    xs = [f.position[0] for f in plan.steps]
    assert all(b >= a for a, b in zip(xs, xs[1:]))
    assert plan.n_steps == 8 + 1  # 2 m / 0.25 m, then the closing step
    assert all(f.yaw == 0 for f in plan.steps)


def test_turn_in_place_stays_on_the_spot_and_turns_towards_the_goal_yaw():
    o = StepOptions(turn_per_step=0.3)
    plan = walk_to((0, 0, math.pi / 2), options=o)
    assert plan.steps[0].side is Side.LEFT  # the left foot opens a left turn
    assert plan.n_steps == math.ceil((math.pi / 2) / 0.3) + 1
    for f in plan.steps:
        assert np.linalg.norm(f.position[:2]) == pytest.approx(o.step_width / 2, abs=1e-12)
    yaws = [f.yaw for f in plan.steps]
    assert all(b >= a - 1e-12 for a, b in zip(yaws, yaws[1:]))


def test_goal_behind_is_walked_backwards_on_the_arc():
    plan = walk_to((-1, 0.5, 0), options=StepOptions(path="arc"))
    assert all(f.yaw == pytest.approx(0.0) for f in plan.steps)
    xs = [f.position[0] for f in plan.steps]
    assert all(b <= a + 1e-12 for a, b in zip(xs, xs[1:]))
    assert plan.steps[0].side is Side.LEFT  # the foot on the side of the sideways motion first


def test_turn_first_faces_the_goal_then_walks_straight():
    o = StepOptions(path="turn_first", allow_backward=False)
    plan = walk_to((2, 2, 0), options=o)
    heading = math.pi / 4
    yaws = np.array([f.yaw for f in plan.steps])
    walking = np.isclose(yaws, heading)
    assert walking.sum() >= math.ceil(2 * math.sqrt(2) / o.step_length)  # one step per step_length
    for f in np.array(plan.steps)[walking]:  # on the line to the goal, a half width to the side
        assert abs(f.position[1] - f.position[0]) / math.sqrt(2) == pytest.approx(o.step_width / 2)
    # First it turns (left) to the heading, then back to yaw 0.
    first_walk = int(np.argmax(walking))
    assert np.all(np.diff(yaws[:first_walk + 1]) >= -1e-12)
    assert yaws[-1] == pytest.approx(0.0)


def test_backward_turn_first_for_a_close_goal_behind():
    o = StepOptions(path="turn_first", max_backward_distance=1.5)
    plan = walk_to((-1.2, 0.2, 0), options=o)
    # Walking backwards needs less turning than facing the goal: the yaw stays small.
    assert max(abs(f.yaw) for f in plan.steps) < 0.3


def test_sidestep_keeps_the_closing_foot_at_stance_width():
    o = StepOptions(side_step=0.08)
    plan = walk_to((0, 1, 0), options=o)
    widths = []
    previous = plan.first_stance_foot
    for f in plan.steps:
        widths.append(f.side.sign * local(previous, f)[1])
        previous = f
    assert min(widths) == pytest.approx(o.step_width)
    assert max(widths) == pytest.approx(o.step_width + 2 * 1 / math.ceil(1 / 0.08))


def test_terrain_lifts_every_foothold():
    terrain = Staircase(height_differences=(0.05, 0.05), tread_depth=0.5, first_tread_x=0.6, width=2.0)
    plan = walk_to((1.2, 0, 0), height=terrain.height)
    heights = [terrain.height(*f.position[:2]) for f in (plan.initial_left, plan.initial_right, *plan.steps)]
    assert [f.position[2] for f in (plan.initial_left, plan.initial_right, *plan.steps)] == heights
    assert max(heights) == pytest.approx(0.10)


def test_limits_are_respected_when_the_nominal_step_exceeds_them():
    limits = PlanLimits(max_step_length=0.2, max_yaw_change=0.2)
    plan = walk_to((1, 1, math.pi / 2), options=StepOptions(step_length=0.5, turn_per_step=0.8), limits=limits)
    check_walk(plan, StepOptions())
    assert plan.limits == limits


def test_planner_timing_reaches_the_plan():
    plan = walk_to((1, 0, 0), t_step=0.9, t_ds=0.25, foot=FootGeometry(length=0.2))
    assert set(plan.step_durations) == {0.9} and plan.t_ds == 0.25 and plan.foot.length == 0.2


@given(x=st.floats(-5, 5), y=st.floats(-5, 5), yaw=st.floats(-math.pi, math.pi),
       path=st.sampled_from(["auto", "arc", "turn_first"]))
def test_property_random_goals_within_5m_make_valid_plans(x, y, yaw, path):
    if math.hypot(x, y) > 5.0 or (math.hypot(x, y) < 1e-3 and abs(yaw) < 1e-3):
        return
    o = StepOptions(path=path)
    plan = walk_to((x, y, yaw), options=o)
    # Plan validation (the FootstepPlan rules) on a plan rebuilt from the returned fields.
    FootstepPlan(plan.initial_left, plan.initial_right, plan.steps, plan.step_durations, plan.foot, plan.limits,
                 **plan.plan_timing())
    check_walk(plan, o)
    left, right = final_feet(plan)
    want_l, want_r = goal_feet((x, y, yaw), o.step_width)
    np.testing.assert_allclose(left.position[:2], want_l, atol=1e-8)
    np.testing.assert_allclose(right.position[:2], want_r, atol=1e-8)


def arc_end(v, t):
    """Closed form of the body pose after moving with body-frame twist v for time t."""
    vx, vy, w = v
    if abs(w) < 1e-12:
        return np.array([vx * t, vy * t, 0.0])
    a = w * t
    return np.array([(vx * math.sin(a) - vy * (1 - math.cos(a))) / w,
                     (vx * (1 - math.cos(a)) + vy * math.sin(a)) / w, a])


@pytest.mark.parametrize("v", [(0.3, 0, 0), (0, 0.1, 0), (0.2, 0, 0.3), (-0.15, 0.05, -0.2)])
def test_velocity_walk_ends_where_the_command_takes_the_body(v):
    t_step, duration = 0.8, 8.0
    plan = velocity_walk(v, duration, t_step=t_step)
    check_walk(plan, StepOptions())
    n = round(duration / t_step)
    end = arc_end(v, n * t_step)
    left, right = final_feet(plan)
    want_l, want_r = goal_feet(end, 0.19)
    np.testing.assert_allclose(left.position[:2], want_l, atol=1e-9)
    np.testing.assert_allclose(right.position[:2], want_r, atol=1e-9)
    assert plan.n_steps in (n, n + 1)


@given(vx=st.floats(-0.2, 0.4), vy=st.floats(-0.1, 0.1), w=st.floats(-0.4, 0.4), duration=st.floats(0.8, 10))
def test_property_velocity_commands_make_valid_plans(vx, vy, w, duration):
    if max(abs(vx), abs(vy), abs(w)) < 1e-6:
        return
    plan = velocity_walk((vx, vy, w), duration)
    check_walk(plan, StepOptions())
    n = max(1, round(duration / 0.8))
    left, right = final_feet(plan)
    want_l, _ = goal_feet(arc_end((vx, vy, w), n * 0.8), 0.19)
    np.testing.assert_allclose(left.position[:2], want_l, atol=1e-8)


def test_velocity_steps_are_the_command_times_t_step():
    plan = velocity_walk((0.3, 0, 0), 4.0, t_step=0.8)
    xs = [f.position[0] for f in plan.steps]
    np.testing.assert_allclose(np.diff(xs[:-1]), 0.24, atol=1e-12)


def test_se2_exp_log_roundtrip_against_the_closed_form():
    for v in [(0.3, 0.1, 0.5), (-0.2, 0.0, -2.5), (0.1, -0.3, 0.0)]:
        np.testing.assert_allclose(se2_exp(v), arc_end(v, 1.0), atol=1e-12)
        np.testing.assert_allclose(se2_log(arc_end(v, 1.0)), v, atol=1e-12)


def test_polygon_distance():
    a = np.array([[0, 0], [1, 0], [1, 1], [0, 1]], float)
    assert polygon_distance(a, a + [3, 0]) == pytest.approx(2.0)
    assert polygon_distance(a, a + [2, 2]) == pytest.approx(math.sqrt(2))
    assert polygon_distance(a, a + [0.5, 0.5]) == 0.0


@pytest.mark.parametrize("call, field", [
    (lambda: walk_to((1, 0)), "WalkTo.goal"),
    (lambda: walk_to((1, float("nan"), 0)), "WalkTo.goal"),
    (lambda: walk_to((0, 0, 0)), "WalkTo.goal"),
    (lambda: walk_to((1, 0, 0), start=(0, 0, float("inf"))), "WalkTo.start"),
    (lambda: StepOptions(step_length=0), "StepOptions.step_length"),
    (lambda: StepOptions(path="zigzag"), "StepOptions.path"),
    (lambda: StepOptions(turn_per_step=2.0), "StepOptions.turn_per_step"),
    (lambda: StepOptions(first_foot="middle"), "StepOptions.first_foot"),
    (lambda: velocity_walk((0, 0, 0), 5), "Velocity.velocity"),
    (lambda: velocity_walk((0.3, 0, 0), 0), "Velocity.duration"),
    (lambda: velocity_walk((0.3, 0, 0), float("inf")), "Velocity.duration"),
    (lambda: velocity_walk((2.0, 0, 0), 5), "Velocity.velocity"),  # 1.6 m steps > max_step_length
    (lambda: velocity_walk((0, 0, 2.0), 5), "Velocity.velocity"),  # 1.6 rad per step > max_yaw_change
])
def test_bad_input_names_the_field(call, field):
    with pytest.raises(InvalidInputError) as e:
        call()
    assert e.value.field == field
