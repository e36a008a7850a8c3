"""The walk's settings: everything about the controller and the simulation that is not the
plan or the robot (the scenario's ``controller``, ``gains``, ``weights`` and ``simulation``
sections map onto it). Plain data, numpy only."""

from __future__ import annotations

from dataclasses import dataclass, field

from dcm_drake.core.dcm import GRAVITY
from dcm_drake.core.external_wrench import check_bandwidth
from dcm_drake.core.force_mapping import QpWeights, TaskGains
from dcm_drake.core.preview import DEFAULT_PREVIEW
from dcm_drake.core.sensing import ESTIMATORS, SensorSettings
from dcm_drake.core.state_estimation import EstimatorGains
from dcm_drake.core.step_adjustment.params import StepAdjustmentParams
from dcm_drake.core.touchdown import TouchdownParams
from dcm_drake.errors import InvalidInputError, require_finite, require_positive

SOLVER_BACKENDS = ("daqp", "osqp", "clarabel", "proxqp")
"""The force QP's backends (:mod:`dcm_drake.solvers.qp_backends`)."""
ENGINES = ("drake", "mujoco")
"""The physics engines that simulate the robot (``simulation.engine``; :mod:`dcm_drake.builders.simulated_robot`)."""


@dataclass(frozen=True)
class Payload:
    """A point mass ``mass`` [kg] at ``offset`` [m] (in the frame of the robot's body
    ``body``) that the simulated robot carries and the controller's model does not have
    (a load of unknown mass properties: Sec. VI-1 and VI-2, eqs. 40 and 43)."""

    body: str
    mass: float
    offset: tuple[float, float, float] = (0.0, 0.0, 0.0)

    def __post_init__(self):
        if not isinstance(self.body, str) or not self.body:
            raise InvalidInputError("Payload.body", "must name a body of the robot", self.body)
        require_positive("Payload.mass", self.mass)
        require_finite("Payload.offset", self.offset)
        if len(self.offset) != 3:
            raise InvalidInputError("Payload.offset", "must have 3 entries (x, y, z) [m]", list(self.offset))


#: [rad/s] The external-wrench observer's default bandwidth (time constant 50 ms, five times
#: the DCM loop's k_xi = 4 1/s; within 2 % of a step in ln(50) / 20 = 0.196 s).
OBSERVER_BANDWIDTH = 20.0
#: [s] The lean into a known force (WalkSettings.external_force_lean_time_constant): at 0.5 s
#: the feet's eCMP moves at most 1.09 b^2 f / m when a force starts (core.external_wrench.lean_step)
#: and is back within 13 % of the planned foot point 2 s later.
LEAN_TIME_CONSTANT = 0.5


@dataclass(frozen=True)
class WalkSettings:
    """Everything about the controller and the simulation that is not the plan or the robot."""

    generator: str = "cds"
    k_xi: float = 4.0
    delta_z_vrp: float | None = None  # None: the CoM height of the nominal standing pose; else the
    # robot starts standing with its CoM this high (the DCM at rest, CoM = DCM)
    g: float | None = None  # [m/s^2] the gravity the controller assumes; None: the world's (``gravity``).
    # A value other than ``gravity`` is a model error (reported in the summary's controller_gravity_error)
    n_preview: int | None = DEFAULT_PREVIEW
    control_period: float = 1e-3
    time_step: float = 1e-3
    gravity: float = GRAVITY  # [m/s^2] the world's gravity: the simulated plant's (downward, along -z)
    start_time: float = 0.5  # stand before the initial transfer starts
    mu: float | None = None  # foot-ground friction (simulated and assumed); None: the robot config's
    swing_clearance: float = 0.06
    swing_travel: tuple[float, float] = (0.15, 0.80)  # fractions of the swing that carry the foot forward
    weights: QpWeights = field(default_factory=QpWeights)
    gains: TaskGains = field(default_factory=TaskGains)
    solver: str = "daqp"  # the force QP's backend: daqp | osqp | clarabel | proxqp (solvers/qp_backends.py)
    log_period: float = 1e-3
    toe_off: bool = False  # the rear foot may rotate about its toe edge in double support (IV-B)
    toe_off_knee_threshold: float = 0.35  # [rad] toe-off also starts when the rear knee is this straight
    mass_estimate_error: float = 0.0  # d_m: the DCM controller assumes the mass (1 + d_m) m (Sec. VI, eq. 49)
    com_estimate_offset: tuple[float, float, float] = (0.0, 0.0, 0.0)  # [m] delta_x of (37): the controller
    # (DCM law, QP, toe-off projection) sees the CoM this far from where it is; the logs keep the true CoM / DCM
    force_lag_k_f: float | None = None  # [1/s] k_f of (44): the leg force lags the commanded one; None: no lag
    step_adjustment: bool = False  # push recovery: adjust the next foothold and touchdown time online
    step_adjustment_params: StepAdjustmentParams = field(default_factory=StepAdjustmentParams)
    engine: str = "drake"  # the physics engine: drake (MultibodyPlant, SAP) | mujoco (systems/mujoco_plant.py)
    # The momentum-based external-wrench observer (systems/external_wrench_observer.py): its
    # estimate enters the QP's wrench balance as a known force does. Off: today's controller.
    external_force_observer: bool = False
    external_force_observer_bandwidth: float = OBSERVER_BANDWIDTH  # [rad/s] K: the estimate lags by 1 / K
    # [s] The DCM plan leans into a known force (its VRPs move by -b^2 f / m, eq. 10) through a
    # critically damped filter of this time constant (core.external_wrench.lean_step); 0: no lean.
    external_force_lean_time_constant: float = LEAN_TIME_CONSTANT
    payloads: tuple[Payload, ...] = ()  # masses the simulated robot carries and the controller's model lacks
    sensors: SensorSettings | None = None  # simulated sensors (None: none; the controller reads the true state)
    estimator: str = "ground_truth"  # ground_truth | kinematic_imu (the state estimator on the sensors)
    estimator_gains: EstimatorGains = field(default_factory=EstimatorGains)
    # Contact-driven phases (core/touchdown.py): a single support ends at the swing foot's
    # detected touchdown (foot switch), not before min_single_support_share of it; a late foot
    # descends at touchdown_velocity [m/s] down to max_extension [m] below its target.
    touchdown_detection: bool = False
    min_single_support_share: float = 0.5
    touchdown_velocity: float = 0.5
    max_extension: float = 0.15

    def __post_init__(self):
        require_positive("WalkSettings.k_xi", self.k_xi)
        require_positive("WalkSettings.gravity", self.gravity)
        if self.g is None:  # the controller assumes the world's gravity (g is a float from here on;
            # dataclasses.replace(s, gravity=...) keeps it: pass g=None too to follow the new gravity)
            object.__setattr__(self, "g", self.gravity)
        require_positive("WalkSettings.g", self.g)
        require_positive("WalkSettings.control_period", self.control_period)
        require_positive("WalkSettings.time_step", self.time_step)
        if self.engine not in ENGINES:
            raise InvalidInputError("WalkSettings.engine", f"must be one of {list(ENGINES)}", self.engine)
        if self.delta_z_vrp is not None:
            require_positive("WalkSettings.delta_z_vrp", self.delta_z_vrp)
        if self.mu is not None and not 0.0 < self.mu <= 2.0:
            raise InvalidInputError("WalkSettings.mu", "must lie in (0, 2]", self.mu)
        require_finite("WalkSettings.com_estimate_offset", self.com_estimate_offset)
        if len(self.com_estimate_offset) != 3:
            raise InvalidInputError("WalkSettings.com_estimate_offset", "must have 3 entries (x, y, z) [m]",
                                    list(self.com_estimate_offset))
        if self.force_lag_k_f is not None:
            require_positive("WalkSettings.force_lag_k_f", self.force_lag_k_f)
        require_finite("WalkSettings.external_force_lean_time_constant", self.external_force_lean_time_constant)
        if self.external_force_lean_time_constant < 0.0:
            raise InvalidInputError("WalkSettings.external_force_lean_time_constant", "must be >= 0 s (0: no lean)",
                                    self.external_force_lean_time_constant)
        check_bandwidth("WalkSettings.external_force_observer_bandwidth", self.external_force_observer_bandwidth,
                        self.control_period)
        for i, p in enumerate(self.payloads):
            if not isinstance(p, Payload):
                raise InvalidInputError(f"WalkSettings.payloads[{i}]", "must be a Payload", p)
        if self.estimator not in ESTIMATORS:
            raise InvalidInputError("WalkSettings.estimator", f"must be one of {', '.join(ESTIMATORS)}",
                                    self.estimator)
        self.touchdown_params()  # checks its fields
        if not -0.95 <= self.mass_estimate_error <= 10.0:
            raise InvalidInputError("WalkSettings.mass_estimate_error", "must lie in [-0.95, 10]",
                                    self.mass_estimate_error)

    @property
    def controller_g(self) -> float:
        """[m/s^2] The gravity the controller assumes (``g``; the world's ``gravity`` unless set)."""
        return self.g

    @property
    def controller_gravity_error(self) -> float:
        """[m/s^2] The controller's gravity minus the world's (0: no model error)."""
        return self.controller_g - self.gravity

    def touchdown_params(self) -> TouchdownParams:
        """The contact-driven phases' parameters (:mod:`dcm_drake.core.touchdown`)."""
        return TouchdownParams(self.min_single_support_share, self.touchdown_velocity, self.max_extension)
