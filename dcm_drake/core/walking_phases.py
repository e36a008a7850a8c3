"""The walking phases of the state machine (Section IV-C, Fig. 8) and their timing.

``Stance -> Initial Transfer -> (Single Support -> Double Support) x N -> Stance``.
Step ``k`` (1-based) is ``SS_k`` (the foot ``steps[k-1].side`` swings to ``f_k`` while
``f_{k-1}`` supports) followed by ``DS_k`` (both feet; weight moves onto ``f_k``).
The paper's instantaneous support switch onto ``f_k`` lies ``alpha_ds_ini * t_ds``
into ``DS_k``; the switch onto ``f_0`` lies ``(1 - alpha_ds_ini) t_ds`` before the end
of the initial transfer. A zero ``t_ds`` (the point-foot model of Section VIII-A)
drops the double supports, a zero ``t_initial_transfer`` the initial transfer.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from enum import IntEnum

import numpy as np

from dcm_drake.core.footstep_plan import FootstepPlan, Side


class Phase(IntEnum):
    STANCE = 0
    INITIAL_TRANSFER = 1
    SINGLE_SUPPORT = 2
    DOUBLE_SUPPORT = 3

    @property
    def label(self) -> str:
        return {0: "stance", 1: "initial transfer", 2: "single support", 3: "double support"}[int(self)]


_PHASES = tuple(Phase)


def phase_from_number(x: float) -> Phase:
    """The :class:`Phase` a port carries as a number (``Phase(round(x))``, ten times cheaper)."""
    k = int(x + 0.5)
    if not 0 <= k < len(_PHASES) or abs(x - k) > 1e-6:
        raise ValueError(f"{x} is not a walking phase number (0-{len(_PHASES) - 1})")
    return _PHASES[k]


@dataclass(frozen=True)
class PhaseInterval:
    """One phase of the walk. ``step`` is ``k`` for ``SS_k`` / ``DS_k``, the step it
    prepares (1) for the initial transfer, and the number of completed steps for a
    stance (0 before the walk, ``N`` after it)."""

    phase: Phase
    step: int
    t_start: float
    duration: float

    @property
    def t_end(self) -> float:
        return self.t_start + self.duration


def phase_duration(plan: FootstepPlan, phase: Phase, step: int) -> float:
    """Duration of a phase of the plan (``inf`` for stance)."""
    if phase is Phase.INITIAL_TRANSFER:
        return plan.t_initial_transfer
    if phase is Phase.SINGLE_SUPPORT:
        return plan.single_support_duration(step)
    if phase is Phase.DOUBLE_SUPPORT:
        return plan.t_ds
    return math.inf


def next_phase(plan: FootstepPlan, phase: Phase, step: int) -> tuple[Phase, int]:
    """The transition of Fig. 8 that follows ``(phase, step)``; zero-length phases are skipped.

    A stance with ``k`` completed steps is left for the initial transfer of step
    ``k + 1`` when the plan has more steps; otherwise it persists.
    """
    if phase is Phase.STANCE:
        if step >= plan.n_steps:
            return phase, step
        candidate = (Phase.INITIAL_TRANSFER, step + 1)
    elif phase is Phase.INITIAL_TRANSFER:
        candidate = (Phase.SINGLE_SUPPORT, step)
    elif phase is Phase.SINGLE_SUPPORT:
        candidate = (Phase.DOUBLE_SUPPORT, step)
    else:
        candidate = (Phase.SINGLE_SUPPORT, step + 1) if step < plan.n_steps else (Phase.STANCE, plan.n_steps)
    if candidate[0] is Phase.STANCE or phase_duration(plan, *candidate) > 0.0:
        return candidate
    return next_phase(plan, *candidate)


def round_times(times):
    """Phase times are rounded to 1e-12 s so that nominal times land exactly on control ticks."""
    return np.round(np.asarray(times, dtype=float), 12)


class PhaseSchedule(Sequence):
    """All phases of a plan, from the initial transfer to the final stance (a sequence of
    :class:`PhaseInterval`), with the phase start times also as an array ``t_starts``."""

    def __init__(self, plan: FootstepPlan, t_start: float = 0.0):
        N = plan.n_steps
        phases, steps, durations = [], [], []
        if plan.t_initial_transfer > 0.0:
            phases.append([int(Phase.INITIAL_TRANSFER)]); steps.append([1]); durations.append([plan.t_initial_transfer])
        k = np.arange(1, N + 1)
        ss = plan.durations - plan.t_ds
        if plan.t_ds > 0.0:
            phases.append(np.tile([int(Phase.SINGLE_SUPPORT), int(Phase.DOUBLE_SUPPORT)], N))
            steps.append(np.repeat(k, 2))
            durations.append(np.column_stack([ss, np.full(N, plan.t_ds)]).ravel())
        else:
            phases.append(np.full(N, int(Phase.SINGLE_SUPPORT))); steps.append(k); durations.append(ss)
        self.phases = np.concatenate(phases + [[int(Phase.STANCE)]]).astype(int)
        self.steps = np.concatenate(steps + [[N]]).astype(int)
        self.durations = np.concatenate(durations + [[math.inf]])
        self.t_starts = round_times(t_start + np.concatenate([[0.0], np.cumsum(self.durations[:-1])]))

    def __len__(self) -> int:
        return len(self.phases)

    def __getitem__(self, i):
        if isinstance(i, slice):
            return [self[j] for j in range(*i.indices(len(self)))]
        return PhaseInterval(Phase(int(self.phases[i])), int(self.steps[i]), float(self.t_starts[i]),
                             float(self.durations[i]))

    def index_at(self, t: float) -> int:
        """The phase active at ``t`` (phases are right-open; clamped to the first)."""
        return max(int(np.searchsorted(self.t_starts, t, side="right")) - 1, 0)


def phase_schedule(plan: FootstepPlan, t_start: float = 0.0) -> PhaseSchedule:
    """All phases of the plan from the start of the initial transfer at ``t_start``."""
    return PhaseSchedule(plan, t_start)


def support_switch_times(plan: FootstepPlan, t_start: float = 0.0) -> list[float]:
    """The instantaneous support switch onto ``f_1 ... f_N`` (middle of each DS for alpha 0.5)."""
    t0 = t_start + plan.t_initial_transfer - (1.0 - plan.alpha_ds_ini) * plan.t_ds
    return round_times(t0 + np.cumsum(plan.durations)).tolist()


def swing_side(plan: FootstepPlan, step: int) -> Side:
    """The foot that moves in step ``step`` (1-based)."""
    return plan.steps[step - 1].side


def stance_side(plan: FootstepPlan, phase: Phase, step: int) -> Side | None:
    """The single supporting foot in ``SS_step``, ``None`` (both feet) otherwise."""
    return swing_side(plan, step).other if phase is Phase.SINGLE_SUPPORT else None
