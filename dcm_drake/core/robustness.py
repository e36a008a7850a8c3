"""Robustness of DCM tracking control (Section VI, eqs. 33, 39-52) in closed form.

Pure numpy (no Drake). ``b = sqrt(delta_z_vrp / g)`` is the DCM time constant,
``d = k_xi b`` the dimensionless DCM gain. The state of every 3-D matrix is stacked
per quantity as in the paper: ``[x (3), xi (3)]`` for (33) and (50), ``[x, xi, F]``
for (45), where ``F`` is the *total* force acting on the CoM (gravity included, eq. 5),
so the equilibrium of every loop is ``x = xi = xi_d``, ``F = 0``.

Every printed formula of Section VI was re-derived from the system matrices and is
checked numerically in ``tests/test_robustness.py`` (eigenvalues of the matrices
against the closed forms, bisected critical values against (46)-(48) and (52)). All of
(33), (39), (40), (42), (43), (45)-(48), (50)-(52) are correct as printed; the only
printing error of Sections V-VI is (35) (see :func:`dcm_drake.core.dcm.dcm_tracking_vrp_constant`).
Derivations are summarised in the docstrings below.
"""

from __future__ import annotations

import math

import numpy as np

from dcm_drake.errors import InvalidInputError, require_finite, require_positive

UNIT_GAIN_TOLERANCE = 1e-12
"""``|k_xi b - 1|`` below which (47) is treated as its removable ``0/0`` (see :func:`kf_crit_imag`)."""


def _gains(k_xi: float, b: float) -> tuple[float, float]:
    return require_positive("k_xi", k_xi), require_positive("b", b)


def _blocks(blocks) -> np.ndarray:
    """A 3-D matrix from a per-axis scalar matrix: every entry times the 3x3 identity."""
    return np.kron(np.asarray(blocks, dtype=float), np.eye(3))


def _triple(values) -> np.ndarray:
    """Each per-axis eigenvalue three times (x, y, z decouple), sorted."""
    return np.sort_complex(np.repeat(np.asarray(values, dtype=complex), 3))


# --------------------------------------------------------------------------- (33)
def nominal_matrix(k_xi: float, b: float) -> np.ndarray:
    """Eq. (33): the 6x6 system matrix of the nominal closed loop, state ``[x, xi]``:
    ``[[-I/b, I/b], [0, -k_xi I]]`` (unchanged by a CoM error (39) or a constant
    external force (42))."""
    k_xi, b = _gains(k_xi, b)
    return _blocks([[-1.0 / b, 1.0 / b], [0.0, -k_xi]])


def nominal_eigenvalues(k_xi: float, b: float) -> np.ndarray:
    """Eigenvalues of (33) (block triangular): ``-1/b`` (x3) and ``-k_xi`` (x3), sorted."""
    k_xi, b = _gains(k_xi, b)
    return _triple([-1.0 / b, -k_xi])


# --------------------------------------------------------------------------- (40), (43)
def stationary_error_com_offset(delta_x, k_xi: float, b: float, delta_x_dot=(0.0, 0.0, 0.0)) -> np.ndarray:
    """Eq. (40): the stationary DCM error ``e_xi = xi - xi_d`` (of the *true* DCM) for a
    constant CoM measurement offset ``delta_x`` (37): ``e_xi,stat = -delta_x``.

    From (39), ``e_dot = -k_xi e - k_xi delta_x - (k_xi b + 1) delta_x_dot``; the optional
    constant velocity offset ``delta_x_dot`` adds ``-(1 + k_xi b) / k_xi delta_x_dot``
    (the paper assumes ``delta_x_dot = 0`` for a constant offset).
    """
    k_xi, b = _gains(k_xi, b)
    dx = np.asarray(delta_x, dtype=float)
    dxd = np.asarray(delta_x_dot, dtype=float)
    require_finite("delta_x", dx)
    require_finite("delta_x_dot", dxd)
    return -dx - (1.0 + k_xi * b) / k_xi * dxd


def stationary_error_force(delta_force, mass: float, k_xi: float, b: float) -> np.ndarray:
    """Eq. (43): the stationary DCM error for a constant unknown external force
    ``delta_F`` (41): ``e_xi,stat = b delta_F / (m k_xi)`` (a spring of stiffness
    ``m k_xi / b``). From (42): ``e_dot = -k_xi e + b / m delta_F``."""
    k_xi, b = _gains(k_xi, b)
    mass = require_positive("mass", mass)
    f = np.asarray(delta_force, dtype=float)
    require_finite("delta_force", f)
    return b * f / (mass * k_xi)


def stationary_error_gravity_compensation(d_m: float, k_xi: float, b: float, g: float = 9.81) -> np.ndarray:
    """(43) for the mass estimate ``m_hat = (1 + d_m) m`` of (49) under gravity: the
    controller's gravity compensation ``m_hat g`` leaves the force ``d_m m g`` upward
    unaccounted for, against the spring ``m_hat k_xi / b`` of the estimated mass:
    ``e_xi,stat = d_m g b / ((1 + d_m) k_xi) z`` (independent of ``m``)."""
    require_finite("d_m", d_m)
    if not d_m > -1.0:
        raise InvalidInputError("d_m", "must be > -1 (a positive estimated mass)", d_m)
    g = require_positive("g", g)
    return stationary_error_force([0.0, 0.0, d_m * g], 1.0 + d_m, k_xi, b)


# --------------------------------------------------------------------------- (44)-(48)
def force_lag_matrix(k_xi: float, b: float, k_f: float, mass: float) -> np.ndarray:
    """Eq. (45): the 9x9 system matrix with the force lag (44), state ``[x, xi, F]``::

        [[ -I/b,              I/b,                      0   ],
         [ -I/b,              I/b,                    b/m I ],
         [ m k_f/b^2 I,  -m k_f (1 + k_xi b)/b^2 I,   -k_f I ]]

    (``xi_dot = x_dot + b x_ddot = (xi - x)/b + b F/m``; ``F_dot = -k_f (F - F_c)`` with (36)).
    """
    k_xi, b = _gains(k_xi, b)
    k_f = require_positive("k_f", k_f)
    mass = require_positive("mass", mass)
    return _blocks([[-1.0 / b, 1.0 / b, 0.0],
                    [-1.0 / b, 1.0 / b, b / mass],
                    [mass * k_f / b ** 2, -mass * k_f * (1.0 + k_xi * b) / b ** 2, -k_f]])


def force_lag_characteristic_polynomial(k_xi: float, b: float, k_f: float) -> np.ndarray:
    """Per-axis characteristic polynomial of (45), coefficients of ``s^3 .. s^0``::

        p(s) = s^3 + k_f s^2 + k_f (k_xi + 1/b) s + k_f k_xi / b
             = s^2 (s + k_f) + k_f (s + k_xi)(s + 1/b)

    (independent of ``m``; for ``k_f -> inf`` the roots tend to those of (33) and ``-k_f``).
    In ``sigma = b s``, ``kappa = b k_f``, ``d = k_xi b``:
    ``sigma^3 + kappa sigma^2 + kappa (1 + d) sigma + kappa d``.
    """
    k_xi, b = _gains(k_xi, b)
    k_f = require_positive("k_f", k_f)
    return np.array([1.0, k_f, k_f * (k_xi + 1.0 / b), k_f * k_xi / b])


def force_lag_eigenvalues(k_xi: float, b: float, k_f: float) -> np.ndarray:
    """Eigenvalues of (45): the roots of :func:`force_lag_characteristic_polynomial`,
    each three times, sorted."""
    return _triple(np.roots(force_lag_characteristic_polynomial(k_xi, b, k_f)))


def force_lag_discriminant(k_xi: float, b: float, k_f: float) -> float:
    """Discriminant of the cubic in ``sigma`` (see :func:`force_lag_characteristic_polynomial`)::

        Delta = kappa^2 [ (1 - d)^2 kappa^2 - 2 (1 + d)(2 - d)(1 - 2 d) kappa - 27 d^2 ]

    ``Delta > 0``: three distinct real eigenvalues; ``Delta < 0``: one real eigenvalue and a
    complex pair; ``Delta = 0``: a double eigenvalue (``k_f = k_f,crit,imag``).
    """
    k_xi, b = _gains(k_xi, b)
    k_f = require_positive("k_f", k_f)
    d, kappa = k_xi * b, k_f * b
    return kappa ** 2 * ((1 - d) ** 2 * kappa ** 2 - 2 * (1 + d) * (2 - d) * (1 - 2 * d) * kappa - 27 * d ** 2)


def kf_crit_stab(k_xi: float, b: float) -> float:
    """Eq. (46): ``k_f,crit,stab = k_xi / (1 + k_xi b)``; (45) is asymptotically stable
    iff ``k_f > k_f,crit,stab``.

    Derivation: Routh-Hurwitz on ``sigma^3 + kappa sigma^2 + kappa (1+d) sigma + kappa d``
    (all coefficients positive) requires ``kappa * kappa (1 + d) > kappa d``, i.e.
    ``b k_f > d / (1 + d)``. Tends to ``1/b`` for ``k_xi -> inf`` (Remark 6).
    """
    k_xi, b = _gains(k_xi, b)
    return k_xi / (1.0 + k_xi * b)


def k_xi_max_stable(k_f: float, b: float) -> float:
    """Remark 6: the largest stable DCM gain for a given ``k_f``,
    ``k_f / (1 - k_f b)``; ``inf`` for ``k_f >= 1/b`` (every ``k_xi`` stable)."""
    k_f, b = require_positive("k_f", k_f), require_positive("b", b)
    return math.inf if k_f * b >= 1.0 else k_f / (1.0 - k_f * b)


def kf_crit_imag(k_xi: float, b: float) -> float:
    """Eqs. (47), (48): all eigenvalues of (45) are real iff ``k_f >= k_f,crit,imag``::

        k_f,crit,imag = (2 - 3d - 3d^2 + 2d^3 + 2w) / (b (1 - d)^2),
        w = sqrt(1 - 3d + 6d^2 - 7d^3 + 6d^4 - 3d^5 + d^6),   d = k_xi b.

    Derivation (confirms the printed formula): the discriminant of the cubic is
    ``kappa^2 [(1-d)^2 kappa^2 - 2 B kappa - 27 d^2]`` with ``B = (1+d)(2-d)(1-2d)
    = 2 - 3d - 3d^2 + 2d^3`` (:func:`force_lag_discriminant`). Its roots in ``kappa = b k_f``
    are ``(B +- sqrt(B^2 + 27 d^2 (1-d)^2)) / (1-d)^2``; their product is negative, so the
    ``+`` root is the only positive one, and ``B^2 + 27 d^2 (1-d)^2 = 4 w^2`` (expand both).

    At ``d = 1`` (``k_xi = 1/b``) (47) as printed is ``0/0``; the singularity is removable:
    the equivalent form ``27 d^2 / (b (sqrt(B^2 + C) - B))`` with ``C = 27 d^2 (1-d)^2`` is
    regular there and gives the limit ``27 / (4 b)`` (``B = -2``, ``w = 1``). To avoid the
    cancellation of (47) near ``d = 1`` (relative error ``~ eps / (1-d)^2``) the value is
    computed with (47) where ``B >= 0`` and with the equivalent form where ``B < 0``
    (``1/2 < d < 2``, which contains ``d = 1``), so the function is continuous everywhere.
    """
    k_xi, b = _gains(k_xi, b)
    d = k_xi * b
    big_b = 2.0 - 3.0 * d - 3.0 * d ** 2 + 2.0 * d ** 3
    w = math.sqrt(1.0 - 3.0 * d + 6.0 * d ** 2 - 7.0 * d ** 3 + 6.0 * d ** 4 - 3.0 * d ** 5 + d ** 6)
    if big_b >= 0.0:
        return (big_b + 2.0 * w) / (b * (1.0 - d) ** 2)  # (47) as printed
    return 27.0 * d ** 2 / (b * (2.0 * w - big_b))  # (47) with its numerator rationalised


def kf_crit_imag_printed(k_xi: float, b: float) -> float:
    """Eq. (47) evaluated literally as printed (for comparison with :func:`kf_crit_imag`)."""
    k_xi, b = _gains(k_xi, b)
    d = k_xi * b
    if abs(d - 1.0) < UNIT_GAIN_TOLERANCE:
        raise InvalidInputError("k_xi", "k_xi b must differ from 1: eq. (47) is 0/0 there", k_xi)
    w = math.sqrt(1 - 3 * d + 6 * d ** 2 - 7 * d ** 3 + 6 * d ** 4 - 3 * d ** 5 + d ** 6)
    return (2 - 3 * d - 3 * d ** 2 + 2 * d ** 3 + 2 * w) / (b * (1 - d) ** 2)


# --------------------------------------------------------------------------- (49)-(52)
def mass_error_matrix(k_xi: float, b: float, d_m: float) -> np.ndarray:
    """Eq. (50): the 6x6 system matrix with the mass estimate ``m_hat = (1 + d_m) m`` (49),
    state ``[x, xi]``: ``[[-I/b, I/b], [d_m/b I, (-k_xi - (k_xi + 1/b) d_m) I]]``."""
    k_xi, b = _gains(k_xi, b)
    require_finite("d_m", d_m)
    return _blocks([[-1.0 / b, 1.0 / b], [d_m / b, -k_xi - (k_xi + 1.0 / b) * d_m]])


def mass_error_eigenvalues(k_xi: float, b: float, d_m: float) -> np.ndarray:
    """Eq. (51): ``lambda_1,2 = -(a +- sqrt(a^2 - 4 k_xi b (1 + d_m))) / (2b)``,
    ``a = (1 + d_m)(1 + k_xi b)``, each three times, sorted. (Trace of (50) ``-a/b``,
    determinant ``k_xi (1 + d_m) / b``.)"""
    k_xi, b = _gains(k_xi, b)
    require_finite("d_m", d_m)
    a = (1.0 + d_m) * (1.0 + k_xi * b)
    root = np.lib.scimath.sqrt(a * a - 4.0 * k_xi * b * (1.0 + d_m))
    return _triple([-(a + root) / (2.0 * b), -(a - root) / (2.0 * b)])


def dm_crit_imag(k_xi: float, b: float) -> float:
    """Eq. (52): the eigenvalues (51) are complex iff ``d_m < d_m,crit,imag
    = -((1 - k_xi b) / (1 + k_xi b))^2`` (for ``d_m > -1``). The radicand of (51) is
    ``(1+d_m) [(1+d_m)(1+k_xi b)^2 - 4 k_xi b]``. Maximum 0 at ``k_xi = 1/b``."""
    k_xi, b = _gains(k_xi, b)
    return -((1.0 - k_xi * b) / (1.0 + k_xi * b)) ** 2


# ---- growth rates of a DCM error (the model-error sweeps) ------------------------------------------
def envelope_growth_rate(t, e, window: float) -> tuple[float, float, float]:
    """``(E1, E2, rate)``: the largest ``e`` over the ``window`` s before ``T / 2`` and before
    ``T`` (``T = t[-1]``; a window of ``T / 2`` or more shrinks to ``T / 4``: a run that
    ended early) and the growth rate ``ln(E2 / E1) / (T / 2)`` of that envelope."""
    t, e = np.asarray(t, float), np.asarray(e, float)
    T = float(t[-1])
    w = window if window < T / 2 else T / 4

    def envelope(t1):
        return float(e[(t > t1 - w) & (t <= t1 + 1e-12)].max())

    e1, e2 = envelope(T / 2), envelope(T)
    return e1, e2, math.log(max(e2, 1e-300) / max(e1, 1e-300)) / (T / 2)


def growth_rate_closed_form(k_xi: float, b: float, k_f: float | None, d_m: float) -> float:
    """The largest real part of the eigenvalues of the reduced loop with mass error ``d_m``
    (49) and force lag ``k_f`` (44) (None: no lag, (51)). Per axis the characteristic
    polynomial is ``s^3 + k_f s^2 + mu k_f (1 + d)/b s + mu k_f d / b^2`` (``mu = 1 + d_m``,
    ``d = k_xi b``; for ``mu = 1`` that of (45))."""

    if k_f is None:
        return float(np.max(np.real(mass_error_eigenvalues(k_xi, b, d_m))))
    mu, d = 1.0 + d_m, k_xi * b
    return float(np.max(np.real(np.roots([1.0, k_f, mu * k_f * (1.0 + d) / b, mu * k_f * d / b ** 2]))))
