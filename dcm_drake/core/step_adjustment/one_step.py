"""The step adjustment of one single support: the landing foothold and touchdown time as the
exact minimum of the box QP (see :mod:`dcm_drake.core.step_adjustment`), and the two-step plan
when the step alone is limited."""

from __future__ import annotations

import math

import numpy as np

from dcm_drake.core.step_adjustment.params import AdjustedStep, StepAdjustmentParams, StepProblem
from dcm_drake.core.step_adjustment.stance_frame import INSIDE_STRICT_LIMITS, Box, StanceFrameStep, rotation
from dcm_drake.core.step_adjustment.targets import Region, boxes_overlapping
from dcm_drake.core.step_adjustment.two_step import two_step


def adjust_step(problem: StepProblem, params: StepAdjustmentParams, limits, regions: list[Region],
                terrain=None, max_step_height: float | None = None) -> AdjustedStep | None:
    """The adjusted landing point and touchdown time (see the package docstring); ``None``
    when no region admits a foothold within the limits. ``limits``: the plan's
    :class:`~dcm_drake.core.footstep_plan.PlanLimits`."""
    pr, p = problem, params
    st = pr.stance
    R = rotation(st.yaw)  # stance frame -> world (horizontal)
    s_xy = st.position[:2]
    # Everything in the stance frame, origin at the stance sole centre.
    xi = R.T @ (np.asarray(pr.dcm, float)[:2] - s_xy)
    n = R.T @ (pr.target.foothold.position[:2] - s_xy)
    a = float(pr.target.a[0])  # the same for every axis (the generators treat axes alike)
    # xi_td(u) = a u + (a_s s + c0), in the stance frame (shift by s, rotate)
    const_w = pr.target.a_stance[:2] * s_xy + pr.target.c0[:2] + a * s_xy - s_xy
    const = R.T @ const_w
    # (a u_world + a_s s + c0) - s = a (R u_local + s) + a_s s + c0 - s = R (a u_local) + const_w
    T_nom = max(pr.remaining_nominal, 0.0)
    tau_nom = math.exp(pr.omega * T_nom)
    T_lo = min(p.min_remaining_time, max(pr.remaining_current, 0.0))
    T_hi = max(T_nom + p.max_delay, T_lo)
    tau_lo, tau_hi = math.exp(pr.omega * T_lo), math.exp(pr.omega * T_hi)
    # The ankle: the CoP offset c (stance frame) that best keeps the nominal, limited.
    target_nom = a * n + const
    p0_nom = tau_nom * xi
    c_max = p.ankle_fraction * np.asarray(pr.half_sole, float)
    if tau_nom > 1.0 + 1e-9:
        c = np.clip((p0_nom - target_nom) / (tau_nom - 1.0), -c_max, c_max)
    else:
        c = np.zeros(2)
    # p(tau) = c + tau (xi - c)   (stance frame, origin at r_s)
    side = pr.target.foothold.side.sign  # lateral axis towards the swing foot's side
    L, W = limits.max_step_length, limits.max_step_width
    # FootstepPlan requires a lateral offset > min_step_width (strict): keep just inside it
    lat_min = max(p.min_lateral_distance, limits.min_step_width + INSIDE_STRICT_LIMITS)
    frame = StanceFrameStep(R, s_xy, xi, c, xi - c, n, tau_nom, tau_lo, tau_hi, side, lat_min, L, W,
                            float(st.position[2]))
    free = Box(np.array([-L, lat_min if side > 0 else -W]), np.array([L, W if side > 0 else -lat_min]))
    box = Box(free.lo.copy(), free.hi.copy())  # ``free``: without the next step's reachability
    if pr.next_step is not None:  # the next planned step stays within the limits from u
        m = frame.to_local(pr.next_step.position)
        box.lo[0], box.hi[0] = max(box.lo[0], m[0] - L), min(box.hi[0], m[0] + L)
        nlat = lat_min  # the next foot on the other side of u, by the same strict bound
        if side > 0:  # u left of the next (right) foot: u_y - m_y in [nlat, W]
            box.lo[1], box.hi[1] = max(box.lo[1], m[1] + nlat), min(box.hi[1], m[1] + W)
        else:
            box.lo[1], box.hi[1] = max(box.lo[1], m[1] - W), min(box.hi[1], m[1] - nlat)
    limit_box = _length_width_bounds(box, side)  # where u may lie on the plan's length / width limit
    best = None
    for region in regions:
        if max_step_height is not None and abs(region.z - frame.z_s) > max_step_height + 1e-9:
            continue
        clipped = box.clip_to(region, frame)
        if clipped is None:
            continue
        u, tau, cost = solve_box(frame, a, const, clipped, p)
        if region.floor and terrain is not None:
            w = frame.to_world(u)
            if boxes_overlapping(terrain, w[0], w[1], 0.5 * math.hypot(*(2 * np.asarray(pr.half_sole)))
                                 + p.edge_margin, region.z):
                continue
        if best is None or cost < best[2] - 1e-12:
            best = (u, tau, cost, region)
    if best is None:
        return None
    u, tau, cost, region = best
    d = frame.d
    inside = _inside_length_width(u, limit_box)
    if inside is not u:  # on a length / width limit: 1 um inside it (the plan rounds through world coordinates)
        u = inside
        r = c + tau * d - (a * u + const)
        cost = float(p.w_step * np.sum((u - n) ** 2) + p.w_offset * np.sum(r * r) + p.w_time * (tau - tau_nom) ** 2)
    den = p.w_step + p.w_offset * a * a
    unclamped = (p.w_step * n + p.w_offset * a * (c + tau * d - const)) / den
    limited = bool(np.any(np.abs(unclamped - u) > 1e-9))
    residual = float(np.linalg.norm(c + tau * d - (a * u + const)))  # touchdown DCM the step leaves off
    world = frame.to_world(u)
    T = math.log(tau) / pr.omega
    nominal = bool(np.linalg.norm(u - n) < 1e-9 and abs(tau - tau_nom) < 1e-9 * tau_nom
                   and abs(region.z - pr.target.foothold.position[2]) < 1e-9)
    pred = frame.to_world(c + tau * d)
    one = AdjustedStep(np.array([world[0], world[1], region.z]), T, tau, pred, R @ c, cost, nominal, limited=limited)
    if not (limited and residual > p.two_step_residual and p.two_step and pr.target.followers):
        return one
    two = two_step(pr, p, regions, terrain, max_step_height, frame, free)
    if two is None or not two.cost < cost - 1e-12:
        return one
    return two


def _length_width_bounds(box: Box, side: float) -> Box:
    """The bounds of ``box`` that are the plan's step length and width limits (the lateral
    minimum, already kept inside the plan's strict limit, is left out: ``-inf`` / ``inf``)."""
    lo, hi = box.lo.copy(), box.hi.copy()
    if side > 0:
        lo[1] = -math.inf
    else:
        hi[1] = math.inf
    return Box(lo, hi)


def _inside_length_width(u: np.ndarray, bounds: Box) -> np.ndarray:
    """``u`` moved ``INSIDE_STRICT_LIMITS`` inside each of ``bounds`` it lies on (the same
    array when it lies on none). FootstepPlan measures the step's length and width from world
    positions: a foothold exactly on a limit in the stance frame may be a rounding over it
    there. Only a foothold on such a limit moves, so the optimum is unchanged elsewhere."""
    moved = u.copy()
    for i in range(2):
        if moved[i] >= bounds.hi[i] - 1e-12:
            moved[i] = bounds.hi[i] - INSIDE_STRICT_LIMITS
        elif moved[i] <= bounds.lo[i] + 1e-12:
            moved[i] = bounds.lo[i] + INSIDE_STRICT_LIMITS
    return u if np.array_equal(moved, u) else moved


def solve_box(frame: StanceFrameStep, a: float, const: np.ndarray, box: Box, p: StepAdjustmentParams):
    """``(u, tau, cost)``: the exact minimum over ``u`` in ``box`` and ``tau`` in
    ``[tau_lo, tau_hi]`` of the one-step cost with the touchdown map ``a u + const`` (see the
    package docstring)."""
    d, c, n = frame.d, frame.c, frame.n
    tau_nom, tau_lo, tau_hi, lo, hi = frame.tau_nom, frame.tau_lo, frame.tau_hi, box.lo, box.hi
    ws, wo, wt = p.w_step, p.w_offset, p.w_time
    den = ws + wo * a * a

    def u_of(tau):
        free = (ws * n + wo * a * (c + tau * d - const)) / den
        return np.clip(free, lo, hi)

    def cost(tau):
        u = u_of(tau)
        r = c + tau * d - (a * u + const)
        return float(ws * np.sum((u - n) ** 2) + wo * np.sum(r * r) + wt * (tau - tau_nom) ** 2), u

    # Breakpoints: where an axis of the unconstrained u reaches a bound.
    points = [tau_lo, tau_hi]
    slope = wo * a * d / den
    base = (ws * n + wo * a * (c - const)) / den
    for i in range(2):
        if abs(slope[i]) > 1e-15:
            for bound in (lo[i], hi[i]):
                t = (bound - base[i]) / slope[i]
                if tau_lo < t < tau_hi:
                    points.append(float(t))
    points = sorted(set(points))
    candidates = list(points)
    for t0, t1 in zip(points[:-1], points[1:]):
        # On (t0, t1) the clamp pattern is fixed: the cost is a quadratic; its vertex from 3 samples.
        tm = 0.5 * (t0 + t1)
        f0, fm, f1 = cost(t0)[0], cost(tm)[0], cost(t1)[0]
        h = 0.5 * (t1 - t0)
        curv = (f0 - 2 * fm + f1) / (h * h)
        if curv > 1e-15:
            v = tm - (f1 - f0) / (2 * h) / curv
            if t0 < v < t1:
                candidates.append(v)
    if tau_lo <= tau_nom <= tau_hi:
        candidates.append(tau_nom)
    best = min(candidates, key=lambda t: cost(t)[0])
    f, u = cost(best)
    return u, best, f
