"""External wrenches on the robot (Sec. II, eqs. 6-11; Sec. VI, eqs. 41-43): pure numpy.

A wrench is the 6-vector ``[moment (3), force (3)]`` in the world frame, the moment taken
about the robot's CoM (Drake's SpatialForce order), as the ``external_wrench_estimate``
interface has it.

* A known force ``f`` at a point ``p`` of the robot: :func:`wrench_about_com`.
* Where it moves the eCMP the feet must realise: the eCMP of eq. (10) encodes the sum of
  *all* external forces, ``F_ext = m / b^2 (x - r_ecmp)``; with ``f_known`` among them the
  contact forces ``F_ext - f_known`` have the eCMP ``r_ecmp + b^2 f_known / m``
  (:func:`contact_ecmp`); the VRP (11), which encodes the total force, does not move.
* The momentum-based observer: the centroidal momentum ``h = [L_G; P]`` obeys
  ``h_dot = W_gravity + W_contact + W_ext`` (moments about the CoM ``G``); the estimate
  ``r = K (h - h_0 - integral(W_gravity + W_contact + r) dt)`` follows the true external
  wrench through the first-order lag ``r_dot = K (W_ext - r)`` (bandwidth ``K`` [rad/s],
  time constant ``1 / K``), without differentiating the measured momentum
  (:func:`observer_step` is its exact discrete form at the control period).
"""

from __future__ import annotations

import math

import numpy as np

from dcm_drake.errors import InvalidInputError, require_finite, require_positive


def cross(a, b) -> np.ndarray:
    a0, a1, a2 = a
    b0, b1, b2 = b
    return np.array([a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0])


def wrench_about_com(force, point, com) -> np.ndarray:
    """The wrench ``[(p - x) x f, f]`` of a force ``f`` acting at ``p``, about the CoM ``x``."""
    f = np.asarray(force, dtype=float)
    return np.concatenate([cross(np.asarray(point, dtype=float) - np.asarray(com, dtype=float), f), f])


def shift_wrench(wrench, from_point, to_point) -> np.ndarray:
    """The same wrench about ``to_point``: moment ``+ (from - to) x f``."""
    w = np.asarray(wrench, dtype=float)
    moved = w.copy()
    moved[:3] += cross(np.asarray(from_point, dtype=float) - np.asarray(to_point, dtype=float), w[3:])
    return moved


def contact_ecmp(ecmp, force_known, mass: float, b: float) -> np.ndarray:
    """The eCMP of the contact forces when ``force_known`` is one of the external forces:
    eq. (10) for the sum, ``F_ext = m / b^2 (x - r_ecmp)``, minus ``force_known``, is
    ``m / b^2 (x - (r_ecmp + b^2 force_known / m))``."""
    return np.asarray(ecmp, dtype=float) + (b * b / mass) * np.asarray(force_known, dtype=float)


def force_line_point(com, point, force) -> tuple[float, float]:
    """``(x, y)`` where the line through the CoM ``x`` along ``force`` meets the height of
    ``point``: ``x - (x_z - p_z) / f_z f`` (``point``'s own if ``f_z <= 0``). For the
    desired force (34) and the nominal eCMP's height this is the commanded eCMP (to the
    commanded eCMP's height difference, (1 + k_xi b) e_z). Python floats: the control tick."""
    x0, x1, x2 = np.asarray(com, dtype=float).tolist()
    f0, f1, f2 = np.asarray(force, dtype=float).tolist()
    p0, p1, p2 = np.asarray(point, dtype=float).tolist()
    if not f2 > 0.0:
        return p0, p1
    k = (x2 - p2) / f2
    return x0 - k * f0, x1 - k * f1


def contact_force_ecmp(com, ecmp, force_desired, force_known) -> np.ndarray:
    """Where the contact forces' line of action meets the height of ``ecmp``: the desired
    external force ``force_desired`` (34) acts along ``x - ecmp`` through the CoM ``x``; of
    it the contacts carry ``F_c = force_desired - force_known``, along the line
    ``x - s F_c``, which meets ``z = ecmp_z`` at ``x - (x_z - ecmp_z) / F_c,z F_c``. For a
    horizontal ``force_known`` this is :func:`contact_ecmp` (``+ b^2 f / m``, eq. 10); for
    ``force_known = 0`` it is ``ecmp``. Needs ``F_c,z > 0`` (the feet push); otherwise
    ``ecmp`` is returned."""
    x = np.asarray(com, dtype=float)
    e = np.asarray(ecmp, dtype=float)
    fc = np.asarray(force_desired, dtype=float) - np.asarray(force_known, dtype=float)
    if not fc[2] > 0.0:
        return e.copy()
    return x - ((x[2] - e[2]) / fc[2]) * fc


def lean_vrp_shift(force_known, mass: float, b: float) -> np.ndarray:
    """Where a sustained known force moves the VRP waypoints (eqs. 10, 11): the feet's eCMP
    stays on the planned foot point ``r_c`` when the eCMP of the sum of the external forces
    is ``r_c - b^2 f / m``, so the VRPs (and the DCM plan, which is affine in them with
    weights summing to one) shift by ``-b^2 f / m``. Horizontal only: a vertical part
    would change the planned CoM height by ``b^2 f_z / m`` (the feet carry it through the
    wrench balance instead)."""
    f = np.asarray(force_known, dtype=float)
    k = -(b * b) / mass
    return np.array([k * f[0], k * f[1], 0.0])


def lean_step(shift, rate, target, time_constant: float, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """One period ``dt`` of the critically damped second-order filter that moves the plan's
    VRP shift ``s`` towards ``target``: ``s'' = (target - s) / T^2 - 2 s' / T``, exact for a
    target held over the period. Starting at rest, the lean's own VRP term ``s - b s'``
    never pushes the feet's eCMP far past the force's shift (at ``T = 0.5 s``,
    ``b = 0.29 s``: at most 1.09 times ``b^2 f / m``, against ``1 + b / T`` for a
    first-order filter and an impulse for a jump). Returns ``(s, s')`` after ``dt``."""
    w = 1.0 / time_constant
    e = np.asarray(shift, dtype=float) - np.asarray(target, dtype=float)
    v = np.asarray(rate, dtype=float)
    decay = math.exp(-w * dt)
    e_new = decay * ((1.0 + w * dt) * e + dt * v)
    v_new = decay * (-w * w * dt * e + (1.0 - w * dt) * v)
    return np.asarray(target, dtype=float) + e_new, v_new


def foot_wrenches_about_com(foot_wrenches, sole_rotations, sole_positions, com) -> np.ndarray:
    """The sum of the measured foot wrenches (``foot_wrenches`` (12): each foot's
    ``[tau, f]`` in its sole frame about the sole origin) as one world wrench about ``com``."""
    w = np.asarray(foot_wrenches, dtype=float).reshape(2, 6)
    total = np.zeros(6)
    for k in range(2):
        R = np.asarray(sole_rotations[k])
        if not w[k].any():  # a foot in the air
            continue
        f = R @ w[k, 3:]
        total[:3] += R @ w[k, :3] + cross(np.asarray(sole_positions[k]) - np.asarray(com), f)
        total[3:] += f
    return total


def observer_step(predicted, estimate, momentum, applied, gain: float, dt: float):
    """One tick of the momentum observer: ``predicted`` (6) is ``h_0 + integral(W_applied +
    r) dt`` so far, ``estimate`` the last estimate ``r``, ``momentum`` the measured ``h``
    now, ``applied`` the known wrench that acted over the last period (gravity plus the
    measured contact wrenches, about the CoM). Returns ``(predicted, estimate)`` now:
    ``predicted + dt (applied + r)`` and ``K (h - predicted)``. Its error ``e = W_ext - r``
    for a constant ``W_ext`` decays as ``(1 - K dt)^k``."""
    predicted = np.asarray(predicted, dtype=float) + dt * (np.asarray(applied, dtype=float) + estimate)
    return predicted, gain * (np.asarray(momentum, dtype=float) - predicted)


def check_bandwidth(name: str, gain: float, dt: float) -> float:
    """A bandwidth ``K`` [rad/s] the discrete observer can run at period ``dt``: ``0 < K dt < 1``."""
    require_positive(name, gain)
    if not gain * dt < 1.0:
        raise InvalidInputError(name, f"must be < 1 / control_period = {1.0 / dt:g} rad/s (a stable discrete "
                                "observer)", gain)
    return float(gain)


def settling_time(gain: float, fraction: float = 0.02) -> float:
    """[s] The time the observer's estimate of a step in the wrench takes to come within
    ``fraction`` of it: ``ln(1 / fraction) / K`` (3.9 time constants for 2 %)."""
    require_finite("fraction", fraction)
    return math.log(1.0 / fraction) / gain
