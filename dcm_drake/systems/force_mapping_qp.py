"""The force-mapping whole-body QP (Section VII, eq. 53) as a Drake system.

The ``MathematicalProgram`` (one per contact set) is built once; every control tick a
periodic discrete update gathers the dynamics and kinematics from the controller's
plant model, updates the constraint and cost coefficients
(:mod:`dcm_drake.core.force_mapping` assembles the numbers: accelerations and contact
forces are the variables, the torques follow from the actuated rows of the equations of
motion) and solves it with the chosen backend (:mod:`dcm_drake.solvers.qp_backends`:
DAQP with a persistent workspace, warm-started from the last working set, by default;
ProxQP; Drake's OSQP or Clarabel). The torques, the planned contact forces and the status
are discrete state, each group a state output port (read in C++, no Python call): the
actuation is zero-order held between ticks (no direct feedthrough). A tick whose solve
fails does not stop the simulation: the previous torques are applied with joint damping,
and the failure is counted in the ``qp_status`` output.
"""

from __future__ import annotations

import time

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.math import RotationMatrix
from pydrake.multibody.tree import JacobianWrtVariable
from pydrake.solvers import MathematicalProgram
from pydrake.systems.framework import EventStatus, LeafSystem

from dcm_drake.core.angles import mean_yaw
from dcm_drake.core.contact_wrenches import load_share, sole_wrench_basis
from dcm_drake.core.dcm import GRAVITY
from dcm_drake.core.external_wrench import contact_force_ecmp, force_line_point, shift_wrench
from dcm_drake.core.footstep_plan import FootGeometry, Side
from dcm_drake.core.force_mapping import (
    FootState,
    OrientationTask,
    QpInput,
    QpLayout,
    QpLimits,
    QpMatrices,
    QpWeights,
    SwingTask,
    TaskGains,
    assemble,
    make_template,
)
from dcm_drake.core.walking_phases import Phase
from dcm_drake.errors import InvalidInputError, require_positive
from dcm_drake.solvers.qp_backends import BACKENDS, DEFAULT_BACKEND, make_backend

SOLVERS = BACKENDS
STATUS_SIZE = 4  # failures so far, last update time [ms], last tick solved (1) or fell back (0),
# time of the last MathematicalProgram Solve call alone [ms]


class ForceMappingQP(LeafSystem):
    """Inputs: ``plant_state`` ``[q; v]``, ``force_external_desired`` (34),
    ``ecmp_desired`` (the nominal eCMP: its height; the load share of a double support
    follows the point where the line of the contact forces asked for (34, less a known
    wrench's force) through the CoM meets that height: the commanded eCMP, which differs
    from the nominal by (1 + k_xi b) e under a perturbation (35); from the nominal one the
    load split contradicted the force's moment),
    ``com_position``, ``support`` (:class:`SupportState`), ``swing_reference``
    (:class:`SwingReference` or ``None``). With ``external_wrench=True`` also
    ``external_wrench`` (6: ``[moment about the CoM, force]``, world: a known or estimated
    external wrench; the contact forces then carry (34) less its force and the angular
    momentum rate less its moment, and the equations of motion include it) and, optional,
    ``external_generalized_force`` (nv: the same wrench as generalized forces, at the bodies
    it acts on; unconnected: applied to the floating base).
    Outputs: ``actuation`` (nu, zero-order held), ``contact_forces_planned``
    (left and right resultant force of the solution, 6), ``qp_status`` (4: failure
    count, the last update's time in ms (gathering the dynamics, assembling and solving the
    QP), 1 if the last tick was solved, the time of the solver call alone in ms).
    """

    def __init__(self, plant, model, foot: FootGeometry, *, period: float = 1e-3,
                 weights: QpWeights = QpWeights(), gains: TaskGains = TaskGains(), mu: float | None = None,
                 n_edges: int = 4, solver: str = DEFAULT_BACKEND, fallback_damping: float = 5.0,
                 tolerance: float | None = None, gravity: float = GRAVITY, external_wrench: bool = False):
        super().__init__()
        require_positive("ForceMappingQP.period", period)
        if solver not in SOLVERS:
            raise InvalidInputError("ForceMappingQP.solver", f"must be one of {list(SOLVERS)}", solver)
        self._plant = plant
        self._model = model
        self._context = plant.CreateDefaultContext()
        self._foot = foot
        self.weights, self.gains = weights, gains
        self.mu = model.mu if mu is None else float(mu)
        if not 0.0 < self.mu <= 2.0:
            raise InvalidInputError("ForceMappingQP.mu", "must lie in (0, 2]", self.mu)
        self.fallback_damping = float(fallback_damping)
        nv, nu = model.nv, model.nu
        self._n_edges = n_edges
        self._wrench_bases = [sole_wrench_basis(f.contact_points, self.mu, n_edges) for f in model.feet]
        rho_per_foot = tuple(Q.shape[1] for Q in self._wrench_bases)
        mass = plant.CalcTotalMass(self._context, [model.instance])
        self.limits = QpLimits(
            B=np.asarray(model.B), torque_limits=np.asarray(model.torque_limits, dtype=float),
            rho_max=2.0 * mass * gravity, mu=self.mu, posture_v_indices=np.asarray(model.posture_v_indices),
            posture_q_nominal=np.asarray(model.nominal_posture, dtype=float),
            posture_is_leg=np.isin(model.posture_v_indices,
                                   np.concatenate([f.leg_v_indices for f in model.feet])))
        self._nq = plant.num_positions()
        self._world = plant.world_frame()
        self._origin = np.zeros(3)
        self._instances = [model.instance]
        self._heading_memo = (None, None)  # a pure memo: (foot yaws, desired rotation)
        self._orientation_frames = (
            (model.pelvis_body.body_frame(), weights.pelvis_orientation, gains.pelvis_kp, gains.pelvis_kd,
             _free_angular_velocity(plant, model.pelvis_body)),
            (model.torso_body.body_frame(), weights.torso_orientation, gains.torso_kp, gains.torso_kd,
             _free_angular_velocity(plant, model.torso_body)))
        self._posture_q = np.asarray(model.posture_q_indices)
        self._posture_v = np.asarray(model.posture_v_indices)
        self._actuated_v = np.asarray(model.actuated_v_indices)
        # One program per contact set (both feet, left only, right only), each built
        # once; every tick updates the coefficients of the one that matches the support.
        # Each with its own solver workspace (warm-started from its own last solution).
        self.solver_name = solver
        # The equalities determine the floating base's and the stance legs' accelerations
        # (the backend may eliminate them: qp_backends.DaqpBackend).
        base_v = np.asarray(self.limits.unactuated_v)
        self._programs = {contact: _Program(QpLayout(nv, nu, rho_per_foot, contact), self.limits, weights,
                                            solver, tolerance,
                                            [base_v] + [model.feet[i].leg_v_indices for i in contact])
                          for contact in ((0, 1), (0,), (1,))}
        # Ports and state.
        nx = plant.num_positions() + plant.num_velocities()
        self._state = self.DeclareVectorInputPort("plant_state", nx)
        self._f_ext = self.DeclareVectorInputPort("force_external_desired", 3)
        self._ecmp = self.DeclareVectorInputPort("ecmp_desired", 3)
        self._com = self.DeclareVectorInputPort("com_position", 3)
        self._support = self.DeclareAbstractInputPort("support", AbstractValue.Make(None))
        self._swing = self.DeclareAbstractInputPort("swing_reference", AbstractValue.Make(None))
        self._toe_off = self.DeclareVectorInputPort("toe_off", 3)  # optional: [active, rear side sign, step]
        self._ext = self._ext_tau = None
        if external_wrench:  # declared only when asked: no cost per tick otherwise
            self._ext = self.DeclareVectorInputPort("external_wrench", 6)
            self._ext_tau = self.DeclareVectorInputPort("external_generalized_force", plant.num_velocities())
            self._base_frame = model.floating_base.body_frame()
        self._nu = nu
        # Three discrete-state groups, each a state output port (computed in C++: no Python
        # call when the plant or a logger reads them).
        self._tau = self.DeclareDiscreteState(nu)
        self._forces = self.DeclareDiscreteState(6)
        self._status = self.DeclareDiscreteState(STATUS_SIZE)
        self.DeclareStateOutputPort("actuation", self._tau)
        self.DeclareStateOutputPort("contact_forces_planned", self._forces)
        self.DeclareStateOutputPort("qp_status", self._status)
        self.DeclarePeriodicDiscreteUpdateEvent(period, 0.0, self._update)
        self.DeclareInitializationDiscreteUpdateEvent(self._update)

    # ---- one tick ------------------------------------------------------------------------
    def gather(self, context) -> QpInput:
        """The QP's data at this tick, from the controller's plant model."""
        plant, model, ctx = self._plant, self._model, self._context
        x = self._state.Eval(context)
        plant.SetPositionsAndVelocities(ctx, x)
        nq = self._nq
        q, v = x[:nq], x[nq:]
        world, kV, origin = self._world, JacobianWrtVariable.kV, self._origin
        support = self._support.Eval(context)
        in_contact = (support.left_in_contact, support.right_in_contact)
        toe_off_side = None
        if self._toe_off.HasValue(context):
            toe = self._toe_off.Eval(context)
            if toe[0] == 1.0:
                toe_off_side = 0 if toe[1] > 0 else 1
        landed = support.landed_side if support.phase is Phase.DOUBLE_SUPPORT else None
        landed_index = None if landed is None else (0 if landed is Side.LEFT else 1)
        feet = []
        for i, (foot, contact) in enumerate(zip(model.feet, in_contact)):
            frame = foot.sole_frame
            J = plant.CalcJacobianSpatialVelocity(ctx, kV, frame, origin, world, world)
            Jdv = plant.CalcBiasSpatialAcceleration(ctx, kV, frame, origin, world, world).get_coeffs()
            X = frame.CalcPoseInWorld(ctx).GetAsMatrix34()
            gap = float(X[2, 3]) - float(support.foot(landed).position[2]) if i == landed_index else 0.0
            feet.append(FootState(contact, X[:, :3], X[:, 3], J, Jdv, J @ v,
                                  self._wrench_bases[i], toe_off=contact and toe_off_side == i,
                                  contact_points=foot.contact_points, mu=self.mu, n_edges=self._n_edges,
                                  touchdown_gap=gap))
        com = self._com.Eval(context)
        L = plant.CalcSpatialMomentumInWorldAboutPoint(ctx, self._instances, com).rotational()
        R_d = self._heading(support)
        tasks = []
        for frame, w, kp, kd, free in self._orientation_frames:
            if free is None:
                J = plant.CalcJacobianAngularVelocity(ctx, kV, frame, world, world)
                Jdv = plant.CalcBiasSpatialAcceleration(ctx, kV, frame, origin, world, world).rotational()
                omega = J @ v
            else:  # the body's own angular velocity variables: J = [0 I 0], Jdot v = 0
                J, Jdv, omega = free[0], free[1], v[free[2]]
            tasks.append((OrientationTask(frame.CalcRotationMatrixInWorld(ctx).matrix(), omega, J, Jdv, R_d),
                          w, kp, kd))
        swing = None
        ref = self._swing.Eval(context)
        if ref is not None and support.phase is Phase.SINGLE_SUPPORT:
            s = ref.sample
            swing = SwingTask(0 if ref.side is Side.LEFT else 1, s.position, s.velocity, s.acceleration,
                              s.rotation, s.angular_velocity, s.angular_acceleration)
        bias = plant.CalcBiasTerm(ctx)
        bias -= plant.CalcGravityGeneralizedForces(ctx)
        wrench = None
        f_ext = self._f_ext.Eval(context)
        ecmp = self._ecmp.Eval(context)
        if self._ext is not None:
            wrench = self._ext.Eval(context)
            bias -= self._external_generalized_force(context, wrench, com)
            ecmp = contact_force_ecmp(com, ecmp, f_ext, wrench[3:])
        else:
            ecmp = force_line_point(com, ecmp, f_ext)
        return QpInput(
            M=plant.CalcMassMatrix(ctx), bias=bias,
            q_posture=q[self._posture_q], v_posture=v[self._posture_v], feet=feet, com=com,
            angular_momentum=L, force_external_desired=f_ext,
            load_share=self._load_share(support, ecmp), swing=swing,
            orientation_tasks=tasks, external_wrench=wrench)

    def _external_generalized_force(self, context, wrench, com) -> np.ndarray:
        """The external wrench in the equations of motion: the ``external_generalized_force``
        input if connected, else ``wrench`` (about the CoM) applied to the floating base."""
        if self._ext_tau.HasValue(context):
            return self._ext_tau.Eval(context)
        plant, ctx, frame = self._plant, self._context, self._base_frame
        p = frame.CalcPoseInWorld(ctx).translation()
        J = plant.CalcJacobianSpatialVelocity(ctx, JacobianWrtVariable.kV, frame, self._origin, self._world,
                                              self._world)
        return J.T @ shift_wrench(wrench, com, p)

    def _heading(self, support) -> np.ndarray:
        """The desired pelvis and torso orientation: the mean yaw of the feet (a Drake
        ``RotationMatrix``, kept while the feet's yaws do not change)."""
        key = (support.left.yaw, support.right.yaw)
        if self._heading_memo[0] != key:
            self._heading_memo = (key, RotationMatrix.MakeZRotation(mean_yaw(*key)).matrix())
        return self._heading_memo[1]

    def _load_share(self, support, ecmp) -> tuple[float, float] | None:
        """Vertical load fractions (left, right) in two-foot phases, from the eCMP of the
        contact forces asked for (``ecmp``: its horizontal position)."""
        if not (support.left_in_contact and support.right_in_contact):
            return None
        if support.phase is Phase.DOUBLE_SUPPORT and support.landed_side is not None:
            front = support.foot(support.landed_side)
            rear = support.foot(support.landed_side.other)
            s_front = load_share(ecmp, rear.local_point((self._foot.toe_ecmp_offset, 0.0)),
                                 front.local_point((self._foot.heel_ecmp_offset, 0.0)))
            return (s_front, 1 - s_front) if support.landed_side is Side.LEFT else (1 - s_front, s_front)
        s_right = load_share(ecmp, support.left.position, support.right.position)
        return 1.0 - s_right, s_right

    def solve(self, context) -> tuple[QpMatrices | None, np.ndarray | None, "_Program | None", float]:
        """One tick's QP from this system's inputs in ``context``: ``(matrices, solution,
        program, solver call time [ms])``; the solution is ``None`` if the solve failed."""
        data = self.gather(context)
        contact = tuple(i for i, f in enumerate(data.feet) if f.in_contact)
        program = self._programs.get(contact)
        if program is None:
            return None, None, None, 0.0
        qp = assemble(data, program.layout, self.limits, self.weights, self.gains, program.template)
        program.update(qp)
        t = time.perf_counter()
        try:
            sol = program.backend.solve(program)
        except RuntimeError:  # the solver failed (only its failure is a QP failure: anything else raises)
            sol = None
        solve_ms = 1e3 * (time.perf_counter() - t)
        if sol is not None and not np.isfinite(sol).all():
            sol = None
        return qp, sol, program, solve_ms

    def _update(self, context, discrete_state):
        previous = context.get_discrete_state(self._tau).value()
        status = context.get_discrete_state(self._status).value().copy()
        t0 = time.perf_counter()
        qp, sol, program, solve_ms = self.solve(context)
        ok = sol is not None
        elapsed_ms = 1e3 * (time.perf_counter() - t0)
        limit = self.limits.torque_limits
        if ok:
            discrete_state.set_value(self._tau, np.clip(qp.torques(sol), -limit, limit))
            forces = np.zeros(6)
            for i, rows in qp.Q_feet.items():
                forces[3 * i:3 * i + 3] = rows @ sol[program.layout.rho(i)]
            discrete_state.set_value(self._forces, forces)
        else:
            # Safe fallback: hold the previous torques, damp the joints (the planned forces
            # keep their last values).
            v = self._state.Eval(context)[self._plant.num_positions():]
            discrete_state.set_value(self._tau, np.clip(previous - self.fallback_damping * v[self._actuated_v],
                                                        -limit, limit))
            status[0] += 1.0
        status[1:] = elapsed_ms, 1.0 if ok else 0.0, solve_ms
        discrete_state.set_value(self._status, status)
        return EventStatus.Succeeded()


def _free_angular_velocity(plant, body):
    """``(J, Jdot v, slice of v)`` if ``body``'s angular velocity in the world, expressed in
    the world, is three of the generalized velocities (a floating base on a quaternion
    floating joint from the world: ``v = [w_WB, v_WB]``), else ``None``."""
    if not body.is_floating_base_body():
        return None
    joint = next((plant.get_joint(j) for j in plant.GetJointIndices(body.model_instance())
                  if plant.get_joint(j).child_body().index() == body.index()), None)
    if joint is None or joint.type_name() != "quaternion_floating" or joint.parent_body().index() != plant.world_body().index():
        return None
    start = body.floating_velocities_start_in_v()
    J = np.zeros((3, plant.num_velocities()))
    J[:, start:start + 3] = np.eye(3)
    J.flags.writeable = False
    bias = np.zeros(3)
    bias.flags.writeable = False
    return J, bias, slice(start, start + 3)


class _Program:
    """The ``MathematicalProgram`` of one contact set, built once (Section VII, eq. 53),
    and the backend that solves it."""

    def __init__(self, layout: QpLayout, limits: QpLimits, weights: QpWeights, solver: str,
                 tolerance: float | None, dependent_v=()):
        self.layout = layout
        self.template = make_template(layout, limits, weights)
        n, nu = layout.n, layout.nu
        self.n = n
        n_eq = self.template.n_eq
        self.prog = MathematicalProgram()
        self.x = x = self.prog.NewContinuousVariables(n, "x")
        self.eq = self.prog.AddLinearEqualityConstraint(np.zeros((n_eq, n)), np.zeros(n_eq), x)
        self.torque = self.prog.AddLinearConstraint(np.zeros((nu, n)), -np.ones(nu), np.ones(nu), x)
        # Accelerations are free: bounds only on the force magnitudes (the first variables).
        n_rho = layout.n_rho
        self.bounds = self.prog.AddBoundingBoxConstraint(np.zeros(n_rho), np.zeros(n_rho), x[layout.rho()])
        self.bound_columns = np.arange(n_rho)
        self.cost = self.prog.AddQuadraticCost(np.eye(n), np.zeros(n), x, is_convex=True)
        self.equalities, self.inequalities = [self.eq], [self.torque]
        self._evaluators = (self.cost.evaluator(), [self.eq.evaluator()], [self.torque.evaluator()],
                            self.bounds.evaluator())
        self._bounds_set = None  # the force bounds last written (they change only in a toe-off)
        # Variables the equalities can be solved for (one per equality row; the backend
        # checks the conditioning every tick): accelerations given as velocity indices.
        dependent = np.sort(np.concatenate([np.asarray(i, dtype=np.int64) for i in dependent_v])
                            if len(dependent_v) else np.zeros(0, dtype=np.int64)) + layout.n_rho
        self.dependent_columns = dependent if len(dependent) == n_eq else None
        self.backend = make_backend(solver, self, tolerance)

    def evaluators(self):
        """``(quadratic cost, [linear equality constraints], [linear constraints], bounding box)``:
        the evaluators of the program's bindings."""
        return self._evaluators

    def update(self, qp: QpMatrices) -> None:
        """Write the tick's coefficients into the program's bindings."""
        cost, (eq,), (torque,), box = self._evaluators
        eq.UpdateCoefficients(qp.A_eq, qp.b_eq)
        torque.UpdateCoefficients(qp.T, qp.tau_lower - qp.t0, qp.tau_upper - qp.t0)
        if self._bounds_set is not qp.ub:
            box.set_bounds(qp.lb, qp.ub)
            self._bounds_set = qp.ub
        cost.UpdateCoefficients(qp.H, qp.g, 0.0, True)
