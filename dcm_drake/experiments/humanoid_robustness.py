"""Section VI on the whole-body loop: the standing humanoid's closed loop linearized.

The diagram of :func:`~dcm_drake.builders.humanoid_walk.build_humanoid_walk` (discrete
``MultibodyPlant`` with SAP contact, estimator, DCM controller, force-mapping QP, and
the model errors of ``WalkSettings``) standing in double support is linearized about its
equilibrium, and its spectrum is compared with the closed forms of
:mod:`dcm_drake.core.robustness`.

Method
------
Drake's ``Linearize`` cannot pass through the loop (its Python systems have no AutoDiff
and the QP is solved by an iterative solver), so the *discrete closed-loop map over one
control period* is linearized numerically:

- The map (:class:`ClosedLoopTick`) is Drake's own ``Simulator`` advanced by one control
  period from a tick time, from a context whose state is set (the initialization events
  suppressed): whatever events the diagram holds in that period run as they do in a
  simulation. The replayed tick reproduces a continuous simulation bit for bit (tested).
- The state is all of it: the plant's ``q, v`` and every numeric discrete state of the
  controller, except the mode logic (walking state machine, swing latch), which is held:
  standing in double support, the contact active set is fixed. Controller states that
  influence nothing (logs, the QP's status and planned forces) and states whose value is
  not reproducible (measured solve times) drop out (:func:`~dcm_drake.core.linearization.passive_states`).
- The floating base's quaternion is perturbed in the tangent space: ``q = q* + N(q*) dq``
  then normalized; ``dq = N(q*)^+ (q - q*)`` back (``MapVelocityToQDot`` /
  ``MapQDotToVelocity``), so the state is ``[dq (nv), dv (nv), controller]``.
- Central differences. The QP is solved with Clarabel (interior point, no warm start,
  tolerances ~1e-8) instead of OSQP at 1e-3 (``WalkSettings.solver``): OSQP's error would
  be far above the differences. Steps: ``STEP`` = 3e-6 on the plant's ``dq, dv``;
  ``CONTROLLER_STEP max(1, |x|)`` (1e-3 relative) on the controller's states (torques,
  forces). The latter must be larger: at an equilibrium the plant's contact solver (SAP)
  starts from a velocity that already meets its stopping tolerance when only the applied
  torques change a little and returns it unchanged -- a torque step of 1e-4 N m or less
  moves nothing (a zero difference quotient). Step study at k_xi = 4
  (:func:`step_study`, in the JSON): plant steps 3e-7 / 3e-5 change the Jacobian by
  5e-4 / 2e-3 relative (noise ``~1/h`` below, truncation ``~h^2`` above) and the six
  modes by 6e-6 / 5e-4; controller steps 1e-2 change both by 1e-7, 1e-4 shifts a mode by
  7 % (SAP's dead band).
- Continuous eigenvalues ``log(mu) / T``. The equilibrium is found from a settled
  standing state by Newton on the map in the modal basis; a few modes are *neutral*
  (``|lambda| < NEUTRAL_RATE``): the feet slide under a fixed CoM (SAP's regularized
  friction has no restoring force for the sole position, and the QP constrains the
  feet's acceleration only), and the map has no isolated fixed point along them.
- Modes of (33): identified by residues of a push / a CoM shift per axis
  (:func:`~dcm_drake.core.linearization.identify_modes`), with the pushes and shifts
  contact-consistent (through the inverse inertia with both soles held).

Model errors: the equilibrium shift of the true DCM under a CoM measurement offset (40)
and a mass estimate error (43): one Newton step of the perturbed loop from the nominal
equilibrium with the nominal Jacobian (first order in the error; iterating that chord
step diverged for the 1 cm CoM offset, the QP failing at the fourth step, so the figure
is the first step); ``k_f,crit,stab`` by bisection on the
linearized spectrum of the loop with the force lag (44) against (46). The lag enters the
map only through the lag's own update ``F+ = a F + (1 - a) F_c`` (``a = exp(-k_f T)``), so
the Jacobian at one ``k_f`` gives it at every ``k_f`` (:func:`with_force_lag`; checked
against direct linearizations). Simulation check: for one stable and one unstable
``k_f`` a small DCM perturbation is simulated and its growth rate (matrix-pencil fit of
the simulated DCM error) compared with the dominant DCM-visible eigenvalue.

Measured (the shipped humanoid, b = 0.2914 s; ``dcm-walk robustness --humanoid``)
----------------------------------------------------------------------------------
- The DCM and CoM modes of (33) are within 1 % for k_xi = 2 and 8 (every axis). At
  k_xi = 4 the CoM modes are within 2.1 %, the DCM modes within 3.6 % (x) and 2.7 % (z),
  and the y DCM mode is 9.9 % off (-4.396): it meets a cluster of whole-body modes at
  -4.9..-5.0 1/s, present at every gain, in which the robot tilts on its feet (sole
  rotation about 1 rad per metre of mass-weighted motion, CoM content 0.88-0.93). Only
  at k_xi = 4 does the DCM mode come within 1 1/s of them; the y DCM mode and one of them
  repel (-4.396 and -4.636), and the DCM response to a lateral push splits between the
  two (residue shares 61 % / 35 %, ``dcm_response_modes``). Whole-body (33) of that
  axis, restricted to its two modes (``centroidal_matrix``): ``[[-3.426, 3.418],
  [0.019, -4.328]]`` against ``[[-3.432, 3.432], [0, -4]]``. With the sole spheres' point-contact
  stiffness set to 1e7 N/m (a robot config with a modified URDF) the mode moves by
  0.3 %: the contact compliance does not set it (at 1e5 N/m the x and y DCM modes turn
  complex). x and z are coupled by the legs
  (their DCM responses share the modes -4.144 and -4.109).
- Besides the six: six neutral foot-slip modes (``|lambda| < 1e-5`` 1/s); the slowest
  other mode is the arms' posture at -0.456 1/s. No unstable mode.
- ``k_f,crit,stab`` 2.1-2.6 % above (46) (1.2895 / 1.8861 / 2.4630 against 1.2636 /
  1.8471 / 2.4015 1/s).
- Equilibrium shifts: CoM offset (40) within 1.4 % per component; mass error (43) within
  0.1 % of its first-order term ``d_m g b / k_xi`` (the linearized shift is first order;
  the exact (43) is 4.9 % lower at d_m = 0.05).
- Simulated growth rates (k_xi = 4, k_f = 0.5 and 2 k_f,crit,stab): +0.3344 and
  -0.8143 1/s against the dominant eigenvalues +0.3337 +- 2.819i and -0.8158 +- 4.881i
  (0.2 %).
- Runtime of ``dcm-walk robustness --humanoid``: 78-97 s CPU (one process, one core;
  two runs) for the three gains with the simulation check and the step study; 320-340 s
  wall on a machine whose 2 cores carried a load average of 11 at the time.
"""

from __future__ import annotations

import dataclasses
import math
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from dcm_drake.core import robustness as closed
from dcm_drake.core.dcm import dcm_time_constant
from dcm_drake.core.linearization import (central_difference_jacobian, constrained_inverse_inertia,
                                          continuous_eigenvalues, effective_matrix, identify_modes,
                                          matrix_pencil, modal_fixed_point_step, modal_residues, passive_states)
from dcm_drake.errors import InvalidInputError

K_XI_VALUES = (2.0, 4.0, 8.0)
STEP = 3e-6
"""Central-difference step per coordinate (rad, m, rad/s, m/s; relative for the controller's states)."""
CONTROLLER_STEP = 1e-3
"""Relative central-difference step on the controller's states (torques [N m], forces [N]):
far larger than ``STEP`` because the plant's contact solver does not respond to torque
changes below its stopping tolerance (about 1e-4 N m here, see :func:`linearize`)."""
SOLVER = "clarabel"
SETTLE_TIME = 0.5
"""[s] standing simulated before the Newton iterations (from the IK pose; a tick time)."""
NEUTRAL_RATE = 1e-2
"""[1/s] modes with ``|lambda|`` below this are neutral (the feet sliding, see the module docstring)."""
NEWTON_ITERATIONS = 6
NEWTON_TOL = 1e-7
"""Newton stops when a step is below this (in units of rad, m, rad/s, m/s, N m, N); the
steps level off at about 2e-8 (the solvers' noise)."""
COM_OFFSET = (0.01, -0.01, 0.005)  # delta_x [m], eq. (37)
MASS_ERROR = 0.05  # d_m, eq. (49)
KF_REFERENCE = 20.0  # [1/s] the lag of the linearized loop from which every k_f is derived
KF_SIM_RATIOS = (0.5, 2.0)  # simulated k_f / k_f,crit,stab (linearized): unstable, stable
SIM_HORIZON = 4.0  # [s]
SIM_SAMPLE = 0.01  # [s]
SIM_FIT_START = 0.3  # [s] the fit starts after the fast transients
SIM_PUSH_DCM = 2e-3  # [m] initial DCM error (x) of the simulated perturbation
PENCIL_ORDER = 8
SIM_K_XI = 4.0
AXES = "xyz"


# --------------------------------------------------------------------------- the diagram
def standing_scenario(k_xi: float = 4.0):
    """The plan and settings of the standing humanoid (those of the standing model-error
    sweep: the walk never starts)."""
    from dcm_drake.experiments.sweeps import HumanoidStandingModelErrorSweep

    return dataclasses.replace(HumanoidStandingModelErrorSweep(), k_xi=float(k_xi), log_period=1.0)


def build_standing(k_xi: float, robot=None, *, solver: str = SOLVER, **settings):
    """The standing walk diagram with ``settings`` (``force_lag_k_f``, ``mass_estimate_error``,
    ``com_estimate_offset``)."""
    from dcm_drake.builders.humanoid_walk import build_humanoid_walk

    scenario = standing_scenario(k_xi)
    return build_humanoid_walk(scenario.plan(), robot, scenario.settings(solver=solver, **settings))


@dataclass
class FullState:
    """The loop's state: plant ``q``, ``v`` and the controller's discrete states (``extra``,
    in the order of :attr:`ClosedLoopTick.groups`)."""

    q: np.ndarray
    v: np.ndarray
    extra: np.ndarray

    def copy(self) -> "FullState":
        return FullState(self.q.copy(), self.v.copy(), self.extra.copy())


class ClosedLoopTick:
    """The discrete closed-loop map of a standing :class:`HumanoidWalk` over one control
    period, in local coordinates ``z = [dq (nv), dv (nv), d_extra]`` about a reference.

    ``context``: a root context at a tick time (its time, abstract state and the held
    mode logic are restored before every evaluation). The controller's states are every
    numeric discrete-state group of the diagram other than the plant's and those of
    ``frozen`` (system names; default: the walking state machine and the swing latch).
    """

    def __init__(self, walk, context, frozen=None):
        from pydrake.systems.analysis import InitializeParams, Simulator

        self.walk = walk
        d = walk.diagram
        self.plant = walk.plant
        self.period = walk.settings.control_period
        frozen = {walk.systems["state_machine"].get_name(), walk.systems["swing"].get_name()} \
            if frozen is None else set(frozen)
        self.base = d.CreateDefaultContext()
        self.base.SetTimeStateAndParametersFrom(context)
        self.t0 = context.get_time()
        self.work = d.CreateDefaultContext()
        self.simulator = Simulator(d, self.work)
        self._init = InitializeParams(suppress_initialization_events=True)
        self.groups = []  # (system, group index, size)
        for system in d.GetSystems():
            if system is self.plant or system.get_name() in frozen:
                continue
            c = system.GetMyContextFromRoot(self.base)
            for i in range(c.num_discrete_state_groups()):
                size = c.get_discrete_state(i).size()
                if size:
                    self.groups.append((system, i, size))
        self.nq, self.nv = self.plant.num_positions(), self.plant.num_velocities()
        self.n_extra = sum(s for _, _, s in self.groups)
        self.n = 2 * self.nv + self.n_extra
        self._pw = self.plant.GetMyMutableContextFromRoot(self.work)
        self._quaternions = [self.plant.get_body(i).floating_positions_start()
                             for i in self.plant.GetFloatingBaseBodies()
                             if self.plant.get_body(i).has_quaternion_dofs()]
        qp_status = walk.systems["qp"].GetOutputPort("qp_status")
        self._failures = lambda ctx: float(qp_status.Eval(walk.systems["qp"].GetMyContextFromRoot(ctx))[0])
        self.evaluations = 0

    # ---- state access
    def offsets(self, name: str) -> np.ndarray:
        """Indices in ``z`` of the discrete state of the system named ``name``."""
        start = 2 * self.nv
        out = []
        for system, _, size in self.groups:
            if system.get_name() == name:
                out.extend(range(start, start + size))
            start += size
        return np.array(out, dtype=int)

    def read(self, context) -> FullState:
        pc = self.plant.GetMyContextFromRoot(context)
        extra = [system.GetMyContextFromRoot(context).get_discrete_state(i).value() for system, i, _ in self.groups]
        return FullState(self.plant.GetPositions(pc).copy(), self.plant.GetVelocities(pc).copy(),
                         np.concatenate(extra) if extra else np.zeros(0))

    def write(self, context, x: FullState) -> None:
        pc = self.plant.GetMyMutableContextFromRoot(context)
        self.plant.SetPositions(pc, x.q)
        self.plant.SetVelocities(pc, x.v)
        start = 0
        for system, i, size in self.groups:
            system.GetMyMutableContextFromRoot(context).SetDiscreteState(i, x.extra[start:start + size])
            start += size

    def retract(self, ref: FullState, z) -> FullState:
        """``ref`` moved by ``z`` (tangent coordinates for the floating base)."""
        z = np.asarray(z, float)
        self.plant.SetPositions(self._pw, ref.q)
        q = ref.q + self.plant.MapVelocityToQDot(self._pw, z[:self.nv])
        for s in self._quaternions:
            q[s:s + 4] /= np.linalg.norm(q[s:s + 4])
        return FullState(q, ref.v + z[self.nv:2 * self.nv], ref.extra + z[2 * self.nv:])

    def local(self, ref: FullState, x: FullState) -> np.ndarray:
        """``x`` in the local coordinates about ``ref`` (inverse of :meth:`retract` to first order)."""
        self.plant.SetPositions(self._pw, ref.q)
        dq = self.plant.MapQDotToVelocity(self._pw, x.q - ref.q)
        return np.concatenate([dq, x.v - ref.v, x.extra - ref.extra])

    # ---- the map
    def step(self, x: FullState) -> FullState:
        """One control period of the closed loop from ``x`` at the tick time ``t0``."""
        self.work.SetTimeStateAndParametersFrom(self.base)
        self.write(self.work, x)
        failures = self._failures(self.work)
        self.simulator.Initialize(self._init)
        self.simulator.AdvanceTo(self.t0 + self.period)
        self.evaluations += 1
        if self._failures(self.work) != failures:
            raise RuntimeError("the force-mapping QP failed during a linearization tick")
        return self.read(self.work)

    def local_map(self, ref: FullState):
        """``z -> local(ref, f(retract(ref, z)))``."""
        return lambda z: self.local(ref, self.step(self.retract(ref, z)))

    def steps(self, ref: FullState, h: float = STEP, h_controller: float = CONTROLLER_STEP) -> np.ndarray:
        """Central-difference steps: ``h`` on ``dq``, ``dv``; ``h_controller max(1, |x|)`` on the
        controller's states."""
        out = np.full(self.n, float(h))
        out[2 * self.nv:] = h_controller * np.maximum(1.0, np.abs(ref.extra))
        return out


@dataclass
class Linearization:
    """The Jacobian of the tick map at ``ref`` on the loop's active states ``keep``
    (indices into the full ``z``), and what was left out."""

    A_d: np.ndarray
    keep: np.ndarray
    ref: FullState
    period: float
    dropped_passive: list = field(default_factory=list)
    dropped_unreproducible: list = field(default_factory=list)
    residual: np.ndarray | None = None  # f(ref) - ref in local coordinates (full z)

    @property
    def eigenvalues(self) -> np.ndarray:
        return continuous_eigenvalues(np.linalg.eigvals(self.A_d), self.period)


def linearize(tick: ClosedLoopTick, ref: FullState, h: float = STEP,
              h_controller: float = CONTROLLER_STEP) -> Linearization:
    """Central differences of the tick map at ``ref`` (every state), then the reduction to
    the states that feed back: non-finite and unreproducible states and passive ones out.

    Steps: ``h`` on the plant's ``dq, dv``; ``h_controller max(1, |x|)`` on the controller's
    states. The latter must be larger: at an equilibrium the plant's contact solver (SAP)
    starts from a velocity that already meets its stopping tolerance when only the applied
    torques change a little, and returns it unchanged (measured: a joint torque changed by
    up to 1e-4 N m moves nothing; from 1e-3 N m on the difference quotients agree to
    4e-7). Perturbing ``q`` or ``v`` changes the contact impulses and the solver iterates:
    their quotients agree to 1e-7 from ``h`` = 1e-7 to 1e-4."""
    F = tick.local_map(ref)
    r0, r1 = F(np.zeros(tick.n)), F(np.zeros(tick.n))
    unreproducible = [int(i) for i in np.flatnonzero(~(r0 == r1))]
    finite = np.isfinite(tick.local(ref, ref)) & np.isfinite(r0)
    nonfinite = [int(i) for i in np.flatnonzero(~finite)]
    out = sorted(set(unreproducible) | set(nonfinite))
    candidates = [j for j in range(tick.n) if j not in out]
    steps = tick.steps(ref, h, h_controller)
    # A controller group that changes no other state when all of it is perturbed at once
    # (e.g. the logging hold) is passive as a whole: one evaluation instead of its columns.
    group_passive = []
    rows_all = np.array(candidates)
    for system, _, _ in tick.groups:
        idx = [j for j in tick.offsets(system.get_name()) if j in set(candidates)]
        if not idx:
            continue
        dz = np.zeros(tick.n)
        dz[idx] = steps[idx]
        others = np.setdiff1d(rows_all, idx)
        if np.array_equal(F(dz)[others], r0[others]):
            group_passive.extend(int(j) for j in idx)
    candidates = [j for j in candidates if j not in set(group_passive)]
    J = np.zeros((tick.n, tick.n))
    for j in candidates:
        dz = np.zeros(tick.n)
        dz[j] = steps[j]
        J[:, j] = (F(dz) - F(-dz)) / (2.0 * steps[j])
    rows = np.array(candidates)
    # Unreproducible states (e.g. measured times) must not feed back: perturbed, they
    # change none of the reproducible states. (A non-finite state that fed back would
    # make the reproducible states non-finite too.)
    for j in unreproducible:
        if j in nonfinite:
            continue
        dz = np.zeros(tick.n)
        dz[j] = steps[j]
        if np.any(F(dz)[rows] != r0[rows]):
            raise RuntimeError(f"state {j} is not reproducible from tick to tick but feeds back into the loop")
    Jc = J[np.ix_(rows, rows)]
    local_passive = passive_states(Jc, range(2 * tick.nv, len(rows)))
    passive = sorted(group_passive + [int(rows[i]) for i in local_passive])
    keep = np.array([j for j in candidates if j not in passive])
    return Linearization(J[np.ix_(keep, keep)], keep, ref, tick.period, passive, out, r0)


def central_jacobian(tick: ClosedLoopTick, ref: FullState, keep, h: float,
                     h_controller: float = CONTROLLER_STEP) -> np.ndarray:
    """The Jacobian on the states ``keep`` only (for the step study)."""
    F = tick.local_map(ref)
    n = tick.n
    keep = np.asarray(keep)

    def f(dz_keep):
        dz = np.zeros(n)
        dz[keep] = dz_keep
        return F(dz)[keep]

    return central_difference_jacobian(f, len(keep), tick.steps(ref, h, h_controller)[keep])


def find_equilibrium(tick: ClosedLoopTick, x0: FullState, lin: Linearization | None = None,
                     iterations: int = NEWTON_ITERATIONS,
                     tol: float = NEWTON_TOL) -> tuple[FullState, list, Linearization, np.ndarray]:
    """Newton (chord) iterations for the fixed point of the tick map from ``x0``, with the
    Jacobian ``lin`` (computed at ``x0`` if ``None``); neutral modes left out. Returns the
    fixed point, the history of step norms (largest component), the Jacobian used and the
    first step (full ``z``)."""
    if lin is None:
        lin = linearize(tick, x0)
    x = x0.copy()
    neutral_tol = NEUTRAL_RATE * tick.period
    history = []
    first = None
    for _ in range(iterations):
        r = tick.local(x, tick.step(x))[lin.keep]
        dz, _ = modal_fixed_point_step(lin.A_d, r, neutral_tol)
        full = np.zeros(tick.n)
        full[lin.keep] = dz
        if first is None:
            first = full.copy()
        x = tick.retract(x, full)
        scaled = dz / tick.steps(x, 1.0, 1.0)[lin.keep]
        history.append(float(np.max(np.abs(scaled))))
        if history[-1] < tol:
            break
    return x, history, lin, first


# --------------------------------------------------------------------------- centroidal maps
@dataclass
class Centroidal:
    """CoM, DCM and contact-consistent push / shift inputs at a state, in local coordinates."""

    com: np.ndarray
    com_velocity: np.ndarray
    J: np.ndarray  # (3, nv) CoM Jacobian
    P: np.ndarray  # (nv, nv) inverse inertia with both soles held
    b: float
    mass: float

    def rows(self, n: int, nv: int, keep) -> tuple[np.ndarray, np.ndarray]:
        """``(C_x, C_xi)`` (3, len(keep)): CoM and DCM of the local state ``z[keep]``."""
        Cx, Cxi = np.zeros((3, n)), np.zeros((3, n))
        Cx[:, :nv] = self.J
        Cxi[:, :nv] = self.J
        Cxi[:, nv:2 * nv] = self.b * self.J
        return Cx[:, keep], Cxi[:, keep]

    def push(self, axis: int, n: int, nv: int, keep) -> np.ndarray:
        """A unit CoM-velocity change along ``axis`` by an impulse at the CoM, feet held."""
        dv = self.P @ self.J[axis]
        dv /= self.J[axis] @ dv
        B = np.zeros(n)
        B[nv:2 * nv] = dv
        return B[keep]

    def shift(self, axis: int, n: int, nv: int, keep) -> np.ndarray:
        """A unit CoM displacement along ``axis`` (feet held) with the DCM unchanged
        (CoM velocity ``-1/b`` times it)."""
        dq = self.P @ self.J[axis]
        dq /= self.J[axis] @ dq
        B = np.zeros(n)
        B[:nv] = dq
        B[nv:2 * nv] = -dq / self.b
        return B[keep]


def centroidal(walk, x: FullState) -> Centroidal:
    from pydrake.multibody.tree import JacobianWrtVariable

    plant, model = walk.plant, walk.model
    ctx = plant.CreateDefaultContext()
    plant.SetPositions(ctx, x.q)
    plant.SetVelocities(ctx, x.v)
    world = plant.world_frame()
    kV = JacobianWrtVariable.kV
    J = plant.CalcJacobianCenterOfMassTranslationalVelocity(ctx, [model.instance], kV, world, world)
    Jc = np.vstack([plant.CalcJacobianSpatialVelocity(ctx, kV, f.sole_frame, np.zeros(3), world, world)
                    for f in model.feet])
    M = plant.CalcMassMatrix(ctx)
    return Centroidal(plant.CalcCenterOfMassPositionInWorld(ctx, [model.instance]),
                      plant.CalcCenterOfMassTranslationalVelocityInWorld(ctx, [model.instance]), J,
                      constrained_inverse_inertia(M, Jc), dcm_time_constant(walk.delta_z_vrp, walk.settings.g),
                      walk.mass)


def true_dcm_error(walk, context) -> np.ndarray:
    """The true DCM (estimator, from the plant's state) minus the reference."""
    est, gen = walk.systems["estimator"], walk.systems["generator"]
    return (est.GetOutputPort("dcm").Eval(est.GetMyContextFromRoot(context))
            - gen.GetOutputPort("dcm_desired").Eval(gen.GetMyContextFromRoot(context)))


def velocity_names(walk) -> list[str]:
    return list(walk.plant.GetVelocityNames(walk.model.instance, add_model_instance_prefix=False))


# --------------------------------------------------------------------------- modes
@dataclass
class Spectrum:
    """The analysed linearization: eigenvalues, the identified modes of (33), the rest."""

    eigenvalues: np.ndarray  # continuous, of lin.A_d
    V: np.ndarray
    matches: dict  # "dcm_x" ... "com_z" -> ModeMatch
    others: np.ndarray  # indices of the eigenvalues that are none of the six (nor their conjugates)
    neutral: np.ndarray  # indices (among all) with |lambda| < NEUTRAL_RATE
    residues: dict = field(default_factory=dict)  # response name -> residue of every eigenvalue

    def competitor(self, name: str) -> int:
        """The eigenvalue with the largest residue in response ``name`` after the matched
        one (and its conjugate)."""
        r = np.abs(self.residues[name]).copy()
        m = self.matches[name]
        r[m.index] = -1.0
        r[np.abs(self.eigenvalues - np.conj(m.eigenvalue)) < 1e-9 * abs(m.eigenvalue)] = -1.0
        return int(np.argmax(r))

    def response_modes(self, name: str, count: int = 3) -> list[dict]:
        """The ``count`` eigenvalues with the largest residues in response ``name``, with
        their share of the sum of the residue magnitudes."""
        r = self.residues[name]
        total = float(np.sum(np.abs(r)))
        return [{"eigenvalue": _pair(self.eigenvalues[i]), "residue": _pair(r[i]),
                 "share": float(abs(r[i]) / total)} for i in np.argsort(-np.abs(r))[:count]]

    def mode(self, kind: str) -> list[complex]:
        return [self.matches[f"{kind}_{a}"].eigenvalue for a in AXES]

    def max_real(self, exclude_neutral: bool = False) -> tuple[float, int]:
        idx = [i for i in self.others if not (exclude_neutral and i in set(self.neutral))]
        i = max(idx, key=lambda k: self.eigenvalues[k].real)
        return float(self.eigenvalues[i].real), int(i)


def analyze(lin: Linearization, cent: Centroidal, n: int, nv: int) -> Spectrum:
    mu, V = np.linalg.eig(lin.A_d)
    lam = continuous_eigenvalues(mu, lin.period)
    keep = lin.keep
    Cx, Cxi = cent.rows(n, nv, keep)
    responses = {}
    for a, name in enumerate(AXES):
        responses[f"dcm_{name}"] = (Cxi[a], cent.push(a, n, nv, keep))
        responses[f"com_{name}"] = (Cx[a], cent.shift(a, n, nv, keep))
    matches = identify_modes(lam, V, responses)
    used = set()
    for m in matches.values():
        used.add(m.index)
        if abs(m.eigenvalue.imag) > 0:
            used.add(int(np.argmin(np.abs(lam - np.conj(m.eigenvalue)))))
    others = np.array([i for i in range(len(lam)) if i not in used])
    neutral = np.flatnonzero(np.abs(lam) < NEUTRAL_RATE)
    U = np.linalg.inv(V)
    residues = {name: modal_residues(V, U, C, B) for name, (C, B) in responses.items()}
    return Spectrum(lam, V, matches, others, neutral, residues)


def centroidal_matrices(spectrum: Spectrum, lin: Linearization, cent: Centroidal, n: int, nv: int) -> list:
    """Per axis, the loop restricted to its DCM and CoM modes in the coordinates
    ``(x_a, xi_a)``: the whole-body counterpart of (33)'s ``[[-1/b, 1/b], [0, -k_xi]]``
    (:func:`~dcm_drake.core.linearization.effective_matrix`)."""
    Cx, Cxi = cent.rows(n, nv, lin.keep)
    out = []
    for a, name in enumerate(AXES):
        d, c = spectrum.matches[f"dcm_{name}"], spectrum.matches[f"com_{name}"]
        A = effective_matrix(np.vstack([Cx[a], Cxi[a]]), spectrum.V[:, [d.index, c.index]],
                             [d.eigenvalue, c.eigenvalue])
        out.append(np.real(A).tolist())
    return out


def describe_mode(walk, spectrum: Spectrum, lin: Linearization, i: int, n: int, nv: int, cent: Centroidal) -> dict:
    """What moves in mode ``i``: its largest generalized-velocity coordinates, how far the
    soles and the CoM move relative to the mass-weighted motion."""
    from pydrake.multibody.tree import JacobianWrtVariable

    w = np.zeros(n, complex)
    w[lin.keep] = spectrum.V[:, i]
    dq = w[:nv]
    names = velocity_names(walk)
    order = np.argsort(-np.abs(dq))[:4]
    plant, model = walk.plant, walk.model
    ctx = plant.CreateDefaultContext()
    plant.SetPositions(ctx, lin.ref.q)
    M = plant.CalcMassMatrix(ctx)
    scale = math.sqrt(max(float(np.real(np.conj(dq) @ M @ dq)) / cent.mass, 1e-300))
    world = plant.world_frame()
    soles = [plant.CalcJacobianSpatialVelocity(ctx, JacobianWrtVariable.kV, f.sole_frame, np.zeros(3), world, world)
             for f in model.feet]
    lam = spectrum.eigenvalues[i]
    return {"eigenvalue": [float(lam.real), float(lam.imag)],
            "largest_coordinates": [names[k] for k in order],
            "sole_translation_per_mass_weighted_motion": float(max(np.linalg.norm(S[3:] @ dq) for S in soles) / scale),
            "sole_rotation_per_mass_weighted_motion": float(max(np.linalg.norm(S[:3] @ dq) for S in soles) / scale),
            "com_motion_per_mass_weighted_motion": float(np.linalg.norm(cent.J @ dq) / scale)}


# --------------------------------------------------------------------------- the force lag
def lag_coefficient(k_f: float, period: float) -> float:
    """``a = exp(-k_f T)`` of the sampled lag (44)."""
    return math.exp(-k_f * period)


def with_force_lag(A_d: np.ndarray, rows, a_ref: float, a: float) -> np.ndarray:
    """The tick Jacobian of the loop with the lag ``a`` from the one with ``a_ref``: the
    lag's rows ``F+ = a F + (1 - a) F_c(x)`` rescaled (``rows``: the lag state in ``A_d``)."""
    A = A_d.copy()
    rows = np.asarray(rows)
    E = np.zeros((len(rows), A.shape[1]))
    E[np.arange(len(rows)), rows] = 1.0
    A[rows] = (1.0 - a) / (1.0 - a_ref) * (A_d[rows] - a_ref * E) + a * E
    return A


def max_real_non_neutral(A_d: np.ndarray, period: float) -> float:
    lam = continuous_eigenvalues(np.linalg.eigvals(A_d), period)
    lam = lam[np.abs(lam) >= NEUTRAL_RATE]
    return float(np.max(lam.real))


def bisect_kf_crit(A_lag: np.ndarray, rows, k_f_ref: float, period: float, guess: float,
                   rel_tol: float = 1e-6) -> dict:
    """``k_f`` where the largest real part of the (non-neutral) linearized spectrum crosses
    zero, by geometric bisection from a bracket around ``guess``."""
    a_ref = lag_coefficient(k_f_ref, period)

    def unstable(k_f):
        return max_real_non_neutral(with_force_lag(A_lag, rows, a_ref, lag_coefficient(k_f, period)), period) > 0.0

    lo, hi = 0.1 * guess, 10.0 * guess
    if not unstable(lo) or unstable(hi):
        raise RuntimeError(f"no stability boundary of the force lag in [{lo:g}, {hi:g}] 1/s")
    n = 2
    while hi / lo - 1.0 > rel_tol:
        mid = math.sqrt(lo * hi)
        n += 1
        if unstable(mid):
            lo = mid
        else:
            hi = mid
    return {"value": math.sqrt(lo * hi), "lo": lo, "hi": hi, "evaluations": n}


# --------------------------------------------------------------------------- the pipeline
class Loop:
    """A built standing loop, its tick map and (once found) its equilibrium and linearization."""

    def __init__(self, k_xi: float, robot=None, **settings):
        self.k_xi = float(k_xi)
        self.walk = build_standing(k_xi, robot, **settings)
        context = self.walk.diagram.CreateDefaultContext()
        context.SetTime(SETTLE_TIME)
        self.tick = ClosedLoopTick(self.walk, context)
        self.b = dcm_time_constant(self.walk.delta_z_vrp, self.walk.settings.g)
        self.x: FullState | None = None
        self.lin: Linearization | None = None
        self.newton: list = []

    def state_from(self, other: "Loop", x: FullState) -> FullState:
        """``x`` of loop ``other`` in this loop's layout: groups matched by system name; a
        force lag that ``other`` lacks starts at the commanded force (its equilibrium)."""
        ctx = other.walk.diagram.CreateDefaultContext()
        ctx.SetTime(SETTLE_TIME)
        other.tick.write(ctx, x)
        values = {}
        start = 0
        for system, i, size in other.tick.groups:
            values[(system.get_name(), i)] = x.extra[start:start + size]
            start += size
        command = other.walk.systems["controller"].GetOutputPort("force_external_desired").Eval(
            other.walk.systems["controller"].GetMyContextFromRoot(ctx))
        extra = []
        for system, i, size in self.tick.groups:
            key = (system.get_name(), i)
            if key in values:
                extra.append(values[key])
            elif system.get_name() == "force_lag":
                extra.append(np.array(command, float))
            else:
                raise InvalidInputError("state", f"no value for the discrete state of {key[0]}", key)
        return FullState(x.q.copy(), x.v.copy(), np.concatenate(extra))

    def settle(self, duration: float = SETTLE_TIME) -> FullState:
        """Stand ``duration`` s from the initial pose (a continuous simulation)."""
        from pydrake.systems.analysis import Simulator

        context = self.walk.diagram.CreateDefaultContext()
        simulator = Simulator(self.walk.diagram, context)
        self.walk.set_initial_state(context)
        simulator.Initialize()
        simulator.AdvanceTo(duration)
        return self.tick.read(context)

    def solve(self, x0: FullState, lin: Linearization | None = None, relinearize: float = 1e-7):
        """Equilibrium from ``x0`` (Newton with ``lin`` or the Jacobian at ``x0``), then the
        linearization there (recomputed if the equilibrium moved by more than ``relinearize``,
        in units of the step scale)."""
        x, history, used, first = find_equilibrium(self.tick, x0, lin)
        self.newton = history
        if max(history) > relinearize:
            used = linearize(self.tick, x)
        self.x, self.lin = x, used
        return first

    def dcm_error(self, x: FullState) -> np.ndarray:
        ctx = self.walk.diagram.CreateDefaultContext()
        ctx.SetTime(SETTLE_TIME)
        self.tick.write(ctx, x)
        return true_dcm_error(self.walk, ctx)

    def centroidal(self) -> Centroidal:
        return centroidal(self.walk, self.x)

    def spectrum(self) -> Spectrum:
        return analyze(self.lin, self.centroidal(), self.tick.n, self.tick.nv)


def _pair(z) -> list[float]:
    z = complex(z)
    return [float(z.real), float(z.imag)]


def _rel(value: float, reference: float) -> float:
    return float(abs(value - reference) / abs(reference))


def equilibrium_shift(nominal: Loop, robot=None, **error) -> dict:
    """The true DCM's stationary error under a model error (``WalkSettings`` keyword),
    linearized: one Newton step for the fixed point of the perturbed loop, from the
    nominal equilibrium with the nominal Jacobian, ``dz = -(A_d - I)^-1 (f_err(x*) - x*)``
    (neutral modes left out). ``linearized``: the DCM change ``C_xi dz``; ``evaluated``:
    the true DCM error of the state ``x* + dz``. (Iterating the chord step diverged for
    the 1 cm CoM offset: the QP failed at the fourth step.)"""
    loop = Loop(nominal.k_xi, robot, **error)
    x0 = loop.state_from(nominal, nominal.x)
    r = loop.tick.local(x0, loop.tick.step(x0))[nominal.lin.keep]
    dz, drift = modal_fixed_point_step(nominal.lin.A_d, r, NEUTRAL_RATE * loop.tick.period)
    full = np.zeros(loop.tick.n)
    full[nominal.lin.keep] = dz
    cent = nominal.centroidal()
    _, Cxi = cent.rows(nominal.tick.n, nominal.tick.nv, nominal.lin.keep)
    e0 = nominal.dcm_error(nominal.x)
    return {"linearized": (e0 + Cxi @ dz).tolist(), "evaluated": loop.dcm_error(loop.tick.retract(x0, full)).tolist()}


def run_case(k_xi: float, robot=None, guess: tuple | None = None) -> tuple[dict, Loop, Loop]:
    """Every figure of one gain: the nominal spectrum and its modes, ``k_f,crit,stab``,
    the equilibrium shifts. ``guess``: ``(loop, state)`` to start the equilibrium search
    from (otherwise the robot stands ``SETTLE_TIME`` s first)."""
    t0 = time.perf_counter()
    nominal = Loop(k_xi, robot)
    x0 = nominal.settle() if guess is None else nominal.state_from(*guess)
    nominal.solve(x0)
    b = nominal.b
    spectrum = nominal.spectrum()
    cent = nominal.centroidal()
    n, nv = nominal.tick.n, nominal.tick.nv
    dcm, com = spectrum.mode("dcm"), spectrum.mode("com")
    max_other, i_other = spectrum.max_real()
    max_non_neutral, i_non_neutral = spectrum.max_real(exclude_neutral=True)
    lag = Loop(k_xi, robot, force_lag_k_f=KF_REFERENCE)
    lag.solve(lag.state_from(nominal, nominal.x))
    rows = [int(np.flatnonzero(lag.lin.keep == j)[0]) for j in lag.tick.offsets("force_lag")]
    formula_kf = closed.kf_crit_stab(k_xi, b)
    kf = bisect_kf_crit(lag.lin.A_d, rows, KF_REFERENCE, lag.tick.period, formula_kf)
    shift_offset = equilibrium_shift(nominal, robot, com_estimate_offset=COM_OFFSET)
    shift_mass = equilibrium_shift(nominal, robot, mass_estimate_error=MASS_ERROR)
    case = {
        "k_xi": float(k_xi), "b": b,
        "eig_dcm_mode": [_pair(z) for z in dcm],
        "eig_com_mode": [_pair(z) for z in com],
        "eig_formula": {"dcm": -float(k_xi), "com": -1.0 / b},
        "relative_error_dcm_mode": [_rel(z.real, -k_xi) for z in dcm],
        "relative_error_com_mode": [_rel(z.real, -1.0 / b) for z in com],
        "residue_share_dcm_mode": [spectrum.matches[f"dcm_{a}"].share for a in AXES],
        "residue_share_com_mode": [spectrum.matches[f"com_{a}"].share for a in AXES],
        "dcm_response_modes": [spectrum.response_modes(f"dcm_{a}") for a in AXES],
        "dcm_competing_mode": [describe_mode(nominal.walk, spectrum, nominal.lin, spectrum.competitor(f"dcm_{a}"),
                                             n, nv, cent) for a in AXES],
        "centroidal_matrix": centroidal_matrices(spectrum, nominal.lin, cent, n, nv),
        "centroidal_matrix_formula": closed.nominal_matrix(k_xi, b)[np.ix_([0, 3], [0, 3])].tolist(),
        "max_real_other": max_other,
        "max_real_other_mode": describe_mode(nominal.walk, spectrum, nominal.lin, i_other, n, nv, cent),
        "max_real_other_non_neutral": max_non_neutral,
        "least_damped_non_neutral_mode": describe_mode(nominal.walk, spectrum, nominal.lin, i_non_neutral, n, nv,
                                                       cent),
        "neutral_modes": {"count": int(len(spectrum.neutral)),
                          "max_abs": float(np.max(np.abs(spectrum.eigenvalues[spectrum.neutral])))
                          if len(spectrum.neutral) else 0.0},
        "kf_crit_stab": {"linearized": kf["value"], "formula": formula_kf},
        "equilibrium_shift": {
            "com_offset": {"delta_x": list(COM_OFFSET), **shift_offset,
                           "formula": closed.stationary_error_com_offset(COM_OFFSET, k_xi, b).tolist()},
            "mass_error": {"d_m": MASS_ERROR, **shift_mass,
                           "formula": closed.stationary_error_gravity_compensation(
                               MASS_ERROR, k_xi, b, nominal.walk.settings.g).tolist(),
                           # the linearized shift is first order in d_m: (43) with the unaccounted
                           # force d_m m g against the true mass's spring, d_m g b / k_xi
                           "formula_first_order": closed.stationary_error_force(
                               [0.0, 0.0, MASS_ERROR * nominal.walk.settings.g], 1.0, k_xi, b).tolist()}},
        "states": {"linearized": int(len(nominal.lin.keep)), "total": int(n),
                   "passive": len(nominal.lin.dropped_passive), "unreproducible_or_nonfinite":
                   len(nominal.lin.dropped_unreproducible)},
        "newton_steps": nominal.newton,
        "spectrum": [_pair(z) for z in sorted(spectrum.eigenvalues, key=lambda z: -z.real)
                     if np.isfinite(z.real) and z.real > -60.0],
        "cpu_s": time.perf_counter() - t0,
    }
    return case, nominal, lag


# --------------------------------------------------------------------------- simulation check
def dcm_push(loop: Loop, x: FullState, dcm_error: float = SIM_PUSH_DCM, axis: int = 0) -> FullState:
    """``x`` with the true DCM moved by ``dcm_error`` along ``axis`` by a contact-consistent
    CoM velocity (an impulse at the CoM with both soles held)."""
    cent = centroidal(loop.walk, x)
    dv = cent.P @ cent.J[axis]
    dv *= dcm_error / (cent.b * (cent.J[axis] @ dv))
    return FullState(x.q.copy(), x.v + dv, x.extra.copy())


def dominant(eigenvalues, amplitudes, t_end: float) -> int:
    """The mode that contributes most at ``t_end``: ``argmax |amplitude| exp(Re lambda t_end)``
    among the non-neutral ones."""
    lam = np.asarray(eigenvalues, complex)
    weight = np.linalg.norm(np.atleast_2d(amplitudes).reshape(len(lam), -1), axis=1) * np.exp(lam.real * t_end)
    weight[~np.isfinite(weight) | (np.abs(lam) < NEUTRAL_RATE)] = -1.0
    return int(np.argmax(weight))


def simulate_growth(loop: Loop, x_eq: FullState, horizon: float = SIM_HORIZON, sample: float = SIM_SAMPLE) -> dict:
    """Simulate the loop ``horizon`` s from its equilibrium with a small DCM push and fit
    the true DCM error with a sum of exponentials (matrix pencil, from ``SIM_FIT_START``):
    the measured poles and the dominant one."""
    from pydrake.systems.analysis import InitializeParams, Simulator

    walk = loop.walk
    ctx = walk.diagram.CreateDefaultContext()
    ctx.SetTime(SETTLE_TIME)
    e_eq = loop.dcm_error(x_eq)
    loop.tick.write(ctx, dcm_push(loop, x_eq))
    simulator = Simulator(walk.diagram, ctx)
    simulator.Initialize(InitializeParams(suppress_initialization_events=True))
    n = int(round(horizon / sample))
    t, e = [], []
    for k in range(n + 1):
        simulator.AdvanceTo(SETTLE_TIME + k * sample)
        t.append(k * sample)
        e.append(true_dcm_error(walk, ctx) - e_eq)
    t, e = np.array(t), np.array(e)
    start = int(round(SIM_FIT_START / sample))
    poles, amplitudes = matrix_pencil(e[start:], sample, PENCIL_ORDER)
    i = dominant(poles, amplitudes, t[-1] - t[start])
    return {"t": t, "dcm_error": e, "poles": poles, "dominant": complex(poles[i])}


def predicted_dominant(loop: Loop, A_d: np.ndarray, lin: Linearization, t_end: float) -> complex:
    """The dominant mode of the linearized DCM-x response to the simulated push."""
    mu, V = np.linalg.eig(A_d)
    lam = continuous_eigenvalues(mu, lin.period)
    cent = loop.centroidal()
    n, nv = loop.tick.n, loop.tick.nv
    _, Cxi = cent.rows(n, nv, lin.keep)
    dv = cent.P @ cent.J[0]
    dv /= cent.b * (cent.J[0] @ dv)
    B = np.zeros(n)
    B[nv:2 * nv] = dv
    r = modal_residues(V, np.linalg.inv(V), Cxi, B[lin.keep])  # (3, modes)
    shifted = np.exp(lam * SIM_FIT_START)
    return complex(lam[dominant(lam, (r * shifted).T, t_end - SIM_FIT_START)])


def simulation_check(k_xi: float, nominal: Loop, lag: Loop, kf_crit: float, robot=None) -> dict:
    """For ``k_f = ratio k_f,crit,stab`` (``KF_SIM_RATIOS``: one unstable, one stable): the
    growth rate measured in simulation against the dominant eigenvalue of the linearization
    (from the reference lag's Jacobian, and the direct linearization of that loop)."""
    rows = [int(np.flatnonzero(lag.lin.keep == j)[0]) for j in lag.tick.offsets("force_lag")]
    a_ref = lag_coefficient(KF_REFERENCE, lag.tick.period)
    out = []
    for ratio in KF_SIM_RATIOS:
        k_f = ratio * kf_crit
        loop = Loop(k_xi, robot, force_lag_k_f=k_f)
        x = loop.state_from(nominal, nominal.x)
        loop.x = x
        loop.lin = linearize(loop.tick, x)
        derived = with_force_lag(lag.lin.A_d, rows, a_ref, lag_coefficient(k_f, lag.tick.period))
        sim = simulate_growth(loop, x)
        t_end = float(sim["t"][-1])
        lam_direct = predicted_dominant(loop, loop.lin.A_d, loop.lin, t_end)
        lam_derived = predicted_dominant(lag, derived, lag.lin, t_end)
        measured = sim["dominant"]
        out.append({"k_f": k_f, "k_f_ratio": ratio, "stable": bool(lam_direct.real < 0.0),
                    "growth_rate_simulated": float(measured.real), "frequency_simulated": float(abs(measured.imag)),
                    "dominant_eigenvalue": _pair(lam_direct), "dominant_eigenvalue_from_reference_lag":
                    _pair(lam_derived), "relative_error": _rel(measured.real, lam_direct.real),
                    "dcm_error_start": float(np.linalg.norm(sim["dcm_error"][0])),
                    "dcm_error_end": float(np.linalg.norm(sim["dcm_error"][-1]))})
    return {"k_xi": k_xi, "push_dcm_m": SIM_PUSH_DCM, "horizon_s": SIM_HORIZON, "fit_start_s": SIM_FIT_START,
            "pencil_order": PENCIL_ORDER, "runs": out}


def kf_sweep(lag: Loop, kf_crit: float, count: int = 40, slowest: int = 12) -> dict:
    """The ``slowest`` non-neutral eigenvalues of the loop with the lag over ``k_f`` from
    ``0.3`` to ``10 k_f,crit,stab`` (Fig. 11 left on the whole body)."""
    rows = [int(np.flatnonzero(lag.lin.keep == j)[0]) for j in lag.tick.offsets("force_lag")]
    a_ref = lag_coefficient(KF_REFERENCE, lag.tick.period)
    grid = np.geomspace(0.3 * kf_crit, 10.0 * kf_crit, count)
    rows_out = []
    for k_f in grid:
        A = with_force_lag(lag.lin.A_d, rows, a_ref, lag_coefficient(k_f, lag.tick.period))
        lam = continuous_eigenvalues(np.linalg.eigvals(A), lag.tick.period)
        lam = lam[np.abs(lam) >= NEUTRAL_RATE]
        lam = lam[np.argsort(-lam.real)][:slowest]
        rows_out.append([_pair(z) for z in lam])
    return {"k_xi": lag.k_xi, "b": lag.b, "k_f": grid.tolist(), "eigenvalues": rows_out}


# --------------------------------------------------------------------------- step study
def step_study(loop: Loop, factors=(0.1, 10.0)) -> dict:
    """The Jacobian's and the six modes' change when the steps are scaled by ``factors``
    (plant steps and controller steps separately), relative to the report's steps."""
    base = loop.lin.A_d
    modes = loop.spectrum()
    names = sorted(modes.matches)

    def compare(A):
        lam = continuous_eigenvalues(np.linalg.eigvals(A), loop.tick.period)
        shift = max(float(np.min(np.abs(lam - modes.matches[k].eigenvalue)) / abs(modes.matches[k].eigenvalue))
                    for k in names)
        return {"jacobian_relative_change": float(np.abs(A - base).max() / np.abs(base).max()),
                "mode_relative_shift": shift}

    out = {"h": STEP, "h_controller": CONTROLLER_STEP, "plant_steps": {}, "controller_steps": {}}
    for f in factors:
        A = central_jacobian(loop.tick, loop.lin.ref, loop.lin.keep, STEP * f, CONTROLLER_STEP)
        out["plant_steps"][f"{STEP * f:.0e}"] = compare(A)
        A = central_jacobian(loop.tick, loop.lin.ref, loop.lin.keep, STEP, CONTROLLER_STEP * f)
        out["controller_steps"][f"{CONTROLLER_STEP * f:.0e}"] = compare(A)
    return out


# --------------------------------------------------------------------------- report
def humanoid_robustness_report(k_xi_values=K_XI_VALUES, robot=None, *, simulate: bool = True,
                               steps: bool = True) -> tuple[dict, list]:
    """``(json_dict, loops)``: every case of :func:`run_case`, the simulation check and the
    step study (on ``SIM_K_XI``, or the given gain closest to it). ``robot``: a
    :class:`~dcm_drake.robot_config.RobotConfig` (default: the shipped humanoid)."""
    wall0, cpu0 = time.perf_counter(), time.process_time()
    k_xi_values = tuple(float(k) for k in k_xi_values)
    if not k_xi_values or len(set(k_xi_values)) != len(k_xi_values):
        raise InvalidInputError("k_xi", "give one or more distinct gains", list(k_xi_values))
    # the checks run on SIM_K_XI if it is one of the gains, else on the gain closest to it
    check_k = min(k_xi_values, key=lambda k: abs(k - SIM_K_XI))
    order = sorted(k_xi_values, key=lambda k: abs(k - check_k))  # the settled state once, then reused
    cases, loops, guess = {}, {}, None
    for k in order:
        case, nominal, lag = run_case(k, robot, guess)
        guess = (nominal, nominal.x)
        cases[k], loops[k] = case, (nominal, lag)
    report = {"method": {"map": "one control period of the diagram's Simulator from a tick time",
                         "solver": SOLVER, "period_s": loops[order[0]][0].tick.period, "step": STEP,
                         "controller_step_relative": CONTROLLER_STEP, "neutral_rate": NEUTRAL_RATE,
                         "k_f_reference": KF_REFERENCE},
              "cases": [cases[k] for k in k_xi_values]}
    report["kf_sweep"] = kf_sweep(loops[check_k][1], cases[check_k]["kf_crit_stab"]["linearized"])
    if simulate:
        nominal, lag = loops[check_k]
        report["simulation_check"] = simulation_check(check_k, nominal, lag,
                                                      cases[check_k]["kf_crit_stab"]["linearized"], robot)
    if steps:
        report["step_study"] = {"k_xi": check_k, **step_study(loops[check_k][0])}
    report["runtime"] = {"wall_s": time.perf_counter() - wall0, "cpu_s": time.process_time() - cpu0}
    return report, loops


def plot_spectrum(report: dict, path: Path) -> None:
    """Fig. 11 style. Left: the humanoid's slow eigenvalues over ``k_xi`` with the
    identified DCM and CoM modes and the lines of (33). Middle: the loop with the force lag
    over ``k_f`` (real parts) against the roots of (45). Right: the bisected
    ``k_f,crit,stab`` against (46)."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.ticker import NullFormatter, ScalarFormatter

    cases = report["cases"]
    k = np.array([c["k_xi"] for c in cases])
    b = cases[0]["b"]
    fig, axes = plt.subplots(1, 3, figsize=(15, 4.6))
    grid = np.geomspace(min(k) / 1.5, max(k) * 1.5, 200)
    ax = axes[0]
    for c in cases:
        sp = np.array(c["spectrum"])
        ax.plot(np.full(len(sp), c["k_xi"]), sp[:, 0], "_", ms=14, color="0.6")
    ax.plot([], [], "_", color="0.6", label="whole-body spectrum")
    dcm = np.array([c["eig_dcm_mode"] for c in cases])
    com = np.array([c["eig_com_mode"] for c in cases])
    for a, marker in enumerate("o^s"):
        ax.plot(k, dcm[:, a, 0], marker, mfc="none", color="tab:red", label=f"DCM mode {AXES[a]}")
        ax.plot(k, com[:, a, 0], marker, mfc="none", color="tab:blue", label=f"CoM mode {AXES[a]}")
    ax.plot(grid, -grid, "r--", lw=0.8, label="(33): -k_xi")
    ax.axhline(-1.0 / b, color="b", ls="--", lw=0.8, label="(33): -1/b")
    ax.set_ylim(-1.6 * max(k), 0.5)
    ax.set_xlabel("k_xi [1/s]")
    ax.set_ylabel("Re(lambda) [1/s]")
    ax.set_title("humanoid standing: eigenvalues over k_xi")
    ax.legend(fontsize=6, loc="lower left", ncol=2)
    sweep = report.get("kf_sweep")
    ax = axes[1]
    if sweep:
        kf = np.array(sweep["k_f"])
        for k_f, lam in zip(kf, sweep["eigenvalues"]):
            lam = np.array(lam)
            ax.plot(np.full(len(lam), k_f), lam[:, 0], "o", mfc="none", ms=4, color="k")
        ax.plot([], [], "ko", mfc="none", ms=4, label="whole body (slowest 12)")
        dense = np.geomspace(kf[0], kf[-1], 400)
        roots = np.array([np.roots(closed.force_lag_characteristic_polynomial(sweep["k_xi"], sweep["b"], v))
                          for v in dense])
        ax.plot(np.repeat(dense, 3), roots.real.ravel(), ".", ms=1.2, color="tab:blue", label="roots of (45)")
        crit = next(c for c in cases if c["k_xi"] == sweep["k_xi"])["kf_crit_stab"]
        ax.axvline(crit["linearized"], color="tab:red", label=f"bisected {crit['linearized']:.3f}")
        ax.axvline(crit["formula"], color="k", ls=":", label=f"(46) {crit['formula']:.3f}")
        ax.axhline(0.0, color="0.5", lw=0.6)
        ax.set_xlabel("k_f [1/s]")
        ax.set_ylabel("Re(lambda) [1/s]")
        ax.set_ylim(-1.6 * max(k), 2.0)
        ax.set_title(f"Fig. 11 left on the humanoid, k_xi = {sweep['k_xi']:g}")
        ax.legend(fontsize=7, loc="lower left")
    ax = axes[2]
    ax.plot(grid, [closed.kf_crit_stab(g, b) for g in grid], color="tab:red", label="k_f,crit,stab (46)")
    ax.axhline(1.0 / b, color="tab:red", ls="--", lw=0.8, label="1/b (Remark 6)")
    ax.plot(k, [c["kf_crit_stab"]["linearized"] for c in cases], "ko", mfc="none", label="bisected, whole body")
    sim = report.get("simulation_check")
    if sim:
        for r in sim["runs"]:
            ax.plot(sim["k_xi"], r["k_f"], "g^" if r["stable"] else "rv",
                    label=f"simulated k_f: growth {r['growth_rate_simulated']:+.3f} 1/s")
    ax.set_xlabel("k_xi [1/s]")
    ax.set_ylabel("k_f [1/s]")
    ax.set_title(f"critical force lag (b = {b:.4f} s)")
    ax.legend(fontsize=7)
    for ax in axes:
        ax.set_xscale("log")
        ax.xaxis.set_major_formatter(ScalarFormatter())
        ax.xaxis.set_minor_formatter(NullFormatter())
        ax.grid(True, which="both", alpha=0.3)
    for ax in (axes[0], axes[2]):
        ax.set_xticks(k)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def format_table(report: dict) -> str:
    lines = ["Whole-body closed loop, standing (linearized over one control tick)",
             f"  {'k_xi':>5}  {'axis':>4}  {'DCM mode':>18}  {'-k_xi':>7}  {'err':>6}  {'CoM mode':>18}  "
             f"{'-1/b':>7}  {'err':>6}"]
    for c in report["cases"]:
        for a in range(3):
            d, m = c["eig_dcm_mode"][a], c["eig_com_mode"][a]
            lines.append(f"  {c['k_xi'] if a == 0 else '':>5}  {AXES[a]:>4}  {d[0]:9.4f}{d[1]:+8.4f}i  "
                         f"{c['eig_formula']['dcm']:7.3f}  {c['relative_error_dcm_mode'][a]:6.1%}  "
                         f"{m[0]:9.4f}{m[1]:+8.4f}i  {c['eig_formula']['com']:7.3f}  "
                         f"{c['relative_error_com_mode'][a]:6.1%}")
        kf = c["kf_crit_stab"]
        sh = c["equilibrium_shift"]
        lines.append(f"  {'':>5}  k_f,crit,stab {kf['linearized']:.4f} vs (46) {kf['formula']:.4f} "
                     f"({_rel(kf['linearized'], kf['formula']):.1%}); max Re other {c['max_real_other']:.2e} "
                     f"({c['neutral_modes']['count']} neutral), non-neutral {c['max_real_other_non_neutral']:.3f} "
                     f"({', '.join(c['least_damped_non_neutral_mode']['largest_coordinates'][:2])})")
        lines.append(f"  {'':>5}  shift (40) " + " ".join(f"{1e3 * v:+.3f}" for v in sh["com_offset"]["linearized"])
                     + " mm vs " + " ".join(f"{1e3 * v:+.3f}" for v in sh["com_offset"]["formula"])
                     + f"; (43) z {1e3 * sh['mass_error']['linearized'][2]:+.3f} mm vs "
                     f"{1e3 * sh['mass_error']['formula'][2]:+.3f}")
    sim = report.get("simulation_check")
    if sim:
        for r in sim["runs"]:
            lines.append(f"  simulated k_xi {sim['k_xi']:g}, k_f {r['k_f']:.4f} ({r['k_f_ratio']:g} k_f,crit): growth "
                         f"{r['growth_rate_simulated']:+.4f} 1/s vs eigenvalue {r['dominant_eigenvalue'][0]:+.4f}"
                         f"{r['dominant_eigenvalue'][1]:+.4f}i ({r['relative_error']:.1%})")
    rt = report.get("runtime")
    if rt:
        lines.append(f"  computed in {rt['wall_s']:.1f} s wall, {rt['cpu_s']:.1f} s CPU")
    return "\n".join(lines)
