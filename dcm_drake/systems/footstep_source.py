"""The footstep source: holds the validated footstep plan in Drake state."""

from __future__ import annotations

from dataclasses import dataclass

from pydrake.common.value import AbstractValue
from pydrake.systems.framework import EventStatus, LeafSystem

from dcm_drake.core.footstep_plan import Foothold, FootstepPlan
from dcm_drake.core.immutable import shared_on_copy
from dcm_drake.errors import InvalidInputError


@shared_on_copy
@dataclass(frozen=True)
class StepAdjustment:
    """A request to move ``steps[index]`` (0-based) of the plan to ``foothold`` (and, if
    ``duration`` is given, to set ``step_durations[index]`` to it: timing adjustment);
    ``next_foothold`` / ``next_duration``, if given, do the same for ``steps[index + 1]``
    (a two-step plan)."""

    index: int
    foothold: Foothold
    duration: float | None = None
    next_foothold: Foothold | None = None
    next_duration: float | None = None


class FootstepSource(LeafSystem):
    """Output ``footstep_plan`` (abstract :class:`FootstepPlan`).

    The plan lives in the context's abstract state. Upcoming steps can be changed while
    the simulation runs, either through the optional abstract input ``step_adjustment``
    (a :class:`StepAdjustment` or ``None``, applied by a periodic update every
    ``period``; declared only with ``accept_adjustments``) or from a script between
    ``AdvanceTo`` calls with :meth:`set_plan` / :meth:`adjust_step`. (Without
    adjustments the source has no event: a discrete ``MultibodyPlant`` with sampled
    output ports would otherwise make Drake rewrite its state, and invalidate the plan
    output, on every step.) Every change builds a new, re-validated plan
    (:class:`~dcm_drake.errors.InvalidInputError` if it breaks a rule).
    """

    def __init__(self, plan: FootstepPlan, period: float = 1e-3, accept_adjustments: bool = True):
        super().__init__()
        if not isinstance(plan, FootstepPlan):
            raise InvalidInputError("FootstepSource.plan", "must be a FootstepPlan", type(plan).__name__)
        self._plan_index = self.DeclareAbstractState(AbstractValue.Make(plan))
        self.DeclareAbstractOutputPort(
            "footstep_plan", lambda: AbstractValue.Make(plan), self._calc_plan,
            prerequisites_of_calc={self.abstract_state_ticket(self._plan_index)})
        self._adjust_port = None
        if accept_adjustments:
            self._adjust_port = self.DeclareAbstractInputPort("step_adjustment", AbstractValue.Make(None))
            self.DeclarePeriodicUnrestrictedUpdateEvent(period, 0.0, self._apply_adjustment)

    def get_plan(self, context) -> FootstepPlan:
        return context.get_abstract_state(self._plan_index).get_value()

    def set_plan(self, context, plan: FootstepPlan) -> None:
        if not isinstance(plan, FootstepPlan):
            raise InvalidInputError("FootstepSource.plan", "must be a FootstepPlan", type(plan).__name__)
        context.get_mutable_abstract_state(self._plan_index).set_value(plan)

    def adjust_step(self, context, index: int, foothold: Foothold) -> FootstepPlan:
        plan = self.get_plan(context).with_step(index, foothold)
        self.set_plan(context, plan)
        return plan

    def _calc_plan(self, context, output):
        output.set_value(self.get_plan(context))

    def _apply_adjustment(self, context, state):
        if not self._adjust_port.HasValue(context):
            return EventStatus.DidNothing()
        request = self._adjust_port.Eval(context)
        if request is None:
            return EventStatus.DidNothing()
        plan = self.get_plan(context)
        changes = [(request.index, request.foothold, request.duration)]
        if request.next_foothold is not None or request.next_duration is not None:
            changes.append((request.index + 1, request.next_foothold, request.next_duration))
        new = changed_plan(plan, changes)
        if new is plan:
            return EventStatus.DidNothing()
        state.get_mutable_abstract_state(self._plan_index).set_value(new)
        return EventStatus.Succeeded()


def changed_plan(plan: FootstepPlan, changes) -> FootstepPlan:
    """``plan`` with every ``(index, foothold, duration)`` of ``changes`` applied at once
    (``foothold`` / ``duration`` ``None``: unchanged; one validation of the whole new plan,
    so two steps may move together where either alone would break a limit); ``plan``
    itself when nothing changes."""
    steps, durations = list(plan.steps), list(plan.step_durations)
    changed = False
    for index, foothold, duration in changes:
        current = steps[index]
        if foothold is not None and not (current.side is foothold.side and current.yaw == foothold.yaw
                                         and (current.position == foothold.position).all()):
            steps[index] = foothold
            changed = True
        if duration is not None and duration != durations[index]:
            durations[index] = float(duration)
            changed = True
    if not changed:
        return plan
    return plan.replace(steps=tuple(steps), step_durations=tuple(durations))
