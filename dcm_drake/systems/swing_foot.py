"""Swing-foot trajectories as a Drake system (liftoff to touchdown, flat foot)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import LeafSystem, ValueProducer

from dcm_drake.core.footstep_plan import Side
from dcm_drake.core.swing_trajectory import SwingSample, SwingTrajectory
from dcm_drake.core.walking_phases import Phase
from dcm_drake.errors import InvalidInputError, require_finite
from dcm_drake.systems.walking_state_machine import SupportState


@dataclass(frozen=True)
class SwingReference:
    """Desired sole motion of the swing foot ``side`` at the current time."""

    def __deepcopy__(self, memo):
        return self  # immutable: Drake's copies of abstract values may share it


    side: Side
    sample: SwingSample


class SwingFootTrajectory(LeafSystem):
    """Input ``support`` (abstract :class:`SupportState`). Output ``swing_reference``
    (abstract :class:`SwingReference`, ``None`` unless in single support).

    In ``SS_k`` the swing sole moves from where it stood to ``support.swing_target``
    (the current plan's foothold, so an adjusted step is followed at once) over the
    single-support duration: :class:`~dcm_drake.core.swing_trajectory.SwingTrajectory`
    (lifted ``clearance`` above the higher foothold, carried, set down with zero velocity
    and acceleration, the foot kept flat, yaw interpolated). It is also lifted above the
    highest ground under the path: from ``terrain`` (a :class:`~dcm_drake.core.terrain.Terrain`)
    when given, otherwise the stance foot's height (the tread it stands on). The
    trajectory is rebuilt only when ``support`` changes (a Drake cache entry).
    """

    def __init__(self, clearance: float = 0.06, travel: tuple[float, float] = (0.15, 0.80), terrain=None,
                 foot_length: float = 0.22):
        super().__init__()
        self.terrain = terrain
        self.foot_margin = 0.5 * float(foot_length) + 0.02
        require_finite("SwingFootTrajectory.clearance", clearance)
        if clearance < 0:
            raise InvalidInputError("SwingFootTrajectory.clearance", "must be >= 0 m", clearance)
        self.clearance = float(clearance)
        self.travel = (float(travel[0]), float(travel[1]))
        self._support = self.DeclareAbstractInputPort("support", AbstractValue.Make(None))
        self._trajectory = self.DeclareCacheEntry(
            "swing_trajectory", ValueProducer(allocate=lambda: AbstractValue.Make(None), calc=self._calc_trajectory),
            prerequisites_of_calc={self.input_port_ticket(self._support.get_index())})
        self.DeclareAbstractOutputPort("swing_reference", lambda: AbstractValue.Make(None), self._calc_reference)
        self.DeclareVectorOutputPort("swing_position_desired", 4, self._calc_position)

    def _calc_position(self, context, output):
        """``[x, y, z, side]`` of the desired swing sole (side +1 left, -1 right; 0 and NaN
        position when no foot swings), for logs and plots."""
        ref = self.GetOutputPort("swing_reference").Eval(context)
        if ref is None:
            output.SetFromVector([np.nan, np.nan, np.nan, 0.0])
        else:
            output.SetFromVector([*ref.sample.position, ref.side.sign])

    def _calc_trajectory(self, context, value):
        support: SupportState = self._support.Eval(context)
        if support.phase is not Phase.SINGLE_SUPPORT:
            value.set_value(None)
            return
        start = support.foot(support.swing_side)
        target = support.swing_target
        if self.terrain is not None:
            obstacle = self.terrain.max_height_along(start.position, target.position, self.foot_margin)
        else:
            obstacle = support.stance_foot.position[2]
        value.set_value((support.swing_side, SwingTrajectory(
            start.position, target.position, start.yaw, target.yaw, support.phase_start, support.phase_duration,
            self.clearance, self.travel[0], obstacle, travel_end=self.travel[1])))

    def _calc_reference(self, context, output):
        trajectory = self._trajectory.Eval(context)
        if trajectory is None:
            output.set_value(None)
            return
        side, swing = trajectory
        output.set_value(SwingReference(side, swing.evaluate(context.get_time())))
