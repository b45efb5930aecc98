"""Dense 3x3 algebra on plain floats: numpy's per-call cost is several times the arithmetic on
matrices this small, and the task Jacobians of every arm here are 3x3."""

from __future__ import annotations

import math

import numpy as np


def solve3(A, b) -> np.ndarray:
    """x with A x = b for a 3x3 A by the adjugate (Cramer's rule), on plain floats: a few us
    where LAPACK's ``numpy.linalg.solve`` costs ~20 on a matrix this small. A is a (3, 3) array
    or three rows of three floats, b a 3-vector; returns a float64 (3,) array. Raises
    ``numpy.linalg.LinAlgError`` for a singular (or non-finite) A, like ``numpy.linalg.solve``."""
    (a, b_, c), (d, e, f), (g, h, i) = A.tolist() if type(A) is np.ndarray else A
    r1, r2, r3 = b.tolist() if type(b) is np.ndarray else b
    co = (e * i - f * h, f * g - d * i, d * h - e * g)  # cofactors of the first row
    det = a * co[0] + b_ * co[1] + c * co[2]
    if det == 0.0 or not math.isfinite(det):
        raise np.linalg.LinAlgError("singular matrix")
    x1 = r1 * co[0] + r2 * (c * h - b_ * i) + r3 * (b_ * f - c * e)
    x2 = r1 * co[1] + r2 * (a * i - c * g) + r3 * (c * d - a * f)
    x3 = r1 * co[2] + r2 * (b_ * g - a * h) + r3 * (a * e - b_ * d)
    return np.array((x1 / det, x2 / det, x3 / det))


def floats3(v) -> tuple:
    """A 3-vector (array, list or tuple) as a sequence of plain floats (a tuple or list stays as
    it is: read it, do not change it)."""
    t = type(v)
    if t is tuple or t is list:
        return v
    if t is np.ndarray and v.dtype == np.float64:
        return v.tolist()
    return np.asarray(v, float).tolist()


def floats_n(value, n: int) -> list:
    """An observation entry as a list of n floats (the fast path: a float64 array of shape
    (n,), as the envs return)."""
    if type(value) is np.ndarray and value.shape == (n,):
        return value.tolist()
    return np.asarray(value, float).reshape(n).tolist()


def dot3(a, b) -> float:
    """a . b of two 3-vectors of floats, summed left to right as numpy's dot of (3,) arrays
    sums them (the same value; a test checks it)."""
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def norm3(v) -> float:
    """||v|| of a 3-vector, the same value as np.linalg.norm (sqrt of the dot) at ~1/5 the cost."""
    return math.sqrt(v.dot(v))


def tangent_part(j, w) -> np.ndarray:
    """Q w with Q = I - J_phi^+ J_phi of one constraint row j (2.19-2.21): w - j (j.w)/(j.j),
    without forming Q."""
    return w - j * (j.dot(w) / j.dot(j))
