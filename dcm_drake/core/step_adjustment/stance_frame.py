"""One step's adjustment problem in the stance foot's frame (origin at its sole centre, x
along its yaw): the measured DCM, the ankle's CoP offset, the nominal foothold and touchdown
time with their bounds, and the boxes the footholds must lie in."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from dcm_drake.core.step_adjustment.targets import Region


def rotation(yaw: float) -> np.ndarray:
    """The 2-D rotation by ``yaw`` (stance frame -> world, horizontal)."""
    c, s = math.cos(yaw), math.sin(yaw)
    return np.array([[c, -s], [s, c]])


INSIDE_STRICT_LIMITS = 1e-6
"""[m] how far an adjusted foothold is kept inside the plan's strict step limits
(:class:`~dcm_drake.core.footstep_plan.FootstepPlan` requires a lateral offset ``>
min_step_width``), so that a bound reached is not a plan the walk then rejects."""


@dataclass(frozen=True)
class StanceFrameStep:
    """``R``: stance frame -> world (2 x 2); ``s_xy``: the stance sole centre (world);
    ``xi``: the measured DCM; ``c``: the ankle's CoP offset; ``d = xi - c`` (so that the
    touchdown DCM is ``p(tau) = c + tau d``); ``n``: the nominal foothold; ``tau_nom``,
    ``tau_lo``, ``tau_hi``: ``exp(omega T)`` of the nominal, earliest and latest touchdown;
    ``side``: +1 when the swing foot is the left one (the lateral axis points to its side);
    ``lat_min``: the least lateral distance between the soles; ``L``, ``W``: the plan's
    step length and width limits; ``z_s``: the stance sole's height. All in the stance
    frame, except ``s_xy`` and ``z_s``."""

    R: np.ndarray
    s_xy: np.ndarray
    xi: np.ndarray
    c: np.ndarray
    d: np.ndarray
    n: np.ndarray
    tau_nom: float
    tau_lo: float
    tau_hi: float
    side: float
    lat_min: float
    L: float
    W: float
    z_s: float

    def to_world(self, u: np.ndarray) -> np.ndarray:
        return self.R @ u + self.s_xy

    def to_local(self, w: np.ndarray) -> np.ndarray:
        return self.R.T @ (np.asarray(w, float)[:2] - self.s_xy)

    def region_box(self, region: Region) -> Box:
        """An axis-aligned box of this frame inside the (world axis-aligned) region."""
        centre = np.array([0.5 * (region.x_min + region.x_max), 0.5 * (region.y_min + region.y_max)])
        h = np.array([0.5 * (region.x_max - region.x_min), 0.5 * (region.y_max - region.y_min)])
        cth, sth = abs(self.R[0, 0]), abs(self.R[1, 0])
        if sth < 1e-12 or cth < 1e-12:  # aligned (0 or 90 degrees)
            hl = h if sth < 1e-12 else h[::-1]
        else:  # the largest box of the region's proportions that fits once rotated
            k = min(h[0] / (cth * h[0] + sth * h[1]), h[1] / (sth * h[0] + cth * h[1]))
            hl = k * h
        cl = self.to_local(centre)
        return Box(cl - hl, cl + hl)


@dataclass(frozen=True)
class Box:
    """The axis-aligned box ``lo <= x <= hi`` of the stance frame (2-D; bounds may be infinite)."""

    lo: np.ndarray
    hi: np.ndarray

    @property
    def empty(self) -> bool:
        return bool(np.any(self.lo > self.hi))

    def intersect(self, other: Box) -> Box:
        return Box(np.maximum(self.lo, other.lo), np.minimum(self.hi, other.hi))

    def clip_to(self, region: Region, frame: StanceFrameStep) -> Box | None:
        """This box intersected with ``region`` (the floor: the box itself), or ``None`` if
        nothing is left."""
        box = self.intersect(frame.region_box(region)) if not region.floor else Box(self.lo.copy(), self.hi.copy())
        return None if box.empty else box
