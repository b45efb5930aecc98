"""The orthogonalization principle (thesis 2.18-2.25), numpy only."""

from __future__ import annotations

import numpy as np


def pseudo_inverse(J_phi):
    """J_phi^+ = J_phi^T (J_phi J_phi^T)^-1 (2.20); J_phi (l, n) of full row rank -> (n, l)."""
    J_phi = np.atleast_2d(np.asarray(J_phi, float))
    return J_phi.T @ np.linalg.inv(J_phi @ J_phi.T)


def projections(J_phi):
    """(J_phi^+, P, Q) with P = J_phi^+ J_phi (2.19) and Q = I - P (2.21).

    P projects onto the normal (force) subspace, Q onto the tangent (motion) subspace; both are
    symmetric idempotents with QP = 0, J_phi Q = 0 and Q J_phi^T = 0.
    """
    J_phi = np.atleast_2d(np.asarray(J_phi, float))
    Jp = pseudo_inverse(J_phi)
    P = Jp @ J_phi
    return Jp, P, np.eye(J_phi.shape[1]) - P


def pseudo_inverse_dot(J_phi, J_phi_dot):
    """Directional derivative of J_phi^+ given that of J_phi (docs/papers.md AN2, analytic form):
    d(J^+) = dJ^T S - J^T S (dJ J^T + J dJ^T) S, with S = (J J^T)^-1."""
    J = np.atleast_2d(np.asarray(J_phi, float))
    dJ = np.atleast_2d(np.asarray(J_phi_dot, float))
    S = np.linalg.inv(J @ J.T)
    return dJ.T @ S - J.T @ S @ (dJ @ J.T + J @ dJ.T) @ S


def projections_dot(J_phi, J_phi_dot):
    """(d J^+, d Q) along the direction that gives ``J_phi_dot``: dQ = -(dJ^+ J + J^+ dJ)."""
    J = np.atleast_2d(np.asarray(J_phi, float))
    dJ = np.atleast_2d(np.asarray(J_phi_dot, float))
    dJp = pseudo_inverse_dot(J, dJ)
    return dJp, -(dJp @ J + pseudo_inverse(J) @ dJ)


_I3 = np.eye(3)


def rank1_projections(j):
    """(J_phi^+, Q) of one constraint row j (n,): J^+ = j^T (j j^T)^-1 (2.20), Q = I - J^+ j
    (2.19, 2.21). The same floating-point operations as :func:`projections` on ``j[None, :]``
    (bitwise the same values) without a general matrix inverse: ~2 us instead of ~10."""
    Jp = j * (1.0 / j.dot(j))
    eye = _I3 if j.shape[0] == 3 else np.eye(j.shape[0])
    return Jp, eye - np.multiply.outer(Jp, j)
