"""The prismatic inverted pendulum plant of Section VIII-A as a Drake system.

A point mass with two massless point feet on a ground surface ``z = h(x, y)``. The leg
can only push along the line CoM -> stance foot: the commanded eCMP is projected with
(55) and the unilateral rule (:mod:`dcm_drake.core.prismatic_inverted_pendulum`), the
leg force follows from (17). The other two directions are unactuated.

Impulsive pushes (sudden velocity changes) are exact jumps of the continuous state: one
unrestricted update per push, declared as a periodic event whose offset is the push
time and whose period (1e9 s) never lets it recur.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import EventStatus, LeafSystem, ValueProducer

from dcm_drake.core import prismatic_inverted_pendulum as pip
from dcm_drake.core.dcm import GRAVITY, dcm_from_com, dcm_time_constant
from dcm_drake.core.walking_phases import Phase
from dcm_drake.errors import InvalidInputError, require_finite, require_positive
from dcm_drake.systems.walking_state_machine import SupportState

PUSH_EVENT_PERIOD = 1e9
"""Period of the push events: each push happens once, at its offset."""


@dataclass(frozen=True)
class VelocityPush:
    """A sudden change ``delta_velocity`` [m/s] of the CoM velocity at ``time`` [s]."""

    time: float
    delta_velocity: tuple[float, float, float]

    def __post_init__(self):
        require_finite("VelocityPush.time", self.time)
        if not self.time >= 0.0:
            raise InvalidInputError("VelocityPush.time", "must be >= 0 s", self.time)
        dv = tuple(float(v) for v in np.asarray(self.delta_velocity, dtype=float).reshape(3))
        require_finite("VelocityPush.delta_velocity", dv)
        object.__setattr__(self, "delta_velocity", dv)


def contact_feet(support: SupportState) -> np.ndarray:
    """Positions of the feet that can push: the stance foot in single support, both feet
    otherwise (stance, double support), shape ``(n, 3)``."""
    if support.phase is Phase.SINGLE_SUPPORT and support.stance_foot is not None:
        return support.stance_foot.position[None, :]
    return np.array([support.left.position, support.right.position])


class PrismaticInvertedPendulum(LeafSystem):
    """Point mass ``m`` with gravity, leg force and an external disturbance force.

    ``m x_ddot = F_leg + m g + F_dist`` with ``F_leg = m g / dz (x - r_ecmp,f)`` and
    ``r_ecmp,f`` the commanded eCMP projected by (55) onto the line CoM -> stance foot
    (unilateral: pulling gives zero force). In a stance on both feet (after the last
    step) the projection is onto the cone of the two pushing legs.

    Inputs: ``ecmp_command`` (3, from the DCM controller), ``support`` (abstract
    :class:`SupportState` from the walking state machine), ``force_disturbance`` (3,
    optional: zero when unconnected). Continuous state ``[x, x_dot]`` (6).
    Outputs: ``com_position``, ``com_velocity``, ``state`` (6), ``dcm`` (3, eq. 3),
    ``ecmp_feasible`` (3), ``leg_force`` (3), ``fall_metrics`` (2: vertical clearance of
    the CoM above the ground, longest leg CoM -> supporting foot).

    Fall check (:meth:`fall_status`): the CoM closer than ``min_clearance`` to the ground
    (Euclidean distance to the surface) or a supporting leg longer than
    ``max_leg_length``.
    """

    def __init__(self, mass: float, delta_z_vrp: float, height: pip.HeightFunction, g: float = GRAVITY,
                 pushes=(), min_clearance: float = 0.3, max_leg_length: float = 1.3,
                 max_slope: float | None = None):
        super().__init__()
        self.mass = require_positive("PrismaticInvertedPendulum.mass", mass)
        self.delta_z_vrp = require_positive("PrismaticInvertedPendulum.delta_z_vrp", delta_z_vrp)
        self.g = require_positive("PrismaticInvertedPendulum.g", g)
        self.b = dcm_time_constant(self.delta_z_vrp, self.g)
        self.height = height
        self.min_clearance = require_positive("PrismaticInvertedPendulum.min_clearance", min_clearance)
        self.max_leg_length = require_positive("PrismaticInvertedPendulum.max_leg_length", max_leg_length)
        if max_slope is None:
            max_slope = height.max_slope_bound() if hasattr(height, "max_slope_bound") else math.inf
        self.max_slope = float(max_slope)
        self.pushes = tuple(pushes)
        for i, p in enumerate(self.pushes):
            if not isinstance(p, VelocityPush):
                raise InvalidInputError(f"PrismaticInvertedPendulum.pushes[{i}]", "must be a VelocityPush",
                                        type(p).__name__)

        self._ecmp = self.DeclareVectorInputPort("ecmp_command", 3)
        self._support = self.DeclareAbstractInputPort("support", AbstractValue.Make(None))
        self._disturbance = self.DeclareVectorInputPort("force_disturbance", 3)
        self.DeclareContinuousState(3, 3, 0)
        xc = {self.xc_ticket()}
        self.DeclareVectorOutputPort("com_position", 3, lambda c, y: y.SetFromVector(self._x(c)[:3]),
                                     prerequisites_of_calc=xc)
        self.DeclareVectorOutputPort("com_velocity", 3, lambda c, y: y.SetFromVector(self._x(c)[3:]),
                                     prerequisites_of_calc=xc)
        self.DeclareVectorOutputPort("state", 6, lambda c, y: y.SetFromVector(self._x(c)), prerequisites_of_calc=xc)
        self.DeclareVectorOutputPort("dcm", 3, lambda c, y: y.SetFromVector(self._dcm(c)), prerequisites_of_calc=xc)
        self._feasible = self.DeclareCacheEntry(
            "ecmp_feasible", ValueProducer(allocate=lambda: AbstractValue.Make(np.zeros(3)),
                                           calc=self._calc_feasible),
            prerequisites_of_calc={self.all_sources_ticket()})
        self.DeclareVectorOutputPort("ecmp_feasible", 3, lambda c, y: y.SetFromVector(self._feasible.Eval(c)))
        self.DeclareVectorOutputPort("leg_force", 3, lambda c, y: y.SetFromVector(self._leg_force(c)))
        self.DeclareVectorOutputPort("fall_metrics", 2, self._calc_fall_metrics)
        for p in self.pushes:
            self.DeclarePeriodicUnrestrictedUpdateEvent(PUSH_EVENT_PERIOD, p.time, self._make_push(p))

    # ---- state ----------------------------------------------------------------------------
    def _x(self, context) -> np.ndarray:
        return context.get_continuous_state_vector().CopyToVector()

    def _dcm(self, context) -> np.ndarray:
        x = self._x(context)
        return dcm_from_com(x[:3], x[3:], self.b)

    def set_state(self, context, position, velocity=(0.0, 0.0, 0.0)) -> None:
        context.SetContinuousState(np.concatenate([np.asarray(position, float).reshape(3),
                                                   np.asarray(velocity, float).reshape(3)]))

    # ---- forces -----------------------------------------------------------------------------
    def _calc_feasible(self, context, value):
        com = self._x(context)[:3]
        support = self._support.Eval(context)
        feet = contact_feet(support)
        command = self._ecmp.Eval(context)
        if len(feet) == 1:
            value.set_value(pip.project_ecmp(com, command, feet[0]))
        else:
            value.set_value(pip.project_ecmp_to_cone(com, command, feet))

    def _leg_force(self, context) -> np.ndarray:
        return pip.leg_force(self._x(context)[:3], self._feasible.Eval(context), self.mass, self.delta_z_vrp,
                             self.g)

    def _disturbance_force(self, context) -> np.ndarray:
        if not self._disturbance.HasValue(context):
            return np.zeros(3)
        return self._disturbance.Eval(context)

    def DoCalcTimeDerivatives(self, context, derivatives):
        x = self._x(context)
        force = pip.leg_force(x[:3], self._feasible.Eval(context), self.mass, self.delta_z_vrp, self.g)
        force = force + self._disturbance_force(context)
        acceleration = force / self.mass - np.array([0.0, 0.0, self.g])
        derivatives.get_mutable_vector().SetFromVector(np.concatenate([x[3:], acceleration]))

    # ---- pushes -----------------------------------------------------------------------------
    def _make_push(self, push: VelocityPush):
        dv = np.asarray(push.delta_velocity)

        def apply(context, state):
            x = self._x(context)
            x[3:] += dv
            state.get_mutable_continuous_state().get_mutable_vector().SetFromVector(x)
            return EventStatus.Succeeded()

        return apply

    # ---- fall check -------------------------------------------------------------------------
    def _leg_lengths(self, context) -> np.ndarray:
        com = self._x(context)[:3]
        d = contact_feet(self._support.Eval(context)) - com
        return np.sqrt((d * d).sum(axis=1))

    def _calc_fall_metrics(self, context, output):
        com = self._x(context)[:3]
        output.SetFromVector([pip.ground_clearance(self.height, com), float(self._leg_lengths(context).max())])

    def ground_distance(self, context) -> float:
        """Distance CoM -> ground; exact when it matters for the fall check, otherwise a
        lower bound that is already above ``min_clearance``."""
        com = self._x(context)[:3]
        c = pip.ground_clearance(self.height, com)
        bound = c / math.sqrt(1.0 + self.max_slope ** 2)  # a surface of slope <= s is >= this far
        if bound >= self.min_clearance:
            return bound
        return pip.ground_distance(self.height, com)

    def fall_status(self, context) -> str | None:
        """``"ground"`` (CoM closer than ``min_clearance`` to the ground), ``"leg"`` (a
        supporting leg longer than ``max_leg_length``), or ``None``."""
        if not np.all(np.isfinite(self._x(context))):
            return "diverged"
        if self.ground_distance(context) < self.min_clearance:
            return "ground"
        if float(self._leg_lengths(context).max()) > self.max_leg_length:
            return "leg"
        return None


SUPPORT_VECTOR_SIZE = 13
"""``[phase, step, swing side (-1 none, 0 left, 1 right), left xyz, right xyz, swing target xyz, n_contacts]``."""


class SupportVector(LeafSystem):
    """The walking state machine's abstract ``support`` as a vector, for logging:
    output ``support_vector`` (:data:`SUPPORT_VECTOR_SIZE`); the swing target is NaN
    when no foot swings."""

    def __init__(self):
        super().__init__()
        self._support = self.DeclareAbstractInputPort("support", AbstractValue.Make(None))
        self.DeclareVectorOutputPort("support_vector", SUPPORT_VECTOR_SIZE, self._calc)

    def _calc(self, context, output):
        s: SupportState = self._support.Eval(context)
        side = -1.0 if s.swing_side is None else (0.0 if s.swing_side.value == "left" else 1.0)
        target = np.full(3, np.nan) if s.swing_target is None or s.swing_side is None else s.swing_target.position
        n = float(int(s.left_in_contact) + int(s.right_in_contact))
        output.SetFromVector(np.concatenate([[float(s.phase), float(s.step), side], s.left.position,
                                             s.right.position, target, [n]]))
