"""Piecewise DCM references made of exponential (20, 22, 23) and cubic (27, 28) pieces,
and the CoM that follows them, obtained from (16) in closed form.

Every piece ``i`` on ``[breaks[i], breaks[i+1])`` is, with ``tau = t - breaks[i]``::

    xi(tau) = a0 + a1 tau + a2 tau^2 + a3 tau^3 + c exp(omega tau)

An exponential piece of constant VRP ``r`` (eq. 20/22) has ``a0 = r``,
``c = xi(0) - r`` and no other terms; a cubic piece (eq. 27/28) has ``c = 0``.
One representation for both keeps evaluation branch-free and gives the CoM of
(16), ``x_dot = -omega (x - xi)``, exactly: on a piece it is::

    x(tau) = p(tau) + c/2 exp(omega tau) + K exp(-omega tau)

with the cubic ``p`` solving ``p' + omega p = omega (a0 + ... + a3 tau^3)`` and ``K``
fixed by continuity of the CoM at the piece's start. Drake's ``PiecewisePolynomial``
cannot hold the exponential pieces; the tests check the cubic of (27) against
``PiecewisePolynomial.CubicHermite``.
"""

from __future__ import annotations

import bisect
import math
from dataclasses import dataclass

import numpy as np


def hermite_matrix(duration: float) -> np.ndarray:
    """The 4x4 matrix of eq. (27): ``[a3; a2; a1; a0] = P [xi_ini; xi_dot_ini; xi_end; xi_dot_end]``."""
    T = float(duration)
    return np.array([
        [2 / T**3, 1 / T**2, -2 / T**3, 1 / T**2],
        [-3 / T**2, -2 / T, 3 / T**2, -1 / T],
        [0.0, 1.0, 0.0, 0.0],
        [1.0, 0.0, 0.0, 0.0],
    ])


@dataclass(frozen=True)
class DcmSpline:
    """A piecewise (cubic + exponential) 3-D DCM reference. See the module docstring."""

    breaks: np.ndarray  # (n + 1,)
    poly: np.ndarray  # (n, 4, 3): a0, a1, a2, a3 of each piece
    expo: np.ndarray  # (n, 3): c of each piece
    omega: float

    # ---- pieces ------------------------------------------------------------------------
    @staticmethod
    def exponential(vrp, dcm_start, duration: float, omega: float) -> "DcmSpline":
        """Eq. (20): constant VRP ``vrp``, ``xi(0) = dcm_start``."""
        vrp = np.asarray(vrp, dtype=float)
        poly = np.zeros((1, 4, 3))
        poly[0, 0] = vrp
        expo = (np.asarray(dcm_start, dtype=float) - vrp)[None, :]
        return DcmSpline(np.array([0.0, float(duration)]), poly, expo, float(omega))

    @staticmethod
    def cubic(dcm_start, velocity_start, dcm_end, velocity_end, duration: float,
              omega: float) -> "DcmSpline":
        """Eqs. (27)-(28): the cubic with the given boundary positions and velocities."""
        boundary = np.vstack([dcm_start, velocity_start, dcm_end, velocity_end]).astype(float)
        coeffs = hermite_matrix(duration) @ boundary  # rows a3, a2, a1, a0
        poly = coeffs[::-1][None, :, :].copy()
        return DcmSpline(np.array([0.0, float(duration)]), poly, np.zeros((1, 3)), float(omega))

    @staticmethod
    def constant(point, duration: float, omega: float) -> "DcmSpline":
        """The DCM at rest at ``point`` (VRP = DCM)."""
        poly = np.zeros((1, 4, 3))
        poly[0, 0] = np.asarray(point, dtype=float)
        return DcmSpline(np.array([0.0, float(duration)]), poly, np.zeros((1, 3)), float(omega))

    @staticmethod
    def concatenate(splines, t_start: float = 0.0) -> "DcmSpline":
        """Pieces of ``splines`` one after the other, the first starting at ``t_start``."""
        splines = [s for s in splines if s is not None]
        breaks = [t_start]
        for s in splines:
            for d in np.diff(s.breaks):
                # Rounded to 1e-12 s like the phase schedule, so that nominal phase
                # times land exactly on control ticks.
                breaks.append(round(breaks[-1] + float(d), 12))
        return DcmSpline(np.array(breaks), np.concatenate([s.poly for s in splines]),
                         np.concatenate([s.expo for s in splines]), splines[0].omega)

    # ---- queries -----------------------------------------------------------------------
    @property
    def start_time(self) -> float:
        return float(self.breaks[0])

    @property
    def end_time(self) -> float:
        return float(self.breaks[-1])

    @property
    def n_pieces(self) -> int:
        return len(self.poly)

    def piece_index(self, t: float) -> int:
        """Index of the piece active at ``t`` (pieces are right-open; clamped at the ends)."""
        i = bisect.bisect_right(self.breaks, t) - 1
        return min(max(i, 0), len(self.poly) - 1)

    def evaluate(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        """DCM position and velocity at ``t`` (extrapolates the first/last piece)."""
        i = self.piece_index(t)
        return self.evaluate_piece(i, t - self.breaks[i])

    def evaluate_piece(self, i: int, tau: float) -> tuple[np.ndarray, np.ndarray]:
        a = self.poly[i]
        e = self.expo[i] * math.exp(self.omega * tau)
        pos = a[0] + tau * (a[1] + tau * (a[2] + tau * a[3])) + e
        vel = a[1] + tau * (2.0 * a[2] + tau * 3.0 * a[3]) + self.omega * e
        return pos, vel

    def sample(self, times) -> tuple[np.ndarray, np.ndarray]:
        """Vectorised :meth:`evaluate` for an array of times: arrays ``(m, 3)``."""
        times = np.asarray(times, dtype=float)
        idx = np.clip(np.searchsorted(self.breaks, times, side="right") - 1, 0, len(self.poly) - 1)
        tau = (times - self.breaks[idx])[:, None]
        a = self.poly[idx]
        e = self.expo[idx] * np.exp(self.omega * tau)
        pos = a[:, 0] + tau * (a[:, 1] + tau * (a[:, 2] + tau * a[:, 3])) + e
        vel = a[:, 1] + tau * (2.0 * a[:, 2] + tau * 3.0 * a[:, 3]) + self.omega * e
        return pos, vel

    def vrp(self, t: float) -> np.ndarray:
        """Eq. (24) on the reference."""
        pos, vel = self.evaluate(t)
        return pos - vel / self.omega

    def start_state(self) -> tuple[np.ndarray, np.ndarray]:
        return self.evaluate_piece(0, 0.0)

    def end_state(self) -> tuple[np.ndarray, np.ndarray]:
        i = len(self.poly) - 1
        return self.evaluate_piece(i, self.breaks[-1] - self.breaks[-2])

    # ---- the CoM of (16) -----------------------------------------------------------------
    def com_coefficients(self, com_start) -> np.ndarray:
        """``K`` of every piece for the CoM that starts at ``com_start`` (module docstring)."""
        w = self.omega
        x = np.asarray(com_start, dtype=float)
        K = np.empty_like(self.expo)
        p0 = self._com_poly()
        for i in range(len(self.poly)):
            K[i] = x - p0[i, 0] - 0.5 * self.expo[i]
            T = self.breaks[i + 1] - self.breaks[i]
            if i + 1 < len(self.poly):
                p = p0[i]
                x = (p[0] + T * (p[1] + T * (p[2] + T * p[3])) + 0.5 * self.expo[i] * math.exp(w * T)
                     + K[i] * math.exp(-w * T))
        return K

    def _com_poly(self) -> np.ndarray:
        """Coefficients of the particular cubic ``p`` of every piece."""
        w = self.omega
        a = self.poly
        p = np.empty_like(a)
        p[:, 3] = a[:, 3]
        p[:, 2] = a[:, 2] - 3.0 * p[:, 3] / w
        p[:, 1] = a[:, 1] - 2.0 * p[:, 2] / w
        p[:, 0] = a[:, 0] - p[:, 1] / w
        return p

    def sample_com(self, times, com_start, K: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
        """The CoM of (16) from ``com_start`` at ``breaks[0]``: positions and velocities ``(m, 3)``.

        ``K``: the result of :meth:`com_coefficients` for ``com_start``, if known."""
        times = np.asarray(times, dtype=float)
        K = self.com_coefficients(com_start) if K is None else K
        p = self._com_poly()
        idx = np.clip(np.searchsorted(self.breaks, times, side="right") - 1, 0, len(self.poly) - 1)
        tau = (times - self.breaks[idx])[:, None]
        q = p[idx]
        x = (q[:, 0] + tau * (q[:, 1] + tau * (q[:, 2] + tau * q[:, 3]))
             + 0.5 * self.expo[idx] * np.exp(self.omega * tau) + K[idx] * np.exp(-self.omega * tau))
        dcm, _ = self.sample(times)
        return x, self.omega * (dcm - x)
