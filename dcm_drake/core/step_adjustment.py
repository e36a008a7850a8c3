"""Step location and timing adjustment for the humanoid (push recovery), in closed form.

During the single support ``SS_k`` (stance foot ``s``, the swing foot going to
``f_k``) the DCM, with the VRP held at the stance foot's ``r_s`` (eq. 20), reaches

    p(tau) = r_s + tau (xi - r_s),        tau = exp(omega T)

at touchdown ``T`` seconds from now. The plan wants it at ``xi_td(u) = a * u + a_s * s +
c0`` (the end of the single-support reference, an affine function of the landing
foothold ``u`` and the stance foot through the backward recursion (21) and the
generator's double-support pieces, the later footholds as planned). The stance foot's
CoP can move the VRP within the sole: a constant offset ``c`` in the foot changes
``p`` by ``-(tau - 1) c``; the adjuster takes the part of the deviation that
``ankle_fraction`` of the half sole absorbs at the nominal time, and steps for the rest.

With ``c`` fixed the problem is a small QP in ``(u_x, u_y, tau)`` (after Khadiv et al.,
"Walking control based on step timing adaptation", and Griffin et al., step timing
and location adjustment on Atlas)::

    min  w_step |u - u_nom|^2 + w_offset |p(tau) - xi_td(u)|^2 + w_time (tau - tau_nom)^2
    s.t. u in a box of the stance foot's frame (PlanLimits step length and width, a
         minimum lateral distance from the stance foot, and the next planned step
         reachable from u), intersected with a terrain region (a tread or block shrunk
         by the sole's half size plus a margin, or the floor);
         tau in [exp(omega T_min), exp(omega T_max)]

The cost is isotropic in ``u``, so for a fixed ``tau`` the best ``u`` is the
unconstrained one clamped to the box per axis of the stance frame; every clamp pattern
is a quadratic in ``tau`` between breakpoints where an axis hits a bound, so the exact
optimum is the best of the vertices of those quadratics (no iterative solver). Regions
are enumerated; the cheapest wins.

Without a disturbance the nominal ``(u_nom, tau_nom)`` satisfies the equality exactly
(``p(tau_nom) = xi_td(u_nom)`` for the exponential single support of ``disc`` and
``cds``) or within the ankle's share, and the solution is the nominal itself: nothing
changes. The nominal is always the original plan's step, so after a push the footholds
return to the plan.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from dcm_drake.core.footstep_plan import Foothold, FootstepPlan, Side
from dcm_drake.core.preview import preview_window
from dcm_drake.errors import InvalidInputError, require_finite


@dataclass(frozen=True)
class StepAdjustmentParams:
    """Limits and weights of the step adjustment.

    ``min_lateral_distance`` [m]: sole centres at least this far apart sideways in the
    stance foot's frame (no leg crossing, no foot collision; the soles are 0.10 m wide);
    ``min_remaining_time`` [s]: touchdown no earlier than this from now (the swing foot
    must get there); ``max_delay`` [s]: touchdown no later than the nominal touchdown of
    the step plus this; ``freeze_time`` [s]: no new adjustment this close to touchdown
    (the foot is coming down); ``edge_margin`` [m]: the whole sole at least this far
    inside a tread or block; ``ankle_fraction``: the share of the half sole the CoP may
    use before the robot steps; ``w_step``, ``w_offset``, ``w_time``: the cost weights
    (per m^2, m^2, and per unit of ``exp(omega T)`` squared); ``tolerance`` [m] and
    ``time_tolerance`` [s]: foothold and touchdown changes smaller than these are not sent.
    """

    min_lateral_distance: float = 0.13
    min_remaining_time: float = 0.15
    max_delay: float = 0.15
    freeze_time: float = 0.06
    edge_margin: float = 0.01
    ankle_fraction: float = 0.5
    w_step: float = 1.0
    w_offset: float = 10.0
    w_time: float = 0.01
    tolerance: float = 0.002
    time_tolerance: float = 0.01

    def __post_init__(self):
        P = "StepAdjustmentParams"
        for name in ("min_lateral_distance", "min_remaining_time", "max_delay", "freeze_time", "edge_margin",
                     "w_step", "w_offset", "w_time", "tolerance", "time_tolerance"):
            v = getattr(self, name)
            require_finite(f"{P}.{name}", v)
            if v < 0:
                raise InvalidInputError(f"{P}.{name}", "must be >= 0", v)
        for name in ("w_step", "w_offset"):
            if not getattr(self, name) > 0:
                raise InvalidInputError(f"{P}.{name}", "must be > 0", getattr(self, name))
        if not 0.0 <= self.ankle_fraction <= 1.0:
            raise InvalidInputError(f"{P}.ankle_fraction", "must lie in [0, 1]", self.ankle_fraction)
        if not self.freeze_time < self.min_remaining_time or self.min_remaining_time <= 0:
            raise InvalidInputError(f"{P}.freeze_time", f"must be < min_remaining_time = "
                                    f"{self.min_remaining_time:g} s (and that > 0)", self.freeze_time)


@dataclass(frozen=True)
class Region:
    """Where a sole centre may land: ``x`` and ``y`` ranges (world) at height ``z``;
    ``floor``: the ground between boxes (a foothold there must not overlap a box)."""

    x_min: float
    x_max: float
    y_min: float
    y_max: float
    z: float
    floor: bool = False


def terrain_regions(terrain, foot_length: float, foot_width: float, margin: float) -> list[Region]:
    """The treads / blocks of ``terrain`` (a :class:`~dcm_drake.core.terrain.Terrain` or
    ``None`` for flat ground at z = 0) shrunk so that a sole of any yaw lies ``margin``
    inside, plus the floor."""
    half = 0.5 * math.hypot(foot_length, foot_width) + margin
    floor = 0.0 if terrain is None else float(terrain.floor)
    out = [Region(-math.inf, math.inf, -math.inf, math.inf, floor, floor=True)]
    if terrain is None:
        return out
    for b in terrain.boxes():
        if b.x_max - b.x_min > 2 * half and b.y_max - b.y_min > 2 * half:
            out.append(Region(b.x_min + half, b.x_max - half, b.y_min + half, b.y_max - half, float(b.top)))
    return out


def _boxes_overlapping(terrain, x: float, y: float, half: float, z_floor: float) -> bool:
    """Whether a square of half size ``half`` at ``(x, y)`` overlaps a box above the floor."""
    for b in terrain.boxes():
        if b.top > z_floor + 1e-9 and b.x_min - half < x < b.x_max + half and b.y_min - half < y < b.y_max + half:
            return True
    return False


@dataclass(frozen=True)
class StepTarget:
    """The nominal of one step of the original plan, precomputed: ``foothold`` (f_k),
    ``single_support`` (its duration, s), and the touchdown DCM map
    ``xi_td(u, s) = a * u + a_stance * s + c0`` (component-wise, (3,) arrays)."""

    foothold: Foothold
    single_support: float
    a: np.ndarray
    a_stance: np.ndarray
    c0: np.ndarray


def step_targets(plan: FootstepPlan, generator, n_preview) -> list[StepTarget]:
    """:class:`StepTarget` of every step ``1..N`` of ``plan`` from ``generator`` (a
    :class:`~dcm_drake.core.generators.base.DcmGenerator`): the end of each single
    support's reference for the planned footholds, with the landing and the stance foot
    each moved by 1 m (every generator is affine in the foot positions)."""
    out = []
    for k in range(1, plan.n_steps + 1):
        window = preview_window(plan, k, n_preview)
        ends = []
        for moved in (None, 1, 0):
            feet = list(window.feet)
            if moved is not None:
                f = feet[moved]
                feet[moved] = Foothold(f.position + 1.0, f.yaw, f.side)
            w = _with_feet(window, feet)
            ss = generator.step_reference(w).single_support(0)
            ends.append(ss.evaluate(ss.end_time)[0])
        base, du, ds = ends
        a, a_s = du - base, ds - base
        target = plan.steps[k - 1]
        c0 = base - a * target.position - a_s * window.feet[0].position
        out.append(StepTarget(target, window.single_support_duration, a, a_s, c0))
    return out


def _with_feet(window, feet):
    from dataclasses import replace

    return replace(window, feet=tuple(feet))


@dataclass(frozen=True)
class AdjustedStep:
    """The result: ``position`` of the landing sole centre (world, 3), ``remaining``
    time to touchdown (s), ``tau = exp(omega remaining)``, the predicted touchdown DCM
    ``dcm_touchdown`` (xy), the ankle's CoP offset ``ankle`` (xy) assumed, ``cost``,
    and ``nominal``: whether it is the nominal step and time."""

    position: np.ndarray
    remaining: float
    tau: float
    dcm_touchdown: np.ndarray
    ankle: np.ndarray
    cost: float
    nominal: bool


@dataclass(frozen=True)
class StepProblem:
    """One adjustment problem (all horizontal quantities in world xy, m).

    ``dcm``: the measured DCM; ``stance``: the stance foot (its sole centre is the VRP's
    footprint, eq. 19); ``target``: the step's :class:`StepTarget`; ``remaining_nominal``:
    time from now to the nominal touchdown; ``remaining_current``: to the touchdown the
    current plan schedules (a touchdown already moved earlier stays allowed);
    ``next_step``: the planned foothold after this one (it must stay reachable) or None;
    ``omega``: 1 / b; ``half_sole``: the sole's half length and half width."""

    dcm: np.ndarray
    stance: Foothold
    target: StepTarget
    remaining_nominal: float
    remaining_current: float
    next_step: Foothold | None
    omega: float
    half_sole: tuple[float, float]


def _rot(yaw: float) -> np.ndarray:
    c, s = math.cos(yaw), math.sin(yaw)
    return np.array([[c, -s], [s, c]])


def adjust_step(problem: StepProblem, params: StepAdjustmentParams, limits, regions: list[Region],
                terrain=None, max_step_height: float | None = None) -> AdjustedStep | None:
    """The adjusted landing point and touchdown time (see the module docstring); ``None``
    when no region admits a foothold within the limits. ``limits``: the plan's
    :class:`~dcm_drake.core.footstep_plan.PlanLimits`."""
    pr, p = problem, params
    st = pr.stance
    R = _rot(st.yaw)  # stance frame -> world (horizontal)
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
    d = xi - c
    side = pr.target.foothold.side.sign  # lateral axis towards the swing foot's side
    L, W = limits.max_step_length, limits.max_step_width
    lat_min = max(p.min_lateral_distance, limits.min_step_width)
    box_lo = np.array([-L, lat_min if side > 0 else -W])
    box_hi = np.array([L, W if side > 0 else -lat_min])
    if pr.next_step is not None:  # the next planned step stays within the limits from u
        m = R.T @ (pr.next_step.position[:2] - s_xy)
        box_lo[0], box_hi[0] = max(box_lo[0], m[0] - L), min(box_hi[0], m[0] + L)
        nlat = max(p.min_lateral_distance, limits.min_step_width)  # next foot on the other side of u
        if side > 0:  # u left of the next (right) foot: u_y - m_y in [nlat, W]
            box_lo[1], box_hi[1] = max(box_lo[1], m[1] + nlat), min(box_hi[1], m[1] + W)
        else:
            box_lo[1], box_hi[1] = max(box_lo[1], m[1] - W), min(box_hi[1], m[1] - nlat)
    z_s = float(st.position[2])
    best = None
    for region in regions:
        if max_step_height is not None and abs(region.z - z_s) > max_step_height + 1e-9:
            continue
        lo, hi = box_lo.copy(), box_hi.copy()
        if not region.floor:
            rlo, rhi = _region_in_stance_frame(region, R, s_xy)
            lo, hi = np.maximum(lo, rlo), np.minimum(hi, rhi)
        if np.any(lo > hi):
            continue
        sol = _solve_box(xi, d, c, n, a, const, tau_nom, tau_lo, tau_hi, lo, hi, p)
        u, tau, cost = sol
        if region.floor and terrain is not None:
            w = R @ u + s_xy
            if _boxes_overlapping(terrain, w[0], w[1], 0.5 * math.hypot(*(2 * np.asarray(pr.half_sole)))
                                  + p.edge_margin, region.z):
                continue
        if best is None or cost < best[2] - 1e-12:
            best = (u, tau, cost, region)
    if best is None:
        return None
    u, tau, cost, region = best
    world = R @ u + s_xy
    T = math.log(tau) / pr.omega
    nominal = bool(np.linalg.norm(u - n) < 1e-9 and abs(tau - tau_nom) < 1e-9 * tau_nom
                   and abs(region.z - pr.target.foothold.position[2]) < 1e-9)
    pred = R @ (c + tau * d) + s_xy
    return AdjustedStep(np.array([world[0], world[1], region.z]), T, tau, pred, R @ c, cost, nominal)


def _region_in_stance_frame(region: Region, R: np.ndarray, s_xy: np.ndarray):
    """An axis-aligned box of the stance frame inside the (world axis-aligned) region."""
    centre = np.array([0.5 * (region.x_min + region.x_max), 0.5 * (region.y_min + region.y_max)])
    h = np.array([0.5 * (region.x_max - region.x_min), 0.5 * (region.y_max - region.y_min)])
    cth, sth = abs(R[0, 0]), abs(R[1, 0])
    if sth < 1e-12 or cth < 1e-12:  # aligned (0 or 90 degrees)
        hl = h if sth < 1e-12 else h[::-1]
    else:  # the largest box of the region's proportions that fits once rotated
        k = min(h[0] / (cth * h[0] + sth * h[1]), h[1] / (sth * h[0] + cth * h[1]))
        hl = k * h
    cl = R.T @ (centre - s_xy)
    return cl - hl, cl + hl


def _solve_box(xi, d, c, n, a, const, tau_nom, tau_lo, tau_hi, lo, hi, p: StepAdjustmentParams):
    """The exact minimum over the box ``[lo, hi]`` and ``[tau_lo, tau_hi]`` (see the module docstring)."""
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


# ---- swing retargeting ------------------------------------------------------------------------
def quintic_boundary(p0, v0, a0, p1, v1, a1, duration: float) -> np.ndarray:
    """Coefficients ``(6, n)`` of the quintic from ``(p0, v0, a0)`` to ``(p1, v1, a1)``
    over ``duration`` (rows: powers 0..5 of the time since the start)."""
    p0, v0, a0, p1, v1, a1 = (np.atleast_1d(np.asarray(x, float)) for x in (p0, v0, a0, p1, v1, a1))
    T = float(duration)
    c = np.zeros((6, p0.size))
    c[0], c[1], c[2] = p0, v0, 0.5 * a0
    M = np.array([[T**3, T**4, T**5], [3 * T**2, 4 * T**3, 5 * T**4], [6 * T, 12 * T**2, 20 * T**3]])
    rhs = np.vstack([p1 - (p0 + v0 * T + 0.5 * a0 * T * T), v1 - (v0 + a0 * T), a1 - a0])
    c[3:] = np.linalg.solve(M, rhs)
    return c


def evaluate_quintic(c: np.ndarray, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Position, velocity, acceleration of :func:`quintic_boundary` at ``t`` (clamped to [0, inf):
    beyond the end use :class:`RetargetedSwing`'s hold)."""
    t = max(t, 0.0)
    pw = np.array([1, t, t**2, t**3, t**4, t**5])
    dpw = np.array([0, 1, 2 * t, 3 * t**2, 4 * t**3, 5 * t**4])
    ddpw = np.array([0, 0, 2, 6 * t, 12 * t**2, 20 * t**3])
    return pw @ c, dpw @ c, ddpw @ c


@dataclass(frozen=True)
class RetargetedSwing:
    """A swing foot moved to a new ``end`` / touchdown time ``t_end`` mid-swing, from the
    state ``(p, v, a)`` the previous swing reference had at ``t_retarget``: continuous
    position, velocity and acceleration.

    Horizontally a quintic to ``end`` with zero velocity and acceleration at ``t_travel``
    (the later of ``t_end - (1 - travel_end) * swing_duration`` and two thirds of the
    remaining time), then held. Vertically: up to ``top`` (a quintic ending at rest) by
    ``t_top``, held, and down to ``end_z`` with the min-jerk blend of
    :class:`~dcm_drake.core.swing_trajectory.SwingTrajectory` over the last ``lift *
    swing_duration``; if the retarget comes during the descent, one quintic to the
    ground at ``t_end``.
    """

    t_retarget: float
    p: np.ndarray
    v: np.ndarray
    a: np.ndarray
    end: np.ndarray
    t_end: float
    top: float
    t_liftoff: float
    travel_end: float = 0.80
    lift: float = 0.35

    def __post_init__(self):
        for name in ("p", "v", "a", "end"):
            object.__setattr__(self, name, np.asarray(getattr(self, name), float).reshape(3))
        if not self.t_end > self.t_retarget:
            raise InvalidInputError("RetargetedSwing.t_end", f"must be > t_retarget = {self.t_retarget:g} s",
                                    self.t_end)
        D = self.t_end - self.t_liftoff
        rest = self.t_end - self.t_retarget
        t_travel = max(self.t_end - (1.0 - self.travel_end) * D, self.t_retarget + 2.0 / 3.0 * rest)
        object.__setattr__(self, "t_travel", t_travel)
        object.__setattr__(self, "_xy", quintic_boundary(self.p[:2], self.v[:2], self.a[:2], self.end[:2],
                                                         np.zeros(2), np.zeros(2), t_travel - self.t_retarget))
        t_down = self.t_end - self.lift * D
        object.__setattr__(self, "t_down", t_down)
        if self.t_retarget >= t_down - 1e-9:  # already descending: straight to the ground
            object.__setattr__(self, "_z_mode", "descend")
            object.__setattr__(self, "_z", quintic_boundary(self.p[2], self.v[2], self.a[2], self.end[2], 0.0, 0.0,
                                                            rest))
        else:
            top = max(self.top, self.p[2])
            t_top = min(max(self.t_liftoff + self.lift * D, self.t_retarget + 0.5 * (t_down - self.t_retarget)),
                        t_down)
            object.__setattr__(self, "top", top)
            object.__setattr__(self, "t_top", t_top)
            object.__setattr__(self, "_z_mode", "lift")
            object.__setattr__(self, "_z", quintic_boundary(self.p[2], self.v[2], self.a[2], top, 0.0, 0.0,
                                                            t_top - self.t_retarget))

    def evaluate(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Position, velocity and acceleration of the sole at ``t``."""
        from dcm_drake.core.swing_trajectory import quintic

        if t >= self.t_travel:
            xy, vxy, axy = self.end[:2], np.zeros(2), np.zeros(2)
        else:
            xy, vxy, axy = evaluate_quintic(self._xy, t - self.t_retarget)
        if self._z_mode == "descend":
            if t >= self.t_end:
                z, vz, az = self.end[2], 0.0, 0.0
            else:
                z, vz, az = (float(v[0]) for v in evaluate_quintic(self._z, t - self.t_retarget))
        elif t < self.t_top:
            z, vz, az = (float(v[0]) for v in evaluate_quintic(self._z, t - self.t_retarget))
        else:
            h = self.t_end - self.t_down
            s, ds, dds = quintic((t - self.t_down) / h)
            fall = self.top - self.end[2]
            z, vz, az = self.top - fall * s, -fall * ds / h, -fall * dds / h ** 2
        return (np.array([xy[0], xy[1], z]), np.array([vxy[0], vxy[1], vz]), np.array([axy[0], axy[1], az]))


def sole_distance(corners_a: np.ndarray, corners_b: np.ndarray, samples: int = 12) -> float:
    """The distance between two rectangular soles given by their 4 corners (world, in
    order around each sole): points along every edge of one against the other's
    rectangle, both ways (exact to the edge sampling; 0 when they touch or overlap)."""
    def rect_distance(points, corners):
        o = corners[0]
        e1, e2 = corners[1] - o, corners[3] - o
        l1, l2 = np.linalg.norm(e1), np.linalg.norm(e2)
        u1, u2 = e1 / l1, e2 / l2
        d = points - o
        s = np.clip(d @ u1, 0.0, l1)
        t = np.clip(d @ u2, 0.0, l2)
        closest = o + s[:, None] * u1 + t[:, None] * u2
        return np.linalg.norm(points - closest, axis=1).min()

    def edge_points(corners):
        ts = np.linspace(0.0, 1.0, samples)[:, None]
        return np.vstack([corners[i] + ts * (corners[(i + 1) % 4] - corners[i]) for i in range(4)])

    return float(min(rect_distance(edge_points(corners_a), corners_b),
                     rect_distance(edge_points(corners_b), corners_a)))


@dataclass(frozen=True)
class RetargetedTrajectory:
    """A swing reference after a retarget: the sole's path from ``retarget``
    (:class:`RetargetedSwing`), its orientation from ``base`` (the swing as first planned;
    adjustments keep the step's yaw)."""

    base: object
    retarget: RetargetedSwing

    @property
    def top(self) -> float:
        return self.retarget.top

    def evaluate(self, t: float):
        from dataclasses import replace

        position, velocity, acceleration = self.retarget.evaluate(t)
        return replace(self.base.evaluate(t), position=position, velocity=velocity, acceleration=acceleration)
