"""Live steering: Meshcat sliders for a velocity command, and a footstep source that extends
the plan online from it (:mod:`dcm_drake.core.steering`)."""

from __future__ import annotations

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.geometry import Meshcat
from pydrake.systems.framework import DiagramBuilder, EventStatus, LeafSystem

from dcm_drake.core import steering as core
from dcm_drake.core.footstep_plan import Foothold
from dcm_drake.core.walking_phases import phase_from_number
from dcm_drake.errors import InvalidInputError, require_positive

SLIDERS = ("vx [m/s]", "vy [m/s]", "yaw rate [rad/s]")
"""Names of the Meshcat sliders of the forward, sideways and yaw-rate commands (an interface)."""
STOP_BUTTON = "Stop walking"
"""Name of the Meshcat button that ends a steered run."""
DEFAULT_RANGES = ((-0.2, 0.4), (-0.1, 0.1), (-0.4, 0.4))
"""Slider ranges (vx [m/s], vy [m/s], yaw rate [rad/s]); each step must stay within the PlanLimits."""


class VelocityCommandSliders(LeafSystem):
    """Three Meshcat sliders and a stop button, polled every ``period`` into discrete state
    ``[vx, vy, yaw_rate, stop clicks]``. Outputs ``velocity_command`` (3) and
    ``stop_clicks`` (1). Set from a script with ``Meshcat.SetSliderValue(SLIDERS[i], v)``."""

    def __init__(self, meshcat: Meshcat, ranges=DEFAULT_RANGES, period: float = 0.05, step: float = 0.01):
        super().__init__()
        require_positive("VelocityCommandSliders.period", period)
        if len(ranges) != 3 or any(not (lo <= 0.0 <= hi and lo < hi) for lo, hi in ranges):
            raise InvalidInputError("VelocityCommandSliders.ranges", "three (min, max) pairs with min <= 0 <= max",
                                    ranges)
        self._meshcat = meshcat
        for name, (lo, hi) in zip(SLIDERS, ranges):
            meshcat.AddSlider(name, lo, hi, step, 0.0)
        meshcat.AddButton(STOP_BUTTON)
        self._xd = self.DeclareDiscreteState(4)
        self.DeclarePeriodicDiscreteUpdateEvent(period, 0.0, self._poll)
        self.DeclareStateOutputPort("state", self._xd)
        self.DeclareVectorOutputPort("velocity_command", 3,
                                     lambda c, y: y.SetFromVector(c.get_discrete_state(self._xd).value()[:3]),
                                     prerequisites_of_calc={self.discrete_state_ticket(self._xd)})
        self.DeclareVectorOutputPort("stop_clicks", 1,
                                     lambda c, y: y.SetAtIndex(0, c.get_discrete_state(self._xd).value()[3]),
                                     prerequisites_of_calc={self.discrete_state_ticket(self._xd)})

    def read(self) -> np.ndarray:
        m = self._meshcat
        return np.array([m.GetSliderValue(n) for n in SLIDERS] + [float(m.GetButtonClicks(STOP_BUTTON))])

    def _poll(self, context, discrete_state):
        now = self.read()
        if np.array_equal(now, context.get_discrete_state(self._xd).value()):
            return EventStatus.DidNothing()
        discrete_state.set_value(self._xd, now)
        return EventStatus.Succeeded()

    def remove(self) -> None:
        """Delete the sliders and the button from Meshcat."""
        for name in SLIDERS:
            self._meshcat.DeleteSlider(name)
        self._meshcat.DeleteButton(STOP_BUTTON)


class SteeringFootstepSource(LeafSystem):
    """Output ``footstep_plan`` (abstract: a :class:`FootstepPlan`, or ``None`` while nothing is
    planned), extended online from input ``velocity_command`` (3: vx, vy [m/s], yaw rate
    [rad/s], body frame) by :func:`dcm_drake.core.steering.update`, with inputs ``phase``
    and ``step_index`` from the walking state machine. State: the
    :class:`~dcm_drake.core.steering.SteeringState` (abstract). A periodic unrestricted
    update every ``period`` (with the state machine's tick: it reads the phase of the
    tick, after its transition; the plan it changes in a double support is the one the
    state machine latches at the next single-support start)."""

    def __init__(self, initial_left: Foothold, initial_right: Foothold,
                 options: core.SteeringOptions = core.SteeringOptions(), period: float = 1e-3,
                 event_offset: float = 0.0):
        super().__init__()
        require_positive("SteeringFootstepSource.period", period)
        self.options = options
        initial = core.initial_state(initial_left, initial_right)
        self._state = self.DeclareAbstractState(AbstractValue.Make(initial))
        self._command = self.DeclareVectorInputPort("velocity_command", 3)
        self._phase = self.DeclareVectorInputPort("phase", 1)
        self._step = self.DeclareVectorInputPort("step_index", 1)
        self.DeclareAbstractOutputPort(
            "footstep_plan", lambda: AbstractValue.Make(None),
            lambda c, y: y.set_value(self.get_steering_state(c).plan),
            prerequisites_of_calc={self.abstract_state_ticket(self._state)})
        self.DeclarePeriodicUnrestrictedUpdateEvent(period, event_offset, self._update)

    def get_steering_state(self, context) -> core.SteeringState:
        return context.get_abstract_state(self._state).get_value()

    def get_plan(self, context):
        return self.get_steering_state(context).plan

    def _update(self, context, state):
        s = self.get_steering_state(context)
        phase = phase_from_number(self._phase.Eval(context)[0])
        step = int(round(self._step.Eval(context)[0]))
        new = core.update(s, phase, step, self._command.Eval(context), self.options)
        if new is s:
            return EventStatus.DidNothing()
        state.get_mutable_abstract_state(self._state).set_value(new)
        return EventStatus.Succeeded()


def steering_diagram(meshcat: Meshcat, initial_left: Foothold, initial_right: Foothold,
                     options: core.SteeringOptions = core.SteeringOptions(), period: float = 1e-3,
                     ranges=DEFAULT_RANGES):
    """A diagram of the sliders and the steering source: inputs ``phase``, ``step_index``,
    output ``footstep_plan`` (the footstep source of a steered walk). Returns
    ``(diagram, sliders, source)``."""
    builder = DiagramBuilder()
    sliders = builder.AddNamedSystem("velocity_command_sliders", VelocityCommandSliders(meshcat, ranges))
    source = builder.AddNamedSystem("steering_footstep_source", SteeringFootstepSource(
        initial_left, initial_right, options, period))
    builder.Connect(sliders.GetOutputPort("velocity_command"), source.GetInputPort("velocity_command"))
    builder.ExportInput(source.GetInputPort("phase"), "phase")
    builder.ExportInput(source.GetInputPort("step_index"), "step_index")
    builder.ExportOutput(source.GetOutputPort("footstep_plan"), "footstep_plan")
    builder.ExportOutput(sliders.GetOutputPort("stop_clicks"), "stop_clicks")
    diagram = builder.Build()
    diagram.set_name("footstep_source")
    return diagram, sliders, source
