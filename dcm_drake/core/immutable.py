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
