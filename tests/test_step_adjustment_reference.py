"""The humanoid step adjustment against references that do not use its code: the QP of
``core/step_adjustment.py``'s docstring set up from its definition and solved by Drake,
and the distance between two soles computed exactly (segment and face distances)."""

import math

import numpy as np
import pytest
from pydrake.solvers import MathematicalProgram, Solve

from dcm_drake.core.footstep_plan import Foothold, PlanLimits, straight_walk
from dcm_drake.core.generators import make_generator
from dcm_drake.core.preview import preview_window
from dcm_drake.core.sole_geometry import sole_distance
from dcm_drake.core.step_adjustment.one_step import adjust_step
from dcm_drake.core.step_adjustment.params import StepAdjustmentParams, StepProblem
from dcm_drake.core.step_adjustment.stance_frame import INSIDE_STRICT_LIMITS
from dcm_drake.core.step_adjustment.targets import step_targets, terrain_regions

DZ, G = 0.85, 9.81
HALF_SOLE = (0.11, 0.05)
FLOOR = terrain_regions(None, 0.22, 0.1, 0.01)


# ---- the one-step QP ----------------------------------------------------------------------------
def turned_plan(yaw: float, limits: PlanLimits):
    """Six 0.3 m steps (0.8 s, 0.2 s double support) turned by ``yaw`` about the origin."""
    base = straight_walk(6, 0.3, 0.19, t_step=0.8, t_ds=0.2, t_initial_transfer=0.8, limits=limits)
    c, s = math.cos(yaw), math.sin(yaw)
    R = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])

    def turn(f):
        return Foothold(R @ f.position, f.yaw + yaw, f.side)

    return base.replace(initial_left=turn(base.initial_left), initial_right=turn(base.initial_right),
                        steps=tuple(turn(f) for f in base.steps))


def touchdown_dcm(gen, plan, k, landing_xy=None):
    """Where the generator's SS_k reference ends (the DCM the plan wants at touchdown), with
    step k's foothold moved to ``landing_xy`` (default: as planned)."""
    if landing_xy is not None:
        f = plan.steps[k - 1]
        plan = plan.with_step(k - 1, Foothold([landing_xy[0], landing_xy[1], f.position[2]], f.yaw, f.side))
    ss = gen.step_reference(preview_window(plan, k, 4)).single_support(0)
    return ss.evaluate(ss.end_time)[0][:2]


def reference_qp(plan, gen, k, t, dcm_xy, params):
    """The QP of the module docstring, built from its definition: the touchdown DCM the plan
    wants from the generator (affine in the foothold: its slope from a 5 cm move), the
    ankle's CoP offset as the share of the deviation ``ankle_fraction`` of the half sole
    absorbs at the nominal time, the VRP held there (eq. 20), and the feasible set as
    linear constraints in world coordinates from ``PlanLimits``' definitions (length and
    width in the frame of the foot the step is taken from; the lateral minimum the larger
    of ``min_lateral_distance`` and ``min_step_width``), each kept ``INSIDE_STRICT_LIMITS``
    (1 um) inside the plan's limits (FootstepPlan's lateral rule is strict, and it measures
    length and width from world positions, i.e. rounded), the planned step after it
    reachable from the new foothold. Solved by Drake. Returns ``(u, tau, cost, cost_of)``
    with ``cost_of(u, tau)`` the QP's cost function and ``feasible(u)``."""
    lim = plan.limits
    ss = gen.step_reference(preview_window(plan, k, 4)).single_support(0)
    stance = preview_window(plan, k, 4).feet[0]
    s = stance.position[:2]
    T_nom = ss.end_time - t
    tau_nom = math.exp(gen.omega * T_nom)
    n = plan.steps[k - 1].position[:2]
    td_nom = touchdown_dcm(gen, plan, k)
    slope = (touchdown_dcm(gen, plan, k, n + [0.05, 0.0])[0] - td_nom[0]) / 0.05
    R = np.array([[math.cos(stance.yaw), -math.sin(stance.yaw)], [math.sin(stance.yaw), math.cos(stance.yaw)]])
    c_max = params.ankle_fraction * np.asarray(HALF_SOLE)
    c_local = np.clip(R.T @ (tau_nom * (dcm_xy - s) - (td_nom - s)) / (tau_nom - 1.0), -c_max, c_max)
    r = s + R @ c_local  # the VRP's footprint, shifted by the ankle

    def cost_of(u, tau):
        res = [r[i] + tau * (dcm_xy[i] - r[i]) - td_nom[i] - slope * (u[i] - n[i]) for i in range(2)]
        return (params.w_step * ((u[0] - n[0]) ** 2 + (u[1] - n[1]) ** 2)
                + params.w_offset * (res[0] ** 2 + res[1] ** 2) + params.w_time * (tau - tau_nom) ** 2)

    side = plan.steps[k - 1].side.sign
    inside = INSIDE_STRICT_LIMITS
    lat = max(params.min_lateral_distance, lim.min_step_width + inside)
    L, W = lim.max_step_length - inside, lim.max_step_width - inside
    fwd, left = R[:, 0], R[:, 1]
    m = plan.steps[k].position[:2]

    def rows(u):
        """Constraint expressions that must be >= 0."""
        step, after = [u[i] - s[i] for i in range(2)], [m[i] - u[i] for i in range(2)]
        along = lambda axis, v: axis[0] * v[0] + axis[1] * v[1]
        return [L - along(fwd, step), L + along(fwd, step),
                side * along(left, step) - lat, W - side * along(left, step),
                L - along(fwd, after), L + along(fwd, after),
                -side * along(left, after) - lat, W + side * along(left, after)]

    tau_lo = math.exp(gen.omega * min(params.min_remaining_time, T_nom))
    tau_hi = math.exp(gen.omega * (T_nom + params.max_delay))
    mp = MathematicalProgram()
    u = mp.NewContinuousVariables(2, "u")
    tau = mp.NewContinuousVariables(1, "tau")[0]
    mp.AddQuadraticCost(cost_of(u, tau))
    for row in rows(u):
        mp.AddLinearConstraint(row >= 0)
    mp.AddBoundingBoxConstraint(tau_lo, tau_hi, tau)
    result = Solve(mp)
    assert result.is_success()

    def feasible(u_xy, tau_value, tol=1e-9):
        return min(rows(u_xy)) >= -tol and tau_lo - 1e-9 * tau_lo <= tau_value <= tau_hi + 1e-9 * tau_hi

    return result.GetSolution(u), result.GetSolution(tau), result.get_optimal_cost(), cost_of, feasible


def one_step_problem(plan, gen, k, t, offset_local):
    """SS_k of ``plan`` ``t`` s in, the DCM off its reference by ``offset_local`` (in the
    stance foot's frame); with the plan's own step targets."""
    w = preview_window(plan, k, 4)
    ss = gen.step_reference(w).single_support(0)
    yaw = w.feet[0].yaw
    R = np.array([[math.cos(yaw), -math.sin(yaw)], [math.sin(yaw), math.cos(yaw)]])
    dcm = ss.evaluate(t)[0] + np.r_[R @ np.asarray(offset_local, float), 0.0]
    T = ss.end_time - t
    targets = step_targets(plan, gen, 4)
    return StepProblem(dcm, w.feet[0], targets[k - 1], T, T, plan.steps[k], gen.omega, HALF_SOLE)


OFFSETS = [(0.0, 0.12), (0.0, -0.15), (0.2, 0.05), (-0.12, 0.0), (0.3, -0.3), (0.0, 0.05)]


@pytest.mark.parametrize("min_step_width", [0.0, 0.16], ids=["min_width_0", "min_width_0.16"])
@pytest.mark.parametrize("yaw", [0.0, 0.7], ids=["yaw_0", "yaw_0.7"])
@pytest.mark.parametrize("offset", OFFSETS, ids=[f"offset{i}" for i in range(len(OFFSETS))])
def test_closed_form_is_the_optimum_of_the_reference_qp(offset, yaw, min_step_width):
    """The closed form's step and time: feasible for the reference constraints, its reported
    cost the reference cost there, no dearer than Drake's optimum of the reference QP (the
    QP is strictly convex: that is the optimum), and within Drake's solver accuracy of its
    solution (measured 9e-6 m, 3e-5 relative in tau; bounds 3x). With ``min_step_width =
    0.16`` (above ``min_lateral_distance``) the lateral bound of a push towards the stance
    foot is the plan's limit."""
    plan = turned_plan(yaw, PlanLimits(min_step_width=min_step_width))
    gen = make_generator("cds", DZ, G)
    params = StepAdjustmentParams(two_step=False)
    k, t = 3, 0.15  # the right foot swings, the left one stands
    prob = one_step_problem(plan, gen, k, t, offset)
    u_ref, tau_ref, cost_ref, cost_of, feasible = reference_qp(plan, gen, k, t, prob.dcm[:2], params)
    r = adjust_step(prob, params, plan.limits, FLOOR)
    u = r.position[:2]
    assert feasible(u, r.tau)
    assert r.cost == pytest.approx(cost_of(u, r.tau), rel=1e-12, abs=1e-15)
    assert r.cost <= cost_ref + 1e-9  # measured: at most 2e-8 apart (Drake's tolerance)
    np.testing.assert_allclose(u, u_ref, atol=3e-5)
    assert r.tau == pytest.approx(tau_ref, rel=1e-4)
    if offset == (0.0, 0.12):  # pushed towards the stance foot: the lateral bound is active
        stance = prob.stance
        lateral = -(np.array([-math.sin(stance.yaw), math.cos(stance.yaw)]) @ (u - stance.position[:2]))
        assert lateral == pytest.approx(max(0.13, min_step_width + INSIDE_STRICT_LIMITS), abs=1e-9)
        assert lateral > min_step_width  # FootstepPlan's rule (strict)


def test_an_adjusted_step_at_the_plan_s_lateral_limit_is_a_valid_plan():
    """With ``min_step_width >= min_lateral_distance`` the one-step adjuster put the foot
    exactly at ``min_step_width``, which FootstepPlan rejects (it requires ``>``); the walk
    then dropped the adjustment (``n_rejected_adjustments``)."""
    plan = turned_plan(0.0, PlanLimits(min_step_width=0.16))
    gen = make_generator("cds", DZ, G)
    prob = one_step_problem(plan, gen, 3, 0.15, (0.0, 0.12))
    r = adjust_step(prob, StepAdjustmentParams(two_step=False), plan.limits, FLOOR)
    f = plan.steps[2]
    plan.with_step(2, Foothold(r.position, f.yaw, f.side))


@pytest.mark.parametrize("generator", ["cds", "disc", "ht"])
def test_on_the_fig9_plan_the_dcm_on_its_reference_keeps_the_plan(generator):
    """The Fig. 9 plan (four 0.5 m steps, the robot's 0.22 m sole): with the DCM on the
    generator's reference the adjuster returns the planned step (to rounding) at every time
    of SS_2 and SS_3, so what the walk adjusts is the DCM's tracking error; a 40 mm forward
    DCM offset 0.25 s into SS_2 (what the cds walk shows) moves the step by more than the 2 mm
    tolerance (measured: 2.36 mm cds and disc, 1.65 mm ht), 30 mm by nothing (the ankle
    takes it)."""
    plan = straight_walk(4, 0.5, 0.2, t_step=0.8, t_ds=0.2, t_initial_transfer=0.8)
    gen = make_generator(generator, 0.8, G)
    params = StepAdjustmentParams()
    for k in (2, 3):
        for t in np.linspace(0.0, 0.55, 12):
            r = adjust_step(one_step_problem(plan, gen, k, t, (0.0, 0.0)), params, plan.limits, FLOOR)
            np.testing.assert_allclose(r.position, plan.steps[k - 1].position, atol=1e-15)
    moved = {}
    for ahead in (0.03, 0.04):
        r = adjust_step(one_step_problem(plan, gen, 2, 0.25, (ahead, 0.0)), params, plan.limits, FLOOR)
        moved[ahead] = float(np.linalg.norm(r.position[:2] - plan.steps[1].position[:2]))
    assert moved[0.03] == 0.0
    assert moved[0.04] == pytest.approx({"cds": 2.36e-3, "disc": 2.36e-3, "ht": 1.65e-3}[generator], abs=5e-6)
    assert (moved[0.04] > params.tolerance) == (generator != "ht")


EXTREME_OFFSETS = OFFSETS + [(0.6, 0.6), (-0.6, -0.6), (0.8, -0.1), (0.0, 0.5), (0.0, -0.5)]


@pytest.mark.parametrize("yaw", [0.0, 0.7, 2.3, -1.9])
def test_every_adjusted_step_at_any_bound_is_a_valid_plan(yaw):
    """What the adjuster proposes (one step, or two) passes FootstepPlan's own validation for
    pushes that reach every bound of its box (lateral minimum at ``min_lateral_distance`` or
    at ``min_step_width`` above it, the step width and length, also tight limits), on plans
    turned by ``yaw``. Before the adjuster kept inside the plan's limits, 308 of the 704
    cases (four yaws) were refused: at ``min_step_width`` (strict) and, on turned plans, at the step
    width and length (reached exactly in the stance frame, a rounding over them as the plan
    measures them from world positions)."""
    gen = make_generator("cds", DZ, G)
    checked = 0
    for min_step_width in (0.0, 0.13, 0.16, 0.18):
        for width, length in ((0.6, 0.9), (0.25, 0.35)):
            plan = turned_plan(yaw, PlanLimits(min_step_width=min_step_width, max_step_width=width,
                                               max_step_length=length))
            f = plan.steps[2]
            for offset in EXTREME_OFFSETS:
                prob = one_step_problem(plan, gen, 3, 0.15, offset)
                for two in (False, True):
                    r = adjust_step(prob, StepAdjustmentParams(two_step=two), plan.limits, FLOOR)
                    adjusted = plan.with_step(2, Foothold(r.position, f.yaw, f.side))
                    if r.next_position is not None:
                        g = plan.steps[3]
                        adjusted.with_step(3, Foothold(r.next_position, g.yaw, g.side))
                    checked += 1
    assert checked == 4 * 2 * len(EXTREME_OFFSETS) * 2


def test_an_adjusted_step_is_a_valid_plan_with_the_default_limits():
    """What the walk applies must pass the plan's own validation (FootstepPlan, independent
    of the adjuster's box), for every push of the QP test, yawed or not."""
    gen = make_generator("cds", DZ, G)
    for yaw in (0.0, 0.7):
        plan = turned_plan(yaw, PlanLimits())
        for offset in OFFSETS:
            prob = one_step_problem(plan, gen, 3, 0.15, offset)
            r = adjust_step(prob, StepAdjustmentParams(two_step=False), plan.limits, FLOOR)
            f = plan.steps[2]
            plan.with_step(2, Foothold(r.position, f.yaw, f.side))


# ---- the distance between two soles -----------------------------------------------------------
def point_segment(p, a, b):
    d = b - a
    t = min(max((p - a) @ d / (d @ d), 0.0), 1.0)
    return float(np.linalg.norm(p - (a + t * d)))


def segment_segment(p1, q1, p2, q2):
    """Exact distance between two segments (Ericson, Real-Time Collision Detection, 5.1.9)."""
    d1, d2, r = q1 - p1, q2 - p2, p1 - p2
    a, e, f, c, b = d1 @ d1, d2 @ d2, d2 @ r, d1 @ r, d1 @ d2
    den = a * e - b * b
    s = min(max((b * f - c * e) / den, 0.0), 1.0) if den > 1e-300 else 0.0
    t = (b * s + f) / e
    if t < 0.0:
        t, s = 0.0, min(max(-c / a, 0.0), 1.0)
    elif t > 1.0:
        t, s = 1.0, min(max((b - c) / a, 0.0), 1.0)
    return float(np.linalg.norm(p1 + s * d1 - (p2 + t * d2)))


def edges(corners):
    return [(corners[i], corners[(i + 1) % 4]) for i in range(4)]


def in_rectangle(p, corners):
    """Whether the projection of ``p`` onto the rectangle's plane lies inside it."""
    o, e1, e2 = corners[0], corners[1] - corners[0], corners[3] - corners[0]
    s, t = (p - o) @ e1 / (e1 @ e1), (p - o) @ e2 / (e2 @ e2)
    return 0.0 <= s <= 1.0 and 0.0 <= t <= 1.0


def normal(corners):
    n = np.cross(corners[1] - corners[0], corners[3] - corners[0])
    return n / np.linalg.norm(n)


def point_rectangle(p, corners):
    if in_rectangle(p, corners):
        return abs((p - corners[0]) @ normal(corners))
    return min(point_segment(p, a, b) for a, b in edges(corners))


def pierces(p, q, corners):
    """Whether the segment crosses the rectangle's plane inside it."""
    n = normal(corners)
    dp, dq = (p - corners[0]) @ n, (q - corners[0]) @ n
    if dp * dq > 0.0 or dp == dq:
        return False
    return in_rectangle(p + dp / (dp - dq) * (q - p), corners)


def exact_sole_distance(A, B):
    """Two convex planar quadrilaterals in 3-D: 0 if an edge of one pierces the other (or,
    coplanar, two edges cross: their distance is 0), else the least of the vertex-face and
    edge-edge distances (the closest features of two disjoint convex polygons)."""
    if any(pierces(p, q, B) for p, q in edges(A)) or any(pierces(p, q, A) for p, q in edges(B)):
        return 0.0
    return min([point_rectangle(p, B) for p in A] + [point_rectangle(p, A) for p in B]
               + [segment_segment(p, q, r, s) for p, q in edges(A) for r, s in edges(B)])


def rotation(roll, pitch, yaw):
    cr, sr, cp, sp, cy, sy = math.cos(roll), math.sin(roll), math.cos(pitch), math.sin(pitch), math.cos(yaw), \
        math.sin(yaw)
    return (np.array([[cy, -sy, 0], [sy, cy, 0], [0, 0, 1]]) @ np.array([[cp, 0, sp], [0, 1, 0], [-sp, 0, cp]])
            @ np.array([[1, 0, 0], [0, cr, -sr], [0, sr, cr]]))


LOCAL = np.array([[0.11, 0.05, 0.0], [-0.11, 0.05, 0.0], [-0.11, -0.05, 0.0], [0.11, -0.05, 0.0]])


def sole(x, y, z=0.0, yaw=0.0, roll=0.0, pitch=0.0):
    return LOCAL @ rotation(roll, pitch, yaw).T + [x, y, z]


def test_exact_reference_distance_closed_forms():
    # the reference itself on cases with a known answer
    assert exact_sole_distance(sole(0, 0.095), sole(0, -0.095)) == pytest.approx(0.09, abs=1e-15)
    assert exact_sole_distance(sole(0, 0), sole(0.25, 0.14)) == pytest.approx(0.05, abs=1e-15)  # corner to corner
    assert exact_sole_distance(sole(0, 0), sole(0, 0, 0.07)) == pytest.approx(0.07, abs=1e-15)
    # a sole turned 45 deg whose corner points at the other's long edge, 2 cm away
    half_diag = math.hypot(0.11, 0.05)
    corner_yaw = math.atan2(0.05, 0.11)
    B = sole(0.0, 0.05 + 0.02 + half_diag, 0.0, yaw=-math.pi / 2 + corner_yaw)
    assert exact_sole_distance(sole(0, 0), B) == pytest.approx(0.02, abs=1e-12)
    # an edge through the other sole (tilted, crossing it): 0
    assert exact_sole_distance(sole(0, 0), sole(0.0, 0.0, 0.0, yaw=math.pi / 2, roll=0.3)) == 0.0


def random_pairs(rng, n, tilt, dz):
    for _ in range(n):
        A = sole(0.0, 0.0, 0.0, rng.uniform(-math.pi, math.pi), *rng.uniform(-tilt, tilt, 2))
        B = sole(*rng.uniform(-0.3, 0.3, 2), rng.uniform(-dz, dz), rng.uniform(-math.pi, math.pi),
                 *rng.uniform(-tilt, tilt, 2))
        yield A, B


def test_sole_distance_of_flat_soles_of_any_yaw_is_exact():
    """Soles parallel to the ground, each at any yaw (the walk's soles at rest): the
    sampled distance is exact -- the closest points of two disjoint convex polygons include
    a vertex, and the vertices are sampled -- apart or overlapping (measured 8e-17 m)."""
    rng = np.random.default_rng(0)
    apart = 0
    for A, B in random_pairs(rng, 2000, 0.0, 0.0):
        exact = exact_sole_distance(A, B)
        apart += exact > 0
        assert sole_distance(A, B) == pytest.approx(exact, abs=1e-12)
    for A, B in random_pairs(rng, 500, 0.0, 0.05):  # parallel, at different heights
        assert sole_distance(A, B) == pytest.approx(exact_sole_distance(A, B), abs=1e-12)
    assert apart > 500  # both kinds of pairs occur


def test_sole_distance_of_tilted_soles_overestimates_by_at_most_4_mm():
    """Soles tilted by up to 0.3 rad (17 deg) in roll and pitch, 5 cm apart in height at
    most: the sampled distance never underestimates (its points lie on the soles) and
    overestimates by at most 3.5 mm (measured over these 3000 pairs: 2.3 mm when they are
    apart, 3.5 mm when they interpenetrate; bound 4 mm). So the push sweep's smallest
    measured distance of 1.5 cm means the soles stayed at least 1.1 cm apart."""
    rng = np.random.default_rng(0)
    worst = 0.0
    for A, B in random_pairs(rng, 3000, 0.3, 0.05):
        exact, sampled = exact_sole_distance(A, B), sole_distance(A, B)
        assert sampled >= exact - 1e-12
        worst = max(worst, sampled - exact)
    assert worst < 4e-3
    assert worst > 1e-3  # the sampling error is real for tilted soles: the test sees it
