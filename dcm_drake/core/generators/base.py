"""The interface shared by the three DCM trajectory generators (Sections III, IV).

A generator turns preview windows (computed when a step's single support starts,
Section IV-C) into the DCM reference of that step's single support ``SS_k`` and
double support ``DS_k``, each a :class:`~dcm_drake.core.dcm_spline.DcmSpline` in the
phase's own time (from 0). Generators work on a
:class:`~dcm_drake.core.preview.PreviewBatch` (all steps of a plan at once, or one
window at run time). The initial transfer (IT) is common to all: a cubic (27) from
the DCM at rest to the state the first single support starts in.
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from dataclasses import dataclass

import numpy as np

from dcm_drake.core.dcm import dcm_time_constant
from dcm_drake.core.dcm_spline import DcmSpline, cubic_coefficients
from dcm_drake.core.preview import PreviewBatch, PreviewWindow
from dcm_drake.errors import InvalidInputError, require_finite


@dataclass(frozen=True)
class StepReferences:
    """References of ``B`` steps: single supports ``ss (B, 5, 3)`` of durations
    ``ss_durations (B,)``; double supports of ``P`` pieces ``ds (B, P, 5, 3)`` with
    durations ``ds_durations (P,)`` (``P = 0`` when ``t_ds = 0``); ``end_points (B, 3)``
    where the DCM comes to rest (NaN unless the window is final)."""

    steps: np.ndarray
    ss: np.ndarray
    ss_durations: np.ndarray
    ds: np.ndarray
    ds_durations: np.ndarray
    end_points: np.ndarray
    omega: float

    def single_support(self, b: int = 0) -> DcmSpline:
        return DcmSpline.from_pieces(self.ss[b][None], [self.ss_durations[b]], self.omega)

    def double_support(self, b: int = 0) -> DcmSpline | None:
        if len(self.ds_durations) == 0:
            return None
        return DcmSpline.from_pieces(self.ds[b], self.ds_durations, self.omega)


class DcmGenerator(ABC):
    """One of ``disc`` / ``cds`` / ``ht``; stateless: all data come in the windows."""

    name: str = ""
    requires_double_support: bool = False

    def __init__(self, delta_z_vrp: float, g: float, vrp_shift=None):
        self.delta_z_vrp = float(delta_z_vrp)
        self.g = float(g)
        self.b = dcm_time_constant(delta_z_vrp, g)
        self.omega = 1.0 / self.b
        # Every VRP waypoint (and the rest point) moved by vrp_shift: a sustained known
        # external force f, -b^2 f / m (eq. 10; core.external_wrench.lean_vrp_shift).
        self.vrp_shift = None if vrp_shift is None or not np.any(vrp_shift) else np.array(vrp_shift, dtype=float)
        if self.vrp_shift is not None:
            require_finite("DcmGenerator.vrp_shift", self.vrp_shift)
            if self.vrp_shift.shape != (3,):
                raise InvalidInputError("DcmGenerator.vrp_shift", "must have 3 entries [m]", self.vrp_shift.tolist())

    @abstractmethod
    def references(self, batch: PreviewBatch) -> StepReferences:
        """The references of ``SS_k`` and ``DS_k`` for every window of the batch."""

    def step_reference(self, window: PreviewWindow) -> StepReferences:
        """:meth:`references` for a single window (a batch of one)."""
        return self.references(window.as_batch())

    def initial_transfer(self, first_step: StepReferences, dcm_start, duration: float) -> DcmSpline:
        """Section IV-C: from rest at ``dcm_start`` to where ``SS_1`` starts, a cubic (27)."""
        target = first_step.single_support(0).start_state()
        coeffs = cubic_coefficients(dcm_start, np.zeros(3), target[0], target[1], duration)
        return DcmSpline.from_pieces(coeffs[None], [duration], self.omega)

    # ---- shared geometry --------------------------------------------------------------------
    def centre_vrps(self, batch: PreviewBatch) -> np.ndarray:
        """Eq. (19): VRPs ``delta_z_vrp`` above the foot centres (plus ``vrp_shift``), ``(B, n, 3)``."""
        r = batch.positions.copy()
        r[..., 2] += self.delta_z_vrp
        if self.vrp_shift is not None:
            r += self.vrp_shift
        return r

    def end_points(self, batch: PreviewBatch, r: np.ndarray) -> np.ndarray:
        """Section IV-D: the midpoint of the last two real feet's VRPs (every window)."""
        b = np.arange(batch.size)
        m = batch.n_feet
        return 0.5 * (r[b, m - 2] + r[b, m - 1])

    def decay(self, durations) -> np.ndarray:
        """``exp(-omega t)`` as a column, for broadcasting against ``(B, 3)``."""
        return np.exp(-self.omega * np.asarray(durations, dtype=float))[..., None]

    def growth(self, duration: float) -> float:
        return math.exp(self.omega * duration)


def backward_recursion(generator: DcmGenerator, r: np.ndarray, durations: np.ndarray,
                       terminal: np.ndarray) -> np.ndarray:
    """Eq. (21) over every window: ``xi[:, i]``, the DCM at the switch onto point ``i``,
    from ``xi[:, i] = r_i + exp(-omega T_i) (xi[:, i+1] - r_i)`` and ``xi[:, n-1] = terminal``.

    A zero duration passes the DCM through unchanged (the padding of final windows)."""
    xi = np.empty_like(r)
    xi[:, -1] = terminal
    decay = generator.decay(durations)
    for i in range(r.shape[1] - 2, -1, -1):
        xi[:, i] = r[:, i] + decay[:, i] * (xi[:, i + 1] - r[:, i])
    return xi


def centre_recursion(generator: DcmGenerator, batch: PreviewBatch):
    """Eq. (21) over the centre VRPs. Returns ``(r, xi_ini, end, r_next)``:
    ``xi_ini[:, i]`` is the DCM at the switch onto foot ``i`` (= ``xi_eos`` of foot
    ``i - 1``); the terminal is the end point for final windows (IV-D) and the last
    previewed VRP otherwise (III); ``r_next`` the VRP right after the switch onto
    ``feet[1]`` (the end point when that foot is the plan's last)."""
    r = generator.centre_vrps(batch)
    end = generator.end_points(batch, r)
    final = batch.final[:, None]
    terminal = np.where(final, end, r[:, -1])
    xi_ini = backward_recursion(generator, r, batch.durations, terminal)
    r_next = np.where(final & (batch.n_feet == 2)[:, None], end, r[:, 1])
    return r, xi_ini, np.where(final, end, np.nan), r_next
