"""The prismatic inverted pendulum (PIP) of Section VIII-A: point mass, two massless
point feet, leg forces only along the line CoM -> foot (Figs. 13-16).

Pure numpy, no Drake. Everything the PIP plant and the step adjuster compute lives here:

- :func:`project_ecmp`: eq. (55), the best feasible eCMP on the line CoM -> stance
  foot, with the unilateral rule (a desired eCMP "above" the CoM, i.e. a pulling leg,
  is projected onto the CoM itself: zero leg force, free fall);
- :func:`project_ecmp_to_cone`: the same least-squares projection onto the cone of
  several pushing legs (the final stance on two point feet; one foot gives (55));
- :func:`leg_force`: eq. (17) for the feasible eCMP;
- :func:`ideal_vrp`: eq. (21) solved for the VRP that takes the DCM from
  ``xi_ini,2,est`` to ``xi_eos,2,d`` in one step;
- :func:`intersect_ray_with_height_field`: the first crossing of a ray with a ground
  surface ``z = h(x, y)`` (marching bracket + bisection);
- :func:`adjust_foothold`: the step adjustment of Fig. 13 (ideal VRP, ideal eCMP, the
  line from ``x_ini,2,est`` through it intersected with the ground);
- :class:`GaussianHills`: a smooth height field (the terrain of ``models/terrain``);
- :func:`ground_clearance`, :func:`ground_distance`: for the fall check.
"""

from __future__ import annotations

import dataclasses
import itertools
import math
from dataclasses import dataclass
from typing import Callable, Sequence

import numpy as np

from dcm_drake.core.bisection import bisect
from dcm_drake.core.dcm import GRAVITY, dcm_time_constant
from dcm_drake.core.footstep_plan import Foothold
from dcm_drake.core.generators.base import DcmGenerator, centre_recursion
from dcm_drake.core.preview import PreviewWindow
from dcm_drake.errors import InvalidInputError, require_positive

HeightFunction = Callable[[np.ndarray, np.ndarray], np.ndarray]
"""``h(x, y) -> z`` on numpy arrays (broadcasting), or on floats."""

E_Z = np.array([0.0, 0.0, 1.0])


# ---- eq. (55) and the unilateral rule ----------------------------------------------------------
def project_ecmp(com, ecmp_command, foot) -> np.ndarray:
    """Eq. (55) with the unilateral rule: the best feasible eCMP for a point foot.

    ``r_ecmp,f = x + u u^T (r_ecmp,c - x)`` with ``u`` the unit vector from the CoM
    ``x`` to the point foot. The leg can only push (``F_ext = m g / dz (x - r_ecmp,f)``
    must point from the foot towards the CoM), so a commanded eCMP whose component
    along ``u`` is negative ("above" the CoM) is projected onto the CoM itself: zero
    leg force, free fall. A foot at the CoM (no leg direction) also gives zero force.
    """
    com = np.asarray(com, dtype=float)
    d = np.asarray(foot, dtype=float) - com
    n = math.sqrt(float(d @ d))
    if n == 0.0:
        return com.copy()
    u = d / n
    a = float(u @ (np.asarray(ecmp_command, dtype=float) - com))
    return com + max(a, 0.0) * u


def project_ecmp_to_cone(com, ecmp_command, feet) -> np.ndarray:
    """The feasible eCMP for several pushing point feet (least squares, unilateral).

    Feasible eCMPs are ``x + sum_i a_i u_i`` with ``u_i`` the unit vectors CoM -> foot
    ``i`` and ``a_i >= 0`` (every leg pushes); this returns the one closest to the
    commanded eCMP (a non-negative least-squares problem over at most a few legs,
    solved by enumerating the active sets). With one foot it is exactly
    :func:`project_ecmp` (eq. 55 and the unilateral rule).
    """
    com = np.asarray(com, dtype=float)
    feet = np.atleast_2d(np.asarray(feet, dtype=float))
    target = np.asarray(ecmp_command, dtype=float) - com
    dirs = []
    for f in feet:
        d = f - com
        n = math.sqrt(float(d @ d))
        if n > 0.0:
            dirs.append(d / n)
    if not dirs:
        return com.copy()
    U = np.array(dirs).T  # (3, n)
    best, best_cost = np.zeros(3), float(target @ target)
    for r in range(1, U.shape[1] + 1):
        for subset in itertools.combinations(range(U.shape[1]), r):
            A = U[:, subset]
            a, *_ = np.linalg.lstsq(A, target, rcond=None)
            if np.any(a < 0.0):
                continue
            v = A @ a
            cost = float((target - v) @ (target - v))
            if cost < best_cost - 1e-15:
                best, best_cost = v, cost
    return com + best


def leg_force(com, ecmp_feasible, mass: float, delta_z_vrp: float, g: float = GRAVITY) -> np.ndarray:
    """Eq. (17) for the feasible eCMP: ``F_leg = m g / dz (x - r_ecmp,f)`` (= ``m / b^2 (x - r_ecmp,f)``)."""
    return (mass * g / delta_z_vrp) * (np.asarray(com, float) - np.asarray(ecmp_feasible, float))


# ---- eq. (21) reordered ----------------------------------------------------------------------
def ideal_vrp(dcm_ini, dcm_eos, t_step: float, b: float) -> np.ndarray:
    """The constant VRP that moves the DCM from ``dcm_ini`` to ``dcm_eos`` in ``t_step``.

    Eq. (21), ``xi_eos = r + e^{t/b} (xi_ini - r)``, solved for ``r``:
    ``r = (xi_eos - e^{t/b} xi_ini) / (1 - e^{t/b})``.
    """
    require_positive("ideal_vrp.t_step", t_step)
    require_positive("ideal_vrp.b", b)
    e = math.exp(t_step / b)
    return (np.asarray(dcm_eos, float) - e * np.asarray(dcm_ini, float)) / (1.0 - e)


def surface_point(height: HeightFunction, x: float, y: float) -> np.ndarray:
    return np.array([x, y, float(height(x, y))])


def intersect_ray_with_height_field(height: HeightFunction, origin, through, *, max_distance: float = 20.0,
                                    march_step: float = 0.02, tol: float = 1e-12) -> np.ndarray | None:
    """The first point where the ray from ``origin`` through ``through`` meets ``z = h(x, y)``.

    ``origin`` must lie above the ground. The ray is marched in steps of
    ``march_step`` (arc length, m) until the signed height ``z - h(x, y)`` changes
    sign, which brackets the first crossing; bisection then narrows the bracket to
    ``tol``. Returns ``None`` if the ray does not reach the ground within
    ``max_distance`` (e.g. it points upwards), or if ``origin`` is not above ground.
    """
    o = np.asarray(origin, dtype=float)
    d = np.asarray(through, dtype=float) - o
    n = math.sqrt(float(d @ d))
    if n == 0.0 or not np.all(np.isfinite(d)):
        return None
    d = d / n

    def f(s: float) -> float:
        p = o + s * d
        return float(p[2] - height(p[0], p[1]))

    lo, f_lo = 0.0, f(0.0)
    if not f_lo > 0.0:
        return None
    s = 0.0
    while s < max_distance:
        hi = min(s + march_step, max_distance)
        f_hi = f(hi)
        if f_hi <= 0.0:
            break
        lo, f_lo, s = hi, f_hi, hi
    else:
        return None
    if f_hi > 0.0:
        return None
    hi = bisect(lambda s: f(s) > 0.0, lo, hi, abs_tol=tol, max_iter=200, check_ends=False).hi  # f(lo) > 0 >= f(hi)
    p = o + hi * d
    p[2] = float(height(p[0], p[1]))  # on the surface exactly (differs from the ray by < tol * slope)
    return p


def ground_clearance(height: HeightFunction, point) -> float:
    """Vertical distance of ``point`` above the ground."""
    p = np.asarray(point, dtype=float)
    return float(p[2] - height(p[0], p[1]))


def ground_distance(height: HeightFunction, point, *, radius: float | None = None) -> float:
    """Euclidean distance of ``point`` to the surface ``z = h(x, y)`` (nearest surface point).

    Found by nested grid searches around the point (radius: the vertical clearance,
    which bounds the distance). Negative (minus the vertical depth) if below ground.
    """
    p = np.asarray(point, dtype=float)
    c = ground_clearance(height, p)
    if c <= 0.0:
        return c
    r = c if radius is None else min(radius, c)
    cx, cy, best = p[0], p[1], c
    for _ in range(6):
        g = np.linspace(-r, r, 21)
        X, Y = np.meshgrid(cx + g, cy + g)
        Z = np.asarray(height(X, Y))
        D = np.sqrt((X - p[0]) ** 2 + (Y - p[1]) ** 2 + (Z - p[2]) ** 2)
        i = np.unravel_index(np.argmin(D), D.shape)
        if D[i] < best:
            best = float(D[i])
        cx, cy = X[i], Y[i]
        r *= 0.2
    return best


# ---- step adjustment (Fig. 13) ---------------------------------------------------------------
@dataclass(frozen=True)
class FootholdAdjustment:
    """The result of the step adjustment of Fig. 13.

    ``position``: the adjusted foothold ``r_ecmp,2,a`` on the ground; ``ideal_vrp`` /
    ``ideal_ecmp``: ``r*_vrp,2,d`` and ``r*_ecmp,2,d``; ``dcm_eos_desired``: the
    ``xi_eos,2,d`` used; ``ray_hit``: False if the line from the CoM through the ideal
    eCMP did not reach the ground (the foothold is then the ground point below the
    ideal eCMP).
    """

    position: np.ndarray
    ideal_vrp: np.ndarray
    ideal_ecmp: np.ndarray
    dcm_eos_desired: np.ndarray
    ray_hit: bool
    reach_limited: bool = False


def adjust_foothold(height: HeightFunction, com_ini_est, dcm_ini_est, dcm_eos_desired, t_step: float,
                    delta_z_vrp: float, g: float = GRAVITY) -> FootholdAdjustment:
    """Fig. 13: where to put the next foot so that its step ends at ``dcm_eos_desired``.

    The ideal VRP takes the estimated initial DCM ``xi_ini,2,est`` to ``xi_eos,2,d``
    within ``t_step`` (eq. 21 reordered, :func:`ideal_vrp`); the ideal eCMP lies
    ``delta_z_vrp`` below it (11); the foothold is the intersection of the line from
    the estimated CoM ``x_ini,2,est`` through the ideal eCMP with the ground.
    """
    b = dcm_time_constant(delta_z_vrp, g)
    vrp = ideal_vrp(dcm_ini_est, dcm_eos_desired, t_step, b)
    ecmp = vrp - delta_z_vrp * E_Z
    hit = intersect_ray_with_height_field(height, com_ini_est, ecmp)
    if hit is None:
        hit_ok, position = False, surface_point(height, ecmp[0], ecmp[1])
    else:
        hit_ok, position = True, hit
    return FootholdAdjustment(position, vrp, ecmp, np.asarray(dcm_eos_desired, float).copy(), hit_ok)


def adjust_foothold_fixed_point(height: HeightFunction, com_ini_est, dcm_ini_est,
                                dcm_eos_of: Callable[[np.ndarray], np.ndarray], t_step: float,
                                delta_z_vrp: float, g: float = GRAVITY, *, initial=None,
                                iterations: int = 20, tol: float = 1e-10) -> FootholdAdjustment:
    """:func:`adjust_foothold` when ``xi_eos,2,d`` depends on the foothold itself.

    Only near the end of a plan: the DCM comes to rest between the last two feet
    (Section IV-D), so the end-of-step DCM of the second-to-last foot depends on where
    that foot is. ``dcm_eos_of(position)`` gives ``xi_eos,2,d`` for a candidate foothold;
    the fixed point is found by iteration (a contraction: the foothold enters
    ``xi_eos`` with weight 1/2 and the ideal VRP with ``1 / (e^{t/b} - 1)``).
    """
    position = None if initial is None else np.asarray(initial, float)
    eos = dcm_eos_of(position)
    result = adjust_foothold(height, com_ini_est, dcm_ini_est, eos, t_step, delta_z_vrp, g)
    for _ in range(iterations):
        eos = dcm_eos_of(result.position)
        new = adjust_foothold(height, com_ini_est, dcm_ini_est, eos, t_step, delta_z_vrp, g)
        moved = float(np.linalg.norm(new.position - result.position))
        result = new
        if moved <= tol:
            break
    return result


def final_stance_foothold(height: HeightFunction, dcm_ini_est, other_foot, delta_z_vrp: float) -> FootholdAdjustment:
    """The last step of a plan: after it the robot stands on both feet with its DCM at
    rest ``delta_z_vrp`` above their midpoint (Section IV-D). The foot is placed so that
    this midpoint lies under the estimated DCM at touchdown:
    ``r_f,xy = 2 (xi_ini,est)_xy - (r_other)_xy``, on the ground.

    (Eq. (21) for a support of infinite duration gives ``r*_vrp = xi_ini,est``; the
    midpoint takes the role of the foot, so the construction is done on it.)
    """
    xi = np.asarray(dcm_ini_est, float)
    other = np.asarray(other_foot, float)
    xy = 2.0 * xi[:2] - other[:2]
    position = surface_point(height, xy[0], xy[1])
    vrp = xi.copy()
    return FootholdAdjustment(position, vrp, vrp - delta_z_vrp * E_Z, xi.copy(), True)


def desired_end_of_support_dcm(window: PreviewWindow, generator: DcmGenerator, foothold_position=None) -> np.ndarray:
    """``xi_eos,d`` of the support on ``window.feet[0]``: the desired DCM at the switch
    onto ``window.feet[1]``, from (19) and the backward recursion (21) over the window
    (Section III; at the end of a plan the DCM comes to rest between the last two
    feet, Section IV-D). ``foothold_position`` replaces the position of ``feet[0]``
    (the candidate foothold of the step adjustment); the other feet are as planned.
    """
    if foothold_position is not None:
        f0 = window.feet[0]
        feet = (Foothold(foothold_position, f0.yaw, f0.side),) + tuple(window.feet[1:])
        window = dataclasses.replace(window, feet=feet)
    _, xi_ini, _, _ = centre_recursion(generator, window.as_batch())
    return xi_ini[0, 1].copy()


def limit_reach(height: HeightFunction, com, foothold, max_reach: float) -> tuple[np.ndarray, bool]:
    """Keep a foothold within ``max_reach`` of the CoM (not part of the paper's method).

    If ``foothold`` is farther than ``max_reach`` from ``com``, the foothold is moved
    along the ground path (straight in x-y, on the surface) from the ground point below
    the CoM towards it, to the first point at distance ``max_reach`` (bisection).
    Returns ``(position, limited)``.
    """
    require_positive("limit_reach.max_reach", max_reach)
    com = np.asarray(com, float)
    foothold = np.asarray(foothold, float)
    if float(np.linalg.norm(foothold - com)) <= max_reach:
        return foothold, False
    start = surface_point(height, com[0], com[1])

    def point(s: float) -> np.ndarray:
        xy = (1.0 - s) * start[:2] + s * foothold[:2]
        return surface_point(height, xy[0], xy[1])

    if float(np.linalg.norm(start - com)) >= max_reach:
        return start, True
    def within(s: float) -> bool:
        return float(np.linalg.norm(point(s) - com)) <= max_reach

    return point(bisect(within, 0.0, 1.0, max_iter=60, check_ends=False).lo), True  # within at 0, not at 1


# ---- evaluation helpers ---------------------------------------------------------------------
def steps_to_recover(errors: Sequence[float], landing_times: Sequence[float], t_disturbance_end: float,
                     tolerance: float = 0.05) -> int | None:
    """Steps after ``t_disturbance_end`` until the footholds stay within ``tolerance`` of the plan.

    Counts the footholds that land after the disturbance has ended and lie outside
    the tolerance before the first one from which every later foothold stays inside
    (0: the first foothold after the disturbance is already back on the plan).
    ``None`` if the footholds never settle (the last one is outside) or no foothold
    lands after the disturbance.
    """
    errors = np.asarray(errors, float)
    landing_times = np.asarray(landing_times, float)
    after = np.flatnonzero(landing_times > t_disturbance_end)
    if after.size == 0:
        return None
    inside = errors[after] <= tolerance
    if not inside[-1]:
        return None
    last_out = np.flatnonzero(~inside)
    return 0 if last_out.size == 0 else int(last_out[-1] + 1)


def height_field_mesh(height: HeightFunction, x_min: float, x_max: float, y_min: float, y_max: float,
                      resolution: float) -> tuple[np.ndarray, np.ndarray]:
    """A triangle mesh of the surface on a regular grid: ``vertices (N, 3)``, ``faces (M, 3)``
    (counter-clockwise seen from above, i.e. normals pointing up)."""
    require_positive("height_field_mesh.resolution", resolution)
    if not (x_max > x_min and y_max > y_min):
        raise InvalidInputError("height_field_mesh", "needs x_max > x_min and y_max > y_min",
                                (x_min, x_max, y_min, y_max))
    nx = max(1, int(math.ceil((x_max - x_min) / resolution)))
    ny = max(1, int(math.ceil((y_max - y_min) / resolution)))
    xs = np.linspace(x_min, x_max, nx + 1)
    ys = np.linspace(y_min, y_max, ny + 1)
    X, Y = np.meshgrid(xs, ys, indexing="ij")
    Z = np.asarray(height(X, Y), dtype=float)
    vertices = np.column_stack([X.ravel(), Y.ravel(), Z.ravel()])
    idx = np.arange((nx + 1) * (ny + 1)).reshape(nx + 1, ny + 1)
    a, b, c, d = idx[:-1, :-1].ravel(), idx[1:, :-1].ravel(), idx[1:, 1:].ravel(), idx[:-1, 1:].ravel()
    faces = np.concatenate([np.column_stack([a, b, c]), np.column_stack([a, c, d])])
    return vertices, faces
