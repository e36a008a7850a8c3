"""The three DCM trajectory generators, selectable by name: ``disc``, ``cds``, ``ht``."""

from __future__ import annotations

from dcm_drake.core.dcm import GRAVITY
from dcm_drake.core.generators.base import DcmGenerator, StepReferences
from dcm_drake.core.generators.continuous_double_support import ContinuousDoubleSupportGenerator
from dcm_drake.core.generators.discontinuous import DiscontinuousGenerator
from dcm_drake.core.generators.heel_to_toe import HeelToToeGenerator
from dcm_drake.errors import InvalidInputError

GENERATORS = {
    "disc": DiscontinuousGenerator,
    "cds": ContinuousDoubleSupportGenerator,
    "ht": HeelToToeGenerator,
}


def make_generator(name: str, delta_z_vrp: float, g: float = GRAVITY, vrp_shift=None) -> DcmGenerator:
    """The generator called ``name`` (``disc``, ``cds`` or ``ht``); ``vrp_shift``: every
    VRP waypoint moved by it (a sustained known force, eq. 10)."""
    if name not in GENERATORS:
        raise InvalidInputError("generator", f"must be one of {sorted(GENERATORS)}", name)
    return GENERATORS[name](delta_z_vrp, g, vrp_shift)


__all__ = ["DcmGenerator", "StepReferences", "GENERATORS", "make_generator",
           "DiscontinuousGenerator", "ContinuousDoubleSupportGenerator", "HeelToToeGenerator"]
