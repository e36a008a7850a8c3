"""The schema of a scenario file (see :mod:`dcm_drake.scenario.files`): the dataclasses that
``yaml_load_typed`` fills, their variants chosen by YAML tag (terrain: ``!FlatGround``,
``!Staircase``, ``!BlockField``, ``!Step``, ``!Slope``; plan: ``!StraightWalk``, ``!TerrainSteps``,
``!Footholds``, ``!WalkTo``, ``!Velocity``), the choices and caps the checks use."""

# No "from __future__ import annotations": yaml_load_typed needs real (non-string) type hints.

import functools
from dataclasses import dataclass, field
from typing import Union

from dcm_drake.core import terrain
from dcm_drake.core.footstep_plan import DEFAULT_STEP_WIDTH, FootGeometry, PlanLimits, PlanTiming
from dcm_drake.core.footstep_planner import StepOptions
from dcm_drake.core.force_mapping import QpWeights, TaskGains
from dcm_drake.core.generators import GENERATORS
from dcm_drake.core.sensing import TYPICAL, SensorSettings
from dcm_drake.core.settings import ENGINES, SOLVER_BACKENDS, WalkSettings
from dcm_drake.formats.yaml_types import mirror, source_fields  # noqa: F401 - source_fields: the setup's

GENERATOR_CHOICES = tuple(GENERATORS)
SOLVER_CHOICES = SOLVER_BACKENDS
ENGINE_CHOICES = ENGINES
SIDES = ("left", "right")
MU_MAX = 2.0
MAX_STEPS = 1000
"""Upper bound on the number of steps a scenario may make (a plan is built to validate it)."""
SEED_MAX = 2 ** 63 - 1


_mirror = functools.partial(mirror, module=__name__)


Foot = _mirror(FootGeometry, "Foot", "The plan's foot geometry [m]")
Limits = _mirror(PlanLimits, "Limits", "The plan's kinematic limits")
Gains = _mirror(TaskGains, "Gains", "The task gains, each > 0")
Weights = _mirror(QpWeights, "Weights", "The QP weights, each >= 0")


@dataclass
class FlatGround:
    """Flat ground at z = 0."""


Staircase = _mirror(terrain.Staircase, "Staircase", "Treads whose heights change by ``height_differences`` [m] "
                    "(default: Fig. 17), the first centred at ``first_tread_x``", exclude=("floor",))
BlockField = _mirror(terrain.BlockField, "BlockField", "Flat blocks at seeded random heights", exclude=("floor",))


@dataclass
class Step:
    """One step across the whole path at ``x = edge_x`` [m], ``height`` [m] up (> 0) or down
    (< 0) from the flat ground before it (:class:`dcm_drake.core.terrain.Step`)."""

    edge_x: float = 1.05
    height: float = -0.05


Slope = _mirror(terrain.Slope, "Slope", "Flat ground up to ``x_start`` [m], then an incline along +x of "
                "``angle_deg`` degrees (negative: down), ``length`` [m] along the incline")

TERRAINS = Union[FlatGround, Staircase, BlockField, Step, Slope]
"""The terrain variants (``terrain`` and ``terrain_map``)."""


@dataclass
class StraightWalk:
    """:func:`dcm_drake.core.footstep_plan.straight_walk` (on a terrain: lifted onto it)."""

    n_steps: int = 10
    step_length: float = 0.3
    step_width: float = DEFAULT_STEP_WIDTH
    first_step_length: float | None = None
    first_foot: str = "right"
    close_feet: bool = False


@dataclass
class TerrainSteps:
    """One foothold per tread of a :class:`Staircase` or per block column of a
    :class:`BlockField` (the terrain's ``plan()``)."""

    first_foot: str = "right"
    step_width: float | None = None  # Staircase only (null: the default of its plan(), 0.19 m)
    close_feet: bool = True


@dataclass
class FootholdSpec:
    """One explicit foothold: sole centre ``position`` [m], ``yaw`` [rad], ``side``, and for
    a step its ``duration`` [s] (null: ``timing.t_step``)."""

    position: list[float] = field(default_factory=list)
    yaw: float = 0.0
    side: str = ""
    duration: float | None = None

    _required = ("position",)


@dataclass
class Footholds:
    """Explicit footholds: the initial stance and the steps, in order."""

    initial_left: FootholdSpec = field(default_factory=FootholdSpec)
    initial_right: FootholdSpec = field(default_factory=FootholdSpec)
    steps: list[FootholdSpec] = field(default_factory=list)

    _required = ("initial_left", "initial_right", "steps")


WalkTo = _mirror(
    StepOptions, "WalkTo",
    ":func:`dcm_drake.core.footstep_planner.walk_to`: from the stance at ``start`` to the stance at "
    "``goal`` (``[x, y, yaw]``: m, m, rad; world frame; on a terrain the footholds are lifted onto it); "
    "``path``: ``auto`` (the one of ``arc`` and ``turn_first`` with fewer steps), ``arc`` (turn while "
    "walking, sideways or backwards as needed) or ``turn_first`` (turn in place, walk straight, turn in "
    "place); the other keys are the nominal step",
    first=(("goal", list[float], field(default_factory=list)),
           ("start", list[float], field(default_factory=lambda: [0.0, 0.0, 0.0]))))
WalkTo._required = ("goal",)


@dataclass
class Velocity:
    """:func:`dcm_drake.core.footstep_planner.velocity_walk`: the steps of the constant body-frame
    command ``velocity = [vx, vy, yaw_rate]`` (m/s, m/s, rad/s) held for ``duration`` [s]
    (``round(duration / timing.t_step)`` steps), then the feet close side by side."""

    velocity: list[float] = field(default_factory=list)
    duration: float = 8.0
    start: list[float] = field(default_factory=lambda: [0.0, 0.0, 0.0])
    step_width: float = DEFAULT_STEP_WIDTH
    first_foot: str = "right"
    foot_clearance: float = 0.02

    _required = ("velocity",)


Timing = _mirror(PlanTiming, "Timing", "Step timing: ``t_step`` [s] (each step's duration) and the plan's timing",
                 first=(("t_step", float, field(default=0.8)),))


#: ``controller.touchdown_detection`` when a scenario leaves it out (the library's WalkSettings
#: leaves it off).
TOUCHDOWN_DETECTION_DEFAULT = False

# step_adjustment: on by default in scenarios (a push should not topple the robot; without
# one the walk is the same tick for tick); the library's WalkSettings leaves it off.
Controller = _mirror(WalkSettings, "Controller", "The controller part of the walk settings", names=(
    "generator", "k_xi", "delta_z_vrp", "g", "n_preview", "control_period", "start_time", "swing_clearance",
    "swing_travel", "solver", "toe_off", "toe_off_knee_threshold", "external_force_observer",
    "external_force_observer_bandwidth", "external_force_lean_time_constant", "min_single_support_share",
    "touchdown_velocity", "max_extension"),
    first=(("step_adjustment", bool, field(default=True)),
           # null: ground_truth with sensors !Ideal, kinematic_imu with any other sensors
           ("estimator", str | None, field(default=None)),
           ("touchdown_detection", bool, field(default=TOUCHDOWN_DETECTION_DEFAULT))))


@dataclass
class Ideal:
    """No sensors: the controller reads the plant's true state (with ``controller.estimator:
    kinematic_imu``: sensors without noise, bias or delay)."""


Typical = _mirror(SensorSettings, "Typical", "Simulated sensors: a tactical-grade MEMS IMU, 17-bit absolute "
                  "encoders, 6-axis force/torque sensors at the soles; the defaults are the data-sheet figures "
                  "of ``dcm_drake.core.sensing.TYPICAL``, every field may be overridden", exclude=("preset",),
                  defaults=TYPICAL)


@dataclass
class PushSpec:
    """A constant force ``force`` [N] (world frame) on the torso from ``t_start`` for
    ``duration`` [s] (:class:`dcm_drake.systems.pushes.Push`); ``body``, ``point``,
    ``known`` as in a force window."""

    t_start: float = 0.0
    duration: float = 0.0
    force: list[float] = field(default_factory=list)
    body: str | None = None
    point: list[float] = field(default_factory=lambda: [0.0, 0.0, 0.0])
    known: bool = False

    _required = ("t_start", "duration", "force")


ForceWindowSpec = _mirror(
    PushSpec, "ForceWindowSpec",
    "A constant force ``force`` [N] (world frame) from ``t_start`` to ``t_end`` [s], at ``point`` [m] (body "
    "frame) of the robot's body ``body`` (null: the torso, at its origin). ``known: true``: the controller is "
    "told (it enters the eCMP / VRP and the force QP's wrench balance, Sec. II); ``false``: a surprise, met by "
    "the DCM feedback alone (eq. 43) or by ``controller.external_force_observer``. A push given by its end",
    exclude=("t_start", "duration"),
    first=(("t_start", float, field(default=0.0)), ("t_end", float, field(default=0.0))))
ForceWindowSpec._required = ("t_start", "t_end", "force")


@dataclass
class PayloadSpec:
    """A point mass ``mass`` [kg] at ``offset`` [m] in the frame of the robot's body
    ``body`` that the simulated robot carries and the controller's model does not have
    (:class:`dcm_drake.core.settings.Payload`)."""

    body: str = ""
    mass: float = 0.0
    offset: list[float] = field(default_factory=lambda: [0.0, 0.0, 0.0])

    _required = ("body", "mass")


@dataclass
class Perturbations:
    pushes: list[PushSpec] = field(default_factory=list)
    force_windows: list[ForceWindowSpec] = field(default_factory=list)
    payloads: list[PayloadSpec] = field(default_factory=list)


Simulation = _mirror(WalkSettings, "Simulation", "The simulation: its ``duration`` [s] (null: the plan plus "
                     "``settle``) and the simulation part of the walk settings",
                     names=("time_step", "gravity", "mu", "log_period", "engine"),
                     first=(("duration", float | None, field(default=None)), ("settle", float, field(default=1.0))))


@dataclass
class Scenario:
    """A humanoid walk: robot, terrain, footstep plan, controller, perturbations, simulation."""

    name: str = ""
    description: str = ""
    robot: str = ""
    terrain: TERRAINS = field(default_factory=FlatGround)  # the world the plant simulates
    terrain_map: TERRAINS | None = None  # what the planner, plan check, swing and controller know (null: terrain)
    plan: Union[StraightWalk, TerrainSteps, Footholds, WalkTo, Velocity] = field(default_factory=StraightWalk)
    timing: Timing = field(default_factory=Timing)
    foot: Foot = field(default_factory=Foot)
    limits: Limits = field(default_factory=Limits)
    controller: Controller = field(default_factory=Controller)
    sensors: Union[Ideal, Typical] = field(default_factory=Ideal)
    gains: Gains = field(default_factory=Gains)
    weights: Weights = field(default_factory=Weights)
    perturbations: Perturbations = field(default_factory=Perturbations)
    simulation: Simulation = field(default_factory=Simulation)
