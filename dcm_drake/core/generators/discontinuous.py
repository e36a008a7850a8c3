"""The discontinuous DCM generator of Section III, eqs. (19)-(23).

Constant VRPs ``delta_z_vrp`` above the foot centres (19), backward recursion (21),
exponential DCM pieces (22) with velocities (23). The VRP, the eCMP and the external
force jump at the instantaneous support switches (which lie inside the double
supports of the walking state machine, ``alpha_ds_ini * t_ds`` into ``DS_k``).
"""

from __future__ import annotations

import math

from dcm_drake.core.dcm_spline import DcmSpline
from dcm_drake.core.generators.base import DcmGenerator, StepReference, after_switch_vrp, recurse_centre
from dcm_drake.core.preview import PreviewWindow


class DiscontinuousGenerator(DcmGenerator):
    name = "disc"

    def step_reference(self, window: PreviewWindow) -> StepReference:
        w = self.omega
        r, xi_ini = recurse_centre(self, window)
        a, t_ds = window.alpha_ds_ini, window.t_ds
        # SS: eq. (22) on the support foot, starting (1 - a) t_ds after the switch onto it.
        start = r[0] + math.exp(w * (1.0 - a) * t_ds) * (xi_ini[0] - r[0])
        ss = DcmSpline.exponential(r[0], start, window.single_support_duration, w)
        ds = None
        if t_ds > 0.0:
            before = DcmSpline.exponential(r[0], r[0] + math.exp(-w * a * t_ds) * (xi_ini[1] - r[0]),
                                           a * t_ds, w)
            r_next = after_switch_vrp(self, window, r)
            after = DcmSpline.exponential(r_next, xi_ini[1], (1.0 - a) * t_ds, w)
            ds = DcmSpline.concatenate([p for p, d in ((before, a), (after, 1 - a)) if d > 0.0])
        return StepReference(window.step, ss, ds, self.end_point(window) if window.final else None)
