"""The peak and the rupture of one measured traction curve (no LAMMPS, no files).

:func:`find_peak` gives T_M, T_r and the failure mode (see :mod:`yarnmd.experiments` for the
rules); :func:`isolated_spikes` finds the samples a glitch of the tester put far off their
neighbours, which would otherwise move the peak.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .measure import largest_running_mean

#: The parabola is fitted where the running mean is within this fraction of its maximum.
PEAK_CAP = 0.02

def running_mean(values: np.ndarray, window: int) -> np.ndarray:
    """Centred running mean over ``window`` samples, shape (n,); the window shrinks at the ends."""
    v = np.asarray(values, float)
    window = max(1, min(window, len(v)))
    c = np.concatenate([[0.0], np.cumsum(v)])
    i = np.arange(len(v))
    lo = np.clip(i - (window - 1) // 2, 0, len(v))
    hi = np.clip(i + window // 2 + 1, 0, len(v))
    return (c[hi] - c[lo]) / (hi - lo)


def noise_level(force: np.ndarray) -> float:
    """sigma of the noise on a sampled force, from the median absolute deviation of its
    successive differences (a smooth curve's own change per sample is far smaller)."""
    d = np.diff(np.asarray(force, float))
    return float(1.4826 * np.median(np.abs(d - np.median(d))) / math.sqrt(2.0))


@dataclass(frozen=True)
class Peak:
    """What one curve gives (forces in N, displacements in m from the first row)."""

    T_M: float
    T_M_error: float
    displacement_at_peak: float
    T_r: float            # NaN without a rupture
    T_r_error: float
    displacement_at_rupture: float
    failure_mode: str     # "sliding" or "breaking"
    capped_by_rupture: bool
    method: str           # "parabola", "running_mean" or "rupture"
    noise: float


def line_fit(x, y, at: float) -> tuple[float, float, float]:
    """(value at ``at``, its standard error, residual std) of y = a + b x by least squares;
    NaN where there are too few points (two for the value, three for the errors)."""
    x, y = np.asarray(x, float), np.asarray(y, float)
    if len(np.unique(np.round(x, 12))) < 2:
        return float("nan"), float("nan"), float("nan")
    A = np.column_stack([np.ones_like(x), x - at])
    coef, *_ = np.linalg.lstsq(A, y, rcond=None)
    if len(x) < 3:
        return float(coef[0]), float("nan"), float("nan")
    s2 = float(np.sum((y - A @ coef) ** 2)) / (len(x) - 2)
    return float(coef[0]), math.sqrt(s2 * np.linalg.inv(A.T @ A)[0, 0]), math.sqrt(s2)


def parabola_vertex(x, f) -> tuple[float, float, float] | None:
    """(vertex value, its standard error, vertex position) of a least-squares parabola
    through (x, f), or None when it has no maximum inside the points."""
    if len(x) < 7:
        return None
    x0, scale = float(np.mean(x)), float(np.ptp(x)) or 1.0
    u = (x - x0) / scale
    A = np.column_stack([np.ones_like(u), u, u * u])
    coef, *_ = np.linalg.lstsq(A, f, rcond=None)
    a, b, c = coef
    if c >= 0:
        return None
    uv = -b / (2 * c)
    if not u.min() <= uv <= u.max():
        return None
    s2 = float(np.sum((f - A @ coef) ** 2)) / (len(x) - 3)
    cov = s2 * np.linalg.inv(A.T @ A)
    g = np.array([1.0, -b / (2 * c), b * b / (4 * c * c)])
    return float(a - b * b / (4 * c)), math.sqrt(float(g @ cov @ g)), x0 + uv * scale


def find_peak(displacement, force, smoothing: int = 11, rupture_drop: float = 0.15,
              peak: str = "parabola") -> Peak:
    """T_M, T_r and the failure mode of one curve (see the module doc)."""
    x = np.asarray(displacement, float) - float(displacement[0])
    f = np.asarray(force, float)
    w = max(1, int(smoothing))
    sigma = noise_level(f)
    smooth = running_mean(f, w)
    # a rupture: the running mean falls by rupture_drop of the largest force within w samples
    top = float(smooth.max())
    fall = smooth[w:] - smooth[:-w] if len(f) > w else np.array([])
    falls = np.flatnonzero(fall < -rupture_drop * top)
    T_r = T_r_err = x_r = float("nan")
    end = len(f)
    if falls.size:
        i = int(falls[0])
        span = np.arange(i, min(i + 2 * w + 1, len(f) - 1))
        j = int(span[np.argmin(f[span + 1] - f[span])])  # the force falls between samples j and j + 1
        lo = max(0, j - w + 1)
        if j - lo >= 2:
            T_r, T_r_err, _ = line_fit(x[lo:j + 1], f[lo:j + 1], at=x[j])
        else:
            T_r, T_r_err = float(np.mean(f[lo:j + 1])), float("nan")
        x_r, end = float(x[j]), j + 1
    s = smooth[:end]
    k = int(np.argmax(s))
    cap_depth = max(PEAK_CAP * s[k], 3 * sigma / math.sqrt(w))
    lo = k
    while lo > 0 and s[lo - 1] >= s[k] - cap_depth:
        lo -= 1
    hi = k
    while hi < end - 1 and s[hi + 1] >= s[k] - cap_depth:
        hi += 1
    if falls.size and hi >= end - 1 - w // 2:
        # the yarn broke while the force was still at its peak: T_M is the rupture force
        return Peak(T_r, T_r_err, x_r, T_r, T_r_err, x_r, "breaking", True, "rupture", sigma)
    if peak == "max":
        # the largest sample before any rupture: biased up by the noise (about 3 sigma over a
        # few hundred samples of the cap), but free of any assumption on the peak's shape
        m = int(np.argmax(f[:end]))
        return Peak(float(f[m]), sigma, float(x[m]), T_r, T_r_err, x_r, "breaking" if falls.size else "sliding",
                    False, "max", sigma)
    vertex = parabola_vertex(x[lo:hi + 1], f[lo:hi + 1]) if peak == "parabola" else None
    if vertex is not None:
        T_M, T_M_err, x_M, method = *vertex, "parabola"
    else:
        # the largest full-window running mean, yarnmd.measure.peak_tension's rule on a run's history
        T_M, m = largest_running_mean(f[:end], w)
        T_M_err, x_M, method = sigma / math.sqrt(w), float(x[min(m + w // 2, end - 1)]), "running_mean"
    return Peak(T_M, T_M_err, x_M, T_r, T_r_err, x_r, "breaking" if falls.size else "sliding", False, method, sigma)


#: A sample is a spike when it lies this many noise sigmas off the median of its neighbours...
SPIKE_SIGMAS = 12.0
#: ...and also by more than this fraction of the curve's largest force (its median-smoothed top).
SPIKE_FRACTION = 0.05


def isolated_spikes(force) -> np.ndarray:
    """Indices of the samples that a glitch put far from both sides of the curve, shape (k,).

    A sample is a spike when it differs from the median of the five samples centred on it
    by more than SPIKE_SIGMAS noise sigmas and SPIKE_FRACTION of the curve's top. A median
    of five follows a rupture (a step) and the curve's own shape, so only samples that
    jump away and come back (one or two of them) stand out; non-finite samples are not
    looked at here (the reader refuses them)."""
    f = np.asarray(force, float)
    if len(f) < 5:
        return np.array([], int)
    padded = np.concatenate([f[:1].repeat(2), f, f[-1:].repeat(2)])
    windows = np.lib.stride_tricks.sliding_window_view(padded, 5)
    median = np.median(windows, axis=1)
    off = np.abs(f - median)
    sigma = noise_level(f)
    top = float(np.max(np.abs(median)))
    return np.flatnonzero((off > SPIKE_SIGMAS * sigma) & (off > SPIKE_FRACTION * top))
