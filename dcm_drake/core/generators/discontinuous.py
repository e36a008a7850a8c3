"""The discontinuous DCM generator of Section III, eqs. (19)-(23).

Constant VRPs ``delta_z_vrp`` above the foot centres (19), backward recursion (21),
exponential DCM pieces (22) with velocities (23). The VRP, the eCMP and the external
force jump at the instantaneous support switches (which lie inside the double
supports of the walking state machine, ``alpha_ds_ini * t_ds`` into ``DS_k``).
"""

from __future__ import annotations

import numpy as np

from dcm_drake.core.dcm_spline import exponential_coefficients
from dcm_drake.core.generators.base import DcmGenerator, StepReferences, centre_recursion
from dcm_drake.core.preview import PreviewBatch


class DiscontinuousGenerator(DcmGenerator):
    name = "disc"

    def references(self, batch: PreviewBatch) -> StepReferences:
        r, xi_ini, end, r_next = centre_recursion(self, batch)
        a, t_ds = batch.alpha_ds_ini, batch.t_ds
        # SS: eq. (22) on the support foot, starting (1 - a) t_ds after the switch onto it.
        ss_start = r[:, 0] + self.growth((1.0 - a) * t_ds) * (xi_ini[:, 0] - r[:, 0])
        ss = exponential_coefficients(r[:, 0], ss_start)
        # DS: the same exponential until the switch, then (22) on the next foot.
        pieces, durations = [], []
        if a * t_ds > 0.0:
            before = r[:, 0] + self.growth(-a * t_ds) * (xi_ini[:, 1] - r[:, 0])
            pieces.append(exponential_coefficients(r[:, 0], before))
            durations.append(a * t_ds)
        if (1.0 - a) * t_ds > 0.0:
            pieces.append(exponential_coefficients(r_next, xi_ini[:, 1]))
            durations.append((1.0 - a) * t_ds)
        ds = np.stack(pieces, axis=1) if pieces else np.zeros((batch.size, 0, 5, 3))
        return StepReferences(batch.steps, ss, batch.single_support_durations, ds, np.array(durations),
                              end, self.omega)
