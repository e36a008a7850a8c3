"""Pushes on the humanoid: short external forces on a body, through the plant's
``applied_spatial_force`` input."""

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
    """A constant force ``force`` [N] (world frame) on the robot's torso from ``t_start``
    for ``duration`` s: an impulse of ``force * duration`` [N s]."""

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
    def impulse(self) -> np.ndarray:
        return np.asarray(self.force, dtype=float) * self.duration


class PushSource(LeafSystem):
    """Output ``applied_spatial_force`` (a list of ``ExternallyAppliedSpatialForce``):
    the pushes active at the context time, applied at the origin of ``body``."""

    def __init__(self, body, pushes):
        super().__init__()
        self.pushes = tuple(pushes)
        self._body_index = body.index()
        self.DeclareAbstractOutputPort("applied_spatial_force",
                                       lambda: AbstractValue.Make([ExternallyAppliedSpatialForce()]),
                                       self._calc, prerequisites_of_calc={self.time_ticket()})

    def force_at(self, t: float) -> np.ndarray:
        f = np.zeros(3)
        for p in self.pushes:
            if p.t_start <= t < p.t_start + p.duration:
                f += p.force
        return f

    def _calc(self, context, output):
        applied = ExternallyAppliedSpatialForce()
        applied.body_index = self._body_index
        applied.p_BoBq_B = np.zeros(3)
        applied.F_Bq_W = SpatialForce(np.zeros(3), self.force_at(context.get_time()))
        output.set_value([applied])
