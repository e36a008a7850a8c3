"""The walking state machine of Section IV-C (Fig. 8) as a Drake system.

State (in the context): :class:`WalkingState` — phase, step, phase start time, where
each foot is, and the preview window latched at the start of the current step —
stored as one numeric discrete-state vector (:func:`encode_state`). A periodic
discrete update at the control period applies the transitions of Fig. 8.

One control tick is one simulator step: the machine ticks with the plant and the QP
(no event offset), and its outputs at a tick already show that tick's transition (they
are computed from the stored state advanced by :meth:`WalkingStateMachine.transition`
to the last tick's time; the update stores exactly that state). So the QP, the swing
system and the generator see a new phase at the tick it begins, in one step, in a
defined order: transition, then everything that reads the support. Numeric rather than
abstract state on purpose: a discrete ``MultibodyPlant`` with sampled output ports runs
an unrestricted update every step, and Drake then rewrites the abstract state of every
system that has unrestricted events of its own. Drake rewrites the discrete state of
every system that has an update at an instant where another system's update succeeds,
which invalidates the caches that depend on it; the decoded state is therefore reused
(the same objects) while the stored numbers do not change, so downstream caches that
compare their inputs by identity (the generator's step splines) stay valid.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import EventStatus, LeafSystem, ValueProducer

from dcm_drake.core.footstep_plan import PLAN_TIMING_FIELDS, FootGeometry, Foothold, FootstepPlan, Side, timing_values
from dcm_drake.core.immutable import identical, shared_on_copy
from dcm_drake.core.preview import (
    DEFAULT_PREVIEW,
    PreviewWindow,
    check_preview,
    preview_window,
)
from dcm_drake.core.touchdown import TouchdownParams, reanchored_window, shifted
from dcm_drake.core.walking_phases import Phase
from dcm_drake.errors import InvalidInputError, require_positive

TRANSITION_TOLERANCE = 1e-9
"""A phase ends at the first tick whose time in phase reaches its duration minus this."""


@shared_on_copy
@dataclass(frozen=True)
class WalkingState:
    """``step``: ``k`` in ``SS_k`` / ``DS_k`` and in the initial transfer that prepares
    ``SS_k``; the number of completed steps in a stance."""

    phase: Phase
    step: int
    phase_start: float
    left: Foothold
    right: Foothold
    window: PreviewWindow | None
    # Touchdown detection only: the last touchdown's height error (measured minus planned
    # foothold height; the plan's later footholds are shifted by it), and whether a late
    # foot reached its deepest reach (the walk then ends after this double support).
    offset: float = 0.0
    stopped: bool = False
    touchdown_lag: float = 0.0  # in DS_k: the measured minus the planned single-support duration [s]

    def foot(self, side: Side) -> Foothold:
        return self.left if side is Side.LEFT else self.right

    @property
    def duration(self) -> float:
        if self.phase is Phase.INITIAL_TRANSFER:
            return self.window.t_initial_transfer
        if self.phase is Phase.SINGLE_SUPPORT:
            return self.window.single_support_duration
        if self.phase is Phase.DOUBLE_SUPPORT:
            return self.window.t_ds
        return math.inf


@shared_on_copy
@dataclass(frozen=True)
class SupportState:
    """Which feet support the robot and where, for the swing, contact and QP systems.

    ``left`` / ``right``: where each foot stands (for the swing foot: where it lifted
    off). ``swing_target``: where the swing foot lands (from the current plan, so an
    adjusted step is followed at once).
    """

    phase: Phase
    step: int
    left: Foothold
    right: Foothold
    left_in_contact: bool
    right_in_contact: bool
    swing_side: Side | None
    swing_target: Foothold | None
    phase_start: float
    phase_duration: float
    landed_side: Side | None = None  # in DS_k: the foot that has just landed on f_k
    touchdown_lag: float = 0.0  # in DS_k (touchdown detection): measured minus planned SS_k duration [s]

    def foot(self, side: Side) -> Foothold:
        return self.left if side is Side.LEFT else self.right

    def in_contact(self, side: Side) -> bool:
        return self.left_in_contact if side is Side.LEFT else self.right_in_contact

    @property
    def stance_foot(self) -> Foothold | None:
        """The single supporting foot in SS, ``None`` otherwise."""
        return None if self.swing_side is None else self.foot(self.swing_side.other)

    def midpoint(self):
        return 0.5 * (self.left.position + self.right.position)


class WalkingStateMachine(LeafSystem):
    """Fig. 8: Stance -> Initial Transfer -> (Single Support -> Double Support)* -> Stance.

    Input ``footstep_plan`` (abstract :class:`FootstepPlan`). Outputs ``phase``
    (:class:`Phase` as a number), ``step_index``, ``time_in_phase`` (context time minus
    the phase start, so it is exact between ticks), ``support`` (abstract
    :class:`SupportState`), ``previewed_steps`` (abstract :class:`PreviewWindow`,
    ``None`` before the first step) and ``phase_duration`` (the current phase's planned
    duration, ``inf`` in a stance; for logs).

    Transitions: Stance -> IT when the plan has steps not yet taken (and the time is
    past ``start_time``); IT -> SS_k -> DS_k -> SS_{k+1} ...; after the last DS ->
    Stance. A plan extended while walking is taken up at the next SS (or, from Stance,
    with a new IT). The preview window is refreshed at the start of every SS (Section
    IV-C), and at touchdown if the plan changed the steps it holds meanwhile (online
    step adjustment). Zero-length double supports / initial transfers are skipped.
    Phase durations should be multiples of ``period``; otherwise a phase ends at the
    first tick after its nominal end.

    ``touchdown`` (:class:`~dcm_drake.core.touchdown.TouchdownParams`; ``None``: timed
    phases): contact-driven single supports (:mod:`dcm_drake.core.touchdown`). Inputs
    ``foot_contact`` (2: the foot switches, left, right) and ``sole_poses`` (8: ``[x, y, z,
    yaw]`` of the left then the right sole). A single support ends at the tick the swing
    foot's switch reports contact, not before the minimum share of its duration; a late
    one lasts until contact or the foot's deepest reach (then the walk stops after the
    double support). The landed foothold is the measured sole pose, and the plan's later
    footholds are shifted by its height error (:func:`reanchored_window`).
    """

    def __init__(self, initial_plan: FootstepPlan, period: float = 1e-3,
                 n_preview: int | None = DEFAULT_PREVIEW, start_time: float = 0.0,
                 preview_capacity: int | None = None, follow_plan_in_single_support: bool = False,
                 touchdown: TouchdownParams | None = None):
        super().__init__()
        require_positive("WalkingStateMachine.period", period)
        check_preview(n_preview)
        if not isinstance(initial_plan, FootstepPlan):
            raise InvalidInputError("WalkingStateMachine.initial_plan", "must be a FootstepPlan",
                                    type(initial_plan).__name__)
        if not math.isfinite(start_time) and start_time != math.inf:
            raise InvalidInputError("WalkingStateMachine.start_time", "must be finite or +inf", start_time)
        self.period = float(period)
        self.n_preview = n_preview
        # Online step adjustment: re-preview the current step (footholds and its single
        # support's duration) whenever the plan changes them during the single support.
        self.follow_plan_in_single_support = bool(follow_plan_in_single_support)
        self.start_time = float(start_time)
        # Feet a latched window can hold: the preview, or (previewing all steps) the
        # initial plan's and 64 more for plans extended while walking.
        self.capacity = (n_preview if n_preview is not None else initial_plan.n_steps + 65) \
            if preview_capacity is None else int(preview_capacity)
        initial = WalkingState(Phase.STANCE, 0, 0.0, initial_plan.initial_left, initial_plan.initial_right, None)
        self._xd = self.DeclareDiscreteState(encode_state(initial, self.capacity))
        self._plan_port = self.DeclareAbstractInputPort("footstep_plan", AbstractValue.Make(initial_plan))
        self.touchdown = touchdown
        sensed = set()
        if touchdown is not None:
            self._contact = self.DeclareVectorInputPort("foot_contact", 2)
            self._soles = self.DeclareVectorInputPort("sole_poses", 8)
            sensed = {self.input_port_ticket(self._contact.get_index()),
                      self.input_port_ticket(self._soles.get_index())}
        # The stored state as objects (reused while the numbers are unchanged), and the
        # state after this tick's transition (what the outputs show and the update stores).
        self._stored = self.DeclareCacheEntry(
            "stored_walking_state", ValueProducer(allocate=lambda: AbstractValue.Make((None, None)),
                                                  calc=self._calc_stored),
            prerequisites_of_calc={self.discrete_state_ticket(self._xd)})
        self._decoded = self.DeclareCacheEntry(
            "walking_state", ValueProducer(allocate=lambda: AbstractValue.Make((None, None, None)),
                                           calc=self._calc_decoded),
            prerequisites_of_calc={self._stored.ticket(), self.time_ticket(),
                                   self.input_port_ticket(self._plan_port.get_index())} | sensed)
        decoded = {self._decoded.ticket()}
        self.DeclareVectorOutputPort("phase", 1, lambda c, y: y.SetAtIndex(0, float(self._state(c).phase)),
                                     prerequisites_of_calc=decoded)
        self.DeclareVectorOutputPort("step_index", 1, lambda c, y: y.SetAtIndex(0, float(self._state(c).step)),
                                     prerequisites_of_calc=decoded)
        self.DeclareVectorOutputPort("time_in_phase", 1, self._calc_time_in_phase)
        self.DeclareVectorOutputPort("phase_duration", 1, lambda c, y: y.SetAtIndex(0, self._state(c).duration),
                                     prerequisites_of_calc=decoded)
        self.DeclareAbstractOutputPort(
            "support", lambda: AbstractValue.Make(self._support(initial, initial_plan)), self._calc_support,
            prerequisites_of_calc=decoded | {self.input_port_ticket(self._plan_port.get_index())})
        self.DeclareAbstractOutputPort(
            "previewed_steps", lambda: AbstractValue.Make(None), lambda c, y: y.set_value(self._state(c).window),
            prerequisites_of_calc=decoded)
        self._decoded_memo: dict[bytes, WalkingState] = {}
        self.DeclarePeriodicDiscreteUpdateEvent(self.period, 0.0, self._update)

    # ---- queries ------------------------------------------------------------------------
    def _calc_stored(self, context, value):
        v = context.get_discrete_state(self._xd).value()
        numbers, state = value.get_value()
        if numbers is None or not identical(numbers, v):
            key = v.tobytes()
            state = self._decoded_memo.get(key)  # the object the update encoded, if it was this one
            value.set_value((v.copy(), decode_state(v) if state is None else state))

    def last_tick(self, t: float) -> float:
        """The time of the last control tick at or before ``t``."""
        return math.floor(t / self.period + 1e-6) * self.period

    def _calc_decoded(self, context, value):
        stored = self._stored.Eval(context)[1]
        plan = self._plan_port.Eval(context)
        t = self.last_tick(context.get_time())
        previous = value.get_value()
        if previous[0] is stored and previous[1] is plan and previous[2] is not None and previous[2][0] == t:
            return
        sensed = None
        if self.touchdown is not None:
            sensed = (self._contact.Eval(context), self._soles.Eval(context))
        value.set_value((stored, plan, (t, self.transition(stored, plan, t, sensed))))

    def _state(self, context) -> WalkingState:
        """The state at the context's time: the stored one after this tick's transition."""
        entry = self._decoded.Eval(context)
        return entry[2][1]

    def get_walking_state(self, context) -> WalkingState:
        return self._state(context)

    def set_walking_state(self, context, state: WalkingState) -> None:
        """Put ``state`` into this machine's ``context`` (e.g. to start a prediction from
        another diagram's state)."""
        if state.window is not None and len(state.window.feet) > self.capacity:
            raise InvalidInputError("WalkingStateMachine.set_walking_state",
                                    f"the window has {len(state.window.feet)} feet; the machine holds {self.capacity}",
                                    len(state.window.feet))
        context.SetDiscreteState(self._xd, encode_state(state, self.capacity))

    def _calc_time_in_phase(self, context, output):
        output.SetAtIndex(0, context.get_time() - self._state(context).phase_start)

    def _support(self, s: WalkingState, plan: FootstepPlan) -> SupportState:
        swing_side = swing_target = landed = None
        left_contact = right_contact = True
        if s.phase is Phase.SINGLE_SUPPORT:
            swing_target = plan.steps[s.step - 1] if s.step <= plan.n_steps else s.window.feet[1]
            if self.touchdown is not None:
                swing_target = shifted(swing_target, s.offset)
            swing_side = swing_target.side
            left_contact, right_contact = swing_side is Side.RIGHT, swing_side is Side.LEFT
        elif s.phase is Phase.DOUBLE_SUPPORT:
            landed = s.window.feet[1].side
        return SupportState(s.phase, s.step, s.left, s.right, left_contact, right_contact, swing_side,
                            swing_target, s.phase_start, s.duration, landed,
                            s.touchdown_lag if s.phase is Phase.DOUBLE_SUPPORT else 0.0)

    def _calc_support(self, context, output):
        output.set_value(self._support(self._state(context), self._plan_port.Eval(context)))

    # ---- transitions ----------------------------------------------------------------------
    def _update(self, context, discrete_state):
        stored = self._stored.Eval(context)[1]
        new = self._state(context)  # after this tick's transition
        if new is stored:
            return EventStatus.DidNothing()
        if new.window is not None and len(new.window.feet) > self.capacity:
            raise InvalidInputError("WalkingStateMachine.preview_capacity",
                                    f"the preview window has {len(new.window.feet)} feet; the state machine "
                                    f"holds {self.capacity}", len(new.window.feet))
        numbers = encode_state(new, self.capacity)
        # A pure memo (numbers -> the same WalkingState object): decoding the stored numbers
        # gives back the object the outputs showed at the transition.
        if len(self._decoded_memo) >= 8:
            self._decoded_memo.pop(next(iter(self._decoded_memo)))
        self._decoded_memo[numbers.tobytes()] = new
        discrete_state.set_value(self._xd, numbers)
        return EventStatus.Succeeded()

    def transition(self, s: WalkingState, plan: FootstepPlan, t: float, sensed=None) -> WalkingState:
        """The state after the tick at ``t`` (``s`` itself when nothing happens). ``sensed``
        (touchdown detection): ``(foot_contact (2), sole_poses (8))`` at this tick."""
        if s.phase is Phase.STANCE:
            if plan is None or plan.n_steps <= s.step or t < self.start_time - TRANSITION_TOLERANCE or s.stopped:
                return s
            return self._enter_step(s, plan, s.step + 1, t)
        if (self.follow_plan_in_single_support and s.phase is Phase.SINGLE_SUPPORT and plan is not None
                and s.step <= plan.n_steps):
            fresh = self._plan_window(plan, s.step, s)
            if not same_window(fresh, s.window):
                s = replace(s, window=fresh)
        if self.touchdown is not None and s.phase is Phase.SINGLE_SUPPORT:
            return self._contact_single_support(s, plan, t, *sensed)
        if t - s.phase_start < s.duration - TRANSITION_TOLERANCE:
            return s
        if s.phase is Phase.INITIAL_TRANSFER:
            return replace(s, phase=Phase.SINGLE_SUPPORT, phase_start=t)
        if s.phase is Phase.SINGLE_SUPPORT:
            landed = self._touchdown(s, plan)
            if landed.window.t_ds > 0.0:
                return replace(landed, phase=Phase.DOUBLE_SUPPORT, phase_start=t)
            return self._after_step(landed, plan, t)
        return self._after_step(s, plan, t)

    def _enter_step(self, s: WalkingState, plan: FootstepPlan, k: int, t: float) -> WalkingState:
        """From stance: the initial transfer of step ``k`` (or SS_k directly if it has no duration)."""
        window = self._plan_window(plan, k, s)
        phase = Phase.INITIAL_TRANSFER if window.t_initial_transfer > 0.0 else Phase.SINGLE_SUPPORT
        return WalkingState(phase, k, t, s.left, s.right, window, s.offset)

    def _plan_window(self, plan: FootstepPlan, k: int, s: WalkingState, landed: Foothold | None = None):
        """The plan's window of step ``k``; with touchdown detection re-anchored on where the
        support foot of ``s`` stands (and ``landed``), the later footholds shifted by ``s.offset``."""
        window = preview_window(plan, k, self.n_preview)
        if self.touchdown is None:
            return window
        return reanchored_window(window, s.foot(window.feet[0].side), s.offset, landed)

    def _contact_single_support(self, s: WalkingState, plan: FootstepPlan, t: float, contact, soles):
        """A contact-driven single support at the tick at ``t`` (see the class docstring)."""
        elapsed, duration = t - s.phase_start, s.duration
        planned = plan.steps[s.step - 1] if s.step <= plan.n_steps else s.window.feet[1]
        i = 0 if planned.side is Side.LEFT else 1
        touched = contact[i] > 0.5 and elapsed >= self.touchdown.min_single_support_share * duration \
            - TRANSITION_TOLERANCE
        exhausted = elapsed >= duration + self.touchdown.max_late_time - TRANSITION_TOLERANCE
        if not (touched or exhausted):
            return s
        landed = Foothold(soles[4 * i:4 * i + 3], float(soles[4 * i + 3]), planned.side)
        left, right = (landed, s.right) if planned.side is Side.LEFT else (s.left, landed)
        new = replace(s, left=left, right=right, offset=float(landed.position[2] - planned.position[2]),
                      stopped=not touched, touchdown_lag=elapsed - duration)
        window = self._plan_window(plan, s.step, new, landed)
        if not touched:  # the walk ends here: the DCM comes to rest between these two feet (IV-D)
            window = replace(window, feet=window.feet[:2], support_durations=window.support_durations[:1],
                             final=True)
        new = replace(new, window=window)
        if new.window.t_ds > 0.0:
            return replace(new, phase=Phase.DOUBLE_SUPPORT, phase_start=t)
        return self._after_step(new, plan, t)

    def _touchdown(self, s: WalkingState, plan: FootstepPlan) -> WalkingState:
        """The swing foot lands where the current plan puts it; the window follows a changed plan."""
        target = plan.steps[s.step - 1] if s.step <= plan.n_steps else s.window.feet[1]
        left, right = (target, s.right) if target.side is Side.LEFT else (s.left, target)
        window = s.window
        fresh = preview_window(plan, s.step, self.n_preview)
        if not same_window(fresh, window):
            window = fresh
        return replace(s, left=left, right=right, window=window)

    def _after_step(self, s: WalkingState, plan: FootstepPlan, t: float) -> WalkingState:
        """After DS_k (or SS_k without DS): SS_{k+1}, or Stance when the plan is done."""
        k = s.step
        if plan is not None and plan.n_steps > k and not s.stopped:
            return WalkingState(Phase.SINGLE_SUPPORT, k + 1, t, s.left, s.right,
                                self._plan_window(plan, k + 1, s), s.offset)
        return WalkingState(Phase.STANCE, k, t, s.left, s.right, s.window, s.offset, s.stopped)


def same_window(a: PreviewWindow, b: PreviewWindow) -> bool:
    """The same preview (feet, durations, timing), by value."""
    if a is b:
        return True
    if (a.step != b.step or a.support_durations != b.support_durations or len(a.feet) != len(b.feet)
            or a.final != b.final or timing_values(a) != timing_values(b) or a.foot != b.foot):
        return False
    return all(f.side is g.side and f.yaw == g.yaw and (f.position == g.position).all()
               for f, g in zip(a.feet, b.feet))


# ---- the state as numbers ------------------------------------------------------------------
_FOOT = 5  # x, y, z, yaw, side (+1 left, -1 right)
_HEAD = 3 + 2 * _FOOT + 1  # phase, step, phase_start, left, right, has_window
_TIMING = 3  # where the window's PlanTiming fields start (PLAN_TIMING_FIELDS, in their order)
_WINDOW = _TIMING + len(PLAN_TIMING_FIELDS) + 4  # step, n_feet, final, the timing, foot (4)
_TAIL = 3  # offset, stopped, touchdown_lag (touchdown detection), after the window's durations


def _foot_numbers(f: Foothold) -> list[float]:
    return [*f.position.tolist(), f.yaw, f.side.sign]


def _foothold(v) -> Foothold:
    return Foothold(v[:3], v[3], Side.LEFT if v[4] > 0 else Side.RIGHT)


def encode_state(s: WalkingState, capacity: int) -> np.ndarray:
    """:class:`WalkingState` as the state machine's discrete-state vector."""
    out = np.zeros(_HEAD + _WINDOW + (_FOOT + 1) * capacity + _TAIL)
    out[-3:] = (s.offset, float(s.stopped), s.touchdown_lag)
    out[:3] = (float(s.phase), float(s.step), s.phase_start)
    out[3:3 + _FOOT] = _foot_numbers(s.left)
    out[3 + _FOOT:3 + 2 * _FOOT] = _foot_numbers(s.right)
    w = s.window
    if w is not None:
        out[_HEAD - 1] = 1.0
        g = w.foot
        out[_HEAD:_HEAD + _WINDOW] = (w.step, len(w.feet), float(w.final), *timing_values(w), g.length,
                                      g.width, g.heel_ecmp_offset, g.toe_ecmp_offset)
        feet = _HEAD + _WINDOW
        for i, f in enumerate(w.feet):
            out[feet + _FOOT * i: feet + _FOOT * (i + 1)] = _foot_numbers(f)
        durations = feet + _FOOT * capacity
        out[durations:durations + len(w.support_durations)] = w.support_durations
    return out


def decode_state(v: np.ndarray) -> WalkingState:
    """The inverse of :func:`encode_state`."""
    window = None
    capacity = (len(v) - _HEAD - _WINDOW - _TAIL) // (_FOOT + 1)
    if v[_HEAD - 1] > 0.5:
        h = v[_HEAD:_HEAD + _WINDOW]
        n = int(round(h[1]))
        feet = _HEAD + _WINDOW
        durations = feet + _FOOT * capacity
        final = bool(h[2] > 0.5)
        n_dur = n - 1 if final else n  # see PreviewWindow
        window = PreviewWindow(
            step=int(round(h[0])), feet=tuple(_foothold(v[feet + _FOOT * i: feet + _FOOT * (i + 1)])
                                              for i in range(n)),
            support_durations=tuple(float(d) for d in v[durations:durations + n_dur]), final=final,
            foot=FootGeometry(*h[_TIMING + len(PLAN_TIMING_FIELDS):_WINDOW]),
            **{name: float(x) for name, x in zip(PLAN_TIMING_FIELDS, h[_TIMING:])})
    return WalkingState(Phase(int(round(v[0]))), int(round(v[1])), float(v[2]), _foothold(v[3:3 + _FOOT]),
                        _foothold(v[3 + _FOOT:3 + 2 * _FOOT]), window, float(v[-3]), bool(v[-2] > 0.5),
                        float(v[-1]))
