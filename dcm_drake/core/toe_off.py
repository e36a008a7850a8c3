"""Toe-off during double support (Section IV-B, Fig. 7): pure numpy.

When the rear foot rotates about its toe edge, the support polygon shrinks to the
toe-off support polygon (TOSP): the convex hull of the rear foot's toe edge and the
front foot's sole. The DCM reference assumes the eCMP at the CoP, so a commanded eCMP
outside the TOSP is projected into it (the discontinuity the paper describes).
Toe-off starts when the nominal eCMP enters the TOSP (early with the heel-to-toe
generator, whose eCMP reaches the rear toe at the start of the double support), or
when the rear knee nears its stretched limit.
"""

from __future__ import annotations

import numpy as np

from dcm_drake.core.footstep_plan import Foothold
from dcm_drake.core.sole import sole_corners


def _cross(a, b) -> float:
    """z of the cross product of 2-D vectors."""
    return float(a[0] * b[1] - a[1] * b[0])


def convex_hull(points) -> np.ndarray:
    """Counter-clockwise convex hull of 2-D points (Andrew's monotone chain)."""
    pts = sorted({(float(x), float(y)) for x, y in np.asarray(points, dtype=float)[:, :2]})
    if len(pts) <= 2:
        return np.array(pts)

    def half(seq):
        out = []
        for p in seq:
            while len(out) >= 2 and _cross(np.subtract(out[-1], out[-2]), np.subtract(p, out[-2])) <= 0:
                out.pop()
            out.append(p)
        return out

    lower, upper = half(pts), half(reversed(pts))
    return np.array(lower[:-1] + upper[:-1])


def toe_off_support_polygon(rear: Foothold, front: Foothold, length: float, width: float) -> np.ndarray:
    """Fig. 7: the hull of the rear foot's toe edge and the front sole (counter-clockwise)."""
    toe = sole_corners(rear, length, width)[[0, 3]]  # toe-left, toe-right
    return convex_hull(np.vstack([toe, sole_corners(front, length, width)]))


def contains(polygon: np.ndarray, point, tolerance: float = 1e-12) -> bool:
    """Whether the 2-D ``point`` lies in the counter-clockwise convex ``polygon``."""
    p = np.asarray(point, dtype=float)[:2]
    n = len(polygon)
    for i in range(n):
        a, b = polygon[i], polygon[(i + 1) % n]
        if _cross(b - a, p - a) < -tolerance:
            return False
    return True


def project_into(polygon: np.ndarray, point) -> np.ndarray:
    """The point of the convex ``polygon`` nearest to ``point`` (2-D; ``point`` itself if inside)."""
    p = np.asarray(point, dtype=float)[:2]
    if contains(polygon, p):
        return p.copy()
    best, best_d = None, np.inf
    n = len(polygon)
    for i in range(n):
        a, b = polygon[i], polygon[(i + 1) % n]
        d = b - a
        t = min(1.0, max(0.0, float((p - a) @ d / (d @ d))))
        q = a + t * d
        dist = float(np.linalg.norm(p - q))
        if dist < best_d:
            best, best_d = q, dist
    return best


def project_ecmp(ecmp, polygon: np.ndarray, contact_shift=None) -> np.ndarray:
    """The commanded eCMP with its horizontal position projected into the TOSP (height kept).

    ``contact_shift``: where the feet's eCMP lies relative to ``ecmp`` when a known external
    force ``f`` is among the forces the eCMP encodes (eq. 10: ``+ b^2 f / m``,
    :func:`dcm_drake.core.external_wrench.contact_ecmp`): the feet's eCMP is what must lie
    in the TOSP, so it is projected and the shift taken off again."""
    e = np.array(ecmp, dtype=float)
    if contact_shift is None:
        e[:2] = project_into(polygon, e[:2])
        return e
    d = np.asarray(contact_shift, dtype=float)[:2]
    e[:2] = project_into(polygon, e[:2] + d) - d
    return e
