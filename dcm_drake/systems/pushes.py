"""Pushes: constant external forces over time windows. :class:`ForceWindows` outputs their
sum as a vector (the unknown external force of the reduced models, (41));
:class:`PushSource` also applies it to a body of a plant (the humanoid's torso), through
the plant's ``applied_spatial_force`` input."""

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


class ForceWindows(LeafSystem):
    """Output ``force`` (3): the sum of the :class:`Push` es active at the context time
    (``t_start <= t < t_end``)."""

    def __init__(self, pushes=()):
        super().__init__()
        self.pushes = tuple(pushes)
        self.DeclareVectorOutputPort("force", 3, self._calc_force, prerequisites_of_calc={self.time_ticket()})

    def force_at(self, t: float) -> np.ndarray:
        f = np.zeros(3)
        for p in self.pushes:
            if p.t_start <= t < p.t_end:
                f += p.force
        return f

    def _calc_force(self, context, output):
        output.SetFromVector(self.force_at(context.get_time()))


class PushSource(ForceWindows):
    """:class:`ForceWindows` whose force also acts on ``body``: output
    ``applied_spatial_force`` (a list of one ``ExternallyAppliedSpatialForce``, the force
    at the body's origin, world frame)."""

    def __init__(self, body, pushes):
        super().__init__(pushes)
        self._body_index = body.index()
        self.DeclareAbstractOutputPort("applied_spatial_force",
                                       lambda: AbstractValue.Make([ExternallyAppliedSpatialForce()]),
                                       self._calc, prerequisites_of_calc={self.time_ticket()})

    def _calc(self, context, output):
        applied = ExternallyAppliedSpatialForce()
        applied.body_index = self._body_index
        applied.p_BoBq_B = np.zeros(3)
        applied.F_Bq_W = SpatialForce(np.zeros(3), self.force_at(context.get_time()))
        output.set_value([applied])
