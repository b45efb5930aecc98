"""Dense 3x3 algebra on plain floats: numpy's per-call cost is several times the arithmetic on
matrices this small, and the task Jacobians of every arm here are 3x3."""

from __future__ import annotations

import math

import numpy as np


def solve3(A, b) -> np.ndarray:
    """x with A x = b for a (3, 3) A by the adjugate (a few us instead of LAPACK's ~20).

    Raises ``numpy.linalg.LinAlgError`` for a singular (or non-finite) A, like
    ``numpy.linalg.solve``.
    """
    (a, b_, c), (d, e, f), (g, h, i) = np.asarray(A, float).tolist()
    r1, r2, r3 = np.asarray(b, float).tolist()
    co = (e * i - f * h, f * g - d * i, d * h - e * g)  # cofactors of the first row
    det = a * co[0] + b_ * co[1] + c * co[2]
    if det == 0.0 or not math.isfinite(det):
        raise np.linalg.LinAlgError("singular matrix")
    x1 = r1 * co[0] + r2 * (c * h - b_ * i) + r3 * (b_ * f - c * e)
    x2 = r1 * co[1] + r2 * (a * i - c * g) + r3 * (c * d - a * f)
    x3 = r1 * co[2] + r2 * (b_ * g - a * h) + r3 * (a * e - b_ * d)
    return np.array([x1, x2, x3]) / det
