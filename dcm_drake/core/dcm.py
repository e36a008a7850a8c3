"""The Divergent Component of Motion in 3-D: Sections II and V of the paper.

Plain functions on numpy arrays (SI units, world frame x forward, y left, z up).
Every function that takes state or references uses only ``+ - * /`` on its array
arguments, so it also works on numpy object arrays of ``AutoDiffXd`` (the Drake
controller system differentiates through these functions for ``Linearize``).
Scalar parameters (``delta_z_vrp``, ``g``, gains, masses) are plain floats.

Notation: ``b`` is the DCM time constant, ``omega = 1/b``.
"""

from __future__ import annotations

import math

import numpy as np

from dcm_drake.errors import InvalidInputError, require_finite

GRAVITY = 9.81
"""Default gravitational acceleration g [m/s^2] (configurable everywhere)."""


def dcm_time_constant(delta_z_vrp: float, g: float = GRAVITY) -> float:
    """``b = sqrt(delta_z_vrp / g)`` (Section II-D).

    Raises :class:`InvalidInputError` for a non-positive or non-finite
    ``delta_z_vrp`` or ``g``.
    """
    require_finite("delta_z_vrp", delta_z_vrp)
    require_finite("g", g)
    if not delta_z_vrp > 0.0:
        raise InvalidInputError("delta_z_vrp", "must be > 0 (VRP above eCMP)", delta_z_vrp)
    if not g > 0.0:
        raise InvalidInputError("g", "must be > 0", g)
    return math.sqrt(delta_z_vrp / g)


def dcm_from_com(com, com_velocity, b: float):
    """Eq. (3): ``xi = x + b xdot``."""
    return com + b * com_velocity


def com_velocity_from_dcm(com, dcm, b: float):
    """Eq. (4)/(16): ``xdot = -(x - xi) / b``, the stable CoM dynamics."""
    return (dcm - com) / b


def dcm_velocity(dcm, vrp, b: float):
    """Eq. (12)/(15): ``xi_dot = (xi - r_vrp) / b``, the unstable DCM dynamics."""
    return (dcm - vrp) / b


def vrp_offset(delta_z_vrp: float):
    """The vector ``[0, 0, delta_z_vrp]`` of eq. (11)."""
    return np.array([0.0, 0.0, delta_z_vrp])


def ecmp_to_vrp(ecmp, delta_z_vrp: float):
    """Eq. (11): ``r_vrp = r_ecmp + [0, 0, delta_z_vrp]``."""
    return ecmp + vrp_offset(delta_z_vrp)


def vrp_to_ecmp(vrp, delta_z_vrp: float):
    """Eq. (11) inverted: ``r_ecmp = r_vrp - [0, 0, delta_z_vrp]``."""
    return vrp - vrp_offset(delta_z_vrp)


def vrp_from_dcm(dcm, dcm_vel, b: float):
    """Eq. (24): ``r_vrp = xi - b xi_dot``."""
    return dcm - b * dcm_vel


def external_force_from_ecmp(com, ecmp, mass: float, b: float):
    """Eq. (10)/(17): ``F_ext = m / b^2 (x - r_ecmp)`` (with ``b^2 = delta_z_vrp/g``)."""
    return (mass / (b * b)) * (com - ecmp)


def total_force_from_vrp(com, vrp, mass: float, b: float):
    """Eq. (13)/(18): ``F = m / b^2 (x - r_vrp)`` (gravity plus external forces)."""
    return (mass / (b * b)) * (com - vrp)


def gravity_force(mass: float, g: float = GRAVITY):
    """``F_g = m [0, 0, -g]``."""
    return np.array([0.0, 0.0, -mass * g])


def dcm_tracking_vrp(dcm, dcm_desired, dcm_velocity_desired, k_xi: float, b: float):
    """Eq. (32), the DCM tracking law:
    ``r_vrp = xi + k_xi b (xi - xi_d) - b xi_dot_d``.

    Gives the closed loop ``e_dot = -k_xi e`` for ``e = xi - xi_d`` (eq. 31).
    """
    return dcm + (k_xi * b) * (dcm - dcm_desired) - b * dcm_velocity_desired


def dcm_tracking_vrp_constant(vrp_desired, dcm, dcm_desired, k_xi: float, b: float):
    """Eq. (35), (32) for a constant desired VRP:
    ``r_vrp = r_vrp,d + (1 + k_xi b) (xi - xi_d)``.

    The paper prints ``(1 + k_xi) sqrt(delta_z_vrp / g)``, which is not dimensionally
    consistent (``k_xi`` is in 1/s); inserting Remark 5's ``xi_dot_d = (xi_d - r_vrp,d)/b``
    into (32) gives ``1 + k_xi b``, used here (tests/test_dcm.py shows both).
    """
    return vrp_desired + (1.0 + k_xi * b) * (dcm - dcm_desired)


def desired_external_force(com, vrp_command, mass: float, delta_z_vrp: float, g: float = GRAVITY):
    """Eq. (34): ``F_ext,d = m g / delta_z_vrp (x - (r_vrp - [0, 0, delta_z_vrp]))``."""
    return (mass * g / delta_z_vrp) * (com - vrp_to_ecmp(vrp_command, delta_z_vrp))


def commanded_total_force(com_est, dcm_est, dcm_desired, dcm_velocity_desired, mass_est: float,
                          k_xi: float, b: float):
    """Eq. (36): the commanded total force with estimated mass, CoM and DCM,
    ``F_c = m_hat / b^2 (x_hat - xi_hat - k_xi b (xi_hat - xi_d) + b xi_dot_d)``.
    """
    return (mass_est / (b * b)) * (
        com_est - dcm_est - (k_xi * b) * (dcm_est - dcm_desired) + b * dcm_velocity_desired
    )
