"""Validated footstep plans: footholds, timing and foot geometry (Sections III, IV).

A plan is the initial stance (both feet) followed by an ordered list of footholds.
Step ``k`` (1-based in the paper, ``steps[k-1]`` here) moves the foot of side
``steps[k-1].side`` onto that foothold. The foot sequence used by the DCM
generators is ``f_0, f_1, ..., f_N``: ``f_0`` is the initial stance foot (the one
that does not move first), ``f_k = steps[k-1]``.

Timing (see :mod:`dcm_drake.core.walking_phases`): ``step_durations[k-1]`` is the
time from the (virtual, instantaneous) support switch onto ``f_{k-1}`` to the switch
onto ``f_k``, i.e. the paper's ``t_step`` of the support on ``f_{k-1}``. Each step's
swing (single support) lasts ``t_step - t_ds``; double supports of ``t_ds`` are
centred on the switches with ``alpha_ds_ini``.

Every constructor validates; a broken rule raises
:class:`dcm_drake.errors.InvalidInputError` naming the field and the bound.
"""

from __future__ import annotations

import dataclasses
import math
import operator
from dataclasses import dataclass, field
from enum import Enum
from typing import Callable, Sequence

import numpy as np

from dcm_drake.core.immutable import shared_on_copy
from dcm_drake.errors import InvalidInputError


class Side(str, Enum):
    LEFT = "left"
    RIGHT = "right"

    @property
    def other(self) -> "Side":
        return Side.RIGHT if self is Side.LEFT else Side.LEFT

    @property
    def sign(self) -> float:
        """+1 for left (positive y), -1 for right."""
        return 1.0 if self is Side.LEFT else -1.0


@shared_on_copy
@dataclass(frozen=True)
class Foothold:
    """A foot placement: sole centre ``position`` (world, m), ``yaw`` (rad), ``side``."""

    position: np.ndarray
    yaw: float
    side: Side

    def __post_init__(self):
        position = np.array(self.position, dtype=float).reshape(3)
        position.flags.writeable = False
        object.__setattr__(self, "position", position)
        object.__setattr__(self, "yaw", float(self.yaw))
        if not isinstance(self.side, Side):
            object.__setattr__(self, "side", Side(self.side))

    def local_point(self, offset_xy: Sequence[float]) -> np.ndarray:
        """A point given in this foot's frame (x forward along the foot), in world."""
        c, s = math.cos(self.yaw), math.sin(self.yaw)
        dx, dy = offset_xy
        return self.position + np.array([c * dx - s * dy, s * dx + c * dy, 0.0])

    def to_local(self, point: np.ndarray) -> np.ndarray:
        """A world point expressed in this foot's yaw frame (origin at the sole centre)."""
        c, s = math.cos(self.yaw), math.sin(self.yaw)
        d = np.asarray(point, dtype=float) - self.position
        return np.array([c * d[0] + s * d[1], -s * d[0] + c * d[1], d[2]])


@shared_on_copy
@dataclass(frozen=True)
class FootGeometry:
    """Rectangular foot and its eCMP points for the heel-to-toe generator (Fig. 7).

    ``heel_ecmp_offset`` / ``toe_ecmp_offset``: position of the heel and toe eCMP
    along the foot's x axis, relative to the sole centre (m).
    """

    length: float = 0.22
    width: float = 0.10
    heel_ecmp_offset: float = -0.05
    toe_ecmp_offset: float = 0.05


@shared_on_copy
@dataclass(frozen=True)
class PlanLimits:
    """Kinematic limits a plan must respect (all configurable).

    Step length and width are measured in the frame of the stance foot the step
    is taken from; the step height is the vertical change between them.
    """

    max_step_length: float = 0.9
    max_step_width: float = 0.6
    min_step_width: float = 0.0
    max_step_height: float = 0.3
    max_yaw_change: float = 1.0


@shared_on_copy
@dataclass(frozen=True, kw_only=True)
class PlanTiming:
    """The timing of a plan besides its step durations (see the module doc): ``t_ds`` [s] each
    double support, ``alpha_ds_ini`` the share of ``t_ds`` before the support switch, ``alpha_ht``
    the heel-to-toe share of a step (Fig. 7), ``t_initial_transfer`` [s] the initial transfer.

    Declared once here; :class:`FootstepPlan`, :class:`~dcm_drake.core.steering.SteeringOptions`
    and :class:`~dcm_drake.core.preview.PreviewWindow` carry these fields by inheriting them
    (keyword-only), the scenario's ``timing`` section mirrors them."""

    t_ds: float = 0.2
    alpha_ds_ini: float = 0.5
    alpha_ht: float = 0.5
    t_initial_transfer: float = 0.8

    def plan_timing(self) -> dict:
        """The timing fields of this value, as keywords (``FootstepPlan(..., **x.plan_timing())``)."""
        return dict(zip(PLAN_TIMING_FIELDS, timing_values(self)))


PLAN_TIMING_FIELDS = tuple(f.name for f in dataclasses.fields(PlanTiming))
"""``("t_ds", "alpha_ds_ini", "alpha_ht", "t_initial_transfer")``, in this order."""

timing_values = operator.attrgetter(*PLAN_TIMING_FIELDS)
"""``timing_values(x)``: the tuple of the :data:`PLAN_TIMING_FIELDS` of ``x`` (any value carrying them)."""


@shared_on_copy
@dataclass(frozen=True)
class FootstepPlan(PlanTiming):
    """Initial stance, footholds and timing of a walk (validated at construction); the
    :class:`PlanTiming` fields are keywords."""

    initial_left: Foothold
    initial_right: Foothold
    steps: tuple[Foothold, ...]
    step_durations: tuple[float, ...]
    foot: FootGeometry = field(default_factory=FootGeometry)
    limits: PlanLimits = field(default_factory=PlanLimits)

    def __post_init__(self):
        object.__setattr__(self, "steps", tuple(self.steps))
        object.__setattr__(self, "step_durations", tuple(float(t) for t in self.step_durations))
        _validate(self)
        # Derived arrays of the foot sequence f_0..f_N (read-only), for the generators.
        feet = self.foot_sequence()
        positions = np.array([f.position for f in feet])
        yaws = np.array([f.yaw for f in feet])
        durations = np.array(self.step_durations)
        for a in (positions, yaws, durations):
            a.flags.writeable = False
        object.__setattr__(self, "_positions", positions)
        object.__setattr__(self, "_yaws", yaws)
        object.__setattr__(self, "_durations", durations)

    @property
    def sequence_positions(self) -> np.ndarray:
        """Sole centres of ``f_0 .. f_N``, shape ``(N + 1, 3)``."""
        return self._positions

    @property
    def sequence_yaws(self) -> np.ndarray:
        return self._yaws

    @property
    def durations(self) -> np.ndarray:
        """``step_durations`` as an array."""
        return self._durations

    # ---- derived quantities -------------------------------------------------------
    @property
    def n_steps(self) -> int:
        return len(self.steps)

    @property
    def first_stance_foot(self) -> Foothold:
        """``f_0``: the initial foot that supports the first step."""
        return self.initial_right if self.steps[0].side is Side.LEFT else self.initial_left

    def initial_foot(self, side: Side) -> Foothold:
        return self.initial_left if Side(side) is Side.LEFT else self.initial_right

    def foot_sequence(self) -> list[Foothold]:
        """``[f_0, f_1, ..., f_N]``."""
        return [self.first_stance_foot, *self.steps]

    def single_support_duration(self, k: int) -> float:
        return self.step_durations[k - 1] - self.t_ds

    # ---- edits (each returns a new, re-validated plan) -------------------------------
    def replace(self, **changes) -> "FootstepPlan":
        return dataclasses.replace(self, **changes)

    def with_step(self, index: int, foothold: Foothold) -> "FootstepPlan":
        """Replace ``steps[index]`` (0-based)."""
        steps = list(self.steps)
        steps[index] = foothold
        return self.replace(steps=tuple(steps))

    def extended(self, footholds: Sequence[Foothold], durations: Sequence[float] | float) -> "FootstepPlan":
        footholds = list(footholds)
        if np.isscalar(durations):
            durations = [float(durations)] * len(footholds)
        return self.replace(steps=self.steps + tuple(footholds),
                            step_durations=self.step_durations + tuple(durations))


# ---- validation ------------------------------------------------------------------------
def _finite(name: str, value) -> None:
    if isinstance(value, float):
        ok = math.isfinite(value)
    else:
        ok = bool(np.all(np.isfinite(np.asarray(value, dtype=float))))
    if not ok:
        raise InvalidInputError(name, "must be finite (no NaN or inf)", value)


def _validate(plan: FootstepPlan) -> None:
    P = "FootstepPlan"
    if len(plan.steps) == 0:
        raise InvalidInputError(f"{P}.steps", "the plan has no steps (need at least 1)", [])
    if len(plan.step_durations) != len(plan.steps):
        raise InvalidInputError(
            f"{P}.step_durations",
            f"needs one duration per step ({len(plan.steps)} steps)", len(plan.step_durations))
    for name in ("initial_left", "initial_right"):
        f = getattr(plan, name)
        _finite(f"{P}.{name}.position", f.position)
        _finite(f"{P}.{name}.yaw", f.yaw)
    if plan.initial_left.side is not Side.LEFT:
        raise InvalidInputError(f"{P}.initial_left.side", "must be 'left'", plan.initial_left.side.value)
    if plan.initial_right.side is not Side.RIGHT:
        raise InvalidInputError(f"{P}.initial_right.side", "must be 'right'", plan.initial_right.side.value)
    for name in PLAN_TIMING_FIELDS:
        _finite(f"{P}.{name}", float(getattr(plan, name)))
    for i, t in enumerate(plan.step_durations):
        _finite(f"{P}.step_durations[{i}]", t)
        if not t > 0.0:
            raise InvalidInputError(f"{P}.step_durations[{i}]", "must be > 0 s", t)
    if not plan.t_ds >= 0.0:
        raise InvalidInputError(f"{P}.t_ds", "must be >= 0 s (0: instantaneous support switches)", plan.t_ds)
    if not plan.t_initial_transfer >= 0.0:
        raise InvalidInputError(f"{P}.t_initial_transfer", "must be >= 0 s", plan.t_initial_transfer)
    shortest = min(plan.step_durations)
    if not plan.t_ds < shortest:
        i = plan.step_durations.index(shortest)
        raise InvalidInputError(
            f"{P}.t_ds", f"must be < t_step = {shortest:g} s (step_durations[{i}])", plan.t_ds)
    for name in ("alpha_ds_ini", "alpha_ht"):
        a = getattr(plan, name)
        if not 0.0 <= a <= 1.0:
            raise InvalidInputError(f"{P}.{name}", "must lie in [0, 1]", a)
    _validate_foot(plan.foot)
    _validate_limits(plan.limits)
    lim = plan.limits
    # Initial stance: the left foot left of the right one.
    lat = _local(plan.initial_right, plan.initial_left)[1]
    if not lat > lim.min_step_width:
        raise InvalidInputError(
            f"{P}.initial_left.position",
            f"left foot must be more than limits.min_step_width = {lim.min_step_width:g} m to the "
            f"left of the right foot (lateral offset {lat:.4g} m): feet cross", plan.initial_left.position.tolist())
    # Steps: finite, alternate sides, no crossing, kinematic limits.
    previous = plan.initial_right if plan.steps[0].side is Side.LEFT else plan.initial_left
    for i, f in enumerate(plan.steps):
        name = f"{P}.steps[{i}]"
        x, y, z = f.position.tolist()
        if not (math.isfinite(x) and math.isfinite(y) and math.isfinite(z)):
            raise InvalidInputError(f"{name}.position", "must be finite (no NaN or inf)", f.position.tolist())
        _finite(f"{name}.yaw", f.yaw)
        if f.side is previous.side:
            raise InvalidInputError(
                f"{name}.side",
                f"same side as the foot it steps from ({'initial stance' if i == 0 else f'steps[{i-1}]'}); "
                "steps must alternate", f.side.value)
        dx, dy, dz = _local(previous, f)
        lateral = dy if f.side is Side.LEFT else -dy  # towards the stepping foot's own side
        if not lateral > lim.min_step_width:
            raise InvalidInputError(
                f"{name}.position",
                f"{f.side.value} foot lies {lateral:.4g} m to the {f.side.value} of the stance foot in its "
                f"frame; must be > limits.min_step_width = {lim.min_step_width:g} m (feet cross)",
                f.position.tolist())
        if lateral > lim.max_step_width:
            raise InvalidInputError(
                f"{name}.position",
                f"step width {lateral:.4g} m exceeds limits.max_step_width = {lim.max_step_width:g} m",
                f.position.tolist())
        if abs(dx) > lim.max_step_length:
            raise InvalidInputError(
                f"{name}.position",
                f"step length {abs(dx):.4g} m exceeds limits.max_step_length = {lim.max_step_length:g} m",
                f.position.tolist())
        if abs(dz) > lim.max_step_height:
            raise InvalidInputError(
                f"{name}.position",
                f"step height {abs(dz):.4g} m exceeds limits.max_step_height = {lim.max_step_height:g} m",
                f.position.tolist())
        dyaw = math.remainder(f.yaw - previous.yaw, 2 * math.pi)
        if abs(dyaw) > lim.max_yaw_change:
            raise InvalidInputError(
                f"{name}.yaw", f"yaw change {dyaw:.4g} rad exceeds limits.max_yaw_change = "
                f"{lim.max_yaw_change:g} rad", f.yaw)
        previous = f


def _local(frame: Foothold, other: Foothold) -> tuple[float, float, float]:
    """``other``'s sole centre in ``frame``'s yaw frame, as floats."""
    c, s = math.cos(frame.yaw), math.sin(frame.yaw)
    ox, oy, oz = frame.position.tolist()
    px, py, pz = other.position.tolist()
    dx, dy = px - ox, py - oy
    return c * dx + s * dy, -s * dx + c * dy, pz - oz


def _validate_foot(foot: FootGeometry) -> None:
    P = "FootstepPlan.foot"
    for name in ("length", "width", "heel_ecmp_offset", "toe_ecmp_offset"):
        _finite(f"{P}.{name}", getattr(foot, name))
    if not foot.length > 0:
        raise InvalidInputError(f"{P}.length", "must be > 0 m", foot.length)
    if not foot.width >= 0:
        raise InvalidInputError(f"{P}.width", "must be >= 0 m", foot.width)
    half = 0.5 * foot.length
    if not -half <= foot.heel_ecmp_offset <= foot.toe_ecmp_offset <= half:
        raise InvalidInputError(
            f"{P}.heel_ecmp_offset",
            f"need -length/2 <= heel_ecmp_offset <= toe_ecmp_offset <= length/2 (length {foot.length:g} m, "
            f"toe_ecmp_offset {foot.toe_ecmp_offset:g} m)", foot.heel_ecmp_offset)


def _validate_limits(lim: PlanLimits) -> None:
    P = "FootstepPlan.limits"
    for f in dataclasses.fields(lim):
        v = getattr(lim, f.name)
        _finite(f"{P}.{f.name}", v)
        if f.name != "min_step_width" and not v > 0:
            raise InvalidInputError(f"{P}.{f.name}", "must be > 0", v)


# ---- constructors ------------------------------------------------------------------------
def _stance(width: float, x: float = 0.0, y: float = 0.0, z_left: float = 0.0, z_right: float = 0.0):
    return (Foothold([x, y + width / 2, z_left], 0.0, Side.LEFT),
            Foothold([x, y - width / 2, z_right], 0.0, Side.RIGHT))


def straight_walk(n_steps: int, step_length: float, step_width: float = 0.2, *,
                  first_step_length: float | None = None, first_foot: Side | str = Side.RIGHT,
                  close_feet: bool = False, t_step: float = 0.8, **timing) -> FootstepPlan:
    """``n_steps`` steps along +x from feet side by side at ``y = +/- step_width/2``.

    The first step is ``first_step_length`` long (default ``step_length``), measured
    from the initial feet; each further foothold is ``step_length`` ahead of the
    previous one. ``close_feet`` appends a last step that puts the trailing foot
    beside the leading one. ``timing`` goes to :class:`FootstepPlan` (``t_ds``,
    ``alpha_ds_ini``, ``alpha_ht``, ``t_initial_transfer``, ``foot``, ``limits``).
    """
    if not isinstance(n_steps, (int, np.integer)) or n_steps < 1:
        raise InvalidInputError("straight_walk.n_steps", "must be an integer >= 1", n_steps)
    first_foot = Side(first_foot)
    first = step_length if first_step_length is None else first_step_length
    left, right = _stance(step_width)
    steps = []
    side = first_foot
    x = first
    for k in range(n_steps):
        steps.append(Foothold([x, side.sign * step_width / 2, 0.0], 0.0, side))
        side = side.other
        x += step_length
    if close_feet:
        x_last = steps[-1].position[0]
        steps.append(Foothold([x_last, side.sign * step_width / 2, 0.0], 0.0, side))
    return FootstepPlan(left, right, tuple(steps), (t_step,) * len(steps), **timing)


DEFAULT_STEP_WIDTH = 0.19
"""[m] The default lateral distance of the sole centres (the project's humanoid standing: its
hip width). Another robot's is its config's ``scenario_defaults.plan.step_width`` (Talos
0.17 m, G1 0.237 m)."""

FIG17_HEIGHT_DIFFERENCES_CM = (12, 12, 12, -12, -12, -12, 10, 5, 3, -18)
"""Step height differences of the paper's stair simulation (Fig. 17), in cm."""


def stairs(height_differences: Sequence[float], tread_depth: float, step_width: float = 0.2, *,
           first_tread_x: float | None = None, first_foot: Side | str = Side.RIGHT,
           close_feet: bool = True, t_step: float = 0.8, **timing) -> FootstepPlan:
    """One foothold per tread, step-over-step.

    ``height_differences[i]`` (m) is the height of tread ``i`` minus that of the
    previous tread (the floor for ``i = 0``). Treads are ``tread_depth`` long,
    tread ``i`` centred at ``first_tread_x + i * tread_depth`` (default: the first
    tread one tread depth ahead of the start). ``close_feet`` ends with both feet
    on the last tread. See :func:`stair_treads` for the matching terrain.
    """
    dh = np.asarray(height_differences, dtype=float)
    if dh.ndim != 1 or dh.size == 0:
        raise InvalidInputError("stairs.height_differences", "need a non-empty list of heights", list(dh))
    _finite("stairs.height_differences", dh)
    if not tread_depth > 0:
        raise InvalidInputError("stairs.tread_depth", "must be > 0 m", tread_depth)
    x0 = tread_depth if first_tread_x is None else first_tread_x
    z = np.cumsum(dh)
    left, right = _stance(step_width)
    side = Side(first_foot)
    steps = []
    for i, zi in enumerate(z):
        steps.append(Foothold([x0 + i * tread_depth, side.sign * step_width / 2, zi], 0.0, side))
        side = side.other
    if close_feet:
        last = steps[-1].position
        steps.append(Foothold([last[0], side.sign * step_width / 2, last[2]], 0.0, side))
    return FootstepPlan(left, right, tuple(steps), (t_step,) * len(steps), **timing)


def stair_treads(height_differences: Sequence[float], tread_depth: float,
                 first_tread_x: float | None = None):
    """The treads of :func:`stairs` as ``(x_start, x_end, height)`` triples."""
    dh = np.asarray(height_differences, dtype=float)
    x0 = tread_depth if first_tread_x is None else first_tread_x
    z = np.cumsum(dh)
    return [(x0 + (i - 0.5) * tread_depth, x0 + (i + 0.5) * tread_depth, float(zi)) for i, zi in enumerate(z)]


def on_height_field(height: Callable[[float, float], float], n_steps: int, step_length: float,
                    step_width: float = 0.2, *, first_step_length: float | None = None,
                    first_foot: Side | str = Side.RIGHT, close_feet: bool = False,
                    t_step: float = 0.8, **timing) -> FootstepPlan:
    """A straight walk whose footholds (and initial feet) sit on ``z = height(x, y)``."""
    flat = straight_walk(n_steps, step_length, step_width, first_step_length=first_step_length,
                         first_foot=first_foot, close_feet=close_feet, t_step=t_step, **timing)

    def lift(f: Foothold) -> Foothold:
        x, y, _ = f.position
        z = float(height(x, y))
        return Foothold([x, y, z], f.yaw, f.side)

    return flat.replace(initial_left=lift(flat.initial_left), initial_right=lift(flat.initial_right),
                        steps=tuple(lift(f) for f in flat.steps))
