"""The DCM tracking controller (Section V, eqs. 32, 34, 36) as a Drake system.

A ``TemplateSystem`` over ``float`` and ``AutoDiffXd``, so that ``Linearize`` and
scalar conversion differentiate through it (Section VI is verified that way).
"""

from __future__ import annotations

from pydrake.systems.framework import LeafSystem_
from pydrake.systems.scalar_conversion import TemplateSystem

from dcm_drake.core import dcm
from dcm_drake.systems import SCALARS
from dcm_drake.errors import InvalidInputError, require_finite, require_positive


@TemplateSystem.define("DcmController_", T_list=SCALARS)
def DcmController_(T):
    class Impl(LeafSystem_[T]):
        """Inputs ``com_position``, ``com_velocity`` (estimated), ``dcm_desired``,
        ``dcm_velocity_desired``. Outputs ``vrp_command`` (32), ``ecmp_command`` (11),
        ``force_external_desired`` (34) and ``force_total_command`` (36), all computed
        from the estimated DCM ``xi_hat = x_hat + b x_hat_dot`` (3).

        Parameters: DCM gain ``k_xi`` [1/s], ``delta_z_vrp`` [m], the estimated mass
        ``mass`` [kg] (eq. 49: pass ``(1 + d_m) m``), ``g``.
        """

        def _construct(self, k_xi: float, delta_z_vrp: float, mass: float, g: float = dcm.GRAVITY,
                       converter=None):
            LeafSystem_[T].__init__(self, converter)
            require_positive("DcmController.k_xi", k_xi)
            require_positive("DcmController.mass", mass)
            require_finite("DcmController.g", g)
            self.k_xi, self.delta_z_vrp, self.mass, self.g = float(k_xi), float(delta_z_vrp), float(mass), float(g)
            self.b = dcm.dcm_time_constant(self.delta_z_vrp, self.g)
            self._com = self.DeclareVectorInputPort("com_position", 3)
            self._com_vel = self.DeclareVectorInputPort("com_velocity", 3)
            self._dcm_d = self.DeclareVectorInputPort("dcm_desired", 3)
            self._dcm_vel_d = self.DeclareVectorInputPort("dcm_velocity_desired", 3)
            self.DeclareVectorOutputPort("vrp_command", 3, self._calc_vrp)
            self.DeclareVectorOutputPort("ecmp_command", 3, self._calc_ecmp)
            self.DeclareVectorOutputPort("force_external_desired", 3, self._calc_force_external)
            self.DeclareVectorOutputPort("force_total_command", 3, self._calc_force_total)

        def _construct_copy(self, other, converter=None):
            Impl._construct(self, other.k_xi, other.delta_z_vrp, other.mass, other.g, converter=converter)

        def _inputs(self, context):
            x = self._com.Eval(context)
            xi = dcm.dcm_from_com(x, self._com_vel.Eval(context), self.b)
            return x, xi, self._dcm_d.Eval(context), self._dcm_vel_d.Eval(context)

        def _vrp(self, context):
            x, xi, xi_d, xid_d = self._inputs(context)
            return x, dcm.dcm_tracking_vrp(xi, xi_d, xid_d, self.k_xi, self.b)

        def _calc_vrp(self, context, output):
            output.SetFromVector(self._vrp(context)[1])

        def _calc_ecmp(self, context, output):
            output.SetFromVector(dcm.vrp_to_ecmp(self._vrp(context)[1], self.delta_z_vrp))

        def _calc_force_external(self, context, output):
            x, vrp = self._vrp(context)
            output.SetFromVector(dcm.desired_external_force(x, vrp, self.mass, self.delta_z_vrp, self.g))

        def _calc_force_total(self, context, output):
            x, xi, xi_d, xid_d = self._inputs(context)
            output.SetFromVector(dcm.commanded_total_force(x, xi, xi_d, xid_d, self.mass, self.k_xi, self.b))

    return Impl


DcmController = DcmController_[None]
"""The ``float`` instantiation of :func:`DcmController_`."""
