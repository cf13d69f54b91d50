"""yarnmd.fits: the lines the analyses share, against a naive reference and against the
scatter of their estimates over noisy data."""

import math

import numpy as np
import pytest

from yarnmd.fits import line_fit, slope_through_origin


def naive_least_squares(A, y):
    """(coefficients, standard errors) of y = A c, written out: (A^T A)^-1 A^T y, with the
    covariance s^2 (A^T A)^-1 and s^2 the residual variance on n - p degrees of freedom."""
    inverse = np.linalg.inv(A.T @ A)
    c = inverse @ A.T @ y
    s2 = float(np.sum((y - A @ c) ** 2)) / (len(y) - A.shape[1])
    return c, np.sqrt(s2 * np.diag(inverse))


def test_both_fits_match_the_naive_reference():
    rng = np.random.default_rng(1)
    x = rng.uniform(0, 5, 12)
    y = 0.7 + 1.9 * x + rng.normal(0, 0.3, 12)
    (a, b), (sa, sb) = naive_least_squares(np.column_stack([np.ones_like(x), x]), y)
    line = line_fit(x, y)
    assert (line.intercept, line.slope, line.intercept_stderr, line.slope_stderr, line.n) == pytest.approx(
        (a, b, sa, sb, 12), rel=1e-12)
    assert line(2.0) == pytest.approx(a + 2 * b, rel=1e-12)
    (k,), (sk,) = naive_least_squares(x[:, None], y)
    assert slope_through_origin(x, y) == pytest.approx((k, sk, 12), rel=1e-12)


def test_the_stated_errors_are_the_scatter_of_the_estimates():
    rng = np.random.default_rng(2)
    x = np.linspace(0, 4, 10)
    fits = [line_fit(x, 0.5 + 2.0 * x + rng.normal(0, 0.2, x.size)) for _ in range(2000)]
    for name in ("intercept", "slope"):
        estimates = np.array([getattr(f, name) for f in fits])
        stated = np.array([getattr(f, f"{name}_stderr") for f in fits])
        assert estimates.mean() == pytest.approx({"intercept": 0.5, "slope": 2.0}[name], abs=3 * estimates.std() / 40)
        # the mean of s is below sigma by the factor c4(8 dof) = 0.9693; 2000 fits scatter it by ~1.6 %
        assert stated.mean() / 0.9693 == pytest.approx(estimates.std(), rel=0.05)


def test_too_few_points_give_nan_not_an_error():
    assert all(math.isnan(v) for v in (line_fit([1.0], [2.0]).slope, line_fit([1.0, 1.0], [2.0, 3.0]).slope))
    two = line_fit([0.0, 1.0], [1.0, 3.0])
    assert (two.intercept, two.slope) == (1.0, 2.0) and math.isnan(two.slope_stderr)
    slope, stderr, n = slope_through_origin([2.0], [4.0])
    assert (slope, n) == (2.0, 1) and math.isnan(stderr)
