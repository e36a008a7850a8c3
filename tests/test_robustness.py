"""Section VI: the closed forms (33), (40), (43), (45)-(52) against their matrices, and
Drake's Linearize / Simulator of the reduced loop against the closed forms."""

import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from dcm_drake.core import robustness as closed
from dcm_drake.errors import InvalidInputError
from dcm_drake.experiments import robustness as exp

ROOT = Path(__file__).resolve().parents[1]
B = math.sqrt(0.8 / 9.81)
M = 60.0
GAINS = (2.0, 5.0)


def eig(A):
    return np.linalg.eigvals(A)


# --------------------------------------------------------------------------- closed forms
@pytest.mark.parametrize("k", [0.3, 1.0, 2.0, 5.0, 10.0, 40.0])
def test_nominal_eigenvalues_are_those_of_matrix_33(k):
    assert exp.match_eigenvalues(eig(closed.nominal_matrix(k, B)), closed.nominal_eigenvalues(k, B)) < 1e-12
    assert np.allclose(sorted(closed.nominal_eigenvalues(k, B).real), sorted([-1 / B] * 3 + [-k] * 3))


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


@pytest.mark.parametrize("k", [0.3, 1.0, 2.0, 3.0, 5.0, 10.0, 40.0])
def test_kf_crit_imag_eq47_is_the_double_eigenvalue_of_matrix_45(k):
    kc = closed.kf_crit_imag(k, B)
    assert kc > closed.kf_crit_stab(k, B)
    assert kc == pytest.approx(closed.kf_crit_imag_printed(k, B), rel=1e-12)  # the printed form, far from d = 1
    assert closed.force_lag_discriminant(k, B, kc) == pytest.approx(0.0, abs=1e-9 * (kc * B) ** 4)
    below = np.roots(closed.force_lag_characteristic_polynomial(k, B, kc * (1 - 1e-6)))
    above = np.roots(closed.force_lag_characteristic_polynomial(k, B, kc * (1 + 1e-6)))
    assert np.abs(below.imag).max() > 1e-3 * np.abs(below).max() * math.sqrt(1e-6)
    assert np.all(above.imag == 0.0)


def test_eq48_w_squared_is_a_quarter_of_the_discriminant_radicand():
    for d in np.linspace(0.01, 6.0, 37):
        big_b = (1 + d) * (2 - d) * (1 - 2 * d)
        assert big_b == pytest.approx(2 - 3 * d - 3 * d ** 2 + 2 * d ** 3, abs=1e-12)
        w2 = 1 - 3 * d + 6 * d ** 2 - 7 * d ** 3 + 6 * d ** 4 - 3 * d ** 5 + d ** 6
        assert big_b ** 2 + 27 * d ** 2 * (1 - d) ** 2 == pytest.approx(4 * w2, rel=1e-12)


def test_kf_crit_imag_at_unit_gain_raises_and_is_continuous_around_it():
    with pytest.raises(InvalidInputError, match="k_xi"):
        closed.kf_crit_imag(1.0 / B, B)
    with pytest.raises(InvalidInputError, match="k_xi"):
        closed.kf_crit_imag_printed(1.0 / B, B)
    limit = 27.0 / (4.0 * B)
    for eps in (1e-11, 1e-8, 1e-5):
        for s in (-1, 1):
            k = (1 + s * eps) / B
            assert closed.kf_crit_imag(k, B) == pytest.approx(limit, rel=3 * eps + 1e-14)
            assert closed.force_lag_discriminant(k, B, closed.kf_crit_imag(k, B)) == pytest.approx(0, abs=1e-8)
    # Evaluated as printed, (47) cancels near d = 1 (relative error ~ eps / (1 - d)^2).
    assert abs(closed.kf_crit_imag_printed((1 + 1e-6) / B, B) / closed.kf_crit_imag((1 + 1e-6) / B, B) - 1) > 1e-6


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
    assert np.abs(closed.mass_error_eigenvalues(k, B, dc - 1e-6).imag).max() > 0
    assert np.all(closed.mass_error_eigenvalues(k, B, dc + 1e-6).imag == 0)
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
    np.testing.assert_allclose(closed.stationary_error_com_offset(dx, k, B), -dx)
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
    assert case.kf_crit_stab.value == pytest.approx(closed.kf_crit_stab(k, B), rel=1e-6)
    assert case.kf_crit_imag.value == pytest.approx(closed.kf_crit_imag(k, B), rel=1e-6)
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
    assert case.dm_crit_imag.value == pytest.approx(closed.dm_crit_imag(case.k_xi, B), rel=1e-6)


def test_simulated_stationary_errors_match_40_43(case):
    k = case.k_xi
    np.testing.assert_allclose(case.error_com_offset, -np.asarray(exp.COM_OFFSET), atol=1e-6)
    np.testing.assert_allclose(case.error_force, B * np.asarray(exp.FORCE) / (M * k), atol=1e-6)
    np.testing.assert_allclose(case.error_force, closed.stationary_error_force(exp.FORCE, M, k, B), atol=1e-9)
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
    with pytest.raises(InvalidInputError, match="lo"):
        exp.bisect_boundary(lambda x: x < 1.0, 2.0, 3.0, geometric=True)
    with pytest.raises(InvalidInputError, match="hi"):
        exp.bisect_boundary(lambda x: x < 1.0, 0.1, 0.5, geometric=True)
    assert exp.bisect_boundary(lambda x: x < math.pi, 0.1, 10.0, geometric=True).value == pytest.approx(math.pi,
                                                                                                        rel=1e-11)


def test_script_writes_json_and_figures(tmp_path):
    out = tmp_path / "robustness"
    r = subprocess.run([sys.executable, str(ROOT / "diagrams" / "robustness.py"), "--k-xi", "2", "--out", str(out)],
                       capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    assert "k_f,crit,imag (47)" in r.stdout and "e_xi,stat force (43)" in r.stdout
    data = json.loads((out / "robustness.json").read_text())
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
        assert c[key]["linearized"] == pytest.approx(c[key]["formula"], rel=1e-6)
    assert c["kf_crit_stab"]["formula"] == pytest.approx(closed.kf_crit_stab(2.0, B), rel=1e-12)
    for key in ("stationary_error_com_offset", "stationary_error_force"):
        assert set(c[key]) == {"simulated", "formula"}
        assert len(c[key]["simulated"]) == 3 and len(c[key]["formula"]) == 3
        np.testing.assert_allclose(c[key]["simulated"], c[key]["formula"], atol=1e-6)
    for name in ("fig11.png", "fig12.png"):
        assert (out / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_gravity_compensation_error_is_43_with_the_estimated_mass_in_the_spring():
    """m_hat = (1 + d_m) m leaves d_m m g unaccounted for against the spring m_hat k_xi / b:
    the same error whatever m, zero for d_m = 0, above the reference for d_m > 0."""
    k, b, g = 4.0, 0.29, 9.81
    for d_m in (-0.3, 0.0, 0.25):
        e = closed.stationary_error_gravity_compensation(d_m, k, b, g)
        for m in (1.0, 70.0):
            np.testing.assert_allclose(e, closed.stationary_error_force([0, 0, d_m * m * g], (1 + d_m) * m, k, b),
                                       rtol=1e-14, atol=1e-16)
        assert e[0] == e[1] == 0.0 and np.sign(e[2]) == np.sign(d_m)
    np.testing.assert_allclose(closed.stationary_error_gravity_compensation(0.25, k, b, g)[2],
                               0.25 * g * b / (1.25 * k), rtol=1e-15)
    with pytest.raises(InvalidInputError, match="d_m"):
        closed.stationary_error_gravity_compensation(-1.0, k, b)
