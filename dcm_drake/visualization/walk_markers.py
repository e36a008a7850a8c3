"""DCM, VRP and eCMP markers and the planned footholds of a humanoid walk in Meshcat.

:class:`WalkMarkers` is a ``LeafSystem`` that creates its Meshcat objects once (at
construction) and then only moves them, with ``SetTransform(path, X, t)`` and
``SetProperty(path, "visible", value, t)`` in a periodic publish (30 Hz by default),
so that a Meshcat recording (``Meshcat.StartRecording``) animates them: Meshcat
records transforms and properties with a time, never ``SetObject`` or ``SetLine``.

Scene, under :data:`PREFIX` (``/dcm_drake``); the paths are in :data:`PATHS`:

- ``footholds/<name>``: every planned foothold (initial stance and steps), a flat
  translucent box of the plan's foot size (blue: left, red: right), static;
- ``adjusted/<name>``: a step's foothold as online step adjustment moved it (amber,
  shown while the current plan differs from the original by more than 1 mm; from the
  optional input ``footstep_plan``), next to the planned one;
- ``stance/left``, ``stance/right``: a thin green rim under a foot while it supports
  the robot (from the state machine's ``support``; optional input);
- ``dcm_desired``: desired DCM, black sphere; ``dcm``: estimated (actual) DCM, a
  smaller blue sphere drawn over it (an offset between the two is the tracking error);
- ``vrp_desired``: desired VRP, magenta sphere;
- ``ecmp_command``: commanded eCMP (eq. 32), pink sphere on the ground, with
  ``vrp_command``, a thin pink post of height ``delta_z_vrp`` from it up to the
  commanded VRP (its top beside the magenta sphere shows the controller's correction);
- ``ecmp_desired``: desired (nominal) eCMP, small grey sphere;
- ``dcm_trail/NNN``: optional trail of the actual DCM (small blue dots, a fixed
  pool of objects placed one by one and reused oldest first).

The point markers are drawn on top of the robot (``material.depthTest`` off and a high
``renderOrder``): the DCM and VRP lie inside the robot's body and the eCMP under its
stance foot, where they would otherwise be hidden.
"""

from __future__ import annotations

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.geometry import Box, Cylinder, Meshcat, Rgba, Sphere
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.systems.framework import EventStatus, LeafSystem

from dcm_drake.core.footstep_plan import Foothold, FootstepPlan, Side
from dcm_drake.errors import InvalidInputError, require_positive

PREFIX = "/dcm_drake"
"""Meshcat path under which every object of :class:`WalkMarkers` lives."""

PATHS = {
    "footholds": f"{PREFIX}/footholds",
    "adjusted": f"{PREFIX}/adjusted",
    "stance_left": f"{PREFIX}/stance/left",
    "stance_right": f"{PREFIX}/stance/right",
    "dcm_desired": f"{PREFIX}/dcm_desired",
    "dcm": f"{PREFIX}/dcm",
    "vrp_desired": f"{PREFIX}/vrp_desired",
    "ecmp_command": f"{PREFIX}/ecmp_command",
    "vrp_command": f"{PREFIX}/vrp_command",
    "ecmp_desired": f"{PREFIX}/ecmp_desired",
    "dcm_trail": f"{PREFIX}/dcm_trail",
}
"""Meshcat paths of the markers (an interface: the recording tests look for them)."""

COLORS = {
    "left": Rgba(0.15, 0.45, 0.95, 0.35),
    "right": Rgba(0.90, 0.20, 0.20, 0.35),
    "stance": Rgba(0.10, 0.75, 0.25, 1.0),
    "adjusted": Rgba(1.0, 0.62, 0.0, 0.75),
    "dcm_desired": Rgba(0.0, 0.0, 0.0, 1.0),
    "dcm": Rgba(0.10, 0.35, 1.0, 1.0),
    "vrp_desired": Rgba(0.85, 0.0, 0.85, 1.0),
    "ecmp_command": Rgba(1.0, 0.45, 0.75, 1.0),
    "vrp_command": Rgba(1.0, 0.45, 0.75, 0.8),
    "ecmp_desired": Rgba(0.45, 0.45, 0.45, 1.0),
    "dcm_trail": Rgba(0.10, 0.35, 1.0, 0.8),
}

RADII = {"dcm_desired": 0.034, "dcm": 0.023, "vrp_desired": 0.027, "ecmp_command": 0.025,
         "ecmp_desired": 0.014, "dcm_trail": 0.007, "vrp_command": 0.005}

FOOTHOLD_THICKNESS = 0.004
STANCE_THICKNESS = 0.002
STANCE_RIM = 1.15  # the stance rim is this much larger than the foot

# Draw order of the x-ray markers (higher: later, so on top of the lower ones).
_RENDER_ORDER = {"dcm_trail": 10, "vrp_command": 11, "ecmp_command": 12, "ecmp_desired": 13,
                 "vrp_desired": 12, "dcm_desired": 14, "dcm": 15}

_VECTOR_INPUTS = ("dcm_desired", "dcm", "vrp_desired", "ecmp_command", "ecmp_desired")


def foothold_names(plan: FootstepPlan) -> list[str]:
    """Names of the foothold boxes under ``PATHS["footholds"]``, in plan order."""
    return ["initial_left", "initial_right"] + [f"step_{k:02d}" for k in range(1, plan.n_steps + 1)]


def _foothold_pose(f: Foothold, z_offset: float) -> RigidTransform:
    return RigidTransform(RotationMatrix.MakeZRotation(f.yaw), f.position + np.array([0.0, 0.0, z_offset]))


class WalkMarkers(LeafSystem):
    """Shows the planned footholds and the desired / actual DCM, VRP and eCMP in Meshcat.

    Vector inputs (3 each, world frame): ``dcm_desired``, ``dcm``, ``vrp_desired``,
    ``ecmp_command``, ``ecmp_desired``; abstract input ``support``
    (:class:`~dcm_drake.systems.walking_state_machine.SupportState`, optional: left
    unconnected, no stance rims are drawn). No outputs.

    ``delta_z_vrp``: height of the VRP above the eCMP (the commanded-VRP post).
    ``trail_period``: time between two dots of the DCM trail (``None``: no trail);
    ``trail_length``: number of dots (then the oldest is reused).
    """

    def __init__(self, meshcat: Meshcat, plan: FootstepPlan, delta_z_vrp: float, publish_period: float = 1 / 30,
                 *, trail_period: float | None = 0.05, trail_length: int = 200):
        super().__init__()
        require_positive("WalkMarkers.delta_z_vrp", delta_z_vrp)
        require_positive("WalkMarkers.publish_period", publish_period)
        if trail_period is not None:
            require_positive("WalkMarkers.trail_period", trail_period)
            if int(trail_length) < 1:
                raise InvalidInputError("WalkMarkers.trail_length", "must be >= 1", trail_length)
        self._meshcat = meshcat
        self._plan = plan
        self._dz = float(delta_z_vrp)
        self._period = float(publish_period)
        self._trail_period = None if trail_period is None else float(trail_period)
        self._trail_length = int(trail_length) if trail_period is not None else 0
        self._inputs = {name: self.DeclareVectorInputPort(name, 3) for name in _VECTOR_INPUTS}
        self._support = self.DeclareAbstractInputPort("support", AbstractValue.Make(None))
        self._current_plan = self.DeclareAbstractInputPort("footstep_plan", AbstractValue.Make(None))
        self._adjusted_visible: dict[int, bool] = {}
        self.DeclareInitializationPublishEvent(self._on_initialize)
        self.DeclarePeriodicPublishEvent(self._period, 0.0, self._on_publish)
        # Bookkeeping of the trail and of the stance rims' visibility (a visualiser's
        # own memory, reset at initialization; it does not affect the simulation).
        self._trail_count = 0
        self._trail_next = 0.0
        self._trail_last: list[tuple[np.ndarray, float] | None] = []
        self._stance_visible: dict[str, bool | None] = {}
        self._last_time = 0.0
        self._z = np.array([0.0, 0.0, 0.5 * self._dz])
        self._create_objects()

    # ---- scene ---------------------------------------------------------------------------
    def _create_objects(self) -> None:
        m, plan = self._meshcat, self._plan
        m.Delete(PREFIX)
        foot = plan.foot
        feet = [plan.initial_left, plan.initial_right, *plan.steps]
        for name, f in zip(foothold_names(plan), feet):
            path = f"{PATHS['footholds']}/{name}"
            color = COLORS["left"] if f.side is Side.LEFT else COLORS["right"]
            m.SetObject(path, Box(foot.length, foot.width, FOOTHOLD_THICKNESS), color)
            m.SetTransform(path, _foothold_pose(f, 0.5 * FOOTHOLD_THICKNESS))
        for name, f in zip(foothold_names(plan)[2:], plan.steps):
            path = f"{PATHS['adjusted']}/{name}"
            m.SetObject(path, Box(foot.length, foot.width, 2 * FOOTHOLD_THICKNESS), COLORS["adjusted"])
            m.SetTransform(path, _foothold_pose(f, FOOTHOLD_THICKNESS))
            m.SetProperty(path, "visible", False)
        for side, f in (("left", plan.initial_left), ("right", plan.initial_right)):
            path = PATHS[f"stance_{side}"]
            m.SetObject(path, Box(STANCE_RIM * foot.length, STANCE_RIM * foot.width, STANCE_THICKNESS),
                        COLORS["stance"])
            m.SetTransform(path, _foothold_pose(f, 0.5 * STANCE_THICKNESS))
            m.SetProperty(path, "visible", False)
        for name in _VECTOR_INPUTS:
            m.SetObject(PATHS[name], Sphere(RADII[name]), COLORS[name])
            self._x_ray(PATHS[name], _RENDER_ORDER[name])
        m.SetObject(PATHS["vrp_command"], Cylinder(RADII["vrp_command"], self._dz), COLORS["vrp_command"])
        self._x_ray(PATHS["vrp_command"], _RENDER_ORDER["vrp_command"])
        for i in range(self._trail_length):
            path = self._trail_path(i)
            m.SetObject(path, Sphere(RADII["dcm_trail"]), COLORS["dcm_trail"])
            self._x_ray(path, _RENDER_ORDER["dcm_trail"])
            m.SetProperty(path, "visible", False)

    def _x_ray(self, path: str, order: int) -> None:
        obj = f"{path}/<object>"
        self._meshcat.SetProperty(obj, "material.depthTest", False)
        self._meshcat.SetProperty(obj, "renderOrder", float(order))

    def _trail_path(self, i: int) -> str:
        return f"{PATHS['dcm_trail']}/{i:03d}"

    @property
    def meshcat(self) -> Meshcat:
        return self._meshcat

    # ---- events ---------------------------------------------------------------------------
    def _on_initialize(self, context):
        t = context.get_time()
        self._trail_count = 0
        self._trail_next = t
        self._trail_last = [None] * self._trail_length
        self._stance_visible = {"left": None, "right": None}
        self._adjusted_visible = {}
        for i in range(self._trail_length):
            self._meshcat.SetProperty(self._trail_path(i), "visible", False, t)
        self._last_time = t
        return self._on_publish(context)

    def _on_publish(self, context):
        m = self._meshcat
        t = context.get_time()
        p = {name: port.Eval(context) for name, port in self._inputs.items()}
        for name in _VECTOR_INPUTS:
            m.SetTransform(PATHS[name], RigidTransform(p[name]), t)
        m.SetTransform(PATHS["vrp_command"], RigidTransform(p["ecmp_command"] + self._z), t)
        if self._support.HasValue(context):
            support = self._support.Eval(context)
            if support is not None:
                self._show_stance(support, t)
        if self._current_plan.HasValue(context):
            current = self._current_plan.Eval(context)
            if current is not None:
                self._show_adjusted(current, t)
        if self._trail_length and t >= self._trail_next - 1e-9:
            self._add_trail_dot(p["dcm"], t)
            self._trail_next = t + self._trail_period
        self._last_time = t
        return EventStatus.Succeeded()

    def _show_stance(self, support, t: float) -> None:
        m = self._meshcat
        for side, foot, contact in (("left", support.left, support.left_in_contact),
                                    ("right", support.right, support.right_in_contact)):
            path = PATHS[f"stance_{side}"]
            m.SetTransform(path, _foothold_pose(foot, 0.5 * STANCE_THICKNESS), t)
            contact = bool(contact)
            if self._stance_visible.get(side) is not contact:  # booleans animate as steps
                m.SetProperty(path, "visible", contact, t)
                self._stance_visible[side] = contact

    def _show_adjusted(self, current: FootstepPlan, t: float) -> None:
        m = self._meshcat
        names = foothold_names(self._plan)[2:]
        for i, (planned, now) in enumerate(zip(self._plan.steps, current.steps)):
            moved = bool(np.linalg.norm(now.position - planned.position) > 1e-3)
            path = f"{PATHS['adjusted']}/{names[i]}"
            if moved:
                m.SetTransform(path, _foothold_pose(now, FOOTHOLD_THICKNESS), t)
            if self._adjusted_visible.get(i, False) is not moved:
                m.SetProperty(path, "visible", moved, t)
                self._adjusted_visible[i] = moved

    def _add_trail_dot(self, dcm: np.ndarray, t: float) -> None:
        m = self._meshcat
        i = self._trail_count % self._trail_length
        path = self._trail_path(i)
        previous = self._trail_last[i]
        if previous is not None and self._last_time < t:
            # Reusing the oldest dot: hold it where it was until the previous publish and
            # hide it there, so that the interpolated move to its new place is not seen.
            m.SetTransform(path, RigidTransform(previous[0]), self._last_time)
            m.SetProperty(path, "visible", False, self._last_time)
        m.SetTransform(path, RigidTransform(dcm), t)
        m.SetProperty(path, "visible", True, t)
        self._trail_last[i] = (np.array(dcm, copy=True), t)
        self._trail_count += 1


def add_walk_markers(builder, meshcat: Meshcat, walk_systems: dict, plan: FootstepPlan, delta_z_vrp: float,
                     **kwargs) -> WalkMarkers:
    """Add a :class:`WalkMarkers` to ``builder`` and connect it to the walking systems
    ``walk_systems`` (keys ``generator``, ``estimator``, ``controller`` and, optionally,
    ``state_machine``, as in :attr:`dcm_drake.builders.humanoid_walk.HumanoidWalk.systems`).
    ``kwargs`` go to :class:`WalkMarkers`."""
    markers = builder.AddNamedSystem("walk_markers", WalkMarkers(meshcat, plan, delta_z_vrp, **kwargs))
    gen, est, ctl = walk_systems["generator"], walk_systems["estimator"], walk_systems["controller"]
    for name, port in (("dcm_desired", gen.GetOutputPort("dcm_desired")),
                       ("vrp_desired", gen.GetOutputPort("vrp_desired")),
                       ("ecmp_desired", gen.GetOutputPort("ecmp_desired")),
                       ("dcm", est.GetOutputPort("dcm")),
                       ("ecmp_command", ctl.GetOutputPort("ecmp_command"))):
        builder.Connect(port, markers.GetInputPort(name))
    sm = walk_systems.get("state_machine")
    if sm is not None:
        builder.Connect(sm.GetOutputPort("support"), markers.GetInputPort("support"))
    source = walk_systems.get("source")
    if source is not None:  # online step adjustment: show the adjusted footholds
        builder.Connect(source.GetOutputPort("footstep_plan"), markers.GetInputPort("footstep_plan"))
    return markers


def frame_plan_camera(meshcat: Meshcat, plan: FootstepPlan, *, height: float = 0.6) -> None:
    """Point Meshcat's camera at the whole plan, from the front right and a little above."""
    feet = np.array([f.position for f in (plan.initial_left, plan.initial_right, *plan.steps)])
    lo, hi = feet.min(axis=0), feet.max(axis=0)
    target = 0.5 * (lo + hi) + np.array([0.0, 0.0, height])
    span = float(np.linalg.norm(hi[:2] - lo[:2]))
    direction = np.array([0.45, -1.0, 0.35])
    distance = max(2.2, 1.2 * span)
    meshcat.SetCameraPose(target + distance * direction / np.linalg.norm(direction), target)
