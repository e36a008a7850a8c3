"""The step after in the step adjustment (a two-step plan): when a push cannot be caught by
this step alone, the stance foot's next step and its single-support duration join the
problem (see :mod:`dcm_drake.core.step_adjustment`)."""

from __future__ import annotations

import math

import numpy as np

from dcm_drake.core.step_adjustment.params import AdjustedStep, StepAdjustmentParams, StepProblem
from dcm_drake.core.step_adjustment.stance_frame import INSIDE_STRICT_LIMITS, Box, StanceFrameStep
from dcm_drake.core.step_adjustment.targets import Region, boxes_overlapping, planned_region


def two_step(pr: StepProblem, p: StepAdjustmentParams, regions: list[Region], terrain, max_step_height,
             frame: StanceFrameStep, free: Box) -> AdjustedStep | None:
    """This step and the step after it (taken by the stance foot, from this step's foothold)
    together: ``u`` within this step's box ``free`` (without the planned next step's reachability),
    the next foothold ``v`` within the limits from ``u`` (no crossing: on the stance foot's
    side of ``u`` by at least the lateral distance) and reaching the planned step after,
    its single support one of the target's follower durations::

        min  w_step |u - u_nom|^2 + w_v |v - v_nom|^2 + w_offset |p(tau) - xi_td(u, v)|^2
             + w_time (tau - tau_nom)^2 + w_next_time (T_next - T_next,nom)^2

    (``xi_td(u, v)``: :class:`FollowerTarget`; ``w_v``: ``w_next_step``). The step after
    moves the touchdown DCM only ``a_next / a`` as much as this step (0.1-0.3: eq. (21)
    through its double and single support), so the optimum leaves part of the offset to
    that step's own single support, where it is adjusted again from the measured DCM. (A
    weight scaled by ``(a_next / a)^2``, i.e. per metre of DCM moved, closes more of the
    offset now but lets the step after wander half a metre along the walk to trim a
    centimetre of it.)

    Per axis of the stance frame and fixed ``tau`` a two-variable QP (its optimum among the unconstrained point, the minima on each
    constraint line and the vertices); the cost is jointly convex in ``(u, v, tau)``, so the
    minimum over ``u, v`` is convex in ``tau``, found by grid refinement. Only for a step
    whose yaw is the stance foot's (the boxes are axis-aligned in one frame)."""
    tgt = pr.target
    if abs(tgt.foothold.yaw - pr.stance.yaw) > 1e-9 or abs(tgt.next_foothold.yaw - pr.stance.yaw) > 1e-9:
        return None
    # between two steps of the plan the limits are strict rules (FootstepPlan validates
    # them): keep a micrometre inside so that a bound reached is not a rejected plan
    L, W, lat_min = frame.L - INSIDE_STRICT_LIMITS, frame.W - INSIDE_STRICT_LIMITS, frame.lat_min + INSIDE_STRICT_LIMITS
    side, R, s_xy = frame.side, frame.R, frame.s_xy
    # this step too: inside its length and width limits (its lateral minimum is frame.lat_min)
    u_lo, u_hi = free.lo + [INSIDE_STRICT_LIMITS, 0.0 if side > 0 else INSIDE_STRICT_LIMITS], \
        free.hi - [INSIDE_STRICT_LIMITS, INSIDE_STRICT_LIMITS if side > 0 else 0.0]
    free = Box(u_lo, u_hi)
    n2w = tgt.next_foothold.position
    n2 = frame.to_local(n2w)
    # v - u in the stance frame: the step after goes to the stance foot's side of u
    d_box = Box(np.array([-L, -W if side > 0 else lat_min]), np.array([L, -lat_min if side > 0 else W]))
    v_box = Box(np.full(2, -np.inf), np.full(2, np.inf))
    if pr.after_next is not None:  # the planned step after that stays reachable from v
        m = frame.to_local(pr.after_next.position)
        v_box.lo[0], v_box.hi[0] = m[0] - L, m[0] + L
        if side > 0:  # v right of the after-next (left) foot: m_y - v_y in [lat, W]
            v_box.lo[1], v_box.hi[1] = m[1] - W, m[1] - lat_min
        else:
            v_box.lo[1], v_box.hi[1] = m[1] + lat_min, m[1] + W
    # the step after lands on its planned surface
    region2 = planned_region(regions, n2w)
    if region2 is None:
        return None
    if not region2.floor:
        v_box = v_box.intersect(frame.region_box(region2))
    if v_box.empty:
        return None
    half = 0.5 * math.hypot(*(2 * np.asarray(pr.half_sole))) + p.edge_margin
    best = None
    for region in regions:
        if max_step_height is not None and (abs(region.z - frame.z_s) > max_step_height + 1e-9
                                            or abs(region2.z - region.z) > max_step_height + 1e-9):
            continue
        u_box = free.clip_to(region, frame)
        if u_box is None:
            continue
        for f in tgt.followers:
            a, a2 = float(f.a[0]), float(f.a_next[0])
            const = R.T @ (f.a_stance[:2] * s_xy + f.c0[:2] + a * s_xy + a2 * s_xy - s_xy)
            extra = p.w_next_time * (f.single_support - tgt.next_single_support) ** 2
            sol = solve_pair(frame, n2, a, a2, const, u_box, v_box, d_box, p)
            if sol is None:
                continue
            u, v, tau, cost = sol
            cost += extra
            if terrain is not None:
                if region.floor and boxes_overlapping(terrain, *frame.to_world(u), half, region.z):
                    continue
                if region2.floor and boxes_overlapping(terrain, *frame.to_world(v), half, region2.z):
                    continue
            if best is None or cost < best[3] - 1e-12:
                best = (u, v, tau, cost, region, f)
    if best is None:
        return None
    u, v, tau, cost, region, f = best
    world, world2 = frame.to_world(u), frame.to_world(v)
    pred = frame.to_world(frame.c + tau * frame.d)
    return AdjustedStep(np.array([world[0], world[1], region.z]), math.log(tau) / pr.omega, tau, pred, R @ frame.c,
                        cost, False, np.array([world2[0], world2[1], region2.z]), f.single_support, True)


def pair_axis(n1: float, n2: float, a: float, a2: float, lo1, hi1, lo2, hi2, dlo, dhi, ws: float, w2: float,
              wo: float):
    """Per axis: the minimum of ``ws (x1 - n1)^2 + w2 (x2 - n2)^2 + wo (e - a x1 - a2 x2)^2``
    over ``lo1 <= x1 <= hi1``, ``lo2 <= x2 <= hi2``, ``dlo <= x2 - x1 <= dhi`` as a
    function of the target ``e``: every candidate of the active-set enumeration (the
    unconstrained point, the minimum on each constraint line, the vertices) is affine in
    ``e``; the returned ``evaluate(e)`` (an array) gives ``(cost, x1, x2)`` arrays, the
    cheapest feasible candidate per ``e`` (``inf`` cost where the set is empty)."""
    H = np.array([[ws + wo * a * a, wo * a * a2], [wo * a * a2, w2 + wo * a2 * a2]])
    Hi = np.linalg.inv(H)
    p0 = Hi @ np.array([ws * n1, w2 * n2])  # x_unc = p0 + e p1
    p1 = Hi @ np.array([wo * a, wo * a2])
    cons = [(np.array([1.0, 0.0]), lo1), (np.array([1.0, 0.0]), hi1), (np.array([0.0, 1.0]), lo2),
            (np.array([0.0, 1.0]), hi2), (np.array([-1.0, 1.0]), dlo), (np.array([-1.0, 1.0]), dhi)]
    cons = [(q, float(r)) for q, r in cons if math.isfinite(r)]
    X0, X1 = [p0], [p1]
    for q, r in cons:  # x_unc - Hi q (q . x_unc - r) / (q Hi q)
        Hq = Hi @ q
        k = Hq / (q @ Hq)
        X0.append(p0 - k * (q @ p0 - r))
        X1.append(p1 - k * (q @ p1))
    # vertices: x1 = r1 with x2 = r2 or x2 - x1 = rd; x2 = r2 with x2 - x1 = rd
    b1 = [r for r in (lo1, hi1) if math.isfinite(r)]
    b2 = [r for r in (lo2, hi2) if math.isfinite(r)]
    bd = [r for r in (dlo, dhi) if math.isfinite(r)]
    for r1 in b1:
        X0 += [np.array([r1, r2]) for r2 in b2] + [np.array([r1, r1 + rd]) for rd in bd]
    for r2 in b2:
        X0 += [np.array([r2 - rd, r2]) for rd in bd]
    X1 += [np.zeros(2)] * (len(X0) - len(X1))
    X0, X1 = np.array(X0), np.array(X1)  # (C, 2)
    tol = 1e-9

    def evaluate(e):
        e = np.asarray(e, float)
        x1 = X0[:, 0] + e[:, None] * X1[:, 0]
        x2 = X0[:, 1] + e[:, None] * X1[:, 1]
        ok = ((x1 >= lo1 - tol) & (x1 <= hi1 + tol) & (x2 >= lo2 - tol) & (x2 <= hi2 + tol)
              & (x2 - x1 >= dlo - tol) & (x2 - x1 <= dhi + tol))
        r = e[:, None] - a * x1 - a2 * x2
        f = np.where(ok, ws * (x1 - n1) ** 2 + w2 * (x2 - n2) ** 2 + wo * r * r, np.inf)
        idx = np.argmin(f, axis=1)
        rows = np.arange(len(e))
        return f[rows, idx], x1[rows, idx], x2[rows, idx]

    return evaluate


def solve_pair(frame: StanceFrameStep, n2: np.ndarray, a: float, a2: float, const: np.ndarray, u_box: Box,
               v_box: Box, d_box: Box, p: StepAdjustmentParams, grid: int = 33, rounds: int = 5):
    """The minimum of the two-step cost (see :func:`two_step`): ``u`` in ``u_box``, ``v`` in ``v_box``,
    ``v - u`` in ``d_box``; for one follower map:
    ``(u, v, tau, cost)`` or ``None`` (infeasible). The bracket around the best grid point
    shrinks 16-fold per round (``tau`` to ~1e-6 of its range)."""
    ws, wo, wt = p.w_step, p.w_offset, p.w_time
    c, d, n = frame.c, frame.d, frame.n
    tau_nom, tau_lo, tau_hi = frame.tau_nom, frame.tau_lo, frame.tau_hi
    axes = [pair_axis(n[i], n2[i], a, a2, u_box.lo[i], u_box.hi[i], v_box.lo[i], v_box.hi[i], d_box.lo[i],
                      d_box.hi[i], ws, p.w_next_step, wo) for i in range(2)]

    def evaluate(taus):
        taus = np.asarray(taus, float)
        total = wt * (taus - tau_nom) ** 2
        xs = []
        for i in range(2):
            f, x1, x2 = axes[i](c[i] + taus * d[i] - const[i])
            total = total + f
            xs.append((x1, x2))
        return total, xs

    t0, t1 = tau_lo, tau_hi
    best_tau, best_f = None, math.inf
    extra = [tau_lo, tau_hi] + ([tau_nom] if tau_lo <= tau_nom <= tau_hi else [])
    for _ in range(rounds):
        taus = np.unique(np.concatenate([np.linspace(t0, t1, grid), extra]))
        f, _ = evaluate(taus)
        i = int(np.argmin(f))
        if f[i] < best_f:
            best_f, best_tau = float(f[i]), float(taus[i])
        if not math.isfinite(best_f):
            return None
        step = (t1 - t0) / (grid - 1)
        t0, t1 = max(tau_lo, best_tau - step), min(tau_hi, best_tau + step)
        extra = [best_tau]
        if t1 - t0 < 1e-12 * max(1.0, tau_hi):
            break
    f, xs = evaluate([best_tau])
    u = np.array([xs[0][0][0], xs[1][0][0]])
    v = np.array([xs[0][1][0], xs[1][1][0]])
    return u, v, best_tau, float(f[0])
