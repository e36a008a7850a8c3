"""Footstep plans: constructors and one test per validation rule (named field and bound)."""

import dataclasses
import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from dcm_drake.core.footstep_plan import (
    FIG17_HEIGHT_DIFFERENCES_CM,
    PLAN_TIMING_FIELDS,
    FootGeometry,
    Foothold,
    FootstepPlan,
    PlanLimits,
    PlanTiming,
    Side,
    on_height_field,
    stair_treads,
    stairs,
    straight_walk,
)
from dcm_drake.core.preview import PreviewWindow, preview_window
from dcm_drake.core.steering import SteeringOptions
from dcm_drake.core.walking_phases import Phase
from dcm_drake.errors import InvalidInputError
from dcm_drake.scenario.schema import Timing
from dcm_drake.systems.walking_state_machine import WalkingState, decode_state, encode_state


def base(**kw):
    return straight_walk(4, 0.3, 0.2, **kw)


def test_straight_walk_layout():
    p = straight_walk(4, 0.5, 0.2, first_foot="right", first_step_length=0.25)
    assert [f.side for f in p.steps] == [Side.RIGHT, Side.LEFT, Side.RIGHT, Side.LEFT]
    np.testing.assert_allclose([f.position[0] for f in p.steps], [0.25, 0.75, 1.25, 1.75])
    np.testing.assert_allclose([f.position[1] for f in p.steps], [-0.1, 0.1, -0.1, 0.1])
    assert p.first_stance_foot is p.initial_left
    assert p.foot_sequence()[0] is p.initial_left
    closed = straight_walk(3, 0.3, 0.2, close_feet=True)
    assert closed.n_steps == 4 and closed.steps[-1].position[0] == closed.steps[-2].position[0]


def test_stairs_fig17_heights():
    dh = np.array(FIG17_HEIGHT_DIFFERENCES_CM) / 100
    p = stairs(dh, 0.3)
    z = np.cumsum(dh)
    np.testing.assert_allclose([f.position[2] for f in p.steps[:10]], z)
    assert p.steps[-1].position[2] == pytest.approx(z[-1])  # both feet end on the last tread
    treads = stair_treads(dh, 0.3)
    for f, (x0, x1, h) in zip(p.steps, treads):
        assert x0 < f.position[0] < x1 and f.position[2] == pytest.approx(h)


def test_height_field_plan():
    h = lambda x, y: 0.1 * math.sin(x) + 0.02 * y
    p = on_height_field(h, 5, 0.3)
    for f in (p.initial_left, p.initial_right, *p.steps):
        assert f.position[2] == pytest.approx(h(f.position[0], f.position[1]))


@pytest.mark.parametrize("field, value", [("position", [np.nan, 0, 0]), ("position", [0, np.inf, 0]),
                                          ("yaw", float("nan"))])
def test_rejects_nan_inf(field, value):
    p = base()
    bad = Foothold(value if field == "position" else p.steps[2].position,
                   value if field == "yaw" else 0.0, p.steps[2].side)
    with pytest.raises(InvalidInputError, match=r"steps\[2\]\.%s.*finite" % field) as e:
        p.with_step(2, bad)
    assert e.value.field == f"FootstepPlan.steps[2].{field}"


def test_rejects_nan_in_timing():
    with pytest.raises(InvalidInputError, match="t_ds.*finite"):
        base(t_ds=float("nan"))


def test_rejects_non_positive_step_duration():
    with pytest.raises(InvalidInputError, match=r"step_durations\[0\].*> 0"):
        base(t_step=0.0)
    with pytest.raises(InvalidInputError, match=r"step_durations\[0\].*> 0"):
        base(t_step=-0.8)


def test_rejects_negative_ds_and_it():
    with pytest.raises(InvalidInputError, match="t_ds.*>= 0"):
        base(t_ds=-0.1)
    with pytest.raises(InvalidInputError, match="t_initial_transfer.*>= 0"):
        base(t_initial_transfer=-1.0)


def test_rejects_ds_not_shorter_than_step():
    with pytest.raises(InvalidInputError, match=r"t_ds = 0.8: must be < t_step = 0.8"):
        base(t_ds=0.8, t_step=0.8)


@pytest.mark.parametrize("name", ["alpha_ds_ini", "alpha_ht"])
@pytest.mark.parametrize("value", [-0.01, 1.01])
def test_rejects_alpha_outside_unit_interval(name, value):
    with pytest.raises(InvalidInputError, match=f"{name}.*\\[0, 1\\]"):
        base(**{name: value})


def test_rejects_same_side_twice():
    p = base()
    with pytest.raises(InvalidInputError, match=r"steps\[1\]\.side.*alternate"):
        p.with_step(1, Foothold(p.steps[1].position * [1, -1, 1], 0.0, p.steps[0].side))
    with pytest.raises(InvalidInputError, match=r"steps\[1\]\.side.*alternate"):
        FootstepPlan(p.initial_left, p.initial_right,
                     (Foothold([0.3, 0.1, 0], 0, Side.LEFT), Foothold([0.6, 0.1, 0], 0, Side.LEFT)), (0.8, 0.8))


def test_rejects_crossing_feet():
    p = base()
    s = p.steps[1]  # a left foot, stepping from the right steps[0]
    crossed = Foothold([s.position[0], p.steps[0].position[1] - 0.05, 0.0], 0.0, s.side)
    with pytest.raises(InvalidInputError, match=r"steps\[1\]\.position.*feet cross"):
        p.with_step(1, crossed)
    with pytest.raises(InvalidInputError, match="initial_left.position.*feet cross"):
        p.replace(initial_left=Foothold([0, -0.2, 0], 0, Side.LEFT))


def test_rejects_too_long_wide_high_and_turning_steps():
    p = base(limits=PlanLimits(max_step_length=0.5, max_step_height=0.2, max_step_width=0.4, max_yaw_change=0.5))
    s = p.steps[1]
    with pytest.raises(InvalidInputError, match="step length 0.8 m exceeds limits.max_step_length = 0.5"):
        p.with_step(1, Foothold(s.position + [0.5, 0, 0], 0, s.side))
    with pytest.raises(InvalidInputError, match="step height 0.25 m exceeds limits.max_step_height = 0.2"):
        p.with_step(1, Foothold(s.position + [0, 0, 0.25], 0, s.side))
    with pytest.raises(InvalidInputError, match="step width .* exceeds limits.max_step_width = 0.4"):
        p.with_step(1, Foothold(s.position + [0, 0.5, 0], 0, s.side))
    with pytest.raises(InvalidInputError, match=r"steps\[1\]\.yaw.*max_yaw_change"):
        p.with_step(1, Foothold(s.position, 0.7, s.side))


def test_rejects_empty_plan_and_mismatched_durations():
    p = base()
    with pytest.raises(InvalidInputError, match="steps.*no steps"):
        FootstepPlan(p.initial_left, p.initial_right, (), ())
    with pytest.raises(InvalidInputError, match="step_durations.*one duration per step"):
        p.replace(step_durations=(0.8,))


def test_rejects_bad_foot_geometry():
    with pytest.raises(InvalidInputError, match="foot.length.*> 0"):
        base(foot=FootGeometry(length=0.0))
    with pytest.raises(InvalidInputError, match="foot.heel_ecmp_offset"):
        base(foot=FootGeometry(length=0.2, heel_ecmp_offset=0.05, toe_ecmp_offset=0.02))
    with pytest.raises(InvalidInputError, match="foot.heel_ecmp_offset"):
        base(foot=FootGeometry(length=0.2, heel_ecmp_offset=-0.15, toe_ecmp_offset=0.05))


def test_rejects_bad_limits_and_constructor_args():
    with pytest.raises(InvalidInputError, match="limits.max_step_length.*> 0"):
        base(limits=PlanLimits(max_step_length=0.0))
    with pytest.raises(InvalidInputError, match="n_steps"):
        straight_walk(0, 0.3)
    with pytest.raises(InvalidInputError, match="tread_depth"):
        stairs([0.1], 0.0)


# ---- property tests ------------------------------------------------------------------------
@st.composite
def drawn_plans(draw):
    """A plan within the default limits, with the footholds drawn for it: ``(plan, footholds)``."""
    n = draw(st.integers(1, 8))
    width = draw(st.floats(0.12, 0.35))
    t_step = draw(st.floats(0.4, 1.2))
    t_ds = draw(st.floats(0.05, 0.35)) * t_step
    first = draw(st.sampled_from(["left", "right"]))
    lengths = draw(st.lists(st.floats(-0.2, 0.6), min_size=n, max_size=n))
    heights = draw(st.lists(st.floats(-0.15, 0.15), min_size=n, max_size=n))
    p = straight_walk(n, 0.3, width, first_foot=first, t_step=t_step, t_ds=t_ds,
                      alpha_ds_ini=draw(st.floats(0, 1)), alpha_ht=draw(st.floats(0.1, 0.9)),
                      t_initial_transfer=draw(st.floats(0.2, 1.5)))
    steps, x, z = [], 0.0, 0.0
    for f, L, h in zip(p.steps, lengths, heights):
        x += L
        z += h
        steps.append(Foothold([x, f.position[1] + draw(st.floats(-0.03, 0.03)), z], 0.0, f.side))
    return p.replace(steps=tuple(steps)), steps


def valid_plans():
    return drawn_plans().map(lambda drawn: drawn[0])


@given(drawn_plans())
def test_random_valid_plans_construct_with_the_drawn_footholds(drawn):
    plan, footholds = drawn
    assert plan.n_steps == len(footholds) == len(plan.step_durations)
    for got, want in zip(plan.steps, footholds):
        np.testing.assert_array_equal(got.position, want.position)
        assert got.side is want.side
    # the swing feet alternate, starting with the foot beside the first stance foot
    assert [f.side for f in plan.steps[::2]] == [plan.first_stance_foot.side.other] * len(plan.steps[::2])
    assert [f.side for f in plan.steps[1::2]] == [plan.first_stance_foot.side] * len(plan.steps[1::2])


BREAKERS = {
    "nan_position": lambda p: p.with_step(0, Foothold([np.nan, 0, 0], 0, p.steps[0].side)),
    "negative_duration": lambda p: p.replace(step_durations=(-0.5,) + p.step_durations[1:]),
    "ds_too_long": lambda p: p.replace(t_ds=max(p.step_durations) + 0.1),
    "alpha": lambda p: p.replace(alpha_ds_ini=1.5),
    "alpha_ht": lambda p: p.replace(alpha_ht=-0.5),
    "same_side": lambda p: p.extended([Foothold(p.steps[-1].position + [0.3, 0, 0], 0, p.steps[-1].side)], 0.8),
    "crossing": lambda p: p.with_step(0, Foothold(p.first_stance_foot.position
                                                  + [0.2, -p.steps[0].side.sign * 0.05, 0], 0, p.steps[0].side)),
    "too_long": lambda p: p.with_step(0, Foothold(p.first_stance_foot.position + [2.0, -p.first_stance_foot.side.sign * 0.2, 0],
                                                  0, p.steps[0].side)),
    "too_high": lambda p: p.with_step(0, Foothold(p.first_stance_foot.position + [0.2, -p.first_stance_foot.side.sign * 0.2, 1.0],
                                                  0, p.steps[0].side)),
    "empty": lambda p: p.replace(steps=(), step_durations=()),
}
EXPECTED_FIELD = {"nan_position": "steps[0].position", "negative_duration": "step_durations[0]",
                  "ds_too_long": "t_ds", "alpha": "alpha_ds_ini", "alpha_ht": "alpha_ht",
                  "same_side": "steps[{n}].side", "crossing": "steps[0].position", "too_long": "steps[0].position",
                  "too_high": "steps[0].position", "empty": "steps"}


@given(valid_plans(), st.sampled_from(sorted(BREAKERS)))
def test_random_invalid_plans_raise_named_error(plan, breaker):
    with pytest.raises(InvalidInputError) as e:
        BREAKERS[breaker](plan)
    assert e.value.field == "FootstepPlan." + EXPECTED_FIELD[breaker].format(n=plan.n_steps)


# ---- the plan's timing: declared once (PlanTiming) ----------------------------------------------
def test_the_timing_fields_are_plan_timing_s_everywhere():
    """FootstepPlan, SteeringOptions, PreviewWindow and the scenario's ``timing`` section take their
    timing fields from PlanTiming (same names, same defaults), and a plan built from another's
    ``plan_timing()`` has its timing."""
    defaults = {f.name: f.default for f in dataclasses.fields(PlanTiming)}
    assert tuple(defaults) == PLAN_TIMING_FIELDS == ("t_ds", "alpha_ds_ini", "alpha_ht", "t_initial_transfer")
    for cls in (FootstepPlan, SteeringOptions, PreviewWindow, Timing):
        fields = {f.name: f for f in dataclasses.fields(cls)}
        assert {name: fields[name].default for name in PLAN_TIMING_FIELDS} == defaults, cls.__name__
    plan = base(t_ds=0.1, alpha_ds_ini=0.3, alpha_ht=0.7, t_initial_transfer=0.4)
    again = FootstepPlan(plan.initial_left, plan.initial_right, plan.steps, plan.step_durations, **plan.plan_timing())
    assert (again.t_ds, again.alpha_ds_ini, again.alpha_ht, again.t_initial_transfer) == (0.1, 0.3, 0.7, 0.4)


def test_the_state_machine_stores_every_timing_field_of_its_window():
    """The walking state machine's discrete state holds the latched window's PlanTiming fields:
    encoding and decoding gives back each (distinct, non-default) value."""
    plan = base(t_ds=0.1, alpha_ds_ini=0.3, alpha_ht=0.7, t_initial_transfer=0.4)
    window = preview_window(plan, 2)
    state = WalkingState(Phase.SINGLE_SUPPORT, 2, 1.2, plan.initial_left, plan.steps[0], window)
    back = decode_state(encode_state(state, 4)).window
    assert (back.t_ds, back.alpha_ds_ini, back.alpha_ht, back.t_initial_transfer) == (0.1, 0.3, 0.7, 0.4)
    assert back.foot == plan.foot and back.support_durations == window.support_durations
