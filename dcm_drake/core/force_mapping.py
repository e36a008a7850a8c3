"""The force-mapping QP of Section VII, eq. (53), as numbers: pure numpy.

Decision variables ``x = [v_dot (nv), rho (n_rho)]``: generalized accelerations and
contact force magnitudes on friction-pyramid edges at the sole points (``W_c = Q rho``).
The joint torques are not variables: the equations of motion

    M v_dot + C v - tau_g = B tau + sum_feet J_f^T Q_f rho_f

split into the rows of the unactuated velocities (the floating base: constraints on
``x``) and one row per actuator, which gives its torque as an affine function of ``x``,
``tau = T x + t0`` (``B`` selects one velocity per actuator). This is the same problem
as with ``tau`` among the variables (eliminated, not approximated; the inverse-dynamics
QPs of TSID and of Drake's humanoid examples are written this way), with 6 instead of
nv equality rows and nu fewer variables. Constraints::

    (M v_dot - G rho)_u = -(C v - tau_g)_u     floating-base rows of the equations of motion
    J_f v_dot + Jdot_f v = -K_c V_f            for every foot in contact (6-D, eq. 53)
    -tau_max <= T x + t0 <= tau_max            torque limits
    0 <= rho <= rho_max

Costs (weighted least squares, the weights in :class:`QpWeights`)::

    ||A W_c - F_ext,d||^2           eq. (54): sum of the contact forces vs (34)
    ||L_dot - L_dot_d||^2           centroidal angular momentum damping, L_dot_d = -K_L L
    ||(1 - s) f_z,A - s f_z,B||^2   load share between two supporting feet (see
                                    :func:`dcm_drake.core.contact_wrenches.load_share`)
    ||J_sw v_dot + Jdot_sw v - a_sw,d||^2          swing-foot spatial acceleration
    ||J_w v_dot + Jdot_w v - alpha_d||^2           pelvis and torso orientation
    ||v_dot_j - (Kp (q_nom - q) - Kd q_dot)||^2    posture
    small ||v_dot||^2, ||tau||^2, ||rho||^2 regularization

The rate of centroidal angular momentum is written through the contact forces
(``sum (p_k - x_com) x f_k``; gravity has no moment about the CoM), the external
force through ``rho`` only, so the CoM-level tasks cost nothing in ``v_dot`` and the
Hessian is block diagonal.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, fields

import numpy as np

from dcm_drake.core.contact_wrenches import skew
from dcm_drake.errors import InvalidInputError, require_finite


def _require_nonnegative_fields(params) -> None:
    """Every field of ``params`` finite and >= 0 (named ``Class.field`` in the error)."""
    name = type(params).__name__
    for f in fields(params):
        v = getattr(params, f.name)
        require_finite(f"{name}.{f.name}", v)
        if v < 0:
            raise InvalidInputError(f"{name}.{f.name}", "must be >= 0", v)


@dataclass(frozen=True)
class QpWeights:
    """Task weights of the force-mapping QP (costs are ``w ||residual||^2``)."""

    force_external: float = 1.0  # [1/N^2]
    angular_momentum_rate: float = 0.1  # [1/(N m)^2]
    load_share: float = 0.01  # [1/N^2]
    swing_linear: float = 1000.0  # [s^4/m^2]
    swing_angular: float = 300.0
    pelvis_orientation: float = 10.0
    torso_orientation: float = 5.0
    posture: float = 0.5
    posture_legs: float = 0.02
    vdot: float = 1e-4
    tau: float = 1e-6
    rho: float = 1e-6

    def __post_init__(self):
        _require_nonnegative_fields(self)


@dataclass(frozen=True)
class TaskGains:
    """PD gains of the motion tasks (accelerations commanded to the QP)."""

    swing_kp: float = 900.0
    swing_kd: float = 60.0
    swing_rot_kp: float = 600.0
    swing_rot_kd: float = 50.0
    pelvis_kp: float = 300.0
    pelvis_kd: float = 35.0
    torso_kp: float = 200.0
    torso_kd: float = 30.0
    posture_kp: float = 60.0
    posture_kd: float = 15.0
    angular_momentum_kd: float = 2.0  # L_dot_d = -K_L L  [1/s]
    contact_kd: float = 20.0  # stance sole: J v_dot + Jdot v = -K_c V  [1/s]

    def __post_init__(self):
        _require_nonnegative_fields(self)


@dataclass
class FootState:
    """One foot at the current tick (world frame). ``J``: 6 x nv spatial velocity Jacobian
    of the sole frame origin (angular rows first); ``Jdot_v`` its bias acceleration;
    ``wrench_basis``: the constant ``Q`` of the foot in its sole frame
    (:func:`~dcm_drake.core.contact_wrenches.sole_wrench_basis`)."""

    in_contact: bool
    rotation: np.ndarray  # R_WS
    position: np.ndarray  # p_WS
    J: np.ndarray
    Jdot_v: np.ndarray
    velocity: np.ndarray  # V_WS = J v
    wrench_basis: np.ndarray  # (6, n_rho_foot), sole frame
    toe_off: bool = False  # rotating about its toe edge (Section IV-B): toe points only
    contact_points: np.ndarray | None = None  # (n, 3) sole frame, needed for toe-off
    mu: float = 1.0
    n_edges: int = 4


@dataclass
class OrientationTask:
    """Angular acceleration task of one body: ``J`` 3 x nv, ``Jdot_v`` (3)."""

    rotation: np.ndarray
    angular_velocity: np.ndarray
    J: np.ndarray
    Jdot_v: np.ndarray
    rotation_desired: np.ndarray


@dataclass
class SwingTask:
    """Desired sole motion of the swing foot (index into the feet)."""

    foot: int
    position: np.ndarray
    velocity: np.ndarray
    acceleration: np.ndarray
    rotation: np.ndarray  # desired R_WS
    angular_velocity: np.ndarray
    angular_acceleration: np.ndarray


@dataclass
class QpInput:
    """Everything the QP needs at one tick, gathered from the plant by the Drake system."""

    M: np.ndarray
    bias: np.ndarray  # C(q, v) v - tau_g  (nv)
    q_posture: np.ndarray
    v_posture: np.ndarray
    feet: list[FootState]
    com: np.ndarray
    angular_momentum: np.ndarray
    force_external_desired: np.ndarray
    load_share: tuple[float, float] | None  # vertical load fractions of the feet, if both support
    swing: SwingTask | None
    orientation_tasks: list[tuple[OrientationTask, float, float, float]]  # task, weight, kp, kd


def rotation_error(R_desired: np.ndarray, R: np.ndarray) -> np.ndarray:
    """Rotation vector (axis * angle, world frame, angle in [0, pi]) of ``R_desired R^T``.

    Accurate over the whole range: near 0 from the skew part, near pi (where the skew
    part vanishes) from the symmetric part, whose largest column is the axis."""
    E = R_desired @ R.T
    w = np.array([E[2, 1] - E[1, 2], E[0, 2] - E[2, 0], E[1, 0] - E[0, 1]])
    c = max(-1.0, min(1.0, 0.5 * (E[0, 0] + E[1, 1] + E[2, 2] - 1.0)))
    s = 0.5 * math.sqrt(w @ w)  # sin(angle) >= 0
    angle = math.atan2(s, c)
    if angle < 1e-6:
        return 0.5 * w  # angle * axis = w / (2 sinc): first order
    if angle < math.pi - 1e-3:
        return w * (angle / (2.0 * s))
    # Near pi: E + E^T = 2 cos I + 2 (1 - cos) a a^T.
    S = 0.5 * (E + E.T) - c * np.eye(3)
    k = int(np.argmax(np.diag(S)))
    axis = S[:, k] / math.sqrt(max(S[k, k], 1e-300))
    axis /= np.linalg.norm(axis)
    if axis @ w < 0.0:  # the sign the skew part still carries
        axis = -axis
    return angle * axis


@dataclass(frozen=True)
class QpLayout:
    """Sizes and slices of the decision vector ``[v_dot, rho]`` for one contact set: only
    the feet in contact (``contact_feet``, indices into the feet) carry force variables."""

    nv: int
    nu: int
    rho_per_foot: tuple[int, ...]  # force variables of every foot, in contact or not
    contact_feet: tuple[int, ...]

    @property
    def n_rho(self) -> int:
        return sum(self.rho_per_foot[i] for i in self.contact_feet)

    @property
    def n(self) -> int:
        return self.nv + self.n_rho

    @property
    def vdot(self) -> slice:
        return slice(0, self.nv)

    def rho(self, foot: int | None = None) -> slice:
        """The force variables of ``foot`` (which must be in contact), or all of them."""
        start = self.nv
        if foot is None:
            return slice(start, self.n)
        for i in self.contact_feet:
            if i == foot:
                return slice(start, start + self.rho_per_foot[i])
            start += self.rho_per_foot[i]
        raise ValueError(f"foot {foot} is not in contact in this layout")


@dataclass
class QpMatrices:
    """``A_eq x = b_eq`` (the unactuated rows of the equations of motion, then 6 rows per
    foot in contact), torques ``tau = T x + t0`` with ``tau_lower <= tau <= tau_upper``
    (so ``tau_lower - t0 <= T x <= tau_upper - t0``), ``lb <= rho <= ub``, cost
    ``0.5 x^T H x + g^T x`` (as Drake's QuadraticCost)."""

    A_eq: np.ndarray
    b_eq: np.ndarray
    T: np.ndarray
    t0: np.ndarray
    tau_lower: np.ndarray
    tau_upper: np.ndarray
    lb: np.ndarray
    ub: np.ndarray
    H: np.ndarray
    g: np.ndarray
    Q_feet: dict[int, np.ndarray] = field(default_factory=dict)  # force rows (3 x n_rho_f) per foot in contact

    @property
    def n_eom(self) -> int:
        """Rows of ``A_eq`` that are equations of motion (the rest are contact rows)."""
        return self.A_eq.shape[0] - 6 * len(self.Q_feet)

    def torques(self, x: np.ndarray) -> np.ndarray:
        return self.T @ x + self.t0


@dataclass(frozen=True)
class QpLimits:
    B: np.ndarray  # (nv, nu): one 1 per column (actuator k drives velocity actuated_v[k])
    torque_limits: np.ndarray  # (nu,)
    rho_max: float
    mu: float
    posture_v_indices: np.ndarray
    posture_q_nominal: np.ndarray
    posture_is_leg: np.ndarray  # bool per posture joint

    @property
    def actuated_v(self) -> np.ndarray:
        """The velocity index each actuator drives (``B[actuated_v[k], k] = 1``)."""
        return np.argmax(self.B, axis=0)

    @property
    def unactuated_v(self) -> np.ndarray:
        return np.flatnonzero(~self.B.any(axis=1))

    def check(self) -> None:
        B = np.asarray(self.B)
        nv, nu = B.shape
        ok = np.isin(B, (0.0, 1.0)).all() and (B.sum(axis=0) == 1).all() and (B.sum(axis=1) <= 1).all()
        if not ok:
            raise InvalidInputError("QpLimits.B", "must select one velocity per actuator and drive each velocity "
                                    "by at most one actuator", B.tolist())
        if nv - nu < 6:
            raise InvalidInputError("QpLimits.B", "leaves fewer than 6 unactuated velocities: a floating base has 6",
                                    nv - nu)


@dataclass(frozen=True)
class QpTemplate:
    """The parts of the QP that do not change from tick to tick, for one layout
    (:func:`make_template`)."""

    actuated_v: np.ndarray
    unactuated_v: np.ndarray
    lb: np.ndarray  # rho bounds
    ub: np.ndarray
    H: np.ndarray  # regularization and posture weights on the diagonal
    posture_weights: np.ndarray


def make_template(layout: QpLayout, limits: QpLimits, weights: QpWeights) -> QpTemplate:
    """The row split of the equations of motion, the force bounds, and the regularization
    and posture weights (a diagonal of the Hessian) of ``layout``."""
    limits.check()
    nv = layout.nv
    lb = np.zeros(layout.n_rho)
    ub = np.full(layout.n_rho, limits.rho_max)
    diag = np.concatenate([np.full(nv, weights.vdot), np.full(layout.n_rho, weights.rho)])
    w_post = np.where(limits.posture_is_leg, weights.posture_legs, weights.posture)
    diag[limits.posture_v_indices] += w_post
    for a in (lb, ub):
        a.flags.writeable = False
    return QpTemplate(limits.actuated_v, limits.unactuated_v, lb, ub, np.diag(2.0 * diag), w_post)


def assemble(data: QpInput, layout: QpLayout, limits: QpLimits, weights: QpWeights,
             gains: TaskGains, template: QpTemplate | None = None) -> QpMatrices:
    """The QP of eq. (53) for one tick (``layout`` matches the feet in contact);
    ``template``: :func:`make_template` of the same layout, limits and weights, if known."""
    nv, n = layout.nv, layout.n
    tpl = make_template(layout, limits, weights) if template is None else template
    n_contact = len(layout.contact_feet)
    # [M, -G]: the equations of motion's map from x to the generalized forces of the
    # actuators (G = sum_f J_f^T Q_f: the contact forces in generalized coordinates).
    D = np.empty((nv, n))
    D[:, :nv] = data.M
    A_contact = np.zeros((6 * n_contact, n))
    b_contact = np.empty(6 * n_contact)
    lb, ub = tpl.lb, tpl.ub
    H = tpl.H.copy()
    g = np.zeros(n)
    force_rows, moment_rows, normal_rows = {}, [], []
    for row, i in enumerate(layout.contact_feet):
        foot = data.feet[i]
        sl = layout.rho(i)
        rows = slice(6 * row, 6 * row + 6)
        if foot.toe_off:
            torque_W, force_W, toe_columns = _toe_off_basis(foot)
            ub = ub.copy()
            ub[sl.start - nv + np.flatnonzero(~toe_columns)] = 0.0  # heel unloaded
            A_contact[rows, :nv], b_contact[rows] = _toe_contact_rows(foot, gains.contact_kd)
            D[:, sl] = -(foot.J.T @ np.vstack([torque_W, force_W]))
        else:
            W = (foot.rotation @ foot.wrench_basis.reshape(2, 3, -1)).reshape(6, -1)  # world frame
            torque_W, force_W = W[:3], W[3:]
            A_contact[rows, :nv] = foot.J
            b_contact[rows] = -foot.Jdot_v - gains.contact_kd * foot.velocity
            np.matmul(foot.J.T, W, out=D[:, sl])
            np.negative(D[:, sl], out=D[:, sl])
        force_rows[i] = force_W
        r = foot.position - data.com
        moment = torque_W.copy()  # + r x f, about the CoM
        moment[0] += r[1] * force_W[2] - r[2] * force_W[1]
        moment[1] += r[2] * force_W[0] - r[0] * force_W[2]
        moment[2] += r[0] * force_W[1] - r[1] * force_W[0]
        moment_rows.append(moment)
        normal_rows.append(force_W[2])  # vertical component
    u, a = tpl.unactuated_v, tpl.actuated_v
    A_eq = np.concatenate([D[u], A_contact])
    b_eq = np.concatenate([-data.bias[u], b_contact])
    T, t0 = D[a], data.bias[a]
    # Force-level tasks on rho, stacked: eq. (54) (the sum of the contact forces against
    # F_ext,d of (34)), the centroidal angular momentum damping through the contact
    # moments about the CoM, the load share between two supporting feet.
    if n_contact:
        blocks = [np.hstack(list(force_rows.values())), np.hstack(moment_rows)]
        targets = [data.force_external_desired, -gains.angular_momentum_kd * data.angular_momentum]
        w = [weights.force_external] * 3 + [weights.angular_momentum_rate] * 3
        if data.load_share is not None and n_contact == 2:
            s = [data.load_share[i] for i in layout.contact_feet]
            blocks.append(np.hstack([s[1] * normal_rows[0], -s[0] * normal_rows[1]])[None, :])
            targets.append(np.zeros(1))
            w.append(weights.load_share)
        _add_ls(H, g, layout.rho(), np.vstack(blocks), np.concatenate(targets), np.array(w))
    # Acceleration-level tasks on v_dot, stacked: swing foot, pelvis and torso orientation.
    blocks, targets, w = [], [], []
    if data.swing is not None:
        sw = data.swing
        foot = data.feet[sw.foot]
        alpha = (sw.angular_acceleration + gains.swing_rot_kp * rotation_error(sw.rotation, foot.rotation)
                 + gains.swing_rot_kd * (sw.angular_velocity - foot.velocity[:3]))
        acc = (sw.acceleration + gains.swing_kp * (sw.position - foot.position)
               + gains.swing_kd * (sw.velocity - foot.velocity[3:]))
        blocks.append(foot.J)
        targets += [alpha - foot.Jdot_v[:3], acc - foot.Jdot_v[3:]]
        w += [weights.swing_angular] * 3 + [weights.swing_linear] * 3
    for task, weight, kp, kd in data.orientation_tasks:
        alpha = kp * rotation_error(task.rotation_desired, task.rotation) - kd * task.angular_velocity
        blocks.append(task.J)
        targets.append(alpha - task.Jdot_v)
        w += [weight] * 3
    if blocks:
        _add_ls(H, g, layout.vdot, np.vstack(blocks), np.concatenate(targets), np.array(w))
    # Posture (its weights are on the template's diagonal).
    target = gains.posture_kp * (limits.posture_q_nominal - data.q_posture) - gains.posture_kd * data.v_posture
    g[limits.posture_v_indices] -= 2.0 * tpl.posture_weights * target
    # Torque regularization, w ||T x + t0||^2 (the torques are affine in x).
    if weights.tau > 0.0:
        H += (2.0 * weights.tau) * (T.T @ T)
        g += (2.0 * weights.tau) * (T.T @ t0)
    return QpMatrices(A_eq, b_eq, T, t0, -limits.torque_limits, limits.torque_limits, lb, ub, H, g, force_rows)


def _toe_off_basis(foot: FootState):
    """Wrench basis of a foot rotating about its toe edge: pyramids around the ground
    normal (world z) at the toe points (those with the largest sole-frame x); the
    columns of the other points are kept (their forces are bounded to zero)."""
    from dcm_drake.core.contact_wrenches import friction_pyramid, wrench_basis

    R, p = foot.rotation, foot.position
    points_S = foot.contact_points
    toe = points_S[:, 0] > points_S[:, 0].max() - 1e-9
    edges = friction_pyramid([0.0, 0.0, 1.0], foot.mu, foot.n_edges, tangent=R[:, 0])
    Q = wrench_basis(p + points_S @ R.T, p, edges)
    return Q[:3], Q[3:], np.repeat(toe, foot.n_edges)


def _toe_contact_rows(foot: FootState, kd: float):
    """5 constraints of the toe edge (the 6th row, rotation about the toe axis, is zero):
    angular acceleration about the sole's x and z axes and the toe point's linear
    acceleration (damped like any stance foot)."""
    R = foot.rotation
    points_S = foot.contact_points
    toe_S = points_S[points_S[:, 0] > points_S[:, 0].max() - 1e-9].mean(axis=0)
    r = R @ toe_S
    Jw, Jv = foot.J[:3], foot.J[3:]
    w = foot.velocity[:3]
    rows = np.zeros((6, Jw.shape[1]))
    b = np.zeros(6)
    Jw_S, bias_w_S, w_S = R.T @ Jw, R.T @ foot.Jdot_v[:3], R.T @ w
    for k in (0, 2):  # about the sole x and z axes; y (the toe axis) stays free
        rows[k] = Jw_S[k]
        b[k] = -bias_w_S[k] - kd * w_S[k]
    rows[3:] = Jv - skew(r) @ Jw
    v_toe = foot.velocity[3:] + np.cross(w, r)
    b[3:] = -(foot.Jdot_v[3:] - skew(r) @ foot.Jdot_v[:3] + np.cross(w, np.cross(w, r))) - kd * v_toe
    return rows, b


def _add_ls(H: np.ndarray, g: np.ndarray, cols: slice, A: np.ndarray, b: np.ndarray, w) -> None:
    """Add ``sum_i w_i (A_i x[cols] - b_i)^2`` (row weights ``w``) to ``0.5 x^T H x + g^T x``."""
    WA = (2.0 * np.asarray(w, dtype=float))[:, None] * A
    H[cols, cols] += A.T @ WA
    g[cols] -= WA.T @ b
