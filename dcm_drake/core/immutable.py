"""Immutable values that Drake may share instead of copying."""

from __future__ import annotations


def _same(self, memo):
    return self


def shared_on_copy(cls):
    """Class decorator for a frozen (never modified) value: ``copy.deepcopy`` returns the
    value itself. Drake deep-copies abstract values (outputs, state, before every
    unrestricted update); for an immutable value a copy is pure cost."""
    cls.__deepcopy__ = _same
    return cls


def identical(a, b) -> bool:
    """``a`` and ``b`` hold the same numbers bit for bit (same shape and dtype; NaN equals
    NaN, -0.0 differs from 0.0): a cheap test that a stored value did not change
    (``numpy.array_equal`` costs about ten times as much on the short vectors of a tick)."""
    return a.shape == b.shape and a.dtype == b.dtype and a.tobytes() == b.tobytes()
