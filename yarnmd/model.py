"""The paper's analytic model as pure functions (Seguin & Crassous, PRL 128, 078002, 2022).

Equation numbers are the paper's. Angles in radians, lengths in any one unit.
Functions accept floats or numpy arrays.
"""

from __future__ import annotations

import math

import numpy as np

#: The collapse coefficient of eq. 2: ln(T_M / T_0) = 0.75 H.
EQ2_SLOPE = 0.75
#: mu / mu_m in the paper's simulations and in its experiments.
MU_OVER_MU_M_SIMULATION = 1.13
MU_OVER_MU_M_EXPERIMENT = 0.63


def twist_rate(twist_angle, radius, length):
    """gamma = R theta / L, the twist rate (the paper assumes gamma << 1)."""
    return radius * np.asarray(twist_angle) / length


def hercules_number(friction, twist_angle, radius, length):
    """Hercules twist number H = mu theta^2 R / L (defined after eq. 2)."""
    return friction * np.asarray(twist_angle) ** 2 * radius / length


def hercules_number_staple(friction, radius, fibre_length, reduced_pitch):
    """Hercules number of a staple yarn, H = mu R Lf / p^2 (after eq. 7b), p = P / 2 pi."""
    return friction * radius * fibre_length / np.asarray(reduced_pitch) ** 2


def reference_tension(fibres_per_section, t0, staple=False):
    """The tension T_0 that T_M is measured against: N t_0 / 2 for two brushes (one brush's
    fibres pulled at t_0; eq. 6b), N t_0 for a staple yarn (all N fibres of a section; eq. 7b)."""
    return fibres_per_section * t0 * (1.0 if staple else 0.5)


def amplification_eq2(hercules, slope=EQ2_SLOPE):
    """T_M / T_0 = exp(0.75 H), the fitted collapse of all data (eq. 2)."""
    return np.exp(slope * np.asarray(hercules))


def amplification_continuous(hercules):
    """T_M / T_0 = 2 [(H - 1) e^H + 1] / H^2 for continuous fibres (eq. 6b), T_0 = N t_0 / 2.

    Near H = 0 the closed form loses precision to cancellation, so below H = 1e-3 the
    series 1 + 2H/3 + H^2/4 + H^3/15 is used (the error there is below 1e-13).
    """
    h = np.asarray(hercules, dtype=float)
    small = np.abs(h) < 1e-3
    safe = np.where(small, 1.0, h)
    exact = 2.0 * ((safe - 1.0) * np.exp(safe) + 1.0) / safe ** 2
    series = 1.0 + 2.0 * h / 3.0 + h ** 2 / 4.0 + h ** 3 / 15.0
    out = np.where(small, series, exact)
    return out if out.ndim else float(out)


def amplification_staple(hercules):
    """A(H) = 2 [e^(H/2) - (1 + H/2)] / (H/2)^2 for staple fibres (eq. 7b); T_M = N t_0 A(H).

    A(0) = 1; below H = 1e-3 the series 1 + H/6 + H^2/48 is used.
    """
    h = np.asarray(hercules, dtype=float)
    x = h / 2.0
    small = np.abs(h) < 1e-3
    safe = np.where(small, 1.0, x)
    exact = 2.0 * (np.exp(safe) - (1.0 + safe)) / safe ** 2
    series = 1.0 + h / 6.0 + h ** 2 / 48.0
    out = np.where(small, series, exact)
    return out if out.ndim else float(out)


def tension_growth_rate(friction, radius_of_fibre, reduced_pitch):
    """d ln t / dz = mu r / p^2 along a helical fibre at radius r (eq. 5)."""
    return friction * np.asarray(radius_of_fibre) / np.asarray(reduced_pitch) ** 2


def critical_amplification(rupture_strain, fibre_length, fibre_diameter, tortuosity):
    """A(H_c) = t_r / t_0 ~ eps_r Lf^3 / (xi d^2), from t_r ~ eps_r E d^2, t_0 ~ E d^4 xi / Lf^3."""
    return rupture_strain * fibre_length ** 3 / (tortuosity * fibre_diameter ** 2)


def critical_hercules_number(rupture_strain, fibre_length, fibre_diameter, tortuosity):
    """H_c solving A(H_c) = eps_r Lf^3 / (xi d^2) with A of eq. 7b (the spinning transition)."""
    target = critical_amplification(rupture_strain, fibre_length, fibre_diameter, tortuosity)
    return inverse_amplification_staple(target)


def inverse_amplification(amplification, law=None):
    """The H >= 0 with law(H) = amplification, by bisection; ``law`` is increasing from
    law(0) = 1: eq. 7b's A (the default), eq. 6b's ``amplification_continuous`` or eq. 2."""
    law = amplification_staple if law is None else law
    if amplification < 1.0:
        raise ValueError(f"amplification = {amplification!r}: must be >= 1 (A(0) = 1)")
    lo, hi = 0.0, 1.0
    while law(hi) < amplification:
        hi *= 2.0
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        if law(mid) < amplification:
            lo = mid
        else:
            hi = mid
    return 0.5 * (lo + hi)


def inverse_amplification_staple(amplification):
    """The H >= 0 with A(H) = amplification (eq. 7b)."""
    return inverse_amplification(amplification, amplification_staple)


def critical_hercules_scaling(fibre_length, fibre_diameter):
    """H_c ~ 4 ln(Lf / d), the paper's simple scaling for xi ~ Lf and A ~ exp(H/2)."""
    return 4.0 * np.log(np.asarray(fibre_length) / fibre_diameter)


def optimal_radius(friction, rupture_strain, fibre_length, critical_hercules):
    """R_opt = 2 mu eps_r Lf / H_c, the largest yarn that reaches H_c unbroken (eq. 8)."""
    return 2.0 * friction * rupture_strain * fibre_length / critical_hercules


def pitch(friction, radius, fibre_length, hercules):
    """The pitch P = 2 pi sqrt(mu R Lf / H) at which a staple yarn has Hercules number H."""
    return 2.0 * math.pi * np.sqrt(friction * radius * fibre_length / np.asarray(hercules))


def twist_for_hercules(hercules, friction, radius, length):
    """The twist angle theta (rad) with H = mu theta^2 R / L."""
    return np.sqrt(np.asarray(hercules) * length / (friction * radius))
