"""The bounds of a typed scenario (durations, gains and ``delta_z_vrp`` > 0, friction in
(0, 2], ...); the first broken rule raises :class:`~dcm_drake.errors.InvalidInputError`
naming the key."""

import dataclasses
import math
from pathlib import Path

from dcm_drake.core.footstep_planner import PATH_CHOICES
from dcm_drake.engines.mujoco_model import INSTALL_HINT, mujoco_available
from dcm_drake.errors import InvalidInputError
from dcm_drake.scenario.schema import (
    ENGINE_CHOICES,
    GENERATOR_CHOICES,
    MAX_STEPS,
    MU_MAX,
    SEED_MAX,
    SIDES,
    SOLVER_CHOICES,
    BlockField,
    Footholds,
    Gains,
    Limits,
    Scenario,
    Slope,
    Staircase,
    Step,
    StraightWalk,
    TerrainSteps,
    Velocity,
    WalkTo,
    Weights,
)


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

    def finite(self, key: str, value):
        if not all(math.isfinite(v) for v in (value if isinstance(value, (list, tuple)) else [value])):
            self.fail(key, "must be finite (no NaN or inf)", value)

    def vector(self, key: str, value, n: int = 3):
        if len(value) != n:
            self.fail(key, f"must have {n} components", value)


def _check_applied(c: _Checker, key: str, spec) -> None:
    """A push's or force window's force and point: finite, 3 components."""
    c.finite(f"{key}.force", spec.force)
    c.vector(f"{key}.point", spec.point)
    c.finite(f"{key}.point", spec.point)
    if spec.body is not None and not spec.body:
        c.fail(f"{key}.body", "must name a body of the robot (null: the torso)", spec.body)


#: [m] The largest height of a ``!Step``.
MAX_STEP_HEIGHT = 0.3
#: [deg] The steepest ``!Slope`` at all (the robot's friction may allow less: walk_setup).
MAX_SLOPE_DEG = 30.0


def _check_terrain(c: "_Checker", key: str, t) -> None:
    """Bounds of one terrain (``terrain`` or ``terrain_map``; ``None``: none given)."""
    if isinstance(t, Staircase):
        if not t.height_differences:
            c.fail(f"{key}.height_differences", "needs at least one tread", [])
        if len(t.height_differences) > MAX_STEPS:
            c.fail(f"{key}.height_differences", f"at most {MAX_STEPS} treads", len(t.height_differences))
        c.positive(f"{key}.tread_depth", t.tread_depth, "m")
        c.positive(f"{key}.width", t.width, "m")
    elif isinstance(t, BlockField):
        c.int_range(f"{key}.n_columns", t.n_columns, 1, MAX_STEPS)
        c.int_range(f"{key}.lanes", t.lanes, 1, 100)
        c.positive(f"{key}.block_length", t.block_length, "m")
        c.positive(f"{key}.block_width", t.block_width, "m")
        c.nonnegative(f"{key}.height_range", t.height_range, "m")
        c.int_range(f"{key}.seed", t.seed, 0, SEED_MAX)
    elif isinstance(t, Step):
        if not abs(t.height) <= MAX_STEP_HEIGHT:
            c.fail(f"{key}.height", f"must lie in [-{MAX_STEP_HEIGHT:g}, {MAX_STEP_HEIGHT:g}] m", t.height)
        if not t.edge_x > 0.15:
            c.fail(f"{key}.edge_x", "must be > 0.15 m (ahead of the initial stance)", t.edge_x)
    elif isinstance(t, Slope):
        if not abs(t.angle_deg) <= MAX_SLOPE_DEG:
            c.fail(f"{key}.angle_deg", f"must lie in [-{MAX_SLOPE_DEG:g}, {MAX_SLOPE_DEG:g}] degrees", t.angle_deg)
        if not t.x_start > 0.15:
            c.fail(f"{key}.x_start", "must be > 0.15 m (ahead of the initial stance)", t.x_start)
        c.positive(f"{key}.length", t.length, "m")


def validate_scenario(s: Scenario, where: str = "scenario") -> None:
    """Bounds of a typed :class:`Scenario` (the plan's own rules are checked when it is
    built, in :func:`walk_setup`)."""
    c = _Checker(where)
    if s.robot and not Path(s.robot).is_file():
        c.fail("robot", "robot config file not found", s.robot)
    # Terrain: the world, and the map the controller knows
    for key in ("terrain", "terrain_map"):
        _check_terrain(c, key, getattr(s, key))
    t = s.terrain if s.terrain_map is None else s.terrain_map  # the plans are made on the map
    ct = s.controller
    if not 0.0 < ct.min_single_support_share <= 1.0:
        c.fail("controller.min_single_support_share", "must lie in (0, 1]", ct.min_single_support_share)
    if not 0.0 < ct.touchdown_velocity <= 2.0:
        c.fail("controller.touchdown_velocity", "must lie in (0, 2] m/s", ct.touchdown_velocity)
    if not 0.0 <= ct.max_extension <= 0.5:
        c.fail("controller.max_extension", "must lie in [0, 0.5] m", ct.max_extension)
    # Plan
    p = s.plan
    if isinstance(p, StraightWalk):
        c.int_range("plan.n_steps", p.n_steps, 0, MAX_STEPS)  # 0: standing
        c.positive("plan.step_width", p.step_width, "m")
        c.choice("plan.first_foot", p.first_foot, SIDES)
    elif isinstance(p, TerrainSteps):
        c.choice("plan.first_foot", p.first_foot, SIDES)
        if not isinstance(t, (Staircase, BlockField)):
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
    elif isinstance(p, WalkTo):

        c.vector("plan.goal", p.goal)
        c.vector("plan.start", p.start)
        c.choice("plan.path", p.path, PATH_CHOICES)
        c.choice("plan.first_foot", p.first_foot, SIDES)
    elif isinstance(p, Velocity):
        c.vector("plan.velocity", p.velocity)
        c.vector("plan.start", p.start)
        c.positive("plan.duration", p.duration, "s")
        c.positive("plan.step_width", p.step_width, "m")
        c.nonnegative("plan.foot_clearance", p.foot_clearance, "m")
        c.choice("plan.first_foot", p.first_foot, SIDES)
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
    if ct.g is not None:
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
        _check_applied(c, key, push)
    for i, w in enumerate(s.perturbations.force_windows):
        key = f"perturbations.force_windows[{i}]"
        c.nonnegative(f"{key}.t_start", w.t_start, "s")
        if not w.t_end > w.t_start:
            c.fail(f"{key}.t_end", f"must be > t_start = {w.t_start:g} s", w.t_end)
        c.vector(f"{key}.force", w.force)
        _check_applied(c, key, w)
    for i, p in enumerate(s.perturbations.payloads):
        key = f"perturbations.payloads[{i}]"
        if not p.body:
            c.fail(f"{key}.body", "must name a body of the robot", p.body)
        c.finite(f"{key}.mass", p.mass)
        c.positive(f"{key}.mass", p.mass, "kg")
        c.vector(f"{key}.offset", p.offset)
        c.finite(f"{key}.offset", p.offset)
    c.positive("controller.external_force_observer_bandwidth", ct.external_force_observer_bandwidth, "rad/s")
    if not ct.external_force_observer_bandwidth * ct.control_period < 1.0:
        c.fail("controller.external_force_observer_bandwidth", f"must be < 1 / controller.control_period = "
               f"{1.0 / ct.control_period:g} rad/s (a stable discrete observer)", ct.external_force_observer_bandwidth)
    c.finite("controller.external_force_lean_time_constant", ct.external_force_lean_time_constant)
    c.nonnegative("controller.external_force_lean_time_constant", ct.external_force_lean_time_constant, "s")
    # Simulation
    sim = s.simulation
    if sim.duration is not None:
        c.positive("simulation.duration", sim.duration, "s")
    c.nonnegative("simulation.settle", sim.settle, "s")
    c.positive("simulation.time_step", sim.time_step, "s")
    c.positive("simulation.gravity", sim.gravity, "m/s^2")
    if sim.time_step > 0.01:
        c.fail("simulation.time_step", "must be <= 0.01 s", sim.time_step)
    if sim.mu is not None and not 0.0 < sim.mu <= MU_MAX:
        c.fail("simulation.mu", f"must lie in (0, {MU_MAX:g}]", sim.mu)
    c.positive("simulation.log_period", sim.log_period, "s")
    c.choice("simulation.engine", sim.engine, ENGINE_CHOICES)
    if sim.engine == "mujoco" and not mujoco_available():
        c.fail("simulation.engine", f"needs the mujoco package, which is not installed: {INSTALL_HINT}", sim.engine)
