"""The perturbations of Section VI (each its own system).

- constant unknown external force (41): Drake's ``ConstantVectorSource`` + ``Adder``
  (see :mod:`dcm_drake.builders.reduced_model`), or
  :class:`~dcm_drake.systems.pushes.ForceWindows` for forces that act during time windows;
- CoM measurement offset (37), (38): Drake's ``ConstantVectorSource`` + ``Adder``
  (:func:`dcm_drake.builders.add_offset`);
- mass estimate ``(1 + d_m) m`` (49): :func:`estimated_mass`, the controller's parameter;
- first-order force lag (44): :func:`force_lag` (Drake's ``FirstOrderLowPassFilter``) and
  :class:`~dcm_drake.systems.sampled_force_lag.SampledForceLag` (its exact discretization,
  for discrete diagrams).
"""

from __future__ import annotations

from pydrake.systems.primitives import FirstOrderLowPassFilter

from dcm_drake.errors import InvalidInputError, require_finite, require_positive


def estimated_mass(mass: float, d_m: float) -> float:
    """Eq. (49): ``m_hat = (1 + d_m) m``; ``d_m > -1`` (a positive estimate)."""
    require_finite("d_m", d_m)
    if not d_m > -1.0:
        raise InvalidInputError("d_m", "must be > -1 (the estimated mass must be positive)", d_m)
    return (1.0 + d_m) * mass


def force_lag(k_f: float) -> FirstOrderLowPassFilter:
    """Eq. (44) ``F_dot = -k_f (F - F_c)``: Drake's ``FirstOrderLowPassFilter`` with the time
    constant ``1 / k_f`` on the 3 force components (input: the command ``F_c``, output: its
    continuous state ``F``; zero by default). It converts to AutoDiff (for ``Linearize``)."""
    return FirstOrderLowPassFilter(1.0 / require_positive("force_lag.k_f", k_f), 3)
