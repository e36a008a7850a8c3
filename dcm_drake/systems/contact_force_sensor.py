"""Measured contact forces per foot, and contacts of other bodies (falls), from the plant."""

from __future__ import annotations

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.multibody.plant import ContactResults
from pydrake.systems.framework import LeafSystem


class ContactForceSensor(LeafSystem):
    """Input ``contact_results`` (the plant's ``ContactResults``, point contact).
    Outputs ``foot_forces`` (6: the total contact force on the left and the right foot,
    world frame) and ``non_foot_contacts`` (1: how many robot bodies other than the feet
    touch something)."""

    def __init__(self, plant, model):
        super().__init__()
        self._left = model.left_foot.body.index()
        self._right = model.right_foot.body.index()
        self._robot = set(plant.GetBodyIndices(model.instance))
        self._results = self.DeclareAbstractInputPort("contact_results", AbstractValue.Make(ContactResults()))
        self.DeclareVectorOutputPort("foot_forces", 6, self._calc_forces)
        self.DeclareVectorOutputPort("non_foot_contacts", 1, self._calc_others)

    def _calc_forces(self, context, output):
        results = self._results.Eval(context)
        f = np.zeros(6)
        for i in range(results.num_point_pair_contacts()):
            info = results.point_pair_contact_info(i)
            force = info.contact_force()  # on body B, from body A
            for index, sign in ((info.bodyB_index(), 1.0), (info.bodyA_index(), -1.0)):
                if index == self._left:
                    f[:3] += sign * force
                elif index == self._right:
                    f[3:] += sign * force
        output.SetFromVector(f)

    def _calc_others(self, context, output):
        results = self._results.Eval(context)
        touching = set()
        for i in range(results.num_point_pair_contacts()):
            info = results.point_pair_contact_info(i)
            for index in (info.bodyA_index(), info.bodyB_index()):
                if index in self._robot and index not in (self._left, self._right):
                    touching.add(index)
        output.SetAtIndex(0, float(len(touching)))
