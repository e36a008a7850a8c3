"""The list of previewed steps (Sections III, IV-C, IV-D).

The DCM reference of a step is computed from the current support foot and the next
few footholds only (the paper uses the current and the next three VRPs). At the end
of the plan the DCM comes to rest at the midpoint of the last two feet (IV-D);
otherwise it is planned to stop over the last previewed foot (III).

:class:`PreviewWindow` is one window, as the walking state machine publishes it;
:class:`PreviewBatch` holds several windows as arrays so that a generator computes
the references of a whole plan in one vectorised pass (a single window is a batch
of one).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from dcm_drake.core.footstep_plan import FootGeometry, Foothold, FootstepPlan, PlanTiming
from dcm_drake.core.immutable import shared_on_copy
from dcm_drake.errors import InvalidInputError

DEFAULT_PREVIEW = 4
"""Footholds in the window, the current support foot included (paper: r_vrp,d,1..4)."""


@shared_on_copy
@dataclass(frozen=True)
class PreviewWindow(PlanTiming):
    """What the generators see when step ``step`` (1-based) starts.

    ``feet[0]`` is the support foot ``f_{step-1}``, ``feet[i]`` is ``f_{step-1+i}``.
    ``support_durations[i]`` is the time on ``feet[i]`` (the paper's ``t_step,i``);
    it has ``len(feet) - 1`` entries when ``final`` (the window ends with the plan's
    last foot) and ``len(feet)`` otherwise. The plan's timing: the
    :class:`~dcm_drake.core.footstep_plan.PlanTiming` fields (keywords).
    """

    step: int
    feet: tuple[Foothold, ...]
    support_durations: tuple[float, ...]
    final: bool
    foot: FootGeometry

    @property
    def single_support_duration(self) -> float:
        return self.support_durations[0] - self.t_ds

    def as_batch(self) -> "PreviewBatch":
        n = len(self.feet)
        durations = np.zeros((1, n))
        durations[0, :len(self.support_durations)] = self.support_durations
        return PreviewBatch(
            steps=np.array([self.step]),
            positions=np.array([[f.position for f in self.feet]]),
            yaws=np.array([[f.yaw for f in self.feet]]),
            durations=durations,
            n_feet=np.array([n]),
            final=np.array([self.final]),
            t_ds=self.t_ds, alpha_ds_ini=self.alpha_ds_ini, alpha_ht=self.alpha_ht, foot=self.foot)


@shared_on_copy
@dataclass(frozen=True)
class PreviewBatch:
    """``B`` windows of width ``n`` as arrays; window ``b`` has ``n_feet[b]`` real feet.

    Shorter (final) windows are padded with copies of their last foot and zero
    support durations: the backward recursion (21) passes the terminal DCM through
    such virtual feet unchanged.
    """

    steps: np.ndarray  # (B,)
    positions: np.ndarray  # (B, n, 3)
    yaws: np.ndarray  # (B, n)
    durations: np.ndarray  # (B, n), zero-padded
    n_feet: np.ndarray  # (B,)
    final: np.ndarray  # (B,) bool
    t_ds: float
    alpha_ds_ini: float
    alpha_ht: float
    foot: FootGeometry

    @property
    def size(self) -> int:
        return len(self.steps)

    @property
    def single_support_durations(self) -> np.ndarray:
        return self.durations[:, 0] - self.t_ds


def check_preview(n_preview: int | None) -> None:
    if n_preview is None:
        return
    if isinstance(n_preview, bool) or not isinstance(n_preview, (int, np.integer)) or n_preview < 2:
        raise InvalidInputError("n_preview", "must be an integer >= 2 or None (all steps)", n_preview)


def preview_window(plan: FootstepPlan, step: int, n_preview: int | None = DEFAULT_PREVIEW) -> PreviewWindow:
    """The window for step ``step`` (1 <= step <= N); ``n_preview=None`` previews all steps."""
    check_preview(n_preview)
    if not 1 <= step <= plan.n_steps:
        raise InvalidInputError("step", f"must lie in [1, {plan.n_steps}]", step)
    sequence = plan.foot_sequence()
    first = step - 1
    last = len(sequence) - 1 if n_preview is None else min(len(sequence) - 1, first + n_preview - 1)
    final = last == len(sequence) - 1
    n_durations = last - first if final else last - first + 1
    return PreviewWindow(
        step=step,
        feet=tuple(sequence[first:last + 1]),
        support_durations=tuple(plan.step_durations[first:first + n_durations]),
        final=final,
        foot=plan.foot,
        **plan.plan_timing(),
    )


def preview_batch(plan: FootstepPlan, n_preview: int | None = DEFAULT_PREVIEW) -> PreviewBatch:
    """The windows of every step ``1 .. N`` of ``plan``, in one batch."""
    check_preview(n_preview)
    N = plan.n_steps
    n = N + 1 if n_preview is None else min(n_preview, N + 1)
    first = np.arange(N)  # index of each window's support foot in f_0..f_N
    idx = first[:, None] + np.arange(n)[None, :]
    n_feet = np.minimum(n, N + 1 - first)
    clipped = np.minimum(idx, N)
    final = first + n - 1 >= N
    # The support on f_i lasts step_durations[i] (i < N); the last foot f_N and the
    # padding have none.
    durations = np.where(idx < N, plan.durations[np.minimum(idx, N - 1)], 0.0)
    return PreviewBatch(
        steps=first + 1,
        positions=plan.sequence_positions[clipped],
        yaws=plan.sequence_yaws[clipped],
        durations=durations,
        n_feet=n_feet,
        final=final,
        t_ds=plan.t_ds, alpha_ds_ini=plan.alpha_ds_ini, alpha_ht=plan.alpha_ht, foot=plan.foot)
