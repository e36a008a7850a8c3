"""The continuous double support (CDS) DCM generator of Section IV-A, eqs. (24)-(28).

The zig-zag reference of Section III is rounded around every support switch: during
``DS_k`` a cubic (27, 28) joins ``xi_iniDS`` (25), ``alpha_ds_ini t_ds`` before the
switch, to ``xi_eoDS`` (26), ``(1 - alpha_ds_ini) t_ds`` after it, with the
velocities of the exponential pieces there. The single supports are exponential
(22). DCM position and velocity are continuous, hence (24) the VRP, eCMP and the
external force (17) are continuous too.
"""

from __future__ import annotations

import numpy as np

from dcm_drake.core.dcm_spline import cubic_coefficients, exponential_coefficients
from dcm_drake.core.generators.base import DcmGenerator, StepReferences, centre_recursion
from dcm_drake.core.preview import PreviewBatch


class ContinuousDoubleSupportGenerator(DcmGenerator):
    name = "cds"
    requires_double_support = True

    def references(self, batch: PreviewBatch) -> StepReferences:
        w = self.omega
        r, xi_ini, end, r_next = centre_recursion(self, batch)
        a, t_ds = batch.alpha_ds_ini, batch.t_ds
        # Eq. (26) for the support foot: where the single support starts; then (22).
        eo_ds_0 = r[:, 0] + self.growth((1.0 - a) * t_ds) * (xi_ini[:, 0] - r[:, 0])
        ss = exponential_coefficients(r[:, 0], eo_ds_0)
        # Eqs. (25), (26) around the switch onto feet[1], joined by the cubic (27).
        ini_ds = r[:, 0] + self.growth(-a * t_ds) * (xi_ini[:, 1] - r[:, 0])
        eo_ds = r_next + self.growth((1.0 - a) * t_ds) * (xi_ini[:, 1] - r_next)
        ds = cubic_coefficients(ini_ds, w * (ini_ds - r[:, 0]), eo_ds, w * (eo_ds - r_next),
                                np.full(batch.size, t_ds))
        return StepReferences(batch.steps, ss, batch.single_support_durations, ds[:, None],
                              np.array([t_ds]), end, w)
