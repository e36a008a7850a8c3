"""Swing-foot trajectories: liftoff to touchdown, flat foot, zero velocity and
acceleration at both ends, lifted above the highest ground the foot passes over.

With ``u = (t - t_liftoff) / duration`` in [0, 1] the foot is *lifted, carried and
set down* with overlapping minimum-jerk blends ``s(u) = 10u^3 - 15u^4 + 6u^5``:

* height: from ``z0`` up to ``z_top = max(z0, z1, obstacle_height) + clearance`` over
  ``u in [0, lift]``, held, then down to ``z1`` over ``[1 - lift, 1]``;
* horizontal position and yaw: over ``[travel_start, travel_end]``.

With the defaults (``lift = 0.35``, travel over ``[0.15, 0.80]``) the foot is at 97 %
of its lift when it has travelled 7 % of the way, and at 95 % of the way before it has
come down 1 % of its descent: a toe a few centimetres from a riser clears the tread
edge when stepping up, and a heel the tread it leaves when stepping down.
``obstacle_height`` is the highest ground under the path (e.g. the tread of the stance
foot on stairs). Every blend has zero first and second
derivatives at its ends, so the foot leaves and lands with zero velocity and
acceleration.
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


@dataclass(frozen=True)
class SwingSample:
    position: np.ndarray
    velocity: np.ndarray
    acceleration: np.ndarray
    yaw: float
    yaw_rate: float
    yaw_acceleration: float
    rotation: np.ndarray  # desired R_WS
    angular_velocity: np.ndarray  # world frame
    angular_acceleration: np.ndarray


def rpy_rotation(roll: float, pitch: float, yaw: float) -> np.ndarray:
    """``Rz(yaw) Ry(pitch) Rx(roll)``: ``RollPitchYaw(roll, pitch, yaw).ToRotationMatrix()`` of
    Drake, in numpy (the core has no Drake types; the tests compare the two)."""
    cr, sr, cp, sp, cy, sy = (math.cos(roll), math.sin(roll), math.cos(pitch), math.sin(pitch),
                              math.cos(yaw), math.sin(yaw))
    return np.array([[cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
                     [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
                     [-sp, cp * sr, cp * cr]])


def rpy_angular_velocity(roll: float, pitch: float, yaw: float, rates) -> np.ndarray:
    """World-frame angular velocity of ``rpy_rotation`` for RPY rates ``(roll', pitch', yaw')``:
    Drake's ``RollPitchYaw.CalcAngularVelocityInParentFromRpyDt``."""
    dr, dp, dy = rates
    cy, sy, cp, sp = math.cos(yaw), math.sin(yaw), math.cos(pitch), math.sin(pitch)
    return np.array([cy * cp * dr - sy * dp, sy * cp * dr + cy * dp, -sp * dr + dy])


@dataclass(frozen=True)
class SwingTrajectory:
    """From ``start`` to ``end`` (sole positions, m) and yaws, over ``duration`` s from ``t_liftoff``."""

    start: np.ndarray
    end: np.ndarray
    start_yaw: float
    end_yaw: float
    t_liftoff: float
    duration: float
    clearance: float = 0.06
    travel_start: float = 0.15
    obstacle_height: float = -math.inf
    lift: float = 0.35
    travel_end: float = 0.80
    start_roll: float = 0.0  # the sole's roll and pitch at liftoff (e.g. after toe-off),
    start_pitch: float = 0.0  # blended to a flat foot while the foot is lifted

    def __post_init__(self):
        object.__setattr__(self, "start", np.asarray(self.start, dtype=float).reshape(3))
        object.__setattr__(self, "end", np.asarray(self.end, dtype=float).reshape(3))
        require_finite("SwingTrajectory.start", self.start)
        require_finite("SwingTrajectory.end", self.end)
        require_positive("SwingTrajectory.duration", self.duration)
        require_finite("SwingTrajectory.clearance", self.clearance)
        if self.clearance < 0:
            raise InvalidInputError("SwingTrajectory.clearance", "must be >= 0 m", self.clearance)
        if not 0.0 <= self.travel_start < self.travel_end <= 1.0:
            raise InvalidInputError("SwingTrajectory.travel_start",
                                    f"need 0 <= travel_start < travel_end = {self.travel_end:g} <= 1",
                                    self.travel_start)
        if not 0.0 < self.lift <= 0.5:
            raise InvalidInputError("SwingTrajectory.lift", "must lie in (0, 0.5]", self.lift)

    @property
    def top(self) -> float:
        """Height of the sole while it is carried."""
        return max(self.start[2], self.end[2], self.obstacle_height) + self.clearance

    def evaluate(self, t: float) -> SwingSample:
        T = self.duration
        u = (t - self.t_liftoff) / T
        d, lift = self.travel_start, self.lift
        span = self.travel_end - d
        s, ds, dds = quintic((u - d) / span)
        ds, dds = ds / (span * T), dds / (span * T) ** 2
        up, dup, ddup = quintic(u / lift)
        down, ddown, dddown = quintic((u - (1.0 - lift)) / lift)
        top = self.top
        rise, fall = top - self.start[2], top - self.end[2]
        z = self.start[2] + rise * up - fall * down
        dz = (rise * dup - fall * ddown) / (lift * T)
        ddz = (rise * ddup - fall * dddown) / (lift * T) ** 2
        delta = self.end - self.start
        position = np.array([self.start[0] + delta[0] * s, self.start[1] + delta[1] * s, z])
        velocity = np.array([delta[0] * ds, delta[1] * ds, dz])
        acceleration = np.array([delta[0] * dds, delta[1] * dds, ddz])
        dyaw = math.remainder(self.end_yaw - self.start_yaw, 2 * math.pi)
        yaw, yaw_rate, yaw_acc = self.start_yaw + dyaw * s, dyaw * ds, dyaw * dds
        rotation, omega, alpha = self._orientation(u, up, dup / (lift * T), ddup / (lift * T) ** 2, yaw, yaw_rate,
                                                   yaw_acc)
        return SwingSample(position, velocity, acceleration, yaw, yaw_rate, yaw_acc, rotation, omega, alpha)

    def _orientation(self, u, up, dup, ddup, yaw, yaw_rate, yaw_acc):
        """Roll and pitch blended from their liftoff values to zero with the lift, yaw as
        the horizontal motion; angular velocity exact, angular acceleration too (the
        derivative of :func:`rpy_angular_velocity`)."""
        r0, p0 = self.start_roll, self.start_pitch
        roll, pitch = r0 * (1.0 - up), p0 * (1.0 - up)
        rates = (-r0 * dup, -p0 * dup, yaw_rate)
        accs = (-r0 * ddup, -p0 * ddup, yaw_acc)
        rotation = rpy_rotation(roll, pitch, yaw)
        omega = rpy_angular_velocity(roll, pitch, yaw, rates)
        # d/dt of rpy_angular_velocity: the E(rpy) rpy_ddot term plus dE/dt rpy_dot.
        dr, dp, dy = rates
        cy, sy, cp, sp = math.cos(yaw), math.sin(yaw), math.cos(pitch), math.sin(pitch)
        alpha = rpy_angular_velocity(roll, pitch, yaw, accs) + np.array([
            -sy * dy * cp * dr - cy * sp * dp * dr - cy * dy * dp,
            cy * dy * cp * dr - sy * sp * dp * dr - sy * dy * dp,
            -cp * dp * dr])
        return rotation, omega, alpha
