"""Measurements on bead positions (pure numpy): twist angle, yarn radius, twist rate, H.

Orthoradial end forces set a torque, not an angle, so yarnmd never trusts the nominal
twist: it measures theta from where the beads are.

- The yarn axis is the line along z through the (x, y) centroid of all beads.
- A fibre's azimuth phi(z) about that axis is unwrapped along the chain and fitted by a
  straight line; its twist is theta_i = (d phi / dz) * L_i with L_i the fibre's span in z.
  Fibres whose mean distance from the axis is below a quarter of the fibre diameter have
  no usable azimuth and are left out of the twist (they are reported as NaN).
- The yarn radius is R = sqrt(2 <r^2>) over all beads, the radius of the uniform disc
  with the same second moment (as in :mod:`yarnmd.geometry`).
- The length L in gamma = R theta / L and H = mu theta^2 R / L is the yarn's extent
  along z, or, for a staple yarn (``fibre_length=True``), the median span of a fibre:
  theta is then the twist over one fibre length and gamma = R / p with p the reduced
  pitch, so H = mu theta^2 R / Lf = mu R Lf / p^2 (after eq. 7b).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import model


@dataclass(frozen=True)
class TwistMeasurement:
    """Twist of a yarn measured from bead positions (angles in rad, lengths in m)."""

    fibre_twist: np.ndarray   # (N,) theta_i per fibre, NaN where undefined
    fibre_radius: np.ndarray  # (N,) mean distance of each fibre from the axis
    radius: float             # R = sqrt(2 <r^2>) over all beads
    length: float             # L: the yarn's extent along z, or a staple fibre's span

    @property
    def twist_angle(self) -> float:
        """Median theta over the fibres."""
        return float(np.nanmedian(self.fibre_twist))

    @property
    def twist_spread(self) -> float:
        """Half the interquartile range of theta over the fibres."""
        q1, q3 = np.nanpercentile(self.fibre_twist, [25, 75])
        return float(0.5 * (q3 - q1))

    @property
    def twist_rate(self) -> float:
        """gamma = R theta / L."""
        return float(model.twist_rate(self.twist_angle, self.radius, self.length))

    def hercules_number(self, friction: float) -> float:
        """H = mu theta^2 R / L with the measured theta and R."""
        return float(model.hercules_number(friction, self.twist_angle, self.radius, self.length))

    def as_dict(self) -> dict:
        return {"theta": self.twist_angle, "theta_spread": self.twist_spread,
                "theta_turns": self.twist_angle / (2 * np.pi), "R": self.radius, "L": self.length,
                "gamma": self.twist_rate,
                "theta_per_fibre": [None if np.isnan(t) else float(t) for t in self.fibre_twist]}


def measure_twist(positions: np.ndarray, fibre: np.ndarray, fibre_diameter: float,
                  fibre_length: bool = False) -> TwistMeasurement:
    """Measure the twist of a yarn.

    positions: (M, 3) bead positions in m, each fibre's beads in chain order;
    fibre: (M,) fibre index 0..N-1 of each bead;
    fibre_length: L is the median span of a fibre (staple yarns), not the yarn's extent.
    """
    positions = np.asarray(positions, dtype=float)
    fibre = np.asarray(fibre)
    axis = positions[:, :2].mean(axis=0)
    xy = positions[:, :2] - axis
    r = np.sqrt(np.sum(xy ** 2, axis=1))
    n = int(fibre.max()) + 1
    twist = np.full(n, np.nan)
    mean_r = np.zeros(n)
    span = np.zeros(n)
    for i in range(n):
        sel = fibre == i
        z = positions[sel, 2]
        mean_r[i] = r[sel].mean()
        span[i] = z.max() - z.min()
        if mean_r[i] < 0.25 * fibre_diameter or len(z) < 3:
            continue
        phi = np.unwrap(np.arctan2(xy[sel, 1], xy[sel, 0]))
        slope = np.polyfit(z, phi, 1)[0]
        twist[i] = slope * (z.max() - z.min())
    z_all = positions[:, 2]
    length = float(np.median(span)) if fibre_length else float(z_all.max() - z_all.min())
    return TwistMeasurement(fibre_twist=twist, fibre_radius=mean_r,
                            radius=float(np.sqrt(2.0 * np.mean(r ** 2))), length=length)


#: Displacement mode: T_M is the peak of the grip force averaged over this many chunks
#: (2 transit times at the default chunk of L/2c). One chunk's average still rings with the
#: elastic waves, +-3 % on an untwisted yarn, and the peak of a ringing curve is biased up.
PEAK_WINDOW_CHUNKS = 4


def slips_from_displacements(fibre_dz: np.ndarray, brush: np.ndarray) -> np.ndarray:
    """Each fibre's slip from its mean axial displacement ``fibre_dz`` (per fibre): along its
    pulling direction (brush 0, A, is pulled down; brush 1, B, up) and relative to the mean
    of the other brush, so a common drift or stretch of the whole yarn cancels."""
    in_a = brush == 0
    return np.where(in_a, -(fibre_dz - fibre_dz[~in_a].mean()), fibre_dz - fibre_dz[in_a].mean())


def largest_running_mean(values, window: int) -> tuple[float, int]:
    """(value, index of its first sample) of the largest mean over ``window`` successive
    values (the largest value when there are fewer)."""
    v = np.asarray(values, dtype=float)
    if len(v) < window:
        return float(v.max()), int(np.argmax(v))
    means = np.convolve(v, np.ones(window) / window, mode="valid")
    k = int(np.argmax(means))
    return float(means[k]), k


def peak_tension(tension) -> float:
    """T_M from the per-chunk tensions T of a displacement-mode run: the largest running
    mean over PEAK_WINDOW_CHUNKS chunks (the largest value when the run is shorter)."""
    return largest_running_mean(tension, PEAK_WINDOW_CHUNKS)[0]
