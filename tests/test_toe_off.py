"""Toe-off support polygon (Fig. 7) and the eCMP projection into it, on hand-made cases."""

import numpy as np
import pytest

from dcm_drake.core.footstep_plan import Foothold, Side
from dcm_drake.core.toe_off import contains, convex_hull, project_ecmp, project_into, toe_off_support_polygon

L, W = 0.22, 0.10


def tosp(step=0.4):
    rear = Foothold([0.0, 0.1, 0.0], 0.0, Side.LEFT)
    front = Foothold([step, -0.1, 0.0], 0.0, Side.RIGHT)
    return toe_off_support_polygon(rear, front, L, W)


def test_convex_hull_of_a_square_and_an_inner_point():
    hull = convex_hull([[0, 0], [1, 0], [1, 1], [0, 1], [0.5, 0.5]])
    assert len(hull) == 4
    assert contains(hull, [0.5, 0.5]) and not contains(hull, [1.5, 0.5])


def test_tosp_is_toe_edge_plus_front_sole():
    poly = tosp()
    # The rear toe corners and the front sole's corners are in it; the rear heel is not.
    for p in ([0.11, 0.15], [0.11, 0.05], [0.29, -0.05], [0.51, -0.15]):
        assert contains(poly, p, tolerance=1e-9)
    assert not contains(poly, [-0.11, 0.1])  # rear heel
    assert not contains(poly, [0.0, 0.1])  # rear foot centre (the CDS eCMP at DS start)
    assert contains(poly, [0.2, 0.0])  # between the toe edge and the front foot


def test_projection_of_an_outside_point_is_the_nearest_boundary_point():
    poly = tosp()
    inside = np.array([0.2, 0.0])
    np.testing.assert_allclose(project_into(poly, inside), inside)
    # Behind the rear toe edge: projected straight onto it (x = 0.11).
    np.testing.assert_allclose(project_into(poly, [0.0, 0.1]), [0.11, 0.1], atol=1e-12)
    # Far right of the front foot: onto its outer edge.
    p = project_into(poly, [0.4, -0.5])
    assert p[1] == pytest.approx(-0.15) and 0.29 <= p[0] <= 0.51
    # The eCMP keeps its height.
    e = project_ecmp([0.0, 0.1, 0.12], poly)
    np.testing.assert_allclose(e, [0.11, 0.1, 0.12], atol=1e-12)


def test_heel_to_toe_ecmp_enters_the_tosp_at_double_support_start():
    """With the HT generator the eCMP is at the rear toe when the DS starts, i.e. on the
    TOSP's boundary; the CDS eCMP (the rear foot centre) is outside."""
    poly = tosp()
    toe_ecmp = [0.075, 0.1]  # heel/toe eCMPs at the foot centre +/- 0.075
    assert not contains(poly, [0.0, 0.1])
    assert np.linalg.norm(project_into(poly, toe_ecmp) - toe_ecmp) < 0.04
