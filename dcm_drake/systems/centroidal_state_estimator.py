"""CoM and DCM of the robot, estimated from the plant's state output only."""

from __future__ import annotations

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import LeafSystem, ValueProducer

from dcm_drake.core.dcm import dcm_from_com


class CentroidalStateEstimator(LeafSystem):
    """Input ``plant_state`` ``[q; v]``. Outputs ``com_position``, ``com_velocity``
    (``CalcCenterOfMassPositionInWorld``, ``CalcCenterOfMassTranslationalVelocityInWorld``
    of the robot instance) and ``dcm`` (eq. 3 with ``b``).

    ``plant`` is the controller's model of the robot (a finalized MultibodyPlant,
    possibly a copy of the simulated one); its context is scratch space, overwritten
    from the input at every evaluation.
    """

    def __init__(self, plant, instance, b: float):
        super().__init__()
        self._plant = plant
        self._instances = [instance]
        self._context = plant.CreateDefaultContext()
        self.b = float(b)
        self._state = self.DeclareVectorInputPort("plant_state", plant.num_positions() + plant.num_velocities())
        self._com_cache = self.DeclareCacheEntry(
            "com", ValueProducer(allocate=lambda: AbstractValue.Make((np.zeros(3), np.zeros(3))), calc=self._calc_com),
            prerequisites_of_calc={self.input_port_ticket(self._state.get_index())})
        self.DeclareVectorOutputPort("com_position", 3, lambda c, y: y.SetFromVector(self._com_cache.Eval(c)[0]))
        self.DeclareVectorOutputPort("com_velocity", 3, lambda c, y: y.SetFromVector(self._com_cache.Eval(c)[1]))
        self.DeclareVectorOutputPort(
            "dcm", 3, lambda c, y: y.SetFromVector(dcm_from_com(*self._com_cache.Eval(c), self.b)))

    def _calc_com(self, context, value):
        self._plant.SetPositionsAndVelocities(self._context, self._state.Eval(context))
        com = self._plant.CalcCenterOfMassPositionInWorld(self._context, self._instances)
        vcom = self._plant.CalcCenterOfMassTranslationalVelocityInWorld(self._context, self._instances)
        value.set_value((com, vcom))
