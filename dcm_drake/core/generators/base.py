"""The interface shared by the three DCM trajectory generators (Sections III, IV).

A generator turns a :class:`~dcm_drake.core.preview.PreviewWindow` (computed when a
step's single support starts, Section IV-C) into the DCM reference of that step's
single support ``SS_k`` and double support ``DS_k``, each a
:class:`~dcm_drake.core.dcm_spline.DcmSpline` in the phase's own time (from 0).
The initial transfer (IT) is common: a cubic from the DCM at rest to the state the
first single support starts in.
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from dataclasses import dataclass

import numpy as np

from dcm_drake.core.dcm_spline import DcmSpline
from dcm_drake.core.preview import PreviewWindow


@dataclass(frozen=True)
class StepReference:
    """DCM reference of one step: ``single_support`` on ``[0, T_SS]`` and
    ``double_support`` on ``[0, t_ds]`` (``None`` when ``t_ds = 0``)."""

    step: int
    single_support: DcmSpline
    double_support: DcmSpline | None
    end_point: np.ndarray | None  # where the DCM comes to rest, for the plan's last step


class DcmGenerator(ABC):
    """One of ``disc`` / ``cds`` / ``ht``; stateless: all data come in the window."""

    name: str = ""
    requires_double_support: bool = False

    def __init__(self, delta_z_vrp: float, g: float):
        from dcm_drake.core.dcm import dcm_time_constant

        self.delta_z_vrp = float(delta_z_vrp)
        self.g = float(g)
        self.b = dcm_time_constant(delta_z_vrp, g)
        self.omega = 1.0 / self.b

    @abstractmethod
    def step_reference(self, window: PreviewWindow) -> StepReference:
        """The reference of ``SS_k`` and ``DS_k`` for the window of step ``k``."""

    def initial_transfer(self, window: PreviewWindow, dcm_start, duration: float) -> DcmSpline:
        """Section IV-C: from rest at ``dcm_start`` to where ``SS_1`` starts, a cubic (27)."""
        target, target_velocity = self.step_reference(window).single_support.start_state()
        return DcmSpline.cubic(dcm_start, np.zeros(3), target, target_velocity, duration, self.omega)

    # ---- shared geometry --------------------------------------------------------------------
    def centre_vrps(self, window: PreviewWindow) -> np.ndarray:
        """Eq. (19): VRPs ``delta_z_vrp`` above the foot centres, shape ``(n, 3)``."""
        return np.array([f.position for f in window.feet]) + np.array([0.0, 0.0, self.delta_z_vrp])

    def end_point(self, window: PreviewWindow) -> np.ndarray:
        """Section IV-D: the DCM comes to rest at the midpoint of the last two feet's VRPs."""
        r = self.centre_vrps(window)
        return 0.5 * (r[-2] + r[-1])

    def exp_(self, t: float) -> float:
        return math.exp(self.omega * t)


def recurse_centre(generator: DcmGenerator, window: PreviewWindow):
    """Eq. (21) backwards over the window's centre VRPs.

    Returns ``(r, xi_ini)``: ``r`` the VRPs ``(n, 3)``; ``xi_ini[i]`` the DCM at the
    switch onto ``feet[i]`` (``xi_ini[i+1] = xi_eos[i]``). The terminal is the end
    point (IV-D) for a final window, the last previewed VRP otherwise (III).
    """
    r = generator.centre_vrps(window)
    n = len(r)
    xi_ini = np.empty_like(r)
    xi_ini[n - 1] = generator.end_point(window) if window.final else r[n - 1]
    for i in range(n - 2, -1, -1):
        xi_ini[i] = r[i] + math.exp(-generator.omega * window.support_durations[i]) * (xi_ini[i + 1] - r[i])
    return r, xi_ini


def after_switch_vrp(generator: DcmGenerator, window: PreviewWindow, r: np.ndarray) -> np.ndarray:
    """The (centre) VRP that holds right after the switch onto ``feet[1]``: the end
    point if that foot is the plan's last one (the DCM is then at rest)."""
    return generator.end_point(window) if (window.final and len(r) == 2) else r[1]
