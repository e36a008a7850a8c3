"""Swing-foot trajectories: liftoff to touchdown, flat foot, zero velocity and
acceleration at both ends, an apex height above the higher of the two footholds.

With ``u = (t - t_liftoff) / duration`` in [0, 1]:

* horizontal position and yaw follow the quintic ``s(u) = 10u^3 - 15u^4 + 6u^5`` over
  the middle part ``[delay, 1 - delay]`` of the swing (the foot first lifts, then
  travels, then sets down: it clears tread edges when stepping up or down);
* height ``z(u) = z0 + (z1 - z0) s(u) + h * 64 u^3 (1 - u)^3`` with
  ``h = max(z0, z1, z_obstacle) + clearance - (z0 + z1) / 2``, so that the apex lies
  ``clearance`` above the higher foothold and above ``obstacle_height``, the highest
  ground the foot passes over (e.g. the tread of the stance foot on stairs)
  (``64 u^3 (1-u)^3`` peaks at 1 for ``u = 1/2``).

All pieces have zero first and second derivatives at liftoff and touchdown.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from dcm_drake.errors import InvalidInputError, require_finite, require_positive


def quintic(u: float) -> tuple[float, float, float]:
    """``s, ds/du, d2s/du2`` of the minimum-jerk blend on [0, 1] (clamped outside)."""
    if u <= 0.0:
        return 0.0, 0.0, 0.0
    if u >= 1.0:
        return 1.0, 0.0, 0.0
    u2, u3 = u * u, u * u * u
    return (10 * u3 - 15 * u3 * u + 6 * u3 * u2, 30 * u2 - 60 * u3 + 30 * u2 * u2,
            60 * u - 180 * u2 + 120 * u3)


def bump(u: float) -> tuple[float, float, float]:
    """``64 u^3 (1-u)^3`` and its derivatives (0 outside [0, 1])."""
    if u <= 0.0 or u >= 1.0:
        return 0.0, 0.0, 0.0
    a, b = u, 1.0 - u
    return (64 * a**3 * b**3, 64 * (3 * a**2 * b**3 - 3 * a**3 * b**2),
            64 * (6 * a * b**3 - 18 * a**2 * b**2 + 6 * a**3 * b))


@dataclass(frozen=True)
class SwingSample:
    position: np.ndarray
    velocity: np.ndarray
    acceleration: np.ndarray
    yaw: float
    yaw_rate: float
    yaw_acceleration: float


@dataclass(frozen=True)
class SwingTrajectory:
    """From ``start`` to ``end`` (sole positions, m) and yaws, over ``duration`` s from ``t_liftoff``."""

    start: np.ndarray
    end: np.ndarray
    start_yaw: float
    end_yaw: float
    t_liftoff: float
    duration: float
    clearance: float = 0.08
    horizontal_delay: float = 0.1
    obstacle_height: float = -math.inf

    def __post_init__(self):
        object.__setattr__(self, "start", np.asarray(self.start, dtype=float).reshape(3))
        object.__setattr__(self, "end", np.asarray(self.end, dtype=float).reshape(3))
        require_finite("SwingTrajectory.start", self.start)
        require_finite("SwingTrajectory.end", self.end)
        require_positive("SwingTrajectory.duration", self.duration)
        require_finite("SwingTrajectory.clearance", self.clearance)
        if self.clearance < 0:
            raise InvalidInputError("SwingTrajectory.clearance", "must be >= 0 m", self.clearance)
        if not 0.0 <= self.horizontal_delay < 0.5:
            raise InvalidInputError("SwingTrajectory.horizontal_delay", "must lie in [0, 0.5)",
                                    self.horizontal_delay)

    @property
    def apex_offset(self) -> float:
        top = max(self.start[2], self.end[2], self.obstacle_height)
        return top + self.clearance - 0.5 * (self.start[2] + self.end[2])

    def evaluate(self, t: float) -> SwingSample:
        T = self.duration
        u = (t - self.t_liftoff) / T
        d = self.horizontal_delay
        span = 1.0 - 2.0 * d
        s, ds, dds = quintic((u - d) / span)
        ds, dds = ds / (span * T), dds / (span * T) ** 2
        sz, dsz, ddsz = quintic(u)
        bz, dbz, ddbz = bump(u)
        dsz, ddsz, dbz, ddbz = dsz / T, ddsz / T**2, dbz / T, ddbz / T**2
        delta = self.end - self.start
        h = self.apex_offset
        position = np.array([self.start[0] + delta[0] * s, self.start[1] + delta[1] * s,
                             self.start[2] + delta[2] * sz + h * bz])
        velocity = np.array([delta[0] * ds, delta[1] * ds, delta[2] * dsz + h * dbz])
        acceleration = np.array([delta[0] * dds, delta[1] * dds, delta[2] * ddsz + h * ddbz])
        dyaw = math.remainder(self.end_yaw - self.start_yaw, 2 * math.pi)
        return SwingSample(position, velocity, acceleration, self.start_yaw + dyaw * s, dyaw * ds, dyaw * dds)
