"""Eq. (44), the first-order force lag, sampled with the control tick (discrete diagrams)."""

from __future__ import annotations

import numpy as np
from pydrake.systems.framework import BasicVector, LeafSystem

from dcm_drake.errors import require_finite, require_positive


class SampledForceLag(LeafSystem):
    """Eq. (44) ``F_dot = -k_f (F - F_c)`` sampled every ``period`` s with the command held
    in between: ``F[k+1] = a F[k] + (1 - a) F_c[k]``, ``a = exp(-k_f period)`` (exact for a
    zero-order-held command). Input ``force_command``, output ``force`` (the discrete state,
    ``initial_force`` at the start: no direct feedthrough); the update is periodic with
    offset 0, as Drake's discrete ``LinearSystem`` ``(a I, (1 - a) I, I, 0)``, which it
    replaces: that system draws from the generator in ``SetRandomContext`` (its random
    initial state), so ``MonteCarloSimulation``'s run seeds shifted for every run with a
    force lag. This one has no random element."""

    def __init__(self, k_f: float, period: float, initial_force=(0.0, 0.0, 0.0)):
        super().__init__()
        self.k_f = require_positive("SampledForceLag.k_f", k_f)
        self.period = require_positive("SampledForceLag.period", period)
        initial = np.asarray(initial_force, dtype=float).reshape(3)
        require_finite("SampledForceLag.initial_force", initial)
        self.a = float(np.exp(-self.k_f * self.period))
        self._b = 1.0 - self.a
        self._command = self.DeclareVectorInputPort("force_command", 3)
        self._force = self.DeclareDiscreteState(BasicVector(initial))
        self.DeclareStateOutputPort("force", self._force)
        self.DeclarePeriodicDiscreteUpdateEvent(self.period, 0.0, self._update)

    def _update(self, context, discrete_state):
        force = context.get_discrete_state(self._force).value()
        discrete_state.set_value(self._force, self.a * force + self._b * self._command.Eval(context))
