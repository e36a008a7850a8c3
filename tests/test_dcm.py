"""Section II and V equations against their closed forms and each other."""

import math

import numpy as np
import pytest

from dcm_drake.core import dcm
from dcm_drake.errors import InvalidInputError

DZ, G, M = 0.8, 9.81, 60.0
B = math.sqrt(DZ / G)


def rk4(f, x0, t_end, dt):
    x = np.array(x0, dtype=float)
    t = 0.0
    n = int(round(t_end / dt))
    for _ in range(n):
        k1 = f(t, x)
        k2 = f(t + dt / 2, x + dt / 2 * k1)
        k3 = f(t + dt / 2, x + dt / 2 * k2)
        k4 = f(t + dt, x + dt * k3)
        x = x + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        t += dt
    return x


def test_time_constant():
    assert dcm.dcm_time_constant(0.8, 9.81) == pytest.approx(0.285568, abs=1e-6)
    for bad in (0.0, -0.1, float("nan"), float("inf")):
        with pytest.raises(InvalidInputError, match="delta_z_vrp"):
            dcm.dcm_time_constant(bad)
    with pytest.raises(InvalidInputError, match="g"):
        dcm.dcm_time_constant(0.8, 0.0)


def test_constant_vrp_solution_eq20_matches_integration_of_eq15(rng):
    vrp = rng.normal(size=3)
    xi0 = vrp + rng.normal(scale=0.1, size=3)
    t = 0.7
    closed = vrp + math.exp(t / B) * (xi0 - vrp)  # eq. (20)
    numeric = rk4(lambda _, xi: dcm.dcm_velocity(xi, vrp, B), xi0, t, 1e-4)
    np.testing.assert_allclose(numeric, closed, atol=1e-10)


def test_dcm_com_relations_eq3_eq4(rng):
    x, xd = rng.normal(size=3), rng.normal(size=3)
    xi = dcm.dcm_from_com(x, xd, B)
    np.testing.assert_allclose(xi, x + B * xd)
    np.testing.assert_allclose(dcm.com_velocity_from_dcm(x, xi, B), xd)


def test_vrp_ecmp_eq11_and_eq24(rng):
    e = rng.normal(size=3)
    v = dcm.ecmp_to_vrp(e, DZ)
    np.testing.assert_allclose(v - e, [0, 0, DZ])
    np.testing.assert_allclose(dcm.vrp_to_ecmp(v, DZ), e)
    xi = rng.normal(size=3)
    # (24) inverts (15)
    np.testing.assert_allclose(dcm.vrp_from_dcm(xi, dcm.dcm_velocity(xi, v, B), B), v)


def test_forces_eq17_eq18_sum_to_gravity_plus_external(rng):
    x, e = rng.normal(size=3), rng.normal(size=3)
    f_ext = dcm.external_force_from_ecmp(x, e, M, B)
    f_tot = dcm.total_force_from_vrp(x, dcm.ecmp_to_vrp(e, DZ), M, B)
    np.testing.assert_allclose(f_tot, f_ext + dcm.gravity_force(M, G), atol=1e-9)
    np.testing.assert_allclose(f_ext, M * G / DZ * (x - e), rtol=1e-12)
    # Steady state: x above the eCMP by delta_z_vrp -> F_ext = [0, 0, m g]
    np.testing.assert_allclose(dcm.external_force_from_ecmp(e + [0, 0, DZ], e, M, B), [0, 0, M * G], atol=1e-9)


def test_tracking_law_eq32_gives_eq31(rng):
    k = 3.0
    xi, xi_d, xid_d = rng.normal(size=3), rng.normal(size=3), rng.normal(size=3)
    vrp = dcm.dcm_tracking_vrp(xi, xi_d, xid_d, k, B)
    e_dot = dcm.dcm_velocity(xi, vrp, B) - xid_d
    np.testing.assert_allclose(e_dot, -k * (xi - xi_d), atol=1e-12)


def test_constant_vrp_form_eq35_equals_eq32(rng):
    k = 2.5
    vrp_d, xi, xi_d = rng.normal(size=3), rng.normal(size=3), rng.normal(size=3)
    xid_d = dcm.dcm_velocity(xi_d, vrp_d, B)  # Remark 5
    np.testing.assert_allclose(dcm.dcm_tracking_vrp_constant(vrp_d, xi, xi_d, k, B),
                               dcm.dcm_tracking_vrp(xi, xi_d, xid_d, k, B), atol=1e-12)
    # (35) as printed, (1 + k_xi) b, is dimensionally inconsistent and differs from (32):
    printed = vrp_d + (1 + k) * B * (xi - xi_d)
    assert np.linalg.norm(printed - dcm.dcm_tracking_vrp(xi, xi_d, xid_d, k, B)) > 1e-3


def test_desired_external_force_eq34_and_total_force_eq36(rng):
    k = 2.0
    x, xd = rng.normal(size=3), rng.normal(size=3)
    xi = dcm.dcm_from_com(x, xd, B)
    xi_d, xid_d = rng.normal(size=3), rng.normal(size=3)
    vrp = dcm.dcm_tracking_vrp(xi, xi_d, xid_d, k, B)
    f_ext_d = dcm.desired_external_force(x, vrp, M, DZ, G)
    np.testing.assert_allclose(f_ext_d, dcm.external_force_from_ecmp(x, dcm.vrp_to_ecmp(vrp, DZ), M, B), atol=1e-9)
    f_c = dcm.commanded_total_force(x, xi, xi_d, xid_d, M, k, B)
    np.testing.assert_allclose(f_c, f_ext_d + dcm.gravity_force(M, G), atol=1e-9)
    np.testing.assert_allclose(f_c, dcm.total_force_from_vrp(x, vrp, M, B), atol=1e-9)
    # (5) with F = F_c closes the loop (31)
    xi_dot = -x / B + xi / B + B / M * f_c
    np.testing.assert_allclose(xi_dot - xid_d, -k * (xi - xi_d), atol=1e-9)


def test_functions_carry_autodiff():
    from pydrake.autodiffutils import AutoDiffXd, InitializeAutoDiff, ExtractGradient

    x = InitializeAutoDiff(np.array([0.1, 0.2, 0.8])).reshape(3)
    f = dcm.commanded_total_force(x, x, np.zeros(3), np.zeros(3), M, 2.0, B)
    assert isinstance(f[0], AutoDiffXd)
    grad = ExtractGradient(f)
    # dF/dx for xi_hat = x: m/b^2 (I - I - k b I) = -m k / b I
    np.testing.assert_allclose(grad, -M * 2.0 / B * np.eye(3), rtol=1e-12)
