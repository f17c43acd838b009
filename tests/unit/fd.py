"""Central finite differences of a right-hand side, the reference the analytic Jacobians are tested
against (test_uniform_jacobian, test_uniform_reduced)."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np


def central_jacobian(
    rhs: Callable[[float, np.ndarray], np.ndarray], t: float, y: np.ndarray
) -> np.ndarray:
    """∂rhs/∂y at (t, y), column j by (rhs(y + h e_j) − rhs(y − h e_j))/(2h), h = 1e-6·max(1, |y_j|)."""
    cols = []
    for j in range(len(y)):
        h = 1e-6 * max(1.0, abs(y[j]))
        yp, ym = y.copy(), y.copy()
        yp[j] += h
        ym[j] -= h
        cols.append((rhs(t, yp) - rhs(t, ym)) / (2 * h))
    return np.column_stack(cols)
