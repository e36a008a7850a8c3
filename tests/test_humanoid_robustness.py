"""The whole-body linearization (Sec. VI on the humanoid): the numerical core against
closed forms, the tick map against a continuous simulation, and (slow) the humanoid's
modes, critical force lag and simulated growth rates against (33), (40), (43), (46)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from dcm_drake.core import robustness as closed
from dcm_drake.core.linearization import (
    central_difference_jacobian,
    constrained_inverse_inertia,
    continuous_eigenvalues,
    effective_matrix,
    identify_modes,
    matrix_pencil,
    modal_fixed_point_step,
    passive_states,
)

B = 0.2914
T = 1e-3


def expm(A: np.ndarray) -> np.ndarray:
    """Matrix exponential of a diagonalizable matrix (the test's own, not the code's)."""
    w, V = np.linalg.eig(A)
    return np.real(V @ np.diag(np.exp(w)) @ np.linalg.inv(V))


# --------------------------------------------------------------------------- numerical core
def test_central_differences_match_the_analytic_jacobian():
    A = np.array([[1.0, 2.0, 0.0], [0.0, -1.0, 3.0], [0.5, 0.0, 2.0]])
    x0 = np.array([0.3, -0.2, 0.1])
    f = lambda dz: A @ (x0 + dz) + 0.1 * (x0 + dz) ** 3  # noqa: E731
    J = central_difference_jacobian(f, 3, 1e-5)
    assert np.allclose(J, A + np.diag(0.3 * x0 ** 2), atol=1e-9)


def test_continuous_eigenvalues_invert_the_discretization():
    lam = np.array([-4.0, -1 / B, -0.5 + 2.0j, -0.5 - 2.0j, 0.3])
    assert np.allclose(continuous_eigenvalues(np.exp(lam * T), T), lam, atol=1e-9)


def test_passive_states_are_those_no_other_state_reads():
    # 0, 1 form the loop; 2 reads 0 (passive: nobody reads 2); 3 reads 2 (passive too);
    # 4 reads itself only; 5 is read by 0 (active)
    J = np.zeros((6, 6))
    J[0, 0], J[0, 1], J[1, 0], J[0, 5] = 0.9, 0.1, -0.1, 0.2
    J[2, 0], J[3, 2], J[4, 4], J[5, 5] = 1.0, 1.0, 1.0, 0.5
    assert passive_states(J, range(6)) == [2, 3, 4]
    assert passive_states(J, [3]) == [3]


def test_modal_newton_step_lands_on_the_fixed_point_and_leaves_the_neutral_mode():
    rng = np.random.default_rng(1)
    V = rng.normal(size=(4, 4))
    mu = np.array([0.99, 0.95, 0.5, 1.0])  # the last mode is neutral
    A = V @ np.diag(mu) @ np.linalg.inv(V)
    x_star = rng.normal(size=4)
    f = lambda x: x_star + A @ (x - x_star)  # noqa: E731
    x = x_star + V @ np.array([0.3, -0.2, 0.1, 0.0])
    dz, drift = modal_fixed_point_step(A, f(x) - x, 1e-6)
    assert np.allclose(x + dz, x_star, atol=1e-12)
    assert np.allclose(drift, 0.0, atol=1e-12)
    # a component along the neutral mode cannot be removed: it is returned as the drift
    c = np.array([0.0, 0.0, 0.0, 1.0])
    g = lambda x: f(x) + V @ c  # noqa: E731
    dz, drift = modal_fixed_point_step(A, g(x) - x, 1e-6)
    assert np.allclose(drift, V @ c, atol=1e-12)


def _reduced_loop(gains):
    """(33) discretized, one gain per axis (distinct: every mode is then simple), state
    ``[x (3), x_dot (3)]`` (a mechanical state, like the plant's)."""
    A33 = np.zeros((6, 6))
    for a, k in enumerate(gains):
        axis = [a, 3 + a]
        A33[np.ix_(axis, axis)] = closed.nominal_matrix(k, B)[np.ix_(axis, axis)]  # in [x, xi]
    S = np.block([[np.eye(3), np.zeros((3, 3))], [np.eye(3), B * np.eye(3)]])  # [x, xi] = S [x, x_dot]
    A = np.linalg.inv(S) @ A33 @ S
    return expm(A * T)


@pytest.mark.parametrize("k_xi", [2.0, 4.0, 8.0])
def test_mode_identification_finds_the_dcm_and_com_modes_of_33(k_xi):
    gains = (k_xi, 1.1 * k_xi, 1.2 * k_xi)
    A_d = _reduced_loop(gains)
    # an arbitrary orthonormal basis: identification must not depend on the coordinates
    rng = np.random.default_rng(0)
    Q = np.linalg.qr(rng.normal(size=(6, 6)))[0]
    A_d = Q @ A_d @ Q.T
    mu, V = np.linalg.eig(A_d)
    lam = continuous_eigenvalues(mu, T)
    responses = {}
    for a in range(3):
        e = np.zeros(3)
        e[a] = 1.0
        Cx = np.concatenate([e, np.zeros(3)]) @ Q.T
        Cxi = np.concatenate([e, B * e]) @ Q.T
        push = Q @ np.concatenate([np.zeros(3), e])
        shift = Q @ np.concatenate([e, -e / B])
        responses[f"dcm_{a}"] = (Cxi, push)
        responses[f"com_{a}"] = (Cx, shift)
    matches = identify_modes(lam, V, responses)
    assert len({m.index for m in matches.values()}) == 6
    for a in range(3):
        assert matches[f"dcm_{a}"].eigenvalue == pytest.approx(-gains[a], rel=1e-9)
        assert matches[f"com_{a}"].eigenvalue == pytest.approx(-1.0 / B, rel=1e-9)
        # (33): the push's DCM response is the DCM mode alone, b exp(-k_xi t) (the CoM
        # modes are one triple eigenvalue, whose residue any basis of it splits)
        assert matches[f"dcm_{a}"].residue == pytest.approx(B, rel=1e-9)
        assert matches[f"dcm_{a}"].share == pytest.approx(1.0, abs=1e-9)
        # restricted to the two modes, in (x_a, xi_a): (33) of that axis
        d, c = matches[f"dcm_{a}"], matches[f"com_{a}"]
        A = effective_matrix(np.vstack([responses[f"com_{a}"][0], responses[f"dcm_{a}"][0]]),
                             V[:, [d.index, c.index]], [d.eigenvalue, c.eigenvalue])
        axis = [a, 3 + a]
        assert np.allclose(A, closed.nominal_matrix(gains[a], B)[np.ix_(axis, axis)], atol=1e-6)


def test_constrained_inverse_inertia_holds_the_contacts():
    rng = np.random.default_rng(2)
    L = rng.normal(size=(6, 6))
    M = L @ L.T + 6 * np.eye(6)
    Jc = rng.normal(size=(2, 6))
    P = constrained_inverse_inertia(M, Jc)
    assert np.allclose(Jc @ P, 0.0, atol=1e-12)
    assert np.allclose(P, P.T, atol=1e-12)
    # the same velocity change from the impulse-momentum equations with the contact impulses
    j = rng.normal(size=6)
    K = np.block([[M, -Jc.T], [Jc, np.zeros((2, 2))]])
    dv = np.linalg.solve(K, np.concatenate([j, np.zeros(2)]))[:6]
    assert np.allclose(P @ j, dv, atol=1e-12)


def test_matrix_pencil_recovers_the_poles_of_a_sum_of_exponentials():
    dt = 0.01
    t = np.arange(300) * dt
    lam = (0.3 + 2.8j, -1.7)
    y = np.column_stack([2e-3 * np.exp(lam[0].real * t) * np.cos(lam[0].imag * t + 0.4) + 1e-3 * np.exp(lam[1] * t),
                         -1e-3 * np.exp(lam[0].real * t) * np.sin(lam[0].imag * t)])
    poles, amplitudes = matrix_pencil(y, dt, 3)
    found = sorted(poles, key=lambda z: (round(z.real, 6), z.imag))
    assert found[0] == pytest.approx(-1.7, abs=1e-8)
    assert found[1] == pytest.approx(0.3 - 2.8j, abs=1e-8)
    assert found[2] == pytest.approx(0.3 + 2.8j, abs=1e-8)
    assert amplitudes.shape == (3, 2)


def test_force_lag_rows_give_the_jacobian_at_another_lag():
    from dcm_drake.experiments.humanoid_robustness import lag_coefficient, with_force_lag

    rng = np.random.default_rng(3)
    G, H = rng.normal(size=(4, 4)), rng.normal(size=(4, 3))
    C = rng.normal(size=(3, 4))

    def jacobian(a):  # x+ = G x + H F, F+ = a F + (1 - a) C x
        return np.block([[G, H], [(1 - a) * C, a * np.eye(3)]])

    a0, a1 = lag_coefficient(20.0, T), lag_coefficient(1.5, T)
    assert np.allclose(with_force_lag(jacobian(a0), [4, 5, 6], a0, a1), jacobian(a1), atol=1e-12)
    assert a1 == pytest.approx(math.exp(-1.5e-3))


# --------------------------------------------------------------------------- the Drake tick map
@pytest.mark.slow
def test_the_tick_map_replays_a_continuous_simulation():
    from pydrake.systems.analysis import Simulator

    from dcm_drake.experiments.humanoid_robustness import SETTLE_TIME, Loop

    loop = Loop(4.0, force_lag_k_f=3.0)
    walk = loop.walk
    context = walk.diagram.CreateDefaultContext()
    simulator = Simulator(walk.diagram, context)
    walk.set_initial_state(context)
    simulator.Initialize()
    simulator.AdvanceTo(SETTLE_TIME)
    x = loop.tick.read(context)
    for _ in range(3):
        simulator.AdvanceTo(context.get_time() + loop.tick.period)
        y = loop.tick.read(context)
        replay = loop.tick.step(x)
        assert np.array_equal(replay.q, y.q) and np.array_equal(replay.v, y.v)
        lag = loop.tick.offsets("force_lag") - 2 * loop.tick.nv
        assert np.array_equal(replay.extra[lag], y.extra[lag])
        x = y
        loop.tick.t0 += loop.tick.period
        loop.tick.base.SetTime(loop.tick.t0)


@pytest.fixture(scope="module")
def report():
    from dcm_drake.experiments.humanoid_robustness import humanoid_robustness_report

    result, _ = humanoid_robustness_report((4.0,), steps=False)
    return result


def kf_crit_routh_hurwitz(k_xi: float, b: float) -> float:
    """The stability boundary of (45) derived here: per axis, the characteristic polynomial
    of the loop with the force lag is ``s^3 + k_f s^2 + k_f (k_xi + 1/b) s + k_f k_xi / b``;
    Routh-Hurwitz (``a2 a1 > a0``) gives ``k_f (k_xi + 1/b) > k_xi / b``."""
    return (k_xi / b) / (k_xi + 1.0 / b)


def rel(value, reference) -> float:
    return abs(complex(value) / complex(reference) - 1.0)


# Tolerances: the figures the module docstring of experiments/humanoid_robustness.py
# states for k_xi = 4 (measured on layout-v1 in brackets), each bound about 1.2x the
# stated figure.
@pytest.mark.slow
def test_com_modes_match_33(report):
    case = report["cases"][0]
    for z in case["eig_com_mode"]:  # stated: within 2.1 % (measured 1.84 / 2.13 / 2.01 %)
        assert rel(complex(*z), -1.0 / case["b"]) < 0.025


@pytest.mark.slow
def test_dcm_modes_match_33_in_x_and_z_and_the_stated_y_mode(report):
    case = report["cases"][0]
    x, y, z = (complex(*e) for e in case["eig_dcm_mode"])
    assert rel(x, -case["k_xi"]) < 0.043  # stated 3.6 % (measured 3.60 %)
    assert rel(z, -case["k_xi"]) < 0.033  # stated 2.7 % (measured 2.72 %)
    # stated: 3.6 % off, -4.1455 (measured -4.14545; before issue 28's load-share change 9.9 % off, -4.396)
    assert y == pytest.approx(-4.1455, abs=5e-5)


@pytest.mark.slow
def test_kf_crit_stab_matches_46(report):
    case = report["cases"][0]
    b = case["b"]
    assert case["kf_crit_stab"]["formula"] == pytest.approx(kf_crit_routh_hurwitz(4.0, b), rel=1e-12)
    linearized = case["kf_crit_stab"]["linearized"]
    # stated: 1.8640 against (46)'s 1.8471, 0.92 % above (measured 1.86404; 1.8861 before issue 28's
    # load-share change)
    assert linearized == pytest.approx(1.8640, abs=5e-5)
    assert 0.0 < linearized / kf_crit_routh_hurwitz(4.0, b) - 1.0 < 0.025


@pytest.mark.slow
def test_equilibrium_shifts_match_40_and_43(report):
    case = report["cases"][0]
    offset = case["equilibrium_shift"]["com_offset"]
    delta = np.asarray(offset["delta_x"])
    # (40): the true DCM settles -delta_x off; stated within 1.4 % per component
    # (measured 0.72 / 0.70 / 1.05 %)
    np.testing.assert_allclose(offset["linearized"], -delta, rtol=0.014, atol=0)
    mass = case["equilibrium_shift"]["mass_error"]
    d_m, g, b, k = mass["d_m"], 9.81, case["b"], case["k_xi"]
    exact = d_m * g * b / ((1 + d_m) * k)  # (43)
    first_order = d_m * g * b / k
    assert mass["formula"][2] == pytest.approx(exact, rel=1e-12)
    assert mass["formula_first_order"][2] == pytest.approx(first_order, rel=1e-12)
    # the linearized shift is first order in d_m: stated within 0.1 % of d_m g b / k_xi
    # (measured 0.097 %), hence (1 + d_m) = 5 % above the exact (43)
    assert mass["linearized"][2] == pytest.approx(first_order, rel=1.2e-3)
    assert mass["linearized"][2] / exact == pytest.approx(1 + d_m, rel=1.2e-3)


@pytest.mark.slow
def test_simulated_growth_rates_match_the_dominant_eigenvalue(report):
    runs = report["simulation_check"]["runs"]
    assert {r["stable"] for r in runs} == {True, False}
    for r in runs:
        assert (r["growth_rate_simulated"] > 0) == (not r["stable"])
        # stated 0.2 % (+0.3378 vs +0.3371, -0.7945 vs -0.7961; measured 0.22 / 0.20 %)
        assert r["growth_rate_simulated"] == pytest.approx(r["dominant_eigenvalue"][0], rel=3e-3)
        # the lag's Jacobian derived from the reference lag equals the direct linearization
        # (either member of the complex pair)
        derived, direct = r["dominant_eigenvalue_from_reference_lag"], r["dominant_eigenvalue"]
        assert complex(derived[0], abs(derived[1])) == pytest.approx(complex(direct[0], abs(direct[1])), rel=1e-3)
    stable = {r["stable"]: r for r in runs}
    assert stable[False]["growth_rate_simulated"] == pytest.approx(0.3378, abs=5e-5)
    assert stable[True]["growth_rate_simulated"] == pytest.approx(-0.7945, abs=5e-5)


# --------------------------------------------------------------------------- command line
@pytest.mark.parametrize("argv, words", [
    (["robustness", "--robot", "x.yaml"], "--robot"),
    (["robustness", "--humanoid", "--k-xi", "0"], "--k-xi"),
    (["robustness", "--humanoid", "--k-xi", "2", "--k-xi", "2"], "--k-xi"),
    (["robustness", "--humanoid", "--fig11-k-xi", "3"], "--fig11-k-xi"),
    (["robustness", "--humanoid", "--robot", "missing.yaml"], "missing.yaml"),
])
def test_humanoid_robustness_bad_options_exit_2(argv, words, capsys, tmp_path, monkeypatch):
    from dcm_drake.cli import main

    monkeypatch.chdir(tmp_path)
    code = main(list(argv))
    _, err = capsys.readouterr()
    assert code == 2
    assert words in err
