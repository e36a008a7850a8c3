"""Scenario files: a humanoid walk described in YAML, validated before anything runs.

A scenario file is loaded with ``pydrake.common.yaml.yaml_load_typed`` into the
:class:`Scenario` dataclass below. Every key is optional (an omitted key keeps its
default, shown here); unknown keys are errors. Variants are chosen with a YAML tag, as
in Drake's own scenario files (an untagged mapping is the first variant)::

    name: flat                    # used in the names of the files a run writes (default: file stem)
    description: ""
    robot: ""                     # robot config YAML (models/humanoid/humanoid.yaml if ""),
                                  # relative to the scenario file's folder
    terrain: !FlatGround {}       # or !Staircase {height_differences: [0.12, ...], tread_depth: 0.3,
                                  #                first_tread_x: 0.3, width: 1.2}
                                  # or !BlockField {n_columns: 10, block_length: 0.3, block_width: 0.19,
                                  #                 lanes: 2, height_range: 0.05, x_start: 0.15, seed: 0}
    plan: !StraightWalk           # straight along +x (on a terrain: lifted onto its surface)
      n_steps: 10
      step_length: 0.3
      step_width: 0.19
      first_step_length: null     # null: step_length
      first_foot: right
      close_feet: false           # a last step that puts the trailing foot beside the leading one
    # plan: !TerrainSteps {first_foot: right, step_width: null, close_feet: true}
    #   one foothold per tread (!Staircase; step_width default 0.19) or block column (!BlockField)
    # plan: !Footholds            # explicit footholds (world frame; z on the terrain's surface)
    #   initial_left: {position: [0, 0.095, 0], yaw: 0}
    #   initial_right: {position: [0, -0.095, 0], yaw: 0}
    #   steps:
    #     - {side: right, position: [0.3, -0.095, 0], yaw: 0, duration: null}  # null: timing.t_step
    timing: {t_step: 0.8, t_ds: 0.2, alpha_ds_ini: 0.5, alpha_ht: 0.5, t_initial_transfer: 0.8}
    foot: {length: 0.22, width: 0.10, heel_ecmp_offset: -0.05, toe_ecmp_offset: 0.05}   # FootGeometry
    limits: {max_step_length: 0.9, max_step_width: 0.6, min_step_width: 0.0,
             max_step_height: 0.3, max_yaw_change: 1.0}                                   # PlanLimits
    controller:
      generator: cds              # disc | cds | ht
      k_xi: 4.0                   # DCM gain [1/s]
      delta_z_vrp: null           # [m] null: the CoM height of the nominal standing pose
      g: 9.81
      n_preview: 4                # previewed steps (>= 2); null: all
      control_period: 0.001
      start_time: 0.5             # [s] standing before the initial transfer
      swing_clearance: 0.06
      swing_travel: [0.15, 0.80]
      solver: osqp                # osqp | clarabel
      toe_off: false
      toe_off_knee_threshold: 0.35
    gains: {...}                  # every field of TaskGains (dcm_drake.core.force_mapping), > 0
    weights: {...}                # every field of QpWeights, >= 0
    perturbations:
      pushes: [{t_start: 2.0, duration: 0.1, force: [0, 150, 0]}]        # on the torso [N], world frame
      force_windows: [{t_start: 2.0, t_end: 4.0, force: [0, 20, 0]}]     # the same, given by its end
    simulation:
      duration: null              # [s] null: the plan plus settle
      settle: 1.0                 # [s] simulated after the last double support
      time_step: 0.001            # plant step [s]
      mu: null                    # foot-ground friction in (0, 2]; null: the robot config's
      log_period: 0.001

:func:`load_scenario` checks the file against this schema (unknown keys, missing
required keys, wrong types, NaN/inf), then the bounds (durations, gains and
``delta_z_vrp`` > 0, friction in (0, 2], pushes within the run, ...), then builds the
footstep plan and settings (:func:`walk_setup`); the first broken rule raises
:class:`~dcm_drake.errors.InvalidInputError` whose ``field`` reads ``"<file>: <key>"``
(e.g. ``"scenarios/push.yaml: perturbations.pushes[0].t_start"``). No other exception
type leaves :func:`load_scenario` or :func:`scenario_from_data` for any input.

:func:`load_pip_scenario` reads the files of the PIP demo (``dcm-walk pip``): a
mapping ``pip: {...}`` whose keys are the fields of
:class:`dcm_drake.experiments.pip.PipScenarioParams`.
"""

# No "from __future__ import annotations": yaml_load_typed needs real (non-string) type hints.

import dataclasses
import math
import re
import types
import typing
from dataclasses import dataclass, field
from pathlib import Path
from typing import Union

from dcm_drake.core.footstep_plan import FIG17_HEIGHT_DIFFERENCES_CM, FootGeometry, PlanLimits
from dcm_drake.core.force_mapping import QpWeights, TaskGains
from dcm_drake.errors import InvalidInputError

#: The scenario files shipped with the package (the repository's ``scenarios/`` links here).
SCENARIO_DIR = Path(__file__).resolve().parent / "scenarios"

GENERATOR_CHOICES = ("disc", "cds", "ht")
SOLVER_CHOICES = ("osqp", "clarabel")
SIDES = ("left", "right")
MU_MAX = 2.0
MAX_STEPS = 1000
"""Upper bound on the number of steps a scenario may make (a plan is built to validate it)."""
SEED_MAX = 2 ** 63 - 1


# ---------------------------------------------------------------------------------------------
# The schema
# ---------------------------------------------------------------------------------------------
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
    solver: str = "osqp"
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


# ---------------------------------------------------------------------------------------------
# Loading
# ---------------------------------------------------------------------------------------------
def shipped_scenarios() -> dict[str, Path]:
    """``{name: path}`` of the scenario files shipped with the package."""
    return {p.stem: p for p in sorted(SCENARIO_DIR.glob("*.yaml"))}


def resolve_scenario_path(name_or_path: str | Path) -> Path:
    """A path to an existing file as given, else a shipped scenario by name (``stairs`` or
    ``stairs.yaml``). Raises :class:`InvalidInputError` if neither exists."""
    path = Path(name_or_path)
    if path.is_file():
        return path
    shipped = shipped_scenarios()
    stem = path.name[:-5] if path.name.endswith(".yaml") else path.name
    if path.parent == Path(".") and stem in shipped:
        return shipped[stem]
    raise InvalidInputError(str(name_or_path), f"scenario file not found (shipped scenarios: "
                            f"{', '.join(shipped)})")


def read_yaml(path: str | Path, where: str | None = None):
    """The untyped content of a YAML file; :class:`InvalidInputError` for a missing file
    or a syntax error (naming the line)."""
    from pydrake.common.yaml import yaml_load

    path = Path(path)
    where = str(path) if where is None else where
    if not path.is_file():
        raise InvalidInputError(where, "file not found")
    try:
        return yaml_load(filename=str(path))
    except Exception as error:  # yaml.YAMLError, UnicodeDecodeError, ...
        raise InvalidInputError(where, f"cannot parse YAML: {_one_line(error)}") from None


def load_scenario(path: str | Path, overrides=(), *, where: str | None = None) -> Scenario:
    """Load, validate and check-convert a scenario file (see the module doc).

    ``overrides``: ``(key, value)`` pairs applied to the file's data before validation
    (:func:`apply_override`; ``value`` as it would be written in YAML, parsed). Relative
    paths in the file resolve against its folder; ``robot`` is absolute afterwards.
    """
    path = Path(path)
    where = str(path) if where is None else where
    data = read_yaml(path, where)
    if data is None:
        data = {}
    for key, value in overrides:
        data = apply_override(data, key, value, where)
    return scenario_from_data(data, where=where, base_dir=path.resolve().parent,
                              default_name=path.stem)


def scenario_from_data(data, *, where: str = "scenario", base_dir: str | Path | None = None,
                       default_name: str = "scenario") -> Scenario:
    """Validate untyped YAML data (a dict), load it with ``yaml_load_typed`` and check that it
    converts (:func:`walk_setup`). Raises :class:`InvalidInputError` and nothing else."""
    from pydrake.common.yaml import yaml_dump, yaml_load_typed

    if isinstance(data, dict) and "pip" in data:
        raise InvalidInputError(f"{where}: pip", "unknown key: this is a PIP scenario (run it with `dcm-walk pip "
                                "--scenario FILE`)")
    check_schema(Scenario, data, where)
    try:
        text = yaml_dump(data)
        scenario = yaml_load_typed(schema=Scenario, data=text, allow_yaml_with_no_schema=False,
                                   allow_schema_with_no_yaml=True)
    except Exception as error:  # the schema check above should have caught it
        raise InvalidInputError(where, f"does not match the scenario schema: {_one_line(error)}") from None
    if not scenario.name:
        scenario.name = default_name
    if scenario.robot:
        robot = Path(scenario.robot)
        if not robot.is_absolute() and base_dir is not None:
            robot = Path(base_dir) / robot
        scenario.robot = str(robot)
    validate_scenario(scenario, where)
    walk_setup(scenario, where=where)
    return scenario


def apply_override(data, key: str, value, where: str = "--set"):
    """``data`` with ``key`` (dotted, list items as ``[i]``: ``perturbations.pushes[0].t_start``)
    set to ``value``. Missing mappings on the way are created; anything else that is in
    the way raises :class:`InvalidInputError`."""
    if data is None:
        data = {}
    parts = _split_key(key)
    if not parts:
        raise InvalidInputError(f"{where}: {key!r}", "needs a key such as controller.k_xi")
    node = data
    for i, part in enumerate(parts):
        last = i == len(parts) - 1
        label = _join_key(parts[:i + 1])
        if isinstance(part, int):
            if not isinstance(node, list) or not -len(node) <= part < len(node):
                raise InvalidInputError(f"{where}: {label}", "no such list item", None)
            if last:
                node[part] = value
            else:
                node = node[part]
        else:
            if not isinstance(node, dict):
                above = _join_key(parts[:i]) or "<top level>"
                raise InvalidInputError(f"{where}: {above}", f"must be a mapping (to set {key})", node)
            if last:
                node[part] = value
            else:
                if node.get(part) is None:
                    node[part] = {}
                node = node[part]
    return data


def parse_override(text: str, where: str = "--set") -> tuple[str, object]:
    """``"KEY=VALUE"`` -> ``(KEY, VALUE parsed as YAML)``."""
    from pydrake.common.yaml import yaml_load

    if "=" not in text:
        raise InvalidInputError(where, "must read KEY=VALUE (e.g. controller.k_xi=3)", text)
    key, _, raw = text.partition("=")
    key = key.strip()
    if not key or not re.fullmatch(r"[A-Za-z_][A-Za-z0-9_]*(\[-?\d+\])*(\.[A-Za-z_][A-Za-z0-9_]*(\[-?\d+\])*)*",
                                   key):
        raise InvalidInputError(where, "KEY must be dotted names (list items as [i]), "
                                "e.g. perturbations.pushes[0].t_start", text)
    try:
        value = yaml_load(data=f"value: {raw}")["value"] if raw.strip() else None
    except Exception as error:
        raise InvalidInputError(where, f"VALUE is not valid YAML: {_one_line(error)}", text) from None
    return key, value


def _split_key(key: str) -> list:
    parts = []
    for name in key.split("."):
        m = re.fullmatch(r"([A-Za-z_][A-Za-z0-9_]*)((?:\[-?\d+\])*)", name)
        if not m:
            return []
        parts.append(m.group(1))
        parts.extend(int(i) for i in re.findall(r"\[(-?\d+)\]", m.group(2)))
    return parts


def _join_key(parts) -> str:
    out = ""
    for p in parts:
        out += f"[{p}]" if isinstance(p, int) else (f".{p}" if out else p)
    return out


def _one_line(error: Exception) -> str:
    text = " ".join(str(error).split())
    return text if len(text) <= 300 else text[:297] + "..."


# ---------------------------------------------------------------------------------------------
# Strict schema check of untyped YAML data (precise key paths in the messages)
# ---------------------------------------------------------------------------------------------
def check_schema(schema, data, where: str, prefix: str = "") -> None:
    """Check untyped ``data`` against dataclass ``schema``: a mapping with known keys (and
    the ``_required`` ones), values of the right types, numbers finite."""
    label = prefix.rstrip(".") or "<top level>"
    names = [f.name for f in dataclasses.fields(schema)]
    if not isinstance(data, dict):
        raise InvalidInputError(f"{where}: {label}", f"must be a mapping (keys: {', '.join(names)})", data)
    hints = typing.get_type_hints(schema)
    for key in data:
        if key == "_tag":
            continue
        if not isinstance(key, str) or key not in names:
            raise InvalidInputError(f"{where}: {prefix}{key}", f"unknown key (expected one of: {', '.join(names)})")
    for name in getattr(schema, "_required", ()):
        if name not in data:
            raise InvalidInputError(f"{where}: {prefix}{name}", "missing key (required)")
    for name in names:
        if name in data:
            _check_value(hints[name], data[name], where, f"{prefix}{name}")


def _tag_name(cls) -> str:
    return cls.__name__


def _check_value(hint, value, where: str, key: str) -> None:
    origin = typing.get_origin(hint)
    args = typing.get_args(hint)
    if origin in (Union, types.UnionType):
        options = [a for a in args if a is not type(None)]
        if len(options) < len(args):  # Optional
            if value is None:
                return
            if len(options) == 1:
                _check_value(options[0], value, where, key)
                return
        # A variant of dataclasses, chosen by tag (untagged: the first one).
        tags = {f"!{_tag_name(c)}": c for c in options}
        if not isinstance(value, dict):
            raise InvalidInputError(f"{where}: {key}", f"must be a mapping tagged with one of "
                                    f"{', '.join(tags)}", value)
        tag = value.get("_tag", f"!{_tag_name(options[0])}")
        if not isinstance(tag, str) or tag not in tags:
            raise InvalidInputError(f"{where}: {key}", f"unknown type tag (expected one of {', '.join(tags)})", tag)
        check_schema(tags[tag], value, where, f"{key}.")
        return
    if dataclasses.is_dataclass(hint):
        if isinstance(value, dict) and "_tag" in value:
            raise InvalidInputError(f"{where}: {key}", "takes no type tag (only terrain and plan do)",
                                    value["_tag"])
        check_schema(hint, value, where, f"{key}.")
    elif hint is str:
        if not isinstance(value, str):
            raise InvalidInputError(f"{where}: {key}", "must be a string", value)
    elif hint is bool:
        if not isinstance(value, bool):
            raise InvalidInputError(f"{where}: {key}", "must be true or false", value)
    elif hint is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise InvalidInputError(f"{where}: {key}", "must be an integer", value)
    elif hint is float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise InvalidInputError(f"{where}: {key}", "must be a number", value)
        if not math.isfinite(value):
            raise InvalidInputError(f"{where}: {key}", "must be finite (no NaN or inf)", value)
        if abs(value) > 1e12:
            raise InvalidInputError(f"{where}: {key}", "must lie in [-1e12, 1e12]", value)
    elif origin is list:
        (item,) = args
        if not isinstance(value, list):
            raise InvalidInputError(f"{where}: {key}", "must be a list", value)
        if len(value) > 10 * MAX_STEPS:
            raise InvalidInputError(f"{where}: {key}", f"must have at most {10 * MAX_STEPS} items", len(value))
        for i, element in enumerate(value):
            _check_value(item, element, where, f"{key}[{i}]")
    else:  # pragma: no cover - only reached if the schema grows a new type
        raise TypeError(f"unsupported schema type {hint!r} for {key}")


# ---------------------------------------------------------------------------------------------
# Bounds
# ---------------------------------------------------------------------------------------------
class _Checker:
    def __init__(self, where: str):
        self.where = where

    def fail(self, key: str, bound: str, value=None):
        raise InvalidInputError(f"{self.where}: {key}", bound, value)

    def positive(self, key: str, value, unit: str = ""):
        if not value > 0:
            self.fail(key, f"must be > 0{' ' + unit if unit else ''}", value)

    def nonnegative(self, key: str, value, unit: str = ""):
        if not value >= 0:
            self.fail(key, f"must be >= 0{' ' + unit if unit else ''}", value)

    def choice(self, key: str, value, choices):
        if value not in choices:
            self.fail(key, f"must be one of {', '.join(choices)}", value)

    def int_range(self, key: str, value, low: int, high: int):
        if not low <= value <= high:
            self.fail(key, f"must be an integer in [{low}, {high}]", value)

    def vector(self, key: str, value, n: int = 3):
        if len(value) != n:
            self.fail(key, f"must have {n} components", value)


def validate_scenario(s: Scenario, where: str = "scenario") -> None:
    """Bounds of a typed :class:`Scenario` (the plan's own rules are checked when it is
    built, in :func:`walk_setup`)."""
    c = _Checker(where)
    if s.robot and not Path(s.robot).is_file():
        c.fail("robot", "robot config file not found", s.robot)
    # Terrain
    t = s.terrain
    if isinstance(t, Staircase):
        if not t.height_differences:
            c.fail("terrain.height_differences", "needs at least one tread", [])
        if len(t.height_differences) > MAX_STEPS:
            c.fail("terrain.height_differences", f"at most {MAX_STEPS} treads", len(t.height_differences))
        c.positive("terrain.tread_depth", t.tread_depth, "m")
        c.positive("terrain.width", t.width, "m")
    elif isinstance(t, BlockField):
        c.int_range("terrain.n_columns", t.n_columns, 1, MAX_STEPS)
        c.int_range("terrain.lanes", t.lanes, 1, 100)
        c.positive("terrain.block_length", t.block_length, "m")
        c.positive("terrain.block_width", t.block_width, "m")
        c.nonnegative("terrain.height_range", t.height_range, "m")
        c.int_range("terrain.seed", t.seed, 0, SEED_MAX)
    # Plan
    p = s.plan
    if isinstance(p, StraightWalk):
        c.int_range("plan.n_steps", p.n_steps, 1, MAX_STEPS)
        c.positive("plan.step_width", p.step_width, "m")
        c.choice("plan.first_foot", p.first_foot, SIDES)
    elif isinstance(p, TerrainSteps):
        c.choice("plan.first_foot", p.first_foot, SIDES)
        if isinstance(t, FlatGround):
            c.fail("plan", "!TerrainSteps needs a terrain with treads or blocks (terrain: !Staircase or "
                   "!BlockField); on flat ground use !StraightWalk or !Footholds")
        if p.step_width is not None:
            if isinstance(t, BlockField):
                c.fail("plan.step_width", "must be null on a !BlockField (the feet step on the lane centres, "
                       "terrain.block_width apart)", p.step_width)
            c.positive("plan.step_width", p.step_width, "m")
        if isinstance(t, BlockField) and t.lanes != 2:
            c.fail("terrain.lanes", "must be 2 for plan !TerrainSteps (a lane per foot)", t.lanes)
    elif isinstance(p, Footholds):
        if not p.steps:
            c.fail("plan.steps", "needs at least one step", [])
        if len(p.steps) > MAX_STEPS:
            c.fail("plan.steps", f"at most {MAX_STEPS} steps", len(p.steps))
        for name, side in (("initial_left", "left"), ("initial_right", "right")):
            f = getattr(p, name)
            c.vector(f"plan.{name}.position", f.position)
            if f.side not in ("", side):
                c.fail(f"plan.{name}.side", f"must be {side} (or omitted)", f.side)
            if f.duration is not None:
                c.fail(f"plan.{name}.duration", "only steps have a duration", f.duration)
        for i, f in enumerate(p.steps):
            c.vector(f"plan.steps[{i}].position", f.position)
            c.choice(f"plan.steps[{i}].side", f.side, SIDES)
            if f.duration is not None:
                c.positive(f"plan.steps[{i}].duration", f.duration, "s")
    # Timing (the humanoid needs double supports: both feet carry it between steps)
    tm = s.timing
    c.positive("timing.t_step", tm.t_step, "s")
    c.positive("timing.t_ds", tm.t_ds, "s (the humanoid needs double support between steps)")
    if not tm.t_ds < tm.t_step:
        c.fail("timing.t_ds", f"must be < timing.t_step = {tm.t_step:g} s", tm.t_ds)
    for name in ("alpha_ds_ini", "alpha_ht"):
        if not 0.0 <= getattr(tm, name) <= 1.0:
            c.fail(f"timing.{name}", "must lie in [0, 1]", getattr(tm, name))
    c.nonnegative("timing.t_initial_transfer", tm.t_initial_transfer, "s")
    # Foot and limits
    c.positive("foot.length", s.foot.length, "m")
    c.positive("foot.width", s.foot.width, "m")
    half = 0.5 * s.foot.length
    if not -half <= s.foot.heel_ecmp_offset <= s.foot.toe_ecmp_offset <= half:
        c.fail("foot.heel_ecmp_offset", f"need -length/2 <= heel_ecmp_offset <= toe_ecmp_offset <= length/2 "
               f"(length {s.foot.length:g} m, toe_ecmp_offset {s.foot.toe_ecmp_offset:g} m)", s.foot.heel_ecmp_offset)
    for f in dataclasses.fields(Limits):
        if f.name == "min_step_width":
            continue
        c.positive(f"limits.{f.name}", getattr(s.limits, f.name))
    # Controller
    ct = s.controller
    c.choice("controller.generator", ct.generator, GENERATOR_CHOICES)
    c.positive("controller.k_xi", ct.k_xi, "1/s")
    if ct.delta_z_vrp is not None:
        c.positive("controller.delta_z_vrp", ct.delta_z_vrp, "m")
        if ct.delta_z_vrp > 5.0:
            c.fail("controller.delta_z_vrp", "must be <= 5 m (the CoM height above the feet)", ct.delta_z_vrp)
    c.positive("controller.g", ct.g, "m/s^2")
    if ct.n_preview is not None:
        c.int_range("controller.n_preview", ct.n_preview, 2, MAX_STEPS + 2)
    c.positive("controller.control_period", ct.control_period, "s")
    if ct.control_period > 0.1:
        c.fail("controller.control_period", "must be <= 0.1 s", ct.control_period)
    c.nonnegative("controller.start_time", ct.start_time, "s")
    c.nonnegative("controller.swing_clearance", ct.swing_clearance, "m")
    c.vector("controller.swing_travel", ct.swing_travel, 2)
    a, b = ct.swing_travel
    if not 0.0 <= a < b <= 1.0:
        c.fail("controller.swing_travel", "need 0 <= start < end <= 1 (fractions of the swing)", ct.swing_travel)
    c.choice("controller.solver", ct.solver, SOLVER_CHOICES)
    c.positive("controller.toe_off_knee_threshold", ct.toe_off_knee_threshold, "rad")
    # Gains and weights
    for f in dataclasses.fields(Gains):
        c.positive(f"gains.{f.name}", getattr(s.gains, f.name))
    for f in dataclasses.fields(Weights):
        c.nonnegative(f"weights.{f.name}", getattr(s.weights, f.name))
    # Perturbations (their times against the run: in walk_setup)
    for i, push in enumerate(s.perturbations.pushes):
        key = f"perturbations.pushes[{i}]"
        c.nonnegative(f"{key}.t_start", push.t_start, "s")
        c.positive(f"{key}.duration", push.duration, "s")
        c.vector(f"{key}.force", push.force)
    for i, w in enumerate(s.perturbations.force_windows):
        key = f"perturbations.force_windows[{i}]"
        c.nonnegative(f"{key}.t_start", w.t_start, "s")
        if not w.t_end > w.t_start:
            c.fail(f"{key}.t_end", f"must be > t_start = {w.t_start:g} s", w.t_end)
        c.vector(f"{key}.force", w.force)
    # Simulation
    sim = s.simulation
    if sim.duration is not None:
        c.positive("simulation.duration", sim.duration, "s")
    c.nonnegative("simulation.settle", sim.settle, "s")
    c.positive("simulation.time_step", sim.time_step, "s")
    if sim.time_step > 0.01:
        c.fail("simulation.time_step", "must be <= 0.01 s", sim.time_step)
    if sim.mu is not None and not 0.0 < sim.mu <= MU_MAX:
        c.fail("simulation.mu", f"must lie in (0, {MU_MAX:g}]", sim.mu)
    c.positive("simulation.log_period", sim.log_period, "s")


# ---------------------------------------------------------------------------------------------
# Conversion
# ---------------------------------------------------------------------------------------------
_PLAN_FIELDS = (  # FootstepPlan field -> scenario key, for the messages of the plan's validation
    (r"^FootstepPlan\.foot\.", "foot."),
    (r"^FootstepPlan\.limits\.", "limits."),
    (r"^FootstepPlan\.(t_ds|alpha_ds_ini|alpha_ht|t_initial_transfer)$", r"timing.\1"),
)


def _plan_error(error: InvalidInputError, scenario: Scenario, where: str) -> InvalidInputError:
    """The plan's own error, its field named as a scenario key."""
    name = error.field
    for pattern, repl in _PLAN_FIELDS:
        if re.match(pattern, name):
            key = re.sub(pattern, repl, name)
            return InvalidInputError(f"{where}: {key}", error.bound, error.value)
    if isinstance(scenario.plan, Footholds):
        m = re.match(r"^FootstepPlan\.(steps\[\d+\]|initial_left|initial_right)(.*)$", name)
        if m:
            return InvalidInputError(f"{where}: plan.{m.group(1)}{m.group(2)}", error.bound, error.value)
        m = re.match(r"^FootstepPlan\.step_durations\[(\d+)\]$", name)
        if m:
            return InvalidInputError(f"{where}: plan.steps[{m.group(1)}].duration", error.bound, error.value)
    return InvalidInputError(f"{where}: plan", f"makes an invalid footstep plan: {error}")


def _make_terrain(s: Scenario):
    from dcm_drake.core import terrain as core

    t = s.terrain
    if isinstance(t, Staircase):
        return core.Staircase(height_differences=tuple(t.height_differences), tread_depth=t.tread_depth,
                              first_tread_x=t.first_tread_x, width=t.width)
    if isinstance(t, BlockField):
        return core.BlockField(n_columns=t.n_columns, block_length=t.block_length, block_width=t.block_width,
                               lanes=t.lanes, height_range=t.height_range, x_start=t.x_start, seed=t.seed)
    return None


def _make_plan(s: Scenario, terrain, where: str):
    from dcm_drake.core import terrain as core
    from dcm_drake.core.footstep_plan import Foothold, FootstepPlan, on_height_field, straight_walk

    tm = s.timing
    timing = dict(t_ds=tm.t_ds, alpha_ds_ini=tm.alpha_ds_ini, alpha_ht=tm.alpha_ht,
                  t_initial_transfer=tm.t_initial_transfer, foot=FootGeometry(**dataclasses.asdict(s.foot)),
                  limits=PlanLimits(**dataclasses.asdict(s.limits)))
    p = s.plan
    if isinstance(p, StraightWalk):
        args = dict(first_step_length=p.first_step_length, first_foot=p.first_foot, close_feet=p.close_feet,
                    t_step=tm.t_step, **timing)
        if terrain is None:
            return straight_walk(p.n_steps, p.step_length, p.step_width, **args)
        return on_height_field(terrain.height, p.n_steps, p.step_length, p.step_width, **args)
    if isinstance(p, TerrainSteps):
        if isinstance(terrain, core.Staircase):
            width = 0.19 if p.step_width is None else p.step_width
            return terrain.plan(width, first_foot=p.first_foot, t_step=tm.t_step, close_feet=p.close_feet, **timing)
        return terrain.plan(first_foot=p.first_foot, t_step=tm.t_step, close_feet=p.close_feet, **timing)
    # Footholds: each on the terrain's surface.
    surface = terrain if terrain is not None else core.FlatGround()
    feet = [("initial_left", p.initial_left, "left"), ("initial_right", p.initial_right, "right")]
    feet += [(f"steps[{i}]", f, f.side) for i, f in enumerate(p.steps)]
    made = []
    for key, f, side in feet:
        x, y, z = f.position
        height = surface.height(x, y)
        if abs(z - height) > 1e-3:
            raise InvalidInputError(f"{where}: plan.{key}.position",
                                    f"must lie on the terrain's surface (z = {height:.4g} m at x, y; "
                                    f"tolerance 1 mm)", f.position)
        made.append(Foothold(f.position, f.yaw, side))
    durations = tuple(tm.t_step if f.duration is None else f.duration for f in p.steps)
    return FootstepPlan(made[0], made[1], tuple(made[2:]), durations, **timing)


def walk_setup(scenario: Scenario, *, where: str = "scenario", robot=None) -> WalkSetup:
    """Plan, settings, terrain, pushes and duration of a validated scenario. Raises
    :class:`InvalidInputError` (keys named) when the plan it makes breaks a rule or a push
    falls outside the run. ``robot``: a loaded :class:`RobotConfig` (default: load
    ``scenario.robot``)."""
    from dcm_drake.builders.humanoid_walk import WalkSettings
    from dcm_drake.core.dcm_trajectory import check_generator_for_plan
    from dcm_drake.core.generators import make_generator
    from dcm_drake.experiments.walk import plan_duration
    from dcm_drake.robot_config import load_robot_config
    from dcm_drake.systems.pushes import Push

    s = scenario
    c = _Checker(where)
    if robot is None:
        robot = load_robot_config(s.robot) if s.robot else load_robot_config()
    try:
        terrain = _make_terrain(s)
    except InvalidInputError as error:
        raise InvalidInputError(f"{where}: terrain", str(error)) from None
    try:
        plan = _make_plan(s, terrain, where)
    except InvalidInputError as error:
        if error.field.startswith(f"{where}: "):
            raise
        raise _plan_error(error, s, where) from None
    ct, sim = s.controller, s.simulation
    settings = WalkSettings(
        generator=ct.generator, k_xi=ct.k_xi, delta_z_vrp=ct.delta_z_vrp, g=ct.g, n_preview=ct.n_preview,
        control_period=ct.control_period, time_step=sim.time_step, start_time=ct.start_time, mu=sim.mu,
        swing_clearance=ct.swing_clearance, swing_travel=tuple(ct.swing_travel),
        weights=QpWeights(**dataclasses.asdict(s.weights)), gains=TaskGains(**dataclasses.asdict(s.gains)),
        solver=ct.solver, log_period=sim.log_period, toe_off=ct.toe_off,
        toe_off_knee_threshold=ct.toe_off_knee_threshold)
    try:
        check_generator_for_plan(make_generator(ct.generator, 1.0, ct.g), plan)
    except InvalidInputError as error:
        raise _plan_error(error, s, where) from None
    duration = sim.duration if sim.duration is not None else plan_duration(plan, settings) + sim.settle
    if not math.isfinite(duration):
        c.fail("simulation.duration", "the run must end (finite duration)", duration)
    source = "simulation.duration" if sim.duration is not None else "the plan plus simulation.settle"
    pushes = []
    for i, push in enumerate(s.perturbations.pushes):
        key = f"perturbations.pushes[{i}]"
        if push.t_start + push.duration > duration:
            c.fail(f"{key}.t_start", f"the push must lie within the run [0, {duration:g}] s ({source}); it ends "
                   f"at t_start + duration = {push.t_start + push.duration:g} s", push.t_start)
        pushes.append(Push(push.t_start, push.duration, tuple(push.force)))
    for i, w in enumerate(s.perturbations.force_windows):
        key = f"perturbations.force_windows[{i}]"
        if w.t_end > duration:
            c.fail(f"{key}.t_end", f"must lie within the run [0, {duration:g}] s ({source})", w.t_end)
        pushes.append(Push(w.t_start, w.t_end - w.t_start, tuple(w.force)))
    return WalkSetup(s.name, plan, settings, terrain, tuple(pushes), float(duration), robot, s)


def dump_scenario(scenario: Scenario) -> str:
    """The scenario as YAML: every key (defaults and nulls included), variants tagged;
    :func:`load_scenario` reads it back to the same scenario."""
    import yaml

    class Dumper(yaml.SafeDumper):
        pass

    def represent(dumper, data):
        if "_tag" in data:
            body = {k: v for k, v in data.items() if k != "_tag"}
            return dumper.represent_mapping(data["_tag"], body)
        return dumper.represent_dict(data)

    def represent_list(dumper, data):  # short lists of numbers in flow style ([x, y, z])
        flow = all(isinstance(v, (int, float)) for v in data) and len(data) <= 12
        return dumper.represent_sequence("tag:yaml.org,2002:seq", data, flow_style=flow)

    Dumper.add_representer(dict, represent)
    Dumper.add_representer(list, represent_list)
    return yaml.dump(_to_data(scenario, Scenario), Dumper=Dumper, sort_keys=False, default_flow_style=False,
                     allow_unicode=True, width=100)


def _to_data(value, hint):
    origin = typing.get_origin(hint)
    if origin in (Union, types.UnionType):
        if value is None:
            return None
        options = [a for a in typing.get_args(hint) if a is not type(None)]
        if len(options) == 1:
            return _to_data(value, options[0])
        return {"_tag": f"!{_tag_name(type(value))}", **_to_data(value, type(value))}
    if dataclasses.is_dataclass(hint):
        hints = typing.get_type_hints(hint)
        return {f.name: _to_data(getattr(value, f.name), hints[f.name]) for f in dataclasses.fields(hint)}
    if origin is list:
        (item,) = typing.get_args(hint)
        return [_to_data(v, item) for v in value]
    return value


# ---------------------------------------------------------------------------------------------
# PIP scenarios (dcm-walk pip)
# ---------------------------------------------------------------------------------------------
PIP_TOP_KEYS = ("name", "description", "pip")


def load_pip_scenario(path: str | Path | None = None, overrides=(), *, where: str | None = None):
    """``(name, PipScenarioParams)`` from a PIP scenario file (``None``: the paper's
    defaults). The file holds ``name``, ``description`` and ``pip: {field: value}`` with
    the fields of :class:`~dcm_drake.experiments.pip.PipScenarioParams` (tuples as lists;
    ``terrain``: ``flat``, ``""`` for the default terrain, or a terrain YAML relative to
    the file). ``overrides`` as in :func:`load_scenario` (keys ``pip.<field>``)."""
    if path is None:
        data, where, base, stem = {}, where or "pip", None, "pip"
    else:
        path = Path(path)
        where = str(path) if where is None else where
        data = read_yaml(path, where)
        data = {} if data is None else data
        base, stem = path.resolve().parent, path.stem
    for key, value in overrides:
        data = apply_override(data, key, value, where)
    return pip_params_from_data(data, where=where, base_dir=base, default_name=stem)


def pip_params_from_data(data, *, where: str = "pip", base_dir=None, default_name: str = "pip"):
    from dcm_drake.experiments.pip import PipScenarioParams

    if not isinstance(data, dict):
        raise InvalidInputError(f"{where}: <top level>", f"must be a mapping (keys: {', '.join(PIP_TOP_KEYS)})",
                                data)
    for key in data:
        if key not in PIP_TOP_KEYS:
            hint = " (humanoid scenarios run with `dcm-walk walk`)" if key in {f.name for f in
                                                                          dataclasses.fields(Scenario)} else ""
            raise InvalidInputError(f"{where}: {key}", f"unknown key (expected one of: {', '.join(PIP_TOP_KEYS)})"
                                    + hint)
    for key in ("name", "description"):
        if key in data and not isinstance(data[key], str):
            raise InvalidInputError(f"{where}: {key}", "must be a string", data[key])
    values = data.get("pip", {})
    if values is None:
        values = {}
    if not isinstance(values, dict):
        raise InvalidInputError(f"{where}: pip", "must be a mapping of PipScenarioParams fields", values)
    hints = typing.get_type_hints(PipScenarioParams)
    fields = {f.name: f for f in dataclasses.fields(PipScenarioParams) if f.init}
    kwargs = {}
    for key, value in values.items():
        if key not in fields:
            raise InvalidInputError(f"{where}: pip.{key}", f"unknown key (expected one of: {', '.join(fields)})")
        kwargs[key] = _pip_value(hints[key], value, where, f"pip.{key}")
    terrain = kwargs.get("terrain")
    if isinstance(terrain, str):
        if terrain == "":
            kwargs.pop("terrain")
        elif terrain != "flat":
            p = Path(terrain)
            if not p.is_absolute() and base_dir is not None:
                p = Path(base_dir) / p
            if not p.is_file():
                raise InvalidInputError(f"{where}: pip.terrain", "terrain file not found ('flat', '' for the "
                                        "default terrain, or a terrain YAML)", terrain)
            kwargs["terrain"] = str(p)
    try:
        params = PipScenarioParams(**kwargs)
        params.load_terrain()
    except InvalidInputError as error:
        field_name = re.sub(r"^PipScenarioParams\.", "pip.", error.field)
        if field_name == error.field:
            raise InvalidInputError(f"{where}: pip", str(error)) from None
        raise InvalidInputError(f"{where}: {field_name}", error.bound, error.value) from None
    except Exception as error:  # e.g. a terrain file of the wrong form
        raise InvalidInputError(f"{where}: pip", _one_line(error)) from None
    return data.get("name") or default_name, params


def _pip_value(hint, value, where: str, key: str):
    """Check and convert one YAML value for a PipScenarioParams field (tuples from lists)."""
    origin, args = typing.get_origin(hint), typing.get_args(hint)
    if origin in (Union, types.UnionType):
        if value is None and type(None) in args:
            return None
        options = [a for a in args if a is not type(None)]
        errors = []
        for option in options:
            try:
                return _pip_value(option, value, where, key)
            except InvalidInputError as error:
                errors.append(error.bound)
        raise InvalidInputError(f"{where}: {key}", " or ".join(dict.fromkeys(errors)), value)
    if origin is tuple:
        if not isinstance(value, list):
            raise InvalidInputError(f"{where}: {key}", f"must be a list of {len(args)} numbers", value)
        items = args if not (len(args) == 2 and args[1] is Ellipsis) else (args[0],) * len(value)
        if len(value) != len(items):
            raise InvalidInputError(f"{where}: {key}", f"must have {len(items)} items", value)
        return tuple(_pip_value(a, v, where, f"{key}[{i}]") for i, (a, v) in enumerate(zip(items, value)))
    if hint is float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise InvalidInputError(f"{where}: {key}", "must be a number", value)
        if math.isnan(value):
            raise InvalidInputError(f"{where}: {key}", "must not be NaN", value)
        return float(value)
    if hint is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise InvalidInputError(f"{where}: {key}", "must be an integer", value)
        if abs(value) > 10 ** 6:
            raise InvalidInputError(f"{where}: {key}", "must lie in [-1e6, 1e6]", value)
        return value
    if hint is bool:
        if not isinstance(value, bool):
            raise InvalidInputError(f"{where}: {key}", "must be true or false", value)
        return value
    if hint is str:
        if not isinstance(value, str):
            raise InvalidInputError(f"{where}: {key}", "must be a string", value)
        return value
    raise InvalidInputError(f"{where}: {key}", "cannot be set from a scenario file", value)
