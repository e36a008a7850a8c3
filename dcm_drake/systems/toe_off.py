"""Toe-off of the rear foot during double support (Section IV-B, Fig. 7) as Drake systems.

:class:`ToeOffSwitch` decides when the rear foot starts rotating about its toe edge;
:class:`ToeOffEcmpProjection` keeps the commanded eCMP inside the toe-off support
polygon meanwhile and gives the QP the matching desired external force (34).
"""

from __future__ import annotations

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import EventStatus, LeafSystem

from dcm_drake.core.dcm import desired_external_force, vrp_to_ecmp
from dcm_drake.core.toe_off import contains, project_ecmp, toe_off_support_polygon
from dcm_drake.core.walking_phases import Phase
from dcm_drake.errors import require_positive

TOE_OFF_SIZE = 3  # active (1/0), rear side (+1 left, -1 right), step


class ToeOffSwitch(LeafSystem):
    """Inputs ``support`` (:class:`SupportState`), ``ecmp_desired`` (nominal eCMP) and
    ``plant_state``. Output ``toe_off`` (3: active, rear side sign, step index).

    In ``DS_k`` toe-off of the rear foot (the one that supported ``SS_k``) starts when
    the nominal eCMP enters the toe-off support polygon, or when the rear knee angle
    falls below ``knee_threshold`` (near stretched); it lasts until the foot lifts off.
    The decision is discrete state, updated every control tick.
    """

    def __init__(self, length: float, width: float, rear_knee_q_indices: dict, period: float = 1e-3,
                 knee_threshold: float = 0.35, n_positions: int = 0, n_state: int = 0):
        super().__init__()
        require_positive("ToeOffSwitch.length", length)
        require_positive("ToeOffSwitch.period", period)
        self.length, self.width = float(length), float(width)
        self.knee_q = dict(rear_knee_q_indices)  # side sign -> q index of that leg's knee
        self.knee_threshold = float(knee_threshold)
        self._support = self.DeclareAbstractInputPort("support", AbstractValue.Make(None))
        self._ecmp = self.DeclareVectorInputPort("ecmp_desired", 3)
        self._state = self.DeclareVectorInputPort("plant_state", n_state)
        self._xd = self.DeclareDiscreteState(TOE_OFF_SIZE)
        self.DeclareVectorOutputPort("toe_off", TOE_OFF_SIZE,
                                     lambda c, y: y.SetFromVector(c.get_discrete_state(self._xd).value()),
                                     prerequisites_of_calc={self.xd_ticket()})
        self.DeclarePeriodicDiscreteUpdateEvent(period, 0.0, self._update)

    def _update(self, context, discrete_state):
        support = self._support.Eval(context)
        current = context.get_discrete_state(self._xd).value()
        if support.phase is not Phase.DOUBLE_SUPPORT or support.landed_side is None:
            if current[0] == 0.0:
                return EventStatus.DidNothing()
            discrete_state.set_value(self._xd, np.zeros(TOE_OFF_SIZE))
            return EventStatus.Succeeded()
        if current[0] == 1.0 and current[2] == support.step:
            return EventStatus.DidNothing()
        rear_side = support.landed_side.other
        rear, front = support.foot(rear_side), support.foot(support.landed_side)
        tosp = toe_off_support_polygon(rear, front, self.length, self.width)
        knee = self._state.Eval(context)[self.knee_q[rear_side.sign]]
        if contains(tosp, self._ecmp.Eval(context)) or knee < self.knee_threshold:
            discrete_state.set_value(self._xd, np.array([1.0, rear_side.sign, float(support.step)]))
            return EventStatus.Succeeded()
        return EventStatus.DidNothing()


class ToeOffEcmpProjection(LeafSystem):
    """Inputs ``vrp_command`` (32), ``com_position``, ``support``, ``toe_off``. Output
    ``force_external_desired``: (34) for the commanded eCMP, projected into the toe-off
    support polygon while toe-off is active (unchanged otherwise)."""

    def __init__(self, length: float, width: float, mass: float, delta_z_vrp: float, g: float):
        super().__init__()
        self.length, self.width = float(length), float(width)
        self.mass, self.delta_z_vrp, self.g = float(mass), float(delta_z_vrp), float(g)
        self._vrp = self.DeclareVectorInputPort("vrp_command", 3)
        self._com = self.DeclareVectorInputPort("com_position", 3)
        self._support = self.DeclareAbstractInputPort("support", AbstractValue.Make(None))
        self._toe_off = self.DeclareVectorInputPort("toe_off", TOE_OFF_SIZE)
        self.DeclareVectorOutputPort("force_external_desired", 3, self._calc)
        self.DeclareVectorOutputPort("ecmp_projected", 3, self._calc_ecmp)

    def _projected(self, context) -> np.ndarray:
        ecmp = vrp_to_ecmp(self._vrp.Eval(context), self.delta_z_vrp)
        toe = self._toe_off.Eval(context)
        support = self._support.Eval(context)
        if toe[0] != 1.0 or support.landed_side is None:
            return ecmp
        rear, front = support.foot(support.landed_side.other), support.foot(support.landed_side)
        return project_ecmp(ecmp, toe_off_support_polygon(rear, front, self.length, self.width))

    def _calc_ecmp(self, context, output):
        output.SetFromVector(self._projected(context))

    def _calc(self, context, output):
        ecmp = self._projected(context)
        vrp = ecmp + np.array([0.0, 0.0, self.delta_z_vrp])
        output.SetFromVector(desired_external_force(self._com.Eval(context), vrp, self.mass, self.delta_z_vrp,
                                                    self.g))
