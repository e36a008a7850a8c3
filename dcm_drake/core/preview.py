"""The list of previewed steps (Sections III, IV-C, IV-D).

The DCM reference of a step is computed from the current support foot and the next
few footholds only (the paper uses the current and the next three VRPs). At the end
of the plan the DCM comes to rest at the midpoint of the last two feet (IV-D);
otherwise it is planned to stop over the last previewed foot (III).
"""

from __future__ import annotations

from dataclasses import dataclass

from dcm_drake.core.footstep_plan import FootGeometry, Foothold, FootstepPlan
from dcm_drake.errors import InvalidInputError

DEFAULT_PREVIEW = 4
"""Footholds in the window, the current support foot included (paper: r_vrp,d,1..4)."""


@dataclass(frozen=True)
class PreviewWindow:
    """What the generators see when step ``step`` (1-based) starts.

    ``feet[0]`` is the support foot ``f_{step-1}``, ``feet[i]`` is ``f_{step-1+i}``.
    ``support_durations[i]`` is the time on ``feet[i]`` (the paper's ``t_step,i``);
    it has ``len(feet) - 1`` entries when ``final`` (the window ends with the plan's
    last foot) and ``len(feet)`` otherwise.
    """

    step: int
    feet: tuple[Foothold, ...]
    support_durations: tuple[float, ...]
    final: bool
    t_ds: float
    alpha_ds_ini: float
    alpha_ht: float
    foot: FootGeometry

    @property
    def single_support_duration(self) -> float:
        return self.support_durations[0] - self.t_ds


def check_preview(n_preview: int | None) -> None:
    if n_preview is None:
        return
    if isinstance(n_preview, bool) or not isinstance(n_preview, int) or n_preview < 2:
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
        t_ds=plan.t_ds,
        alpha_ds_ini=plan.alpha_ds_ini,
        alpha_ht=plan.alpha_ht,
        foot=plan.foot,
    )
