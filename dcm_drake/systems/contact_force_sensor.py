"""Measured contact forces per foot, and contacts of other bodies (falls), from the plant."""

from __future__ import annotations

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.multibody.plant import ContactResults
from pydrake.systems.framework import LeafSystem, ValueProducer


class ContactForceSensor(LeafSystem):
    """Input ``contact_results`` (the plant's ``ContactResults``, point contact).
    Outputs ``foot_forces`` (6: the total contact force on the left and the right foot,
    world frame) and ``non_foot_contacts`` (1: how many robot bodies other than the feet
    touch something)."""

    def __init__(self, plant, model):
        super().__init__()
        # Plain ints: comparing Drake's BodyIndex objects costs a Python call each.
        self._left = int(model.left_foot.body.index())
        self._right = int(model.right_foot.body.index())
        self._robot = {int(i) for i in plant.GetBodyIndices(model.instance)}
        self._results = self.DeclareAbstractInputPort("contact_results", AbstractValue.Make(ContactResults()))
        self._sums = self.DeclareCacheEntry(
            "contact_sums", ValueProducer(allocate=lambda: AbstractValue.Make(np.zeros(7)), calc=self._calc_sums),
            prerequisites_of_calc={self.input_port_ticket(self._results.get_index())})
        self.DeclareVectorOutputPort("foot_forces", 6, lambda c, y: y.SetFromVector(self._sums.Eval(c)[:6]))
        self.DeclareVectorOutputPort("non_foot_contacts", 1, lambda c, y: y.SetAtIndex(0, self._sums.Eval(c)[6]))

    def _calc_sums(self, context, value):
        """Forces on the feet (6) and the number of other robot bodies in contact (1), summed
        in Python floats (a pair's force is one Eigen-to-list conversion)."""
        results = self._results.Eval(context)
        lx = ly = lz = rx = ry = rz = 0.0
        touching = set()
        left, right, robot = self._left, self._right, self._robot
        for i in range(results.num_point_pair_contacts()):
            info = results.point_pair_contact_info(i)
            fx, fy, fz = info.contact_force().tolist()  # on body B, from body A
            for index, sign in ((int(info.bodyB_index()), 1.0), (int(info.bodyA_index()), -1.0)):
                if index == left:
                    lx += sign * fx
                    ly += sign * fy
                    lz += sign * fz
                elif index == right:
                    rx += sign * fx
                    ry += sign * fy
                    rz += sign * fz
                elif index in robot:
                    touching.add(index)
        value.set_value(np.array([lx, ly, lz, rx, ry, rz, float(len(touching))]))
