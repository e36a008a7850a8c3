"""Numerical linearization of a discrete closed-loop map and its modal analysis.

Pure numpy (no Drake). Used by :mod:`dcm_drake.experiments.humanoid_robustness` to
linearize the whole-body loop over one control tick and to find in its spectrum the
modes that eq. (33) predicts (the DCM error at ``-k_xi``, the CoM at ``-1/b``).

Conventions: a discrete map ``x+ = f(x)`` is handled in local coordinates ``z`` about a
base point (tangent-space coordinates for rotations, so ``z`` is a plain vector); its
Jacobian ``A_d = df/dz`` has eigenvalues ``mu``; the continuous-time eigenvalues are
``lambda = log(mu) / T`` (principal branch, ``T`` the period).

Mode identification (:func:`identify_modes`) uses the modal residues of two
impulse responses per axis, from (33): a unit CoM-velocity push along axis ``a`` starts
the DCM at ``b`` with the CoM at rest, and (33) answers with the DCM alone,
``xi_a(t) = b exp(-k_xi t)``; a unit CoM shift along ``a`` with ``xi_a = 0`` (the CoM
velocity ``-1/b``) answers with the CoM alone, ``x_a(t) = exp(-t/b)``. The DCM mode of
axis ``a`` is the eigenvalue with the largest residue in the DCM response to the push,
the CoM mode the one with the largest residue in the CoM response to the shift; each
eigenvalue is used once (a complex pair holds two modes). The residues are computed
from the linearization alone (eigenvectors and left eigenvectors), not from the
eigenvalues' closeness to the formula.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from dcm_drake.errors import InvalidInputError, require_positive


def central_difference_jacobian(f, n: int, steps) -> np.ndarray:
    """``J[:, j] = (f(h_j e_j) - f(-h_j e_j)) / (2 h_j)`` for ``f: R^n -> R^m`` (local
    coordinates: ``f(0)`` is the base point's image). ``steps``: ``h_j`` (scalar or ``n``)."""
    steps = np.broadcast_to(np.asarray(steps, dtype=float), (n,))
    if not np.all(steps > 0.0):
        raise InvalidInputError("steps", "must be > 0", steps.tolist())
    columns = []
    for j in range(n):
        dz = np.zeros(n)
        dz[j] = steps[j]
        columns.append((np.asarray(f(dz), float) - np.asarray(f(-dz), float)) / (2.0 * steps[j]))
    return np.column_stack(columns)


def continuous_eigenvalues(mu, period: float) -> np.ndarray:
    """``log(mu) / T`` (principal branch; ``mu = 0`` gives ``-inf``)."""
    period = require_positive("period", period)
    mu = np.asarray(mu, dtype=complex)
    with np.errstate(divide="ignore"):
        return np.log(mu) / period


def passive_states(J: np.ndarray, candidates) -> list[int]:
    """The states among ``candidates`` that influence no other state of the map: their
    column of ``J`` is zero off the diagonal, iterated (a state read only by passive
    states is passive too). Removing them removes their diagonal entries from the
    spectrum and leaves the rest unchanged (the matrix is block triangular)."""
    n = J.shape[0]
    active = np.ones(n, bool)
    candidates = list(candidates)
    changed = True
    while changed:
        changed = False
        for j in candidates:
            if not active[j]:
                continue
            col = J[:, j].copy()
            col[j] = 0.0
            if not np.any(col[active]):
                active[j] = False
                changed = True
    return [j for j in range(n) if not active[j]]


def modal_fixed_point_step(A_d: np.ndarray, residual, neutral_tol: float) -> tuple[np.ndarray, np.ndarray]:
    """One Newton step for the fixed point of ``x+ = f(x)`` from ``residual = f(x) - x``,
    with the Jacobian ``A_d``: ``dz = -(A_d - I)^-1 r`` in the modal basis, leaving out the
    neutral modes (``|mu - 1| <= neutral_tol``), along which the map has no isolated
    fixed point. Returns ``(dz, r_neutral)``: the step and the part of the residual along
    the neutral modes (the drift per tick that no step can remove)."""
    mu, V = np.linalg.eig(A_d)
    coeff = np.linalg.solve(V, np.asarray(residual, dtype=complex))
    neutral = np.abs(mu - 1.0) <= neutral_tol
    step = np.where(neutral, 0.0, -coeff / np.where(neutral, 1.0, mu - 1.0))
    return np.real(V @ step), np.real(V @ np.where(neutral, coeff, 0.0))


def conjugate_representatives(eigenvalues, tol: float = 0.0) -> np.ndarray:
    """Indices of the eigenvalues with ``Im >= -tol``: one per real eigenvalue and per
    complex-conjugate pair (the one with ``Im > 0``)."""
    return np.flatnonzero(np.imag(eigenvalues) >= -tol)


@dataclass
class ModeMatch:
    """One identified mode: the eigenvalue's index, the eigenvalue, its residue in the
    identifying response and that residue's share of the sum of all residue magnitudes."""

    index: int
    eigenvalue: complex
    residue: complex
    share: float


def modal_residues(V: np.ndarray, U: np.ndarray, C: np.ndarray, B: np.ndarray) -> np.ndarray:
    """``r_i = (C v_i)(u_i B)``: the response ``C A^k B = sum_i r_i mu_i^k`` (``V`` right
    eigenvectors as columns, ``U = V^-1``)."""
    return (np.asarray(C) @ V) * (U @ np.asarray(B))


def identify_modes(eigenvalues, V: np.ndarray, responses: dict) -> dict:
    """Greedy assignment of eigenvalues to named responses by residue magnitude.

    ``responses``: ``{name: (C, B)}``, an output row and an input column each. Every
    name gets the not yet assigned eigenvalue with the largest ``|residue|`` (names
    processed in the order of their largest residues), so that one eigenvalue (of a
    complex pair: one of the two) answers one name. Returns ``{name: ModeMatch}``.
    """
    eigenvalues = np.asarray(eigenvalues, dtype=complex)
    U = np.linalg.inv(V)
    residues = {name: modal_residues(V, U, C, B) for name, (C, B) in responses.items()}
    pending = dict(residues)
    taken: set[int] = set()
    matches = {}
    while pending:
        best = None
        for name, r in pending.items():
            mags = np.abs(r)
            mags[list(taken)] = -1.0
            i = int(np.argmax(mags))
            if best is None or mags[i] > best[2]:
                best = (name, i, mags[i])
        name, i, _ = best
        r = pending.pop(name)
        taken.add(i)
        matches[name] = ModeMatch(i, complex(eigenvalues[i]), complex(r[i]),
                                  float(np.abs(r[i]) / max(np.sum(np.abs(r)), 1e-300)))
    return matches


def constrained_inverse_inertia(M: np.ndarray, Jc: np.ndarray) -> np.ndarray:
    """``P = M^-1 - M^-1 Jc^T (Jc M^-1 Jc^T)^+ Jc M^-1``: the velocity change ``P J^T p``
    caused by an impulse ``p`` (applied through ``J``) with the contacts ``Jc v = 0`` held
    (``Jc P = 0``)."""
    Minv = np.linalg.inv(M)
    if Jc.size == 0:
        return Minv
    G = Jc @ Minv
    return Minv - G.T @ np.linalg.pinv(G @ Jc.T) @ G


def matrix_pencil(signals, dt: float, order: int, pencil: int | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Sum-of-exponentials fit of uniformly sampled ``signals`` (``(n_samples,)`` or
    ``(n_samples, n_channels)``, common poles) by the matrix-pencil method (Hua and
    Sarkar 1990): the stacked Hankel matrices, their rank-``order`` SVD, the poles as the
    eigenvalues of the shift-invariance pencil. Returns ``(lambda, amplitudes)``: the
    continuous poles ``log(z) / dt`` and the least-squares amplitudes per channel
    ``(order, n_channels)``."""
    dt = require_positive("dt", dt)
    y = np.asarray(signals, dtype=float)
    if y.ndim == 1:
        y = y[:, None]
    n = y.shape[0]
    L = n // 3 if pencil is None else int(pencil)
    if not (order >= 1 and order <= L < n - order):
        raise InvalidInputError("matrix_pencil.order", f"must satisfy 1 <= order <= pencil ({L}) < n - order", order)
    H = np.vstack([np.lib.stride_tricks.sliding_window_view(y[:, c], L + 1) for c in range(y.shape[1])])
    _, _, Vh = np.linalg.svd(H, full_matrices=False)
    Vr = Vh[:order].T  # (L + 1, order)
    z = np.linalg.eigvals(np.linalg.pinv(Vr[:-1]) @ Vr[1:])
    k = np.arange(n)[:, None]
    Z = z[None, :] ** k
    amplitudes = np.linalg.lstsq(Z, y.astype(complex), rcond=None)[0]
    with np.errstate(divide="ignore"):
        return np.log(z.astype(complex)) / dt, amplitudes


def effective_matrix(C: np.ndarray, V_pair: np.ndarray, eigenvalues) -> np.ndarray:
    """The dynamics restricted to the invariant subspace spanned by two modes, in the
    coordinates ``C z`` (2 rows, e.g. one axis' CoM and DCM): ``T diag(lambda) T^-1`` with
    ``T = C V_pair``. For the DCM and CoM modes of one axis this is the whole-body loop's
    own (33) for that axis, ``[[-1/b, 1/b], [0, -k_xi]]`` in the ideal case."""
    T = np.asarray(C) @ np.asarray(V_pair)
    A = T @ np.diag(np.asarray(eigenvalues, complex)) @ np.linalg.inv(T)
    return np.real_if_close(A, tol=1e6)
