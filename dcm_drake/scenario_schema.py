"""The schema of a scenario file (see :mod:`dcm_drake.scenario`): the dataclasses that
``yaml_load_typed`` fills, their variants chosen by YAML tag (terrain: ``!FlatGround``,
``!Staircase``, ``!BlockField``; plan: ``!StraightWalk``, ``!TerrainSteps``,
``!Footholds``), the choices and caps the checks use, and :class:`WalkSetup`, what a
scenario converts to."""

# No "from __future__ import annotations": yaml_load_typed needs real (non-string) type hints.

import dataclasses
from dataclasses import dataclass, field
from typing import Union

from dcm_drake.core.footstep_plan import FIG17_HEIGHT_DIFFERENCES_CM, FootGeometry, PlanLimits
from dcm_drake.core.force_mapping import QpWeights, TaskGains


GENERATOR_CHOICES = ("disc", "cds", "ht")
SOLVER_CHOICES = ("daqp", "osqp", "clarabel", "proxqp")
SIDES = ("left", "right")
MU_MAX = 2.0
MAX_STEPS = 1000
"""Upper bound on the number of steps a scenario may make (a plan is built to validate it)."""
SEED_MAX = 2 ** 63 - 1


def _mirror(source, name: str, bounds: str):
    """A plain (non-frozen, real type hints) dataclass with the float fields and defaults of
    the frozen dataclass ``source``: the YAML section stays in step with it."""
    fields = []
    for f in dataclasses.fields(source):
        fields.append((f.name, float, field(default=float(f.default))))
    cls = dataclasses.make_dataclass(name, fields)
    cls.__module__ = __name__
    cls.__doc__ = f"Every field of :class:`{source.__module__}.{source.__name__}` ({bounds})."
    cls._source = source
    return cls


Foot = _mirror(FootGeometry, "Foot", "the plan's foot geometry [m]")
Limits = _mirror(PlanLimits, "Limits", "the plan's kinematic limits")
Gains = _mirror(TaskGains, "Gains", "each > 0")
Weights = _mirror(QpWeights, "Weights", "each >= 0")


@dataclass
class FlatGround:
    """Flat ground at z = 0."""


@dataclass
class Staircase:
    """Treads whose heights change by ``height_differences`` [m] (default: Fig. 17), the
    first centred at ``first_tread_x``; :class:`dcm_drake.core.terrain.Staircase`."""

    height_differences: list[float] = field(
        default_factory=lambda: [h / 100 for h in FIG17_HEIGHT_DIFFERENCES_CM])
    tread_depth: float = 0.30
    first_tread_x: float = 0.30
    width: float = 1.2


@dataclass
class BlockField:
    """Flat blocks at seeded random heights; :class:`dcm_drake.core.terrain.BlockField`."""

    n_columns: int = 10
    block_length: float = 0.30
    block_width: float = 0.19
    lanes: int = 2
    height_range: float = 0.05
    x_start: float = 0.15
    seed: int = 0


@dataclass
class StraightWalk:
    """:func:`dcm_drake.core.footstep_plan.straight_walk` (on a terrain: lifted onto it)."""

    n_steps: int = 10
    step_length: float = 0.3
    step_width: float = 0.19
    first_step_length: float | None = None
    first_foot: str = "right"
    close_feet: bool = False


@dataclass
class TerrainSteps:
    """One foothold per tread of a :class:`Staircase` or per block column of a
    :class:`BlockField` (the terrain's ``plan()``)."""

    first_foot: str = "right"
    step_width: float | None = None  # Staircase only (default 0.19 m)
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


@dataclass
class Timing:
    """Step timing (:class:`dcm_drake.core.footstep_plan.FootstepPlan`)."""

    t_step: float = 0.8
    t_ds: float = 0.2
    alpha_ds_ini: float = 0.5
    alpha_ht: float = 0.5
    t_initial_transfer: float = 0.8


@dataclass
class Controller:
    """The controller part of :class:`dcm_drake.builders.humanoid_walk.WalkSettings`."""

    generator: str = "cds"
    k_xi: float = 4.0
    delta_z_vrp: float | None = None
    g: float = 9.81
    n_preview: int | None = 4
    control_period: float = 1e-3
    start_time: float = 0.5
    swing_clearance: float = 0.06
    swing_travel: list[float] = field(default_factory=lambda: [0.15, 0.80])
    solver: str = "daqp"
    toe_off: bool = False
    toe_off_knee_threshold: float = 0.35


@dataclass
class PushSpec:
    """A constant force ``force`` [N] (world frame) on the torso from ``t_start`` for
    ``duration`` [s] (:class:`dcm_drake.systems.pushes.Push`)."""

    t_start: float = 0.0
    duration: float = 0.0
    force: list[float] = field(default_factory=list)

    _required = ("t_start", "duration", "force")


@dataclass
class ForceWindowSpec:
    """A constant force ``force`` [N] on the torso from ``t_start`` to ``t_end`` [s]."""

    t_start: float = 0.0
    t_end: float = 0.0
    force: list[float] = field(default_factory=list)

    _required = ("t_start", "t_end", "force")


@dataclass
class Perturbations:
    pushes: list[PushSpec] = field(default_factory=list)
    force_windows: list[ForceWindowSpec] = field(default_factory=list)


@dataclass
class Simulation:
    duration: float | None = None
    settle: float = 1.0
    time_step: float = 1e-3
    mu: float | None = None
    log_period: float = 1e-3


@dataclass
class Scenario:
    """A humanoid walk: robot, terrain, footstep plan, controller, perturbations, simulation."""

    name: str = ""
    description: str = ""
    robot: str = ""
    terrain: Union[FlatGround, Staircase, BlockField] = field(default_factory=FlatGround)
    plan: Union[StraightWalk, TerrainSteps, Footholds] = field(default_factory=StraightWalk)
    timing: Timing = field(default_factory=Timing)
    foot: Foot = field(default_factory=Foot)
    limits: Limits = field(default_factory=Limits)
    controller: Controller = field(default_factory=Controller)
    gains: Gains = field(default_factory=Gains)
    weights: Weights = field(default_factory=Weights)
    perturbations: Perturbations = field(default_factory=Perturbations)
    simulation: Simulation = field(default_factory=Simulation)


@dataclass(frozen=True)
class WalkSetup:
    """What :func:`dcm_drake.experiments.walk.run_walk` needs, built from a scenario."""

    name: str
    plan: object  # FootstepPlan
    settings: object  # WalkSettings
    terrain: object  # dcm_drake.core.terrain.Terrain or None (flat ground)
    pushes: tuple
    duration: float
    robot: object  # RobotConfig
    scenario: Scenario

    def run(self, **kwargs):
        """:func:`~dcm_drake.experiments.walk.run_walk` on this setup (``kwargs``: meshcat,
        record, progress, before_simulation)."""
        from dcm_drake.experiments.walk import run_walk

        return run_walk(self.plan, self.settings, robot=self.robot, duration=self.duration, terrain=self.terrain,
                        pushes=self.pushes, **kwargs)
