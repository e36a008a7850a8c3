"""Toe-off of the rear foot during double support (Section IV-B, Fig. 7) as Drake systems.

:class:`ToeOffSwitch` decides when the rear foot starts rotating about its toe edge;
:class:`ToeOffEcmpProjection` keeps the commanded eCMP inside the toe-off support
polygon meanwhile and gives the QP the matching desired external force (34).
"""

from __future__ import annotations

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import EventStatus, LeafSystem

from dcm_drake.core.dcm import dcm_time_constant, desired_external_force, vrp_to_ecmp
from dcm_drake.core.external_wrench import contact_ecmp
from dcm_drake.core.toe_off import contains, project_ecmp, toe_off_support_polygon
from dcm_drake.core.walking_phases import Phase
from dcm_drake.errors import require_positive

TOE_OFF_SIZE = 3  # active (1/0), rear side (+1 left, -1 right), step


class ToeOffSwitch(LeafSystem):
    """Inputs ``support`` (:class:`SupportState`), ``ecmp_desired`` (nominal eCMP) and
    ``plant_state``. Output ``toe_off`` (3: active, rear side sign, step index).

    In ``DS_k`` toe-off of the rear foot (the one that supported ``SS_k``) starts when
    the nominal eCMP (the feet's: plus ``b^2 f / m`` for a known force ``f``, input
    ``external_wrench`` when ``external_force=(mass, b)`` is given) enters the toe-off
    support polygon, or when the rear knee angle
    falls below ``knee_threshold`` (near stretched); it lasts until the foot lifts off.
    The decision is discrete state, updated every control tick.
    """

    def __init__(self, length: float, width: float, rear_knee_q_indices: dict, period: float = 1e-3,
                 knee_threshold: float = 0.35, n_positions: int = 0, n_state: int = 0,
                 external_force: tuple[float, float] | None = None):
        super().__init__()
        require_positive("ToeOffSwitch.length", length)
        require_positive("ToeOffSwitch.period", period)
        self.length, self.width = float(length), float(width)
        self.knee_q = dict(rear_knee_q_indices)  # side sign -> q index of that leg's knee
        self.knee_threshold = float(knee_threshold)
        self._support = self.DeclareAbstractInputPort("support", AbstractValue.Make(None))
        self._ecmp = self.DeclareVectorInputPort("ecmp_desired", 3)
        self._state = self.DeclareVectorInputPort("plant_state", n_state)
        self._b2_over_m = None
        if external_force is not None:  # (mass, b): a known force moves the feet's eCMP by b^2 f / m
            mass, b = external_force
            self._b2_over_m = b * b / mass
            self._wrench = self.DeclareVectorInputPort("external_wrench", 6)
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
        ecmp = self._ecmp.Eval(context)
        if self._b2_over_m is not None:  # the feet's nominal eCMP (eq. 10)
            ecmp = ecmp + self._b2_over_m * self._wrench.Eval(context)[3:]
        if contains(tosp, ecmp) or knee < self.knee_threshold:
            discrete_state.set_value(self._xd, np.array([1.0, rear_side.sign, float(support.step)]))
            return EventStatus.Succeeded()
        return EventStatus.DidNothing()


class ToeOffEcmpProjection(LeafSystem):
    """Inputs ``vrp_command`` (32), ``com_position``, ``support``, ``toe_off`` (with
    ``external_wrench=True`` also ``external_wrench``, 6: the known wrench). Output
    ``force_external_desired``: (34) for the commanded eCMP, projected into the toe-off
    support polygon while toe-off is active (unchanged otherwise); with a known force ``f``
    the feet's eCMP (the commanded one plus ``b^2 f / m``, eq. 10) is projected."""

    def __init__(self, length: float, width: float, mass: float, delta_z_vrp: float, g: float,
                 external_wrench: bool = False):
        super().__init__()
        self.length, self.width = float(length), float(width)
        self.mass, self.delta_z_vrp, self.g = float(mass), float(delta_z_vrp), float(g)
        self._vrp = self.DeclareVectorInputPort("vrp_command", 3)
        self._com = self.DeclareVectorInputPort("com_position", 3)
        self._support = self.DeclareAbstractInputPort("support", AbstractValue.Make(None))
        self._toe_off = self.DeclareVectorInputPort("toe_off", TOE_OFF_SIZE)
        # A known (or estimated) external wrench: the feet's eCMP, b^2 f / m from the
        # commanded one (eq. 10), is what must lie in the TOSP. Declared only when asked.
        self._wrench = self.DeclareVectorInputPort("external_wrench", 6) if external_wrench else None
        self.DeclareVectorOutputPort("force_external_desired", 3, self._calc)
        self.DeclareVectorOutputPort("ecmp_projected", 3, self._calc_ecmp)

    def _projected(self, context) -> np.ndarray:
        ecmp = vrp_to_ecmp(self._vrp.Eval(context), self.delta_z_vrp)
        toe = self._toe_off.Eval(context)
        support = self._support.Eval(context)
        if toe[0] != 1.0 or support.landed_side is None:
            return ecmp
        rear, front = support.foot(support.landed_side.other), support.foot(support.landed_side)
        shift = None
        if self._wrench is not None:
            shift = contact_ecmp(np.zeros(3), self._wrench.Eval(context)[3:], self.mass,
                                 dcm_time_constant(self.delta_z_vrp, self.g))
        return project_ecmp(ecmp, toe_off_support_polygon(rear, front, self.length, self.width), shift)

    def _calc_ecmp(self, context, output):
        output.SetFromVector(self._projected(context))

    def _calc(self, context, output):
        ecmp = self._projected(context)
        vrp = ecmp + np.array([0.0, 0.0, self.delta_z_vrp])
        output.SetFromVector(desired_external_force(self._com.Eval(context), vrp, self.mass, self.delta_z_vrp,
                                                    self.g))
