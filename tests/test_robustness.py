"""Section VI: the closed forms (33), (40), (43), (45)-(52) against their matrices, and
Drake's Linearize / Simulator of the reduced loop against the closed forms."""

import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from dcm_drake.core import dcm
from dcm_drake.core import robustness as closed
from dcm_drake.core.bisection import BracketError, bisect, expand_upper
from dcm_drake.errors import InvalidInputError
from dcm_drake.experiments import robustness as exp
from dcm_drake.formats import strict_json

ROOT = Path(__file__).resolve().parents[1]
B = math.sqrt(0.8 / 9.81)
M = 60.0
GAINS = (2.0, 5.0)


def eig(A):
    return np.linalg.eigvals(A)


# --------------------------------------------------------------------------- closed forms
def loop_matrix(k_xi, b):
    """The nominal closed loop's 6x6 matrix in ``[x, xi]`` built column by column from the
    equations it is made of: the CoM follows the DCM, (4) ``x_dot = (xi - x) / b``; the DCM
    obeys (15) ``xi_dot = (xi - r_vrp) / b`` with the VRP of the tracking law (32) for a
    constant reference. The loop is linear and the reference enters only through a
    constant, so column ``j`` is ``f(e_j) - f(0)``."""
    xi_d = np.array([0.1, -0.05, 0.8])

    def f(z):
        x, xi = z[:3], z[3:]
        vrp = dcm.dcm_tracking_vrp(xi, xi_d, np.zeros(3), k_xi, b)
        return np.concatenate([dcm.com_velocity_from_dcm(x, xi, b), dcm.dcm_velocity(xi, vrp, b)])

    f0 = f(np.zeros(6))
    return np.column_stack([f(e) - f0 for e in np.eye(6)])


@pytest.mark.parametrize("k", [0.3, 1.0, 2.0, 5.0, 10.0, 40.0])
def test_nominal_eigenvalues_are_those_of_the_loop_built_from_4_15_32(k):
    A = loop_matrix(k, B)
    np.testing.assert_allclose(A, closed.nominal_matrix(k, B), rtol=1e-12, atol=1e-12 * np.abs(A).max())
    assert exp.match_eigenvalues(eig(A), closed.nominal_eigenvalues(k, B)) < 1e-12 * np.abs(eig(A)).max()


@pytest.mark.parametrize("k", [0.3, 1.0, 2.0, 5.0, 10.0, 40.0])
@pytest.mark.parametrize("k_f_scale", [0.2, 1.0, 3.0, 30.0])
def test_force_lag_polynomial_roots_are_the_eigenvalues_of_matrix_45(k, k_f_scale):
    k_f = k_f_scale * closed.kf_crit_stab(k, B)
    A = closed.force_lag_matrix(k, B, k_f, M)
    assert exp.match_eigenvalues(eig(A), closed.force_lag_eigenvalues(k, B, k_f)) < 1e-6 * np.abs(eig(A)).max()
    np.testing.assert_allclose(np.poly(A[::3, ::3]), closed.force_lag_characteristic_polynomial(k, B, k_f),
                               rtol=1e-9, atol=1e-9)


@pytest.mark.parametrize("k", [0.3, 1.0, 2.0, 3.0, 5.0, 10.0, 40.0])
def test_kf_crit_stab_eq46_is_the_stability_boundary_of_matrix_45(k):
    kc = closed.kf_crit_stab(k, B)
    assert abs(eig(closed.force_lag_matrix(k, B, kc, M)).real.max()) < 1e-9 * kc
    assert eig(closed.force_lag_matrix(k, B, kc * (1 - 1e-6), M)).real.max() > 0
    assert eig(closed.force_lag_matrix(k, B, kc * (1 + 1e-6), M)).real.max() < 0
    assert kc < 1 / B  # Remark 6
    assert closed.k_xi_max_stable(kc, B) == pytest.approx(k, rel=1e-12)


def kf_double_root(k_xi, b):
    """``k_f`` at which the per-axis characteristic polynomial of (45),
    ``p(s) = s^3 + k_f s^2 + k_f c s + k_f k_xi / b`` (``c = k_xi + 1/b``), has a double
    root, derived without the discriminant: ``p = (s - s0)^2 (s - s1)`` gives
    ``k_f = -(2 s0 + s1)``, ``k_f c = s0^2 + 2 s0 s1``, ``k_f k_xi / b = -s0^2 s1``;
    eliminating ``s1`` and ``k_f``: ``s0^2 + 2 c s0 + 3 k_xi / b = 0`` and
    ``k_f = -3 s0^2 / (c + 2 s0)``. With ``r = sqrt(c^2 - 3 k_xi / b)`` (> 0 for every gain)
    only ``s0 = -c - r`` gives ``k_f > 0``: ``k_f = 3 (c + r)^2 / (c + 2 r)``, at the double
    root ``s0``. Regular at ``k_xi b = 1``, where (47) is 0/0. Returns ``(k_f, s0)``."""
    c = k_xi + 1.0 / b
    r = math.sqrt(c * c - 3.0 * k_xi / b)
    return 3.0 * (c + r) ** 2 / (c + 2.0 * r), -c - r


def axis_eigenvalues(A):
    """Eigenvalues of one axis of a 3-D matrix stacked per quantity (x, y, z decouple)."""
    return np.linalg.eigvals(A[::3, ::3])


@pytest.mark.parametrize("k", [0.3, 1.0, 2.0, 3.0, 5.0, 10.0, 40.0])
def test_kf_crit_imag_eq47_is_the_double_eigenvalue_of_matrix_45(k):
    kc = closed.kf_crit_imag(k, B)
    expected, s0 = kf_double_root(k, B)
    assert kc == pytest.approx(expected, rel=1e-12)
    assert closed.kf_crit_imag_printed(k, B) == pytest.approx(expected, rel=1e-12)  # (47) as printed is right
    assert kc > closed.kf_crit_stab(k, B)
    # (45) at k_f = k_f,crit,imag has the double eigenvalue s0 (split by ~sqrt(eps) |s0| numerically) ...
    ev = axis_eigenvalues(closed.force_lag_matrix(k, B, kc, M))
    assert np.sort(np.abs(ev - s0))[1] < 1e-6 * abs(s0)
    # ... a complex pair just below it, three distinct real eigenvalues just above it.
    below = axis_eigenvalues(closed.force_lag_matrix(k, B, kc * (1 - 1e-6), M))
    above = axis_eigenvalues(closed.force_lag_matrix(k, B, kc * (1 + 1e-6), M))
    assert np.abs(below.imag).max() > 0.1 * math.sqrt(1e-6) * abs(s0)
    assert np.all(above.imag == 0.0)


def cubic_discriminant(a, b, c, d):
    """The discriminant of ``a s^3 + b s^2 + c s + d`` (the textbook formula)."""
    return 18 * a * b * c * d - 4 * b ** 3 * d + b ** 2 * c ** 2 - 4 * a * c ** 3 - 27 * a ** 2 * d ** 2


@pytest.mark.parametrize("k", [0.3, 1.0, 3.0, 10.0])
@pytest.mark.parametrize("k_f_scale", [0.2, 0.9, 1.1, 30.0])
def test_discriminant_behind_eq47_48_is_that_of_the_characteristic_polynomial_of_45(k, k_f_scale):
    """The discriminant of (45)'s characteristic polynomial (from the matrix, numerically) in
    ``sigma = b s``: ``Delta_sigma = b^6 Delta_s``; its sign tells complex eigenvalues apart."""
    k_f = k_f_scale * closed.kf_crit_imag(k, B)
    A = closed.force_lag_matrix(k, B, k_f, M)
    delta_s = cubic_discriminant(*np.poly(A[::3, ::3]))
    assert closed.force_lag_discriminant(k, B, k_f) == pytest.approx(B ** 6 * delta_s, rel=1e-8)
    assert (delta_s < 0) == (np.abs(axis_eigenvalues(A).imag).max() > 0) == (k_f_scale < 1)


def test_kf_crit_imag_is_continuous_through_unit_gain():
    """Around ``k_xi b = 1``, where (47) as printed is 0/0, the value is the double root of
    the characteristic polynomial (derived here) and tends to its limit 27 / (4 b)."""
    with pytest.raises(InvalidInputError, match="k_xi"):  # the formula as printed: 0/0
        closed.kf_crit_imag_printed(1.0 / B, B)
    limit = 27.0 / (4.0 * B)
    assert kf_double_root(1.0 / B, B)[0] == pytest.approx(limit, rel=1e-14)  # the limit, from the double root
    for eps in (1e-11, 1e-8, 1e-5):
        for s in (-1, 1):
            k = (1 + s * eps) / B
            assert closed.kf_crit_imag(k, B) == pytest.approx(kf_double_root(k, B)[0], rel=1e-13)
            assert closed.kf_crit_imag(k, B) == pytest.approx(limit, rel=3 * eps + 1e-14)
            assert closed.force_lag_discriminant(k, B, closed.kf_crit_imag(k, B)) == pytest.approx(0, abs=1e-8)
    # Evaluated as printed, (47) cancels near d = 1 (relative error ~ eps / (1 - d)^2).
    assert abs(closed.kf_crit_imag_printed((1 + 1e-6) / B, B) / closed.kf_crit_imag((1 + 1e-6) / B, B) - 1) > 1e-6


@pytest.mark.parametrize("b", [B, 0.1, 0.5, 1.0])
def test_kf_crit_imag_at_unit_gain_is_its_limit(b):
    """At ``k_xi b = 1`` exactly (and within the old 1e-12 refusal band) the value is the
    closed-form limit 27 / (4 b) (derived in the test from the double root of the
    characteristic polynomial), and it joins the values just either side."""
    limit = 27.0 / (4.0 * b)
    assert closed.kf_crit_imag(1.0 / b, b) == pytest.approx(limit, rel=1e-14)
    assert closed.kf_crit_imag(1.0 / b, b) == pytest.approx(kf_double_root(1.0 / b, b)[0], rel=1e-13)
    for eps in (1e-15, 1e-13, 1e-12, 1e-9):
        for s in (-1, 1):
            k = (1 + s * eps) / b
            assert closed.kf_crit_imag(k, b) == pytest.approx(limit, rel=3 * eps + 1e-14)
            assert closed.kf_crit_imag(k, b) == pytest.approx(kf_double_root(k, b)[0], rel=1e-13)


@pytest.mark.parametrize("k", [0.3, 1.0, 2.0, 5.0, 10.0])
@pytest.mark.parametrize("d_m", [-0.9, -0.5, -0.2, -0.05, 0.0, 0.3, 1.5])
def test_eq51_are_the_eigenvalues_of_matrix_50(k, d_m):
    A = closed.mass_error_matrix(k, B, d_m)
    assert exp.match_eigenvalues(eig(A), closed.mass_error_eigenvalues(k, B, d_m)) < 1e-6
    if d_m == 0.0:
        np.testing.assert_array_equal(A, closed.nominal_matrix(k, B))


@pytest.mark.parametrize("k", [0.3, 1.0, 2.0, 5.0, 10.0])
def test_dm_crit_imag_eq52_is_the_double_eigenvalue_of_eq51(k):
    dc = closed.dm_crit_imag(k, B)
    assert -1.0 < dc <= 0.0
    # the eigenvalues of the matrix (50), not the closed form (51): complex below, real above
    assert np.abs(axis_eigenvalues(closed.mass_error_matrix(k, B, dc - 1e-6)).imag).max() > 1e-4
    assert np.all(axis_eigenvalues(closed.mass_error_matrix(k, B, dc + 1e-6)).imag == 0)
    assert closed.dm_crit_imag(1.0 / B, B) == pytest.approx(0.0, abs=1e-15)  # maximum at k_xi = 1/b


def test_stationary_errors_40_43_are_the_steady_states_of_39_42(rng):
    k, dx, dxd, df = 3.0, rng.normal(size=3), rng.normal(size=3), rng.normal(size=3) * 20
    xi_d = rng.normal(size=3)
    A = closed.nominal_matrix(k, B)
    I, O = np.eye(3), np.zeros((3, 3))
    feed = np.block([[O, O], [k * I, I]]) @ np.r_[xi_d, np.zeros(3)]
    # (39): CoM error input matrix [[0, 0], [-k I, -(k b + 1) I]]
    z = np.linalg.solve(A, -(feed + np.block([[O, O], [-k * I, -(k * B + 1) * I]]) @ np.r_[dx, dxd]))
    np.testing.assert_allclose(z[3:] - xi_d, closed.stationary_error_com_offset(dx, k, B, dxd), atol=1e-12)
    # (42): force input matrix [0; b/m I]
    z = np.linalg.solve(A, -(feed + np.r_[np.zeros(3), B / M * df]))
    np.testing.assert_allclose(z[3:] - xi_d, closed.stationary_error_force(df, M, k, B), atol=1e-12)


def test_closed_forms_reject_bad_input():
    for bad in (0.0, -1.0, math.nan):
        with pytest.raises(InvalidInputError, match="k_xi"):
            closed.kf_crit_stab(bad, B)
        with pytest.raises(InvalidInputError, match="b"):
            closed.dm_crit_imag(2.0, bad)
        with pytest.raises(InvalidInputError, match="k_f"):
            closed.force_lag_matrix(2.0, B, bad, M)
    with pytest.raises(InvalidInputError, match="d_m"):
        closed.stationary_error_gravity_compensation(-1.0, 2.0, B)


# --------------------------------------------------------------------------- Drake
@pytest.fixture(scope="module", params=GAINS, ids=lambda k: f"k_xi={k:g}")
def case(request):
    return exp.run_case(request.param, diagnostics=False)


def test_linearized_nominal_loop_has_the_eigenvalues_of_33(case):
    k = case.k_xi
    assert exp.match_eigenvalues(case.eig_nominal, closed.nominal_eigenvalues(k, B)) < 1e-8
    lin = exp.linearize_loop(k)
    np.testing.assert_allclose(lin.A_paper, closed.nominal_matrix(k, B), atol=1e-9)


def test_linearized_force_lag_loop_is_45(case):
    k = case.k_xi
    for k_f in (0.5, 7.0, 60.0):
        lin = exp.linearize_loop(k, k_f=k_f)
        A = closed.force_lag_matrix(k, B, k_f, M)
        np.testing.assert_allclose(lin.A_paper, A, rtol=1e-12, atol=1e-9 * np.abs(A).max())
        assert exp.match_eigenvalues(lin.eigenvalues, closed.force_lag_eigenvalues(k, B, k_f)) < 1e-6


def test_bisected_kf_crit_stab_and_imag_match_46_47(case):
    k = case.k_xi
    # The bracket is 1e-12 wide; the imaginary-part threshold moves k_f,crit,imag by ~2e-12
    # (experiments.robustness docstring; measured 1.7e-12, 1.9e-12).
    assert case.kf_crit_stab.value == pytest.approx(closed.kf_crit_stab(k, B), rel=1e-11)
    assert case.kf_crit_imag.value == pytest.approx(closed.kf_crit_imag(k, B), rel=1e-10)
    for bis in (case.kf_crit_stab, case.kf_crit_imag):
        assert bis.hi / bis.lo - 1 < 1e-9  # the bracket is far tighter than the tolerance


def test_imaginary_part_test_separates_the_two_sides_of_kf_crit_imag(case):
    k = case.k_xi
    kc = closed.kf_crit_imag(k, B)
    assert exp.has_imaginary_parts(exp.linearize_loop(k, k_f=kc * (1 - 1e-7)).eigenvalues)
    assert not exp.has_imaginary_parts(exp.linearize_loop(k, k_f=kc * (1 + 1e-9)).eigenvalues)
    assert not exp.has_imaginary_parts(exp.linearize_loop(k, k_f=kc).eigenvalues)  # the split double eigenvalue


def test_linearized_mass_error_loop_is_50_with_eigenvalues_51(case):
    k = case.k_xi
    for d_m in (-0.6, -0.2, case.dm_crit_imag.value, 0.4):
        lin = exp.linearize_loop(k, d_m=d_m)
        np.testing.assert_allclose(lin.A_paper, closed.mass_error_matrix(k, B, d_m), atol=1e-9)
        tol = 1e-8 if abs(d_m - case.dm_crit_imag.value) > 1e-3 else 1e-6  # sqrt(eps) split at the double one
        assert exp.match_eigenvalues(lin.eigenvalues, closed.mass_error_eigenvalues(k, B, d_m)) < tol


def test_bisected_dm_crit_imag_matches_52(case):
    # the threshold's shift tau^2 / alpha is <= 4e-10 of d_m,crit,imag (measured 2.8e-11, 7.0e-11)
    assert case.dm_crit_imag.value == pytest.approx(closed.dm_crit_imag(case.k_xi, B), rel=1e-9)


def test_simulated_stationary_errors_match_40_43(case):
    k = case.k_xi
    # Simulated for 25 slowest time constants: the transient is e^-25 ~ 1e-11 of the error (cm),
    # the integrator's accuracy 1e-9 relative (measured differences <= 7e-13 m).
    np.testing.assert_allclose(case.error_com_offset, -np.asarray(exp.COM_OFFSET), atol=1e-11)
    np.testing.assert_allclose(case.error_force, B * np.asarray(exp.FORCE) / (M * k), atol=1e-11)
    np.testing.assert_allclose(case.error_force, closed.stationary_error_force(exp.FORCE, M, k, B), atol=1e-11)
    # Not settled yet after one DCM time constant: the simulation is not a copy of the formula.
    early = exp.simulate_dcm_error(k, force=exp.FORCE, t_end=1.0 / k)
    assert np.abs(early - case.error_force).max() > 0.3 * np.abs(case.error_force).max()


def test_imaginary_threshold_ignores_rounding_but_not_real_oscillation():
    # A triple real eigenvalue returned as an eps-sized complex pair (seen from LAPACK at d_m = 1)
    assert not exp.has_imaginary_parts([-1.469 + 1.1e-15j, -1.469 - 1.1e-15j, -1.469, -9.53, -9.53, -9.53])
    assert not exp.has_imaginary_parts([-3.0 + 4e-8j * 3, -3.0 - 4e-8j * 3, -9.0])  # sqrt(eps) split
    assert exp.has_imaginary_parts([-3.0 + 1e-4j, -3.0 - 1e-4j, -9.0])
    assert exp.IMAG_THRESHOLD == pytest.approx(1.49e-6, rel=1e-2)


def test_bisection_rejects_a_bad_bracket():
    """A bracket that does not bracket is the search's own error (BracketError), not bad
    input (InvalidInputError: exit 2)."""
    for lo, hi, end in ((2.0, 3.0, "lo"), (0.1, 0.5, "hi")):
        with pytest.raises(BracketError, match=end) as info:
            bisect(lambda x: x < 1.0, lo, hi, geometric=True, rel_tol=1e-12)
        assert not isinstance(info.value, InvalidInputError)
    with pytest.raises(BracketError, match="no upper end"):
        expand_upper(lambda x: True, 1.0)
    assert bisect(lambda x: x < math.pi, 0.1, 10.0, geometric=True, rel_tol=1e-12).value == pytest.approx(
        math.pi, rel=1e-11)


@pytest.mark.parametrize("geometric", [False, True])
def test_bisection_stops_at_its_tolerances(geometric):
    root = math.sqrt(2.0)
    b = bisect(lambda x: x * x < 2.0, 0.5, 3.0, geometric=geometric, rel_tol=1e-9)
    assert b.lo < root <= b.hi and b.hi - b.lo <= 1e-9 * b.hi
    b = bisect(lambda x: x * x < 2.0, 0.5, 3.0, geometric=geometric, abs_tol=1e-3)
    assert b.lo < root <= b.hi and b.hi - b.lo <= 1e-3
    if not geometric:  # each halving halves the width
        assert b.evaluations == 2 + math.ceil(math.log2(2.5 / 1e-3))
    b = bisect(lambda x: x * x < 2.0, 0.5, 3.0, max_iter=10, check_ends=False)
    assert b.evaluations == 10 and b.hi - b.lo == pytest.approx(2.5 / 2 ** 10, rel=1e-12)


def test_cli_writes_json_and_figures(tmp_path):
    """``dcm-walk robustness --k-xi 2 --out DIR --plots DIR`` (the product's command)."""
    out = tmp_path / "robustness"
    r = subprocess.run([sys.executable, "-m", "dcm_drake.cli", "robustness", "--k-xi", "2", "--out", str(out),
                        "--plots", str(out)], capture_output=True, text=True, timeout=300, cwd=ROOT)
    assert r.returncode == 0, r.stderr
    assert "k_f,crit,imag (47)" in r.stdout and "e_xi,stat force (43)" in r.stdout
    data = strict_json.loads((out / "robustness.json").read_text())
    assert set(data) == {"b", "delta_z_vrp", "mass", "cases"}
    assert data["b"] == pytest.approx(0.2856, abs=1e-4) and data["delta_z_vrp"] == 0.8 and data["mass"] == 60.0
    assert len(data["cases"]) == 1
    c = data["cases"][0]
    assert set(c) == {"k_xi", "eig_nominal", "kf_crit_stab", "kf_crit_imag", "dm_crit_imag",
                      "stationary_error_com_offset", "stationary_error_force"}
    assert c["k_xi"] == 2.0
    assert len(c["eig_nominal"]) == 6 and all(len(e) == 2 for e in c["eig_nominal"])
    assert sorted(round(e[0], 8) for e in c["eig_nominal"]) == sorted([round(-1 / B, 8)] * 3 + [-2.0] * 3)
    for key in ("kf_crit_stab", "kf_crit_imag", "dm_crit_imag"):
        assert set(c[key]) == {"linearized", "formula"}
        assert c[key]["linearized"] == pytest.approx(c[key]["formula"], rel=1e-9)
    # the formula field against (46) derived here (Routh-Hurwitz on the characteristic
    # polynomial s^3 + k_f s^2 + k_f (k_xi + 1/b) s + k_f k_xi / b of (45)), not the code's call
    assert c["kf_crit_stab"]["formula"] == pytest.approx((2.0 / B) / (2.0 + 1.0 / B), rel=1e-12)
    assert c["kf_crit_imag"]["formula"] == pytest.approx(kf_double_root(2.0, B)[0], rel=1e-12)
    # (51)'s radicand (1 + d_m)^2 (1 + k b)^2 - 4 k b (1 + d_m) vanishes at d_m = 4 k b / (1 + k b)^2 - 1
    assert c["dm_crit_imag"]["formula"] == pytest.approx(4 * 2.0 * B / (1 + 2.0 * B) ** 2 - 1, rel=1e-12)
    for key in ("stationary_error_com_offset", "stationary_error_force"):
        assert set(c[key]) == {"simulated", "formula"}
        assert len(c[key]["simulated"]) == 3 and len(c[key]["formula"]) == 3
        np.testing.assert_allclose(c[key]["simulated"], c[key]["formula"], atol=1e-11)
    for name in ("fig11.png", "fig12.png"):
        assert (out / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


@pytest.mark.parametrize("d_m", [-0.3, 0.0, 0.25])
@pytest.mark.parametrize("mass", [1.0, 70.0])
def test_gravity_compensation_error_43_is_where_a_point_mass_under_gravity_comes_to_rest(d_m, mass):
    """The controller with the mass estimate m_hat = (1 + d_m) m (49) commands the external
    force (34), its gravity compensation m_hat g included; the point mass of the true mass
    feels that force and its weight -m g. Simulated to rest (the slowest mode of (50) decays
    at about 2.6 1/s here; 14 s leave e^-36 of the initial 0.3 m), the true DCM's error is
    (43) with the unaccounted force d_m m g and the spring m_hat k_xi / b: the same for every m."""
    from pydrake.systems.analysis import Simulator
    from pydrake.systems.framework import DiagramBuilder
    from pydrake.systems.primitives import Adder, ConstantVectorSource

    from dcm_drake.systems.dcm_controller import DcmController
    from dcm_drake.systems.point_mass import PointMass

    k, dz, g = 4.0, 0.8, 9.81
    b = math.sqrt(dz / g)
    xi_d = np.array([0.1, -0.05, dz])
    builder = DiagramBuilder()
    controller = builder.AddSystem(DcmController(k, dz, (1.0 + d_m) * mass, g))
    plant = builder.AddSystem(PointMass(mass))
    weight = builder.AddSystem(ConstantVectorSource([0.0, 0.0, -mass * g]))
    total = builder.AddSystem(Adder(2, 3))
    for name, value in (("dcm_desired", xi_d), ("dcm_velocity_desired", np.zeros(3))):
        builder.Connect(builder.AddSystem(ConstantVectorSource(value)).get_output_port(),
                        controller.GetInputPort(name))
    builder.Connect(plant.GetOutputPort("com_position"), controller.GetInputPort("com_position"))
    builder.Connect(plant.GetOutputPort("com_velocity"), controller.GetInputPort("com_velocity"))
    builder.Connect(controller.GetOutputPort("force_external_desired"), total.get_input_port(0))
    builder.Connect(weight.get_output_port(), total.get_input_port(1))
    builder.Connect(total.get_output_port(), plant.GetInputPort("force"))
    diagram = builder.Build()
    simulator = Simulator(diagram)
    context = simulator.get_mutable_context()
    plant.set_com(plant.GetMyMutableContextFromRoot(context), xi_d)  # at rest on the reference
    simulator.get_mutable_integrator().set_target_accuracy(1e-10)
    simulator.AdvanceTo(14.0)
    x = plant.GetMyContextFromRoot(context).get_continuous_state_vector().CopyToVector()
    error = x[:3] + b * x[3:] - xi_d  # the true DCM (3)
    np.testing.assert_allclose(error, closed.stationary_error_gravity_compensation(d_m, k, b, g), atol=1e-9)
    np.testing.assert_allclose(x[3:], 0.0, atol=1e-9)  # at rest
    if d_m != 0.0:
        assert abs(error[2]) > 0.05  # a large error: the test tells (43) apart from no error
