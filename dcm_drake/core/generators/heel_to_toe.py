"""The heel-to-toe (HT) DCM generator of Section IV-B, eqs. (29), (30).

Every foot has a heel and a toe VRP (``delta_z_vrp`` above the heel and toe eCMPs
of :class:`~dcm_drake.core.footstep_plan.FootGeometry`). The backward recursion (21)
runs over heel and toe points with durations ``alpha_ht t_step`` (heel to toe) and
``(1 - alpha_ht) t_step`` (toe to next heel), giving ``xi_ini,HT`` (DCM at the switch
onto a heel) and ``xi_ini,TH``. Around each switch the cubic of (27) joins
``xi_iniDS`` (29, on the previous toe's exponential) to ``xi_eoDS`` (30, on the next
heel's); the single supports are cubics too, from ``xi_eoDS,k-1`` to ``xi_iniDS,k``,
so the VRP moves continuously from heel to toe.

Terminal: for a final window the DCM comes to rest at the midpoint of the last two
feet (IV-D); otherwise it stops at the last previewed toe VRP (IV-B).
"""

from __future__ import annotations

import math

import numpy as np

from dcm_drake.core.dcm_spline import DcmSpline
from dcm_drake.core.generators.base import DcmGenerator, StepReference
from dcm_drake.core.preview import PreviewWindow


class HeelToToeGenerator(DcmGenerator):
    name = "ht"
    requires_double_support = True

    def heel_toe_vrps(self, window: PreviewWindow) -> tuple[np.ndarray, np.ndarray]:
        dz = np.array([0.0, 0.0, self.delta_z_vrp])
        heel = np.array([f.local_point((window.foot.heel_ecmp_offset, 0.0)) for f in window.feet]) + dz
        toe = np.array([f.local_point((window.foot.toe_ecmp_offset, 0.0)) for f in window.feet]) + dz
        return heel, toe

    def step_reference(self, window: PreviewWindow) -> StepReference:
        w = self.omega
        heel, toe = self.heel_toe_vrps(window)
        n = len(window.feet)
        a_ht, a, t_ds = window.alpha_ht, window.alpha_ds_ini, window.t_ds
        T = window.support_durations
        xi_ht = np.empty((n, 3))  # DCM at the switch onto heel i
        end = self.end_point(window) if window.final else None
        if window.final:
            xi_ht[n - 1] = end
            heel = heel.copy()
            heel[n - 1] = end  # the last "heel" is the rest point: the DCM stays there
        else:
            xi_ht[n - 1] = heel[n - 1] + math.exp(-w * a_ht * T[n - 1]) * (toe[n - 1] - heel[n - 1])
        for i in range(n - 2, -1, -1):
            xi_th = toe[i] + math.exp(-w * (1.0 - a_ht) * T[i]) * (xi_ht[i + 1] - toe[i])
            xi_ht[i] = heel[i] + math.exp(-w * a_ht * T[i]) * (xi_th - heel[i])

        def eo_ds(i):  # eq. (30)
            p = heel[i] + math.exp(w * (1.0 - a) * t_ds) * (xi_ht[i] - heel[i])
            return p, w * (p - heel[i])

        def ini_ds(i):  # eq. (29)
            p = toe[i - 1] + math.exp(-w * a * t_ds) * (xi_ht[i] - toe[i - 1])
            return p, w * (p - toe[i - 1])

        p0, v0 = eo_ds(0)
        p1, v1 = ini_ds(1)
        ss = DcmSpline.cubic(p0, v0, p1, v1, window.single_support_duration, w)
        ds = None
        if t_ds > 0.0:
            p2, v2 = eo_ds(1)
            ds = DcmSpline.cubic(p1, v1, p2, v2, t_ds, w)
        return StepReference(window.step, ss, ds, end)
