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

import numpy as np

from dcm_drake.core.dcm_spline import cubic_coefficients
from dcm_drake.core.generators.base import DcmGenerator, StepReferences, backward_recursion
from dcm_drake.core.preview import PreviewBatch


class HeelToToeGenerator(DcmGenerator):
    name = "ht"
    requires_double_support = True

    def heel_toe_vrps(self, batch: PreviewBatch) -> tuple[np.ndarray, np.ndarray]:
        """Heel and toe VRPs ``(B, n, 3)``: the foot's eCMP points lifted by ``delta_z_vrp``."""
        r = self.centre_vrps(batch)
        direction = np.stack([np.cos(batch.yaws), np.sin(batch.yaws), np.zeros_like(batch.yaws)], axis=-1)
        return (r + batch.foot.heel_ecmp_offset * direction, r + batch.foot.toe_ecmp_offset * direction)

    def references(self, batch: PreviewBatch) -> StepReferences:
        w = self.omega
        B, n = batch.size, batch.positions.shape[1]
        a_ht, a, t_ds = batch.alpha_ht, batch.alpha_ds_ini, batch.t_ds
        heel, toe = self.heel_toe_vrps(batch)
        final = batch.final[:, None]
        end = self.end_points(batch, self.centre_vrps(batch))
        # Interleave heel and toe points: heel_i lasts a_ht T_i, toe_i (1 - a_ht) T_i.
        points = np.empty((B, 2 * n, 3))
        points[:, 0::2], points[:, 1::2] = heel, toe
        durations = np.empty((B, 2 * n))
        durations[:, 0::2], durations[:, 1::2] = a_ht * batch.durations, (1.0 - a_ht) * batch.durations
        # Terminal: rest at the end point (final) or at the last previewed toe VRP.
        terminal = np.where(final, end, toe[:, -1])
        xi = backward_recursion(self, points, durations, terminal)
        xi_ht = xi[:, 0::2]  # DCM at the switch onto each heel
        # A final window's last foot is the rest point: the DCM stays there after the switch.
        heel_1 = np.where(final & (batch.n_feet == 2)[:, None], end, heel[:, 1])
        growth_end, decay_ini = self.growth((1.0 - a) * t_ds), self.growth(-a * t_ds)
        eo_ds_0 = heel[:, 0] + growth_end * (xi_ht[:, 0] - heel[:, 0])  # eq. (30), support foot
        ini_ds_1 = toe[:, 0] + decay_ini * (xi_ht[:, 1] - toe[:, 0])  # eq. (29)
        eo_ds_1 = heel_1 + growth_end * (xi_ht[:, 1] - heel_1)  # eq. (30), next foot
        v_eo_0, v_ini_1, v_eo_1 = w * (eo_ds_0 - heel[:, 0]), w * (ini_ds_1 - toe[:, 0]), w * (eo_ds_1 - heel_1)
        ss = cubic_coefficients(eo_ds_0, v_eo_0, ini_ds_1, v_ini_1, batch.single_support_durations)
        if t_ds > 0.0:
            ds = cubic_coefficients(ini_ds_1, v_ini_1, eo_ds_1, v_eo_1, np.full(B, t_ds))[:, None]
            ds_durations = np.array([t_ds])
        else:
            ds, ds_durations = np.zeros((B, 0, 5, 3)), np.zeros(0)
        return StepReferences(batch.steps, ss, batch.single_support_durations, ds, ds_durations,
                              np.where(final, end, np.nan), w)
