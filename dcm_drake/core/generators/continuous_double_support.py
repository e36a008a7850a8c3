"""The continuous double support (CDS) DCM generator of Section IV-A, eqs. (24)-(28).

The zig-zag reference of Section III is rounded around every support switch: during
``DS_k`` a cubic (27, 28) joins ``xi_iniDS`` (25), ``alpha_ds_ini t_ds`` before the
switch, to ``xi_eoDS`` (26), ``(1 - alpha_ds_ini) t_ds`` after it, with the
velocities of the exponential pieces there. The single supports are exponential
(22). DCM position and velocity are continuous, hence (24) the VRP, eCMP and the
external force (17) are continuous too.
"""

from __future__ import annotations

import math

from dcm_drake.core.dcm_spline import DcmSpline
from dcm_drake.core.generators.base import DcmGenerator, StepReference, after_switch_vrp, recurse_centre
from dcm_drake.core.preview import PreviewWindow


class ContinuousDoubleSupportGenerator(DcmGenerator):
    name = "cds"
    requires_double_support = True

    def step_reference(self, window: PreviewWindow) -> StepReference:
        w = self.omega
        r, xi_ini = recurse_centre(self, window)
        a, t_ds = window.alpha_ds_ini, window.t_ds
        # Eq. (26) for the current foot: where the single support starts.
        eo_ds_0 = r[0] + math.exp(w * (1.0 - a) * t_ds) * (xi_ini[0] - r[0])
        ss = DcmSpline.exponential(r[0], eo_ds_0, window.single_support_duration, w)
        # Eqs. (25), (26) around the switch onto feet[1], joined by the cubic (27).
        ini_ds = r[0] + math.exp(-w * a * t_ds) * (xi_ini[1] - r[0])
        r_next = after_switch_vrp(self, window, r)
        eo_ds = r_next + math.exp(w * (1.0 - a) * t_ds) * (xi_ini[1] - r_next)
        ds = DcmSpline.cubic(ini_ds, w * (ini_ds - r[0]), eo_ds, w * (eo_ds - r_next), t_ds, w)
        return StepReference(window.step, ss, ds, self.end_point(window) if window.final else None)
