"""The DCM reference of a whole walk, exactly as the walking state machine would see it.

:func:`plan_dcm_trajectory` runs a generator over a footstep plan the way the
Drake systems do at run time: at the start of every single support the preview
window is refreshed and the step's reference computed (Section IV-C); the initial
transfer moves the DCM from rest between the feet to where the first single support
starts; after the last double support the DCM rests at the end point. The CoM is the
closed-form solution of (16) from the given initial CoM, never integrated numerically.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from dcm_drake.core.dcm import GRAVITY
from dcm_drake.core.dcm_spline import DcmSpline, exponential_coefficients
from dcm_drake.core.footstep_plan import FootstepPlan, Side
from dcm_drake.core.generators import DcmGenerator, make_generator
from dcm_drake.core.preview import DEFAULT_PREVIEW, check_preview, preview_batch
from dcm_drake.core.walking_phases import Phase, PhaseInterval, PhaseSchedule, phase_schedule, stance_side
from dcm_drake.errors import InvalidInputError, require_finite


@dataclass(frozen=True)
class DcmSample:
    """The reference at one instant."""

    t: float
    phase: Phase
    step: int
    support: Side | None  # the single support foot, None when both feet support
    dcm: np.ndarray
    dcm_velocity: np.ndarray
    vrp: np.ndarray
    ecmp: np.ndarray
    com: np.ndarray
    com_velocity: np.ndarray


def stance_dcm(plan: FootstepPlan, delta_z_vrp: float) -> np.ndarray:
    """The DCM at rest ``delta_z_vrp`` above the midpoint of the initial feet."""
    return 0.5 * (plan.initial_left.position + plan.initial_right.position) + np.array([0, 0, delta_z_vrp])


def check_generator_for_plan(generator: DcmGenerator, plan: FootstepPlan) -> None:
    if generator.requires_double_support and not plan.t_ds > 0.0:
        raise InvalidInputError("FootstepPlan.t_ds", f"must be > 0 s for the '{generator.name}' generator "
                                "(use 'disc' for instantaneous support switches)", plan.t_ds)


class DcmTrajectory:
    """Whole-walk reference: DCM, VRP, eCMP, CoM, phase and support at any time."""

    def __init__(self, plan: FootstepPlan, generator: DcmGenerator, n_preview: int | None,
                 dcm_start: np.ndarray, com_start: np.ndarray, t_start: float):
        self.plan = plan
        self.generator = generator
        self.n_preview = n_preview
        self.t_start = float(t_start)
        self.schedule: PhaseSchedule = phase_schedule(plan, t_start)
        refs = generator.references(preview_batch(plan, n_preview))
        # Pieces in time order: IT, then per step SS_k and the pieces of DS_k, then rest.
        N, P = plan.n_steps, len(refs.ds_durations)
        per_step = np.concatenate([refs.ss[:, None], refs.ds], axis=1).reshape(-1, 5, 3)
        durations = np.concatenate([refs.ss_durations[:, None], np.broadcast_to(refs.ds_durations, (N, P))],
                                   axis=1).ravel()
        pieces, piece_durations = [per_step], [durations]
        if plan.t_initial_transfer > 0.0:
            it = generator.initial_transfer(refs, dcm_start, plan.t_initial_transfer)
            pieces.insert(0, it.coeffs)
            piece_durations.insert(0, [plan.t_initial_transfer])
        self.end_point = refs.end_points[-1]
        pieces.append(exponential_coefficients(self.end_point, self.end_point)[None])
        piece_durations.append([math.inf])
        self.spline = DcmSpline.from_pieces(np.concatenate(pieces), np.concatenate(piece_durations),
                                            generator.omega, self.t_start)
        self.dcm_start = np.asarray(dcm_start, dtype=float)
        self.com_start = np.asarray(com_start, dtype=float)
        self._com_K = self.spline.com_coefficients(self.com_start)

    @property
    def walk_end_time(self) -> float:
        """When the DCM reference comes to rest (start of the final stance)."""
        return float(self.schedule.t_starts[-1])

    @property
    def b(self) -> float:
        return self.generator.b

    def phase_at(self, t: float) -> PhaseInterval:
        if t < self.t_start:
            return PhaseInterval(Phase.STANCE, 0, -math.inf, math.inf)
        return self.schedule[self.schedule.index_at(t)]

    def evaluate(self, t: float) -> DcmSample:
        interval = self.phase_at(t)
        com, com_vel = self.spline.sample_com([max(t, self.t_start)], self.com_start, self._com_K)
        if t < self.t_start:
            dcm, dcm_vel = self.dcm_start.copy(), np.zeros(3)
        else:
            dcm, dcm_vel = self.spline.evaluate(t)
        vrp = dcm - self.b * dcm_vel
        ecmp = vrp - np.array([0.0, 0.0, self.generator.delta_z_vrp])
        return DcmSample(t, interval.phase, interval.step, stance_side(self.plan, interval.phase, interval.step),
                         dcm, dcm_vel, vrp, ecmp, com[0], com_vel[0])

    def sample(self, times) -> dict[str, np.ndarray]:
        """Arrays over ``times`` (sorted, >= t_start): ``t, phase, step, dcm, dcm_velocity,
        vrp, ecmp, com, com_velocity``. At a support switch the right-sided value is taken."""
        times = np.asarray(times, dtype=float)
        dcm, dcm_vel = self.spline.sample(times)
        com, com_vel = self.spline.sample_com(times, self.com_start, self._com_K)
        vrp = dcm - self.b * dcm_vel
        idx = np.clip(np.searchsorted(self.schedule.t_starts, times, side="right") - 1, 0, len(self.schedule) - 1)
        return {
            "t": times,
            "phase": self.schedule.phases[idx],
            "step": self.schedule.steps[idx],
            "dcm": dcm,
            "dcm_velocity": dcm_vel,
            "vrp": vrp,
            "ecmp": vrp - np.array([0.0, 0.0, self.generator.delta_z_vrp]),
            "com": com,
            "com_velocity": com_vel,
        }

    def one_sided_limits(self, t: float) -> tuple[DcmSample, DcmSample]:
        """Left and right limits at ``t`` (e.g. at a VRP jump), from the adjacent pieces."""
        left = self._evaluate_piece_limit(t, side="left")
        right = self._evaluate_piece_limit(t, side="right")
        return left, right

    def _evaluate_piece_limit(self, t: float, side: str) -> DcmSample:
        s = self.spline
        i = s.piece_index(t) if side == "right" else max(int(np.searchsorted(s.breaks, t, side="left")) - 1, 0)
        dcm, dcm_vel = s.evaluate_piece(i, t - s.breaks[i])
        com, com_vel = s.sample_com([t], self.com_start, self._com_K)
        vrp = dcm - self.b * dcm_vel
        interval = self.phase_at(t if side == "right" else np.nextafter(t, -math.inf))
        return DcmSample(t, interval.phase, interval.step, stance_side(self.plan, interval.phase, interval.step),
                         dcm, dcm_vel, vrp, vrp - np.array([0, 0, self.generator.delta_z_vrp]), com[0], com_vel[0])


def plan_dcm_trajectory(plan: FootstepPlan, generator: str | DcmGenerator = "cds", *,
                        delta_z_vrp: float = 0.8, g: float = GRAVITY,
                        n_preview: int | None = DEFAULT_PREVIEW, dcm_start=None, com_start=None,
                        t_start: float = 0.0) -> DcmTrajectory:
    """The reference of ``plan`` with generator ``disc``, ``cds`` or ``ht``.

    ``n_preview``: footholds in the preview window, the support foot included
    (``None``: all steps). ``dcm_start`` defaults to :func:`stance_dcm`; ``com_start``
    to ``dcm_start`` (the robot at rest).
    """
    if isinstance(generator, str):
        generator = make_generator(generator, delta_z_vrp, g)
    check_generator_for_plan(generator, plan)
    check_preview(n_preview)
    dcm_start = stance_dcm(plan, generator.delta_z_vrp) if dcm_start is None else np.asarray(dcm_start, float)
    com_start = dcm_start if com_start is None else np.asarray(com_start, float)
    require_finite("dcm_start", dcm_start)
    require_finite("com_start", com_start)
    return DcmTrajectory(plan, generator, n_preview, dcm_start, com_start, t_start)
