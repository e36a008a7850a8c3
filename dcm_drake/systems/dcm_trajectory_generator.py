"""The DCM trajectory generator (Sections III, IV) as a Drake system."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import EventStatus, LeafSystem, ValueProducer

from dcm_drake.core.dcm import GRAVITY
from dcm_drake.core.dcm_spline import DcmSpline
from dcm_drake.core.external_wrench import lean_step, lean_vrp_shift
from dcm_drake.core.generators import make_generator
from dcm_drake.core.immutable import identical
from dcm_drake.core.preview import PreviewWindow
from dcm_drake.core.touchdown import reanchored_double_support, single_support_reference
from dcm_drake.core.walking_phases import Phase, phase_from_number
from dcm_drake.errors import require_positive
from dcm_drake.systems.walking_state_machine import SupportState, same_window


@dataclass(frozen=True)
class Lean:
    """The DCM plan leans into a sustained known force (input ``external_wrench``, its
    force): its VRPs move by ``-b^2 f / m`` (eq. 10, :func:`lean_vrp_shift`), through the
    filter :func:`lean_step` of time constant ``time_constant`` [s], updated every
    ``period`` [s]; ``mass`` [kg] the controller's."""

    mass: float
    time_constant: float
    period: float


class DcmTrajectoryGenerator(LeafSystem):
    """Generator ``disc``, ``cds`` or ``ht`` (chosen at construction).

    Inputs: ``phase``, ``time_in_phase`` (vectors of size 1), ``support`` (abstract
    :class:`SupportState`), ``previewed_steps`` (abstract :class:`PreviewWindow`), all
    from :class:`WalkingStateMachine`. Outputs: ``dcm_desired``,
    ``dcm_velocity_desired``, ``vrp_desired`` (24), ``ecmp_desired`` (11).

    The step's reference points are computed once per window (at each SS start) in a
    Drake cache entry that depends only on ``previewed_steps``; the initial transfer's
    cubic in one that also depends on ``support`` (where the feet are); each tick
    evaluates the current phase's spline at ``time_in_phase``. The state machine's state is
    rewritten at every tick (it ticks with the plant), so both entries keep their value
    while their inputs are the same window and rest point (compared by value). In a stance the DCM
    rests ``delta_z_vrp`` above the midpoint of the feet.

    With ``lean`` (:class:`Lean`) also the input ``external_wrench`` (6, the known wrench)
    and the output ``vrp_shift``: the reference leans into the known force.
    """

    def __init__(self, generator: str = "cds", delta_z_vrp: float = 0.8, g: float = GRAVITY,
                 touchdown_detection: bool = False, lean: Lean | None = None):
        super().__init__()
        # Contact-driven phases: a late single support continues on the DCM dynamics, a
        # double support after an early or late touchdown starts from the single support's
        # reference at that tick (core/touchdown.py).
        self.touchdown_detection = bool(touchdown_detection)
        self.generator = make_generator(generator, delta_z_vrp, g)
        self.delta_z_vrp = float(delta_z_vrp)
        self._phase = self.DeclareVectorInputPort("phase", 1)
        self._time = self.DeclareVectorInputPort("time_in_phase", 1)
        self._support = self.DeclareAbstractInputPort("support", AbstractValue.Make(None))
        self._window = self.DeclareAbstractInputPort("previewed_steps", AbstractValue.Make(None))
        window_ticket = self.input_port_ticket(self._window.get_index())
        self._step = self.DeclareCacheEntry(
            "step_reference", ValueProducer(allocate=lambda: AbstractValue.Make(None), calc=self._calc_step),
            prerequisites_of_calc={window_ticket})
        self._transfer = self.DeclareCacheEntry(
            "initial_transfer", ValueProducer(allocate=lambda: AbstractValue.Make(None), calc=self._calc_transfer),
            prerequisites_of_calc={window_ticket, self.input_port_ticket(self._support.get_index())})
        self._sample = self.DeclareCacheEntry(
            "reference_sample", ValueProducer(allocate=lambda: AbstractValue.Make(np.zeros((2, 3))),
                                              calc=self._calc_sample),
            prerequisites_of_calc={self.all_sources_ticket()})
        b = self.generator.b
        self.lean = lean
        if lean is not None:  # declared only when asked: no port, state or event otherwise
            require_positive("DcmTrajectoryGenerator.lean.mass", lean.mass)
            require_positive("DcmTrajectoryGenerator.lean.time_constant", lean.time_constant)
            require_positive("DcmTrajectoryGenerator.lean.period", lean.period)
            self._wrench = self.DeclareVectorInputPort("external_wrench", 6)
            self._lean = self.DeclareDiscreteState(6)  # the VRP shift and its rate
            self.DeclarePeriodicDiscreteUpdateEvent(lean.period, 0.0, self._update_lean)
            self.DeclareVectorOutputPort("vrp_shift", 3, lambda c, y: y.SetFromVector(
                c.get_discrete_state(self._lean).value()[:3]), prerequisites_of_calc={self.xd_ticket()})
        dz = np.array([0.0, 0.0, self.delta_z_vrp])
        self.DeclareVectorOutputPort("dcm_desired", 3, lambda c, y: y.SetFromVector(self._sample.Eval(c)[0]))
        self.DeclareVectorOutputPort("dcm_velocity_desired", 3,
                                     lambda c, y: y.SetFromVector(self._sample.Eval(c)[1]))
        self.DeclareVectorOutputPort("vrp_desired", 3,
                                     lambda c, y: y.SetFromVector(self._vrp(c, b)))
        self.DeclareVectorOutputPort("ecmp_desired", 3,
                                     lambda c, y: y.SetFromVector(self._vrp(c, b) - dz))

    def _update_lean(self, context, discrete_state):
        """The plan's VRP shift follows the known force's (eq. 10) through :func:`lean_step`."""
        x = context.get_discrete_state(self._lean).value()
        target = lean_vrp_shift(self._wrench.Eval(context)[3:], self.lean.mass, self.generator.b)
        shift, rate = lean_step(x[:3], x[3:], target, self.lean.time_constant, self.lean.period)
        discrete_state.set_value(self._lean, np.concatenate([shift, rate]))
        return EventStatus.Succeeded()

    def _vrp(self, context, b):
        s = self._sample.Eval(context)
        return s[0] - b * s[1]

    def _rest_point(self, context) -> np.ndarray:
        support: SupportState = self._support.Eval(context)
        return support.midpoint() + np.array([0.0, 0.0, self.delta_z_vrp])

    def _calc_step(self, context, value):
        """(single support, double support) splines of the window's step (Section IV-C)."""
        window: PreviewWindow | None = self._window.Eval(context)
        previous = value.get_value()
        if window is None:
            value.set_value(None)
            return
        if previous is not None and same_window(previous[3], window):
            return
        refs = self.generator.step_reference(window)
        value.set_value((refs, refs.single_support(0), refs.double_support(0), window))

    def _calc_transfer(self, context, value):
        window: PreviewWindow | None = self._window.Eval(context)
        if window is None or not window.t_initial_transfer > 0.0:
            value.set_value(None)
            return
        step = self._step.Eval(context)
        rest = self._rest_point(context)
        previous = value.get_value()
        if previous is not None and previous[1] is step and identical(previous[2], rest):
            return
        value.set_value((self.generator.initial_transfer(step[0], rest, window.t_initial_transfer), step, rest))

    def _toe(self, context, support: SupportState, stance=None):
        """The stance sole's front point (2 cm inside its toe edge) and its heading."""
        stance = support.stance_foot if stance is None else stance
        length = self._window.Eval(context).foot.length
        heading = np.array([np.cos(stance.yaw), np.sin(stance.yaw)])
        return stance.local_point((0.5 * length - 0.02, 0.0)), heading

    def _spline(self, context, phase: Phase) -> DcmSpline | None:
        if phase is Phase.STANCE:
            return None
        if phase is Phase.INITIAL_TRANSFER:
            transfer = self._transfer.Eval(context)
            return None if transfer is None else transfer[0]
        step = self._step.Eval(context)
        return step[1] if phase is Phase.SINGLE_SUPPORT else step[2]

    def _calc_sample(self, context, value):
        phase = phase_from_number(self._phase.Eval(context)[0])
        spline = self._spline(context, phase)
        if spline is None:
            out = np.zeros((2, 3))
            out[0] = self._rest_point(context)
        elif self.touchdown_detection and phase in (Phase.SINGLE_SUPPORT, Phase.DOUBLE_SUPPORT):
            tau = self._time.Eval(context)[0]
            support: SupportState = self._support.Eval(context)
            if phase is Phase.SINGLE_SUPPORT:
                toe, heading = self._toe(context, support)
                out = single_support_reference(spline, tau, toe, heading)
            elif support.touchdown_lag != 0.0:
                ss = self._spline(context, Phase.SINGLE_SUPPORT)
                toe, heading = self._toe(context, support, stance=support.foot(support.landed_side.other))
                start = single_support_reference(ss, ss.end_time + support.touchdown_lag, toe, heading)
                out = reanchored_double_support(spline, tau, start)
            else:
                out = spline.evaluate(tau)
        else:
            out = spline.evaluate(self._time.Eval(context)[0])
        if self.lean is not None:
            # Every generator is affine in its VRP waypoints with weights summing to one, so
            # shifting them all by s shifts the DCM reference by s (tests/test_lean.py):
            # xi_d + s, xi_dot_d + s_dot (the VRP of (24) then is r_vrp,d + s - b s_dot).
            x = context.get_discrete_state(self._lean).value()
            out = out + x.reshape(2, 3)
        value.set_value(out)
