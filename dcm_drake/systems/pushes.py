"""Pushes: constant external forces over time windows. :class:`ForceWindows` outputs their
sum as a vector (the unknown external force of the reduced models, (41));
:class:`PushSource` applies it to a body of a plant (the humanoid's torso), through the
plant's ``applied_spatial_force`` input."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.multibody.math import SpatialForce
from pydrake.multibody.plant import ExternallyAppliedSpatialForce
from pydrake.systems.framework import LeafSystem

from dcm_drake.errors import InvalidInputError, require_finite, require_positive


@dataclass(frozen=True)
class Push:
    """A constant force ``force`` [N] (world frame) from ``t_start`` for ``duration`` s (until
    :attr:`t_end`): an impulse of ``force * duration`` [N s]."""

    t_start: float
    duration: float
    force: tuple[float, float, float]

    def __post_init__(self):
        require_finite("Push.t_start", self.t_start)
        require_positive("Push.duration", self.duration)
        require_finite("Push.force", self.force)
        if len(self.force) != 3:
            raise InvalidInputError("Push.force", "must have 3 components", self.force)

    @property
    def t_end(self) -> float:
        return self.t_start + self.duration

    @property
    def impulse(self) -> np.ndarray:
        return np.asarray(self.force, dtype=float) * self.duration


def total_force(pushes, t: float) -> np.ndarray:
    """The sum of the forces of the :class:`Push` es active at ``t`` (``t_start <= t < t_end``)."""
    f = np.zeros(3)
    for p in pushes:
        if p.t_start <= t < p.t_end:
            f += p.force
    return f


class ForceWindows(LeafSystem):
    """Output ``force`` (3): :func:`total_force` of ``pushes`` at the context time."""

    def __init__(self, pushes=()):
        super().__init__()
        self.pushes = tuple(pushes)
        self.DeclareVectorOutputPort("force", 3, self._calc, prerequisites_of_calc={self.time_ticket()})

    def _calc(self, context, output):
        output.SetFromVector(total_force(self.pushes, context.get_time()))


class PushSource(LeafSystem):
    """Output ``applied_spatial_force`` (a list of one ``ExternallyAppliedSpatialForce``):
    :func:`total_force` of ``pushes`` at the context time, applied at the origin of ``body``
    (world frame)."""

    def __init__(self, body, pushes):
        super().__init__()
        self.pushes = tuple(pushes)
        self._body_index = body.index()
        self.DeclareAbstractOutputPort("applied_spatial_force",
                                       lambda: AbstractValue.Make([ExternallyAppliedSpatialForce()]),
                                       self._calc, prerequisites_of_calc={self.time_ticket()})

    def _calc(self, context, output):
        applied = ExternallyAppliedSpatialForce()
        applied.body_index = self._body_index
        applied.p_BoBq_B = np.zeros(3)
        applied.F_Bq_W = SpatialForce(np.zeros(3), total_force(self.pushes, context.get_time()))
        output.set_value([applied])
