"""The least-squares lines yarnmd's analyses share (pure numpy).

- :func:`slope_through_origin`: y = slope x, as the paper fits ln(T_M/T_0) against gamma^2,
  L/R or H (eq. 2 has no intercept: an untwisted yarn has T_M = T_0);
- :func:`line_fit`: y = intercept + slope x with both free, to test that intercept.

Both give standard errors from the residuals (ordinary least squares, equal weights).
``yarnmd.analysis`` fits the twist law through the origin with the first; ``yarnmd.experiments``
adds each series' T_0 error to its slopes.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


def slope_through_origin(x, y) -> tuple[float, float, int]:
    """(slope, standard error, n) of y = slope x by least squares through the origin; the error
    from the residuals with n - 1 degrees of freedom (NaN below two points)."""
    x, y = np.asarray(x, float), np.asarray(y, float)
    n = len(x)
    sxx = float(np.sum(x * x))
    if n == 0 or sxx == 0:
        return float("nan"), float("nan"), n
    slope = float(np.sum(x * y) / sxx)
    stderr = math.sqrt(float(np.sum((y - slope * x) ** 2)) / (n - 1) / sxx) if n >= 2 else float("nan")
    return slope, stderr, n


@dataclass(frozen=True)
class Line:
    """y = intercept + slope x fitted by least squares over n points, with standard errors
    from the residuals (n - 2 degrees of freedom; NaN below three points)."""

    intercept: float
    intercept_stderr: float
    slope: float
    slope_stderr: float
    n: int

    def __call__(self, x):
        """The line's y at ``x``."""
        return self.intercept + self.slope * np.asarray(x, float)


def line_fit(x, y) -> Line:
    """y = intercept + slope x by least squares, both free (all NaN with fewer than two
    distinct x, the errors NaN with fewer than three points)."""
    x, y = np.asarray(x, float), np.asarray(y, float)
    n = len(x)
    nan = float("nan")
    if n < 2 or float(np.ptp(x)) == 0:
        return Line(nan, nan, nan, nan, n)
    mean_x = float(np.mean(x))
    sxx = float(np.sum((x - mean_x) ** 2))
    slope = float(np.sum((x - mean_x) * (y - np.mean(y))) / sxx)
    intercept = float(np.mean(y)) - slope * mean_x
    if n < 3:
        return Line(intercept, nan, slope, nan, n)
    s2 = float(np.sum((y - intercept - slope * x) ** 2)) / (n - 2)
    return Line(intercept, math.sqrt(s2 * (1.0 / n + mean_x ** 2 / sxx)), slope, math.sqrt(s2 / sxx), n)
