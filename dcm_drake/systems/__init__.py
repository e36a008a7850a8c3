"""Drake ``LeafSystem`` shells around :mod:`dcm_drake.core`: they own ports and state
and call the core for the math."""

from pydrake.autodiffutils import AutoDiffXd as _AutoDiffXd

SCALARS = [float, _AutoDiffXd]
"""Scalar types of the template systems (``float`` and ``AutoDiffXd``, for ``Linearize``).
Symbolic is left out on purpose: Drake's sparsity analysis would then evaluate them."""
