"""The walking state machine of Section IV-C (Fig. 8) as a Drake system.

State (abstract, in the context): :class:`WalkingState` — phase, step, phase start
time, where each foot is, and the preview window latched at the start of the
current step. A periodic update at the control period applies the transitions of
Fig. 8; on ticks without a transition it reports ``DidNothing``, so Drake keeps every
downstream cache (e.g. the generator's per-step precomputation) valid.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

from pydrake.common.value import AbstractValue
from pydrake.systems.framework import EventStatus, LeafSystem

from dcm_drake.core.footstep_plan import Foothold, FootstepPlan, Side
from dcm_drake.core.preview import DEFAULT_PREVIEW, PreviewWindow, check_preview, preview_window
from dcm_drake.core.walking_phases import Phase
from dcm_drake.errors import InvalidInputError, require_positive

TRANSITION_TOLERANCE = 1e-9
"""A phase ends at the first tick whose time in phase reaches its duration minus this."""


@dataclass(frozen=True)
class WalkingState:
    """``step``: ``k`` in ``SS_k`` / ``DS_k`` and in the initial transfer that prepares
    ``SS_k``; the number of completed steps in a stance."""

    def __deepcopy__(self, memo):
        return self  # immutable: Drake's copies of abstract values may share it


    phase: Phase
    step: int
    phase_start: float
    left: Foothold
    right: Foothold
    window: PreviewWindow | None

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


@dataclass(frozen=True)
class SupportState:
    """Which feet support the robot and where, for the swing, contact and QP systems.

    ``left`` / ``right``: where each foot stands (for the swing foot: where it lifted
    off). ``swing_target``: where the swing foot lands (from the current plan, so an
    adjusted step is followed at once).
    """

    def __deepcopy__(self, memo):
        return self  # immutable: Drake's copies of abstract values may share it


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
    :class:`SupportState`) and ``previewed_steps`` (abstract :class:`PreviewWindow`,
    ``None`` before the first step).

    Transitions: Stance -> IT when the plan has steps not yet taken (and the time is
    past ``start_time``); IT -> SS_k -> DS_k -> SS_{k+1} ...; after the last DS ->
    Stance. A plan extended while walking is taken up at the next SS (or, from Stance,
    with a new IT). The preview window is refreshed at the start of every SS (Section
    IV-C), and at touchdown if the plan changed the steps it holds meanwhile (online
    step adjustment). Zero-length double supports / initial transfers are skipped.
    Phase durations should be multiples of ``period``; otherwise a phase ends at the
    first tick after its nominal end.
    """

    def __init__(self, initial_plan: FootstepPlan, period: float = 1e-3,
                 n_preview: int | None = DEFAULT_PREVIEW, start_time: float = 0.0):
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
        self.start_time = float(start_time)
        initial = WalkingState(Phase.STANCE, 0, 0.0, initial_plan.initial_left, initial_plan.initial_right, None)
        self._state_index = self.DeclareAbstractState(AbstractValue.Make(initial))
        self._plan_port = self.DeclareAbstractInputPort("footstep_plan", AbstractValue.Make(initial_plan))
        state_ticket = {self.abstract_state_ticket(self._state_index)}
        self.DeclareVectorOutputPort("phase", 1, lambda c, y: y.SetAtIndex(0, float(self._state(c).phase)),
                                     prerequisites_of_calc=state_ticket)
        self.DeclareVectorOutputPort("step_index", 1, lambda c, y: y.SetAtIndex(0, float(self._state(c).step)),
                                     prerequisites_of_calc=state_ticket)
        self.DeclareVectorOutputPort("time_in_phase", 1, self._calc_time_in_phase)
        self.DeclareAbstractOutputPort(
            "support", lambda: AbstractValue.Make(self._support(initial, initial_plan)), self._calc_support,
            prerequisites_of_calc=state_ticket | {self.input_port_ticket(self._plan_port.get_index())})
        self.DeclareAbstractOutputPort(
            "previewed_steps", lambda: AbstractValue.Make(None), lambda c, y: y.set_value(self._state(c).window),
            prerequisites_of_calc=state_ticket)
        self.DeclarePeriodicUnrestrictedUpdateEvent(self.period, 0.0, self._update)

    # ---- queries ------------------------------------------------------------------------
    def _state(self, context) -> WalkingState:
        return context.get_abstract_state(self._state_index).get_value()

    def get_walking_state(self, context) -> WalkingState:
        return self._state(context)

    def _calc_time_in_phase(self, context, output):
        output.SetAtIndex(0, context.get_time() - self._state(context).phase_start)

    def _support(self, s: WalkingState, plan: FootstepPlan) -> SupportState:
        swing_side = swing_target = landed = None
        left_contact = right_contact = True
        if s.phase is Phase.SINGLE_SUPPORT:
            swing_target = plan.steps[s.step - 1] if s.step <= plan.n_steps else s.window.feet[1]
            swing_side = swing_target.side
            left_contact, right_contact = swing_side is Side.RIGHT, swing_side is Side.LEFT
        elif s.phase is Phase.DOUBLE_SUPPORT:
            landed = s.window.feet[1].side
        return SupportState(s.phase, s.step, s.left, s.right, left_contact, right_contact, swing_side,
                            swing_target, s.phase_start, s.duration, landed)

    def _calc_support(self, context, output):
        output.set_value(self._support(self._state(context), self._plan_port.Eval(context)))

    # ---- transitions ----------------------------------------------------------------------
    def _update(self, context, state):
        s = self._state(context)
        plan = self._plan_port.Eval(context)
        t = context.get_time()
        new = self.transition(s, plan, t)
        if new is s:
            return EventStatus.DidNothing()
        state.get_mutable_abstract_state(self._state_index).set_value(new)
        return EventStatus.Succeeded()

    def transition(self, s: WalkingState, plan: FootstepPlan, t: float) -> WalkingState:
        """The state after the tick at ``t`` (``s`` itself when nothing happens)."""
        if s.phase is Phase.STANCE:
            if plan is None or plan.n_steps <= s.step or t < self.start_time - TRANSITION_TOLERANCE:
                return s
            return self._enter_step(s, plan, s.step + 1, t)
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
        window = preview_window(plan, k, self.n_preview)
        phase = Phase.INITIAL_TRANSFER if window.t_initial_transfer > 0.0 else Phase.SINGLE_SUPPORT
        return WalkingState(phase, k, t, s.left, s.right, window)

    def _touchdown(self, s: WalkingState, plan: FootstepPlan) -> WalkingState:
        """The swing foot lands where the current plan puts it; the window follows a changed plan."""
        target = plan.steps[s.step - 1] if s.step <= plan.n_steps else s.window.feet[1]
        left, right = (target, s.right) if target.side is Side.LEFT else (s.left, target)
        window = s.window
        fresh = preview_window(plan, s.step, self.n_preview)
        if not _same_window(fresh, window):
            window = fresh
        return replace(s, left=left, right=right, window=window)

    def _after_step(self, s: WalkingState, plan: FootstepPlan, t: float) -> WalkingState:
        """After DS_k (or SS_k without DS): SS_{k+1}, or Stance when the plan is done."""
        k = s.step
        if plan is not None and plan.n_steps > k:
            return WalkingState(Phase.SINGLE_SUPPORT, k + 1, t, s.left, s.right,
                                preview_window(plan, k + 1, self.n_preview))
        return WalkingState(Phase.STANCE, k, t, s.left, s.right, s.window)


def _same_window(a: PreviewWindow, b: PreviewWindow) -> bool:
    if a.support_durations != b.support_durations or len(a.feet) != len(b.feet) or a.final != b.final:
        return False
    return all(f.side is g.side and f.yaw == g.yaw and (f.position == g.position).all()
               for f, g in zip(a.feet, b.feet))
