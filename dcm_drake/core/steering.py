"""Steering: a footstep plan extended online from a velocity command (Sec. III, IV-C).

The paper separates the list of preplanned footsteps from the list of previewed steps,
which the walking state machine refreshes at the start of each single support (IV-C).
Steering edits the preplanned list while the robot walks: during double support
``DS_j`` (after the foot of step ``j`` has landed, before ``SS_{j+1}`` latches its
preview window ``f_j .. f_{j+3}``) the steps from ``f_{j+2+replan_lag}`` on are planned
again from the current command ``(vx, vy, yaw_rate)`` (body frame, as in
:func:`~dcm_drake.core.footstep_planner.velocity_walk`: each step moves the body pose
by the command times ``t_step``); ``n_ahead`` such steps keep the preview window full,
so the DCM does not plan to stop.

``replan_lag = 1`` (default) changes only footholds that no latched window has held:
every window the state machine latches is then the window of the final plan, and the
DCM reference is exactly that of walking the final plan from a fixed source (as
continuous as any walk; the footholds follow a new command from the third step after
the next double support). ``replan_lag = 0`` also changes ``f_{j+2}``, the last foot of
the current window, one step sooner; the reference then jumps at the next single-support
start by about ``exp(-2 t_step / b)`` times the change of that foothold (~1 mm for a
0.3 m/s change at t_step = 0.8 s). The support foot, the swing target and the steps
before are never changed.

A zero command (every component below ``zero_command``) plans one closing step that
puts the other foot beside the last planned one: the robot stops and stands (Stance);
a non-zero command in Stance appends steps from there, and the state machine starts a
new initial transfer. A command that would make an invalid step (PlanLimits, crossing,
footprint clearance) is halved until it does not (and, failing that, the robot stops).

Pure numpy; the Drake system is :class:`dcm_drake.systems.steering.SteeringFootstepSource`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from dcm_drake.core.angles import mean_yaw, wrap_angle
from dcm_drake.core.footstep_plan import (
    DEFAULT_STEP_WIDTH,
    FootGeometry,
    Foothold,
    FootstepPlan,
    PlanLimits,
    PlanTiming,
    Side,
)
from dcm_drake.core.footstep_planner import check_clearance, place_footholds, se2_compose, se2_exp
from dcm_drake.core.immutable import shared_on_copy
from dcm_drake.core.walking_phases import Phase
from dcm_drake.errors import InvalidInputError


@shared_on_copy
@dataclass(frozen=True)
class SteeringOptions(PlanTiming):
    """``t_step`` [s] per planned step, ``step_width`` [m], ``n_ahead`` steps planned past the kept
    ones (>= 3 for a preview of 4), ``replan_lag`` (0 or 1, module doc), ``zero_command``: below this (each component, m/s or
    rad/s) a command is zero, ``foot_clearance`` [m]; the planned steps' ``foot`` and ``limits``, and
    (keywords, :class:`~dcm_drake.core.footstep_plan.PlanTiming`) their ``t_ds``, ...."""

    t_step: float = 0.8
    step_width: float = DEFAULT_STEP_WIDTH
    n_ahead: int = 4
    replan_lag: int = 1
    zero_command: float = 1e-3
    foot_clearance: float = 0.02
    foot: FootGeometry = field(default_factory=FootGeometry)
    limits: PlanLimits = field(default_factory=PlanLimits)

    def __post_init__(self):
        for name in ("t_step", "step_width", "zero_command"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v > 0):
                raise InvalidInputError(f"SteeringOptions.{name}", "must be a finite number > 0", v)
        if self.replan_lag not in (0, 1):
            raise InvalidInputError("SteeringOptions.replan_lag", "must be 0 or 1", self.replan_lag)
        if not (isinstance(self.n_ahead, int) and self.n_ahead >= 1):
            raise InvalidInputError("SteeringOptions.n_ahead", "must be an integer >= 1", self.n_ahead)
        if not self.t_ds < self.t_step:
            raise InvalidInputError("SteeringOptions.t_ds", f"must be < t_step = {self.t_step:g} s", self.t_ds)

    def timing(self) -> dict:
        """What a planned step's :class:`FootstepPlan` takes besides footholds and durations."""
        return dict(self.plan_timing(), foot=self.foot, limits=self.limits)


@shared_on_copy
@dataclass(frozen=True)
class SteeringState:
    """The plan so far (``None`` before the first step), the initial stance, the body pose of
    each planned step, the command the steps were last planned with, and each step's command."""

    plan: FootstepPlan | None
    initial_left: Foothold
    initial_right: Foothold
    bodies: tuple = ()
    command: tuple = (0.0, 0.0, 0.0)
    step_commands: tuple = ()  # per step: the command it was planned from (as scaled; zeros: a closing step)

    @property
    def n_steps(self) -> int:
        return 0 if self.plan is None else self.plan.n_steps

    def last_feet(self, keep: int) -> tuple[Foothold, Foothold]:
        """(last foot, the other foot) after the first ``keep`` steps."""
        feet = {Side.LEFT: self.initial_left, Side.RIGHT: self.initial_right}
        last = None
        for f in (self.plan.steps[:keep] if self.plan is not None else ()):
            feet[f.side] = f
            last = f
        if last is None:
            return None, None
        return last, feet[last.side.other]

    def body(self, keep: int) -> np.ndarray:
        """Body pose after the first ``keep`` steps (the stance midpoint before any)."""
        if keep == 0:
            return stance_body(self.initial_left, self.initial_right)
        return np.asarray(self.bodies[keep - 1], float)


def stance_body(left: Foothold, right: Foothold) -> np.ndarray:
    """Midpoint of two feet, with their mean heading."""
    mid = 0.5 * (left.position[:2] + right.position[:2])
    return np.array([mid[0], mid[1], mean_yaw(left.yaw, right.yaw)])


def initial_state(left: Foothold, right: Foothold) -> SteeringState:
    return SteeringState(None, left, right)


def is_zero(command, options: SteeringOptions) -> bool:
    return bool(np.all(np.abs(np.asarray(command, float)) < options.zero_command))


def keep_count(phase: Phase, step: int, replan_lag: int = 1) -> int | None:
    """How many steps of the plan must stay as they are, or ``None`` when the plan must not
    change now (initial transfer, single support)."""
    if phase is Phase.STANCE:
        return step
    if phase is Phase.DOUBLE_SUPPORT:
        return step + 1 + replan_lag
    return None


def update(state: SteeringState, phase: Phase, step: int, command, options: SteeringOptions) -> SteeringState:
    """The steering state after a tick in ``phase`` of ``step`` with ``command`` (``state``
    itself when nothing changes)."""
    keep = keep_count(phase, step, options.replan_lag)
    if keep is None:
        return state
    command = tuple(float(c) for c in command)
    keep = min(keep, state.n_steps)
    zero = is_zero(command, options)
    if zero:
        if keep >= state.n_steps and phase is Phase.STANCE:
            return state  # standing, nothing to do
        if _is_stopping(state, keep):
            return state
        return _replan(state, keep, None, options)
    planned_ahead = state.n_steps - keep
    if command == state.command and planned_ahead >= options.n_ahead and not _is_stopping(state, keep):
        return state
    return _replan(state, keep, command, options)


def _is_stopping(state: SteeringState, keep: int) -> bool:
    """The plan ends one closing step after ``keep`` (or already stands at ``keep``)."""
    if state.plan is None:
        return True
    rest = state.n_steps - keep
    return rest == 0 or (rest == 1 and state.command == (0.0, 0.0, 0.0))


def _replan(state: SteeringState, keep: int, command, options: SteeringOptions) -> SteeringState:
    """Keep ``keep`` steps; then ``n_ahead`` steps of ``command`` or (``None``) a closing step."""
    steps = list(state.plan.steps[:keep]) if state.plan is not None else []
    bodies = list(state.bodies[:keep])
    kept = tuple(state.step_commands[:keep])
    zero = (0.0, 0.0, 0.0)
    if command is not None:
        scale = 1.0
        for _ in range(6):
            twist = np.array(command) * scale * options.t_step
            new, new_bodies = _command_steps(state, keep, twist, options)
            plan = _plan(state, steps + new, options)
            if plan is not None:
                used = tuple(float(c) * scale for c in command)
                return SteeringState(plan, state.initial_left, state.initial_right, tuple(bodies + new_bodies),
                                     command, kept + (used,) * len(new))
            scale *= 0.5
    # Stop: the other foot beside the last planned one (nothing if it is there already).
    last, other = state.last_feet(keep)
    if last is None:
        return SteeringState(None, state.initial_left, state.initial_right, (), zero)
    close = Foothold(last.local_point((0.0, -last.side.sign * options.step_width)), last.yaw, last.side.other)
    if np.allclose(close.position, other.position, atol=1e-9) and abs(wrap_angle(close.yaw - other.yaw)) < 1e-9:
        plan = _plan(state, steps, options)
        return SteeringState(plan, state.initial_left, state.initial_right, tuple(bodies), zero, kept)
    plan = _plan(state, steps + [close], options)
    if plan is None:  # cannot close here: keep the plan as it is
        plan = _plan(state, steps, options)
        return SteeringState(plan, state.initial_left, state.initial_right, tuple(bodies), zero, kept)
    body = stance_body(*(sorted([close, last], key=lambda f: f.side is Side.RIGHT)))
    return SteeringState(plan, state.initial_left, state.initial_right, tuple(bodies + [body]), zero,
                         kept + (zero,))


def _command_steps(state: SteeringState, keep: int, twist: np.ndarray, options: SteeringOptions):
    """``n_ahead`` steps of the constant ``twist`` per step after the first ``keep`` steps."""
    last, _ = state.last_feet(keep)
    body = state.body(keep)
    if last is None:  # the first step: the foot on the side of the sideways motion, else of the turn
        lateral, turn = float(twist[1]), float(twist[2])
        key = lateral if abs(lateral) > 1e-12 else turn
        side = Side.LEFT if key > 1e-12 else Side.RIGHT
    else:  # steps alternate
        side = last.side.other
    n = options.n_ahead
    step = se2_exp(twist)
    # A first step of the foot away from the sideways motion would narrow the stance by
    # the sideways part unless the last foot stands out by as much (mid-sidestep): it takes
    # only what the last foot's outward offset allows (none when a sidestep starts).
    first = step
    if side.sign * twist[1] < 0 and last is not None:
        out = max(0.0, -side.sign * float(_in_frame(body, last.position)[1]) - options.step_width / 2)
        lateral = math.copysign(min(abs(float(twist[1])), out), float(twist[1]))
        first = se2_exp((twist[0], lateral, twist[2]))
    bodies = [body, se2_compose(body, first)]
    for _ in range(n):
        bodies.append(se2_compose(bodies[-1], step))
    feet = place_footholds(bodies, [float(twist[1])] * (n + 2), side, options.step_width, close=False)[:n]
    return feet, [np.asarray(b) for b in bodies[1:n + 1]]


def _in_frame(pose, point) -> np.ndarray:
    """``point`` (x, y) in the frame of body ``pose``."""
    c, s = math.cos(pose[2]), math.sin(pose[2])
    dx, dy = point[0] - pose[0], point[1] - pose[1]
    return np.array([c * dx + s * dy, -s * dx + c * dy])


def _plan(state: SteeringState, steps: list, options: SteeringOptions) -> FootstepPlan | None:
    if not steps:
        return None
    try:
        plan = FootstepPlan(state.initial_left, state.initial_right, tuple(steps),
                            (options.t_step,) * len(steps), **options.timing())
        check_clearance(plan, options.foot_clearance)
    except InvalidInputError:
        return None
    return plan
