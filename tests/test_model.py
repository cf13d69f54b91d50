"""The analytic model against the paper's own numbers and limits."""

import math

import numpy as np
import pytest

from yarnmd import model

# The paper's cotton fibres ("Critical Hercules twist number"): Lf = 30 mm, d = 16 um,
# mu_m = 0.48, eps_r = 0.08, xi ~ Lf / 3; yarn radius R = 80 um.
LF, D, MU, EPS_R, XI, R_COTTON = 30e-3, 16e-6, 0.48, 0.08, 30e-3 / 3, 80e-6


def test_hercules_number_and_twist_rate_definitions():
    assert model.hercules_number(0.5, 4.0, 2.0, 40.0) == pytest.approx(0.5 * 16 * 2 / 40)
    assert model.twist_rate(4.0, 2.0, 40.0) == pytest.approx(0.2)
    theta = model.twist_for_hercules(3.0, 0.5, 2.0, 40.0)
    assert model.hercules_number(0.5, theta, 2.0, 40.0) == pytest.approx(3.0)


def test_eq2_is_exp_of_075_h():
    assert model.amplification_eq2(0.0) == 1.0
    assert np.log(model.amplification_eq2(4.0)) == pytest.approx(3.0)


def test_eq6b_small_h_limit_is_1_plus_2h_over_3():
    # 2[(H-1)e^H+1]/H^2 = 1 + 2H/3 + H^2/4 + H^3/15 + O(H^4)
    for h in (1e-6, 1e-4, 1e-2):
        assert model.amplification_continuous(h) == pytest.approx(1 + 2 * h / 3 + h ** 2 / 4 + h ** 3 / 15, rel=1e-9)
    assert model.amplification_continuous(0.0) == 1.0
    # both branches agree where they meet
    assert model.amplification_continuous(0.999e-3) == pytest.approx(model.amplification_continuous(1.001e-3),
                                                                     rel=1e-5)


def test_eq6b_is_the_integral_eq6a_over_the_section():
    # eq. 6a: T_M = int_0^R t0 exp(mu theta^2 r / L) dN(r), dN/dr = N r / R^2, T_0 = N t0 / 2
    h = 2.7
    x = np.linspace(0.0, 1.0, 200001)  # r / R
    integrand = np.exp(h * x) * 2 * x  # (1 / T_0) dT_M / d(r/R)
    numeric = float(np.sum((integrand[1:] + integrand[:-1]) / 2 * np.diff(x)))
    assert model.amplification_continuous(h) == pytest.approx(numeric, rel=1e-8)


def test_eq7b_is_the_integral_eq7a_with_uniform_fibre_ends():
    h = 5.0
    x = np.linspace(0.0, 1.0, 1001)      # r / R
    ze = np.linspace(0.0, 0.5, 1001)     # z_e / Lf
    X, Z = np.meshgrid(x, ze, indexing="ij")
    # dN = 2 N r dr / R^2 ; P(z_e) = 2 / Lf ; exponent mu r z_e / p^2 = H (r/R)(z_e/Lf)
    f = 2 * X * 2 * np.exp(h * X * Z)
    numeric = np.trapezoid(np.trapezoid(f, ze, axis=1), x)
    assert model.amplification_staple(h) == pytest.approx(numeric, rel=1e-5)
    assert model.amplification_staple(0.0) == 1.0


def test_cotton_critical_amplification_is_of_order_1e5():
    a_c = model.critical_amplification(EPS_R, LF, D, XI)
    assert 1e5 <= a_c < 1e6  # the paper: "A(H_c) ~ 1e5", dropping constant factors


def test_cotton_critical_hercules_number_is_about_33():
    # The paper rounds A(H_c) to 1e5 and finds H_c ~ 33.
    assert model.inverse_amplification_staple(1e5) == pytest.approx(33, abs=0.5)
    # With the unrounded estimate above H_c moves only logarithmically.
    assert 33 <= model.critical_hercules_number(EPS_R, LF, D, XI) <= 40


def test_cotton_optimal_radius_is_about_80_um():
    assert model.optimal_radius(MU, EPS_R, LF, 30.0) == pytest.approx(80e-6, rel=0.05)


def test_cotton_pitch_is_about_12_mm():
    assert model.pitch(MU, R_COTTON, LF, 33.0) == pytest.approx(1.2e-3, rel=0.05)


def test_hc_scaling_4_ln_lf_over_d_spans_20_to_40():
    low, high = model.critical_hercules_scaling(np.array([1e2, 1e4]), 1.0)
    assert low == pytest.approx(4 * math.log(100))
    # "H_c is in the range 20-40 when Lf/d varies between 1e2 and 1e4" (to one figure)
    assert round(low, -1) == 20 and round(high, -1) == 40


def test_eq5_growth_rate_integrates_to_the_capstan_exponent():
    # t(L) = t0 exp(mu r L / p^2); with theta = L / p that is exp(mu theta^2 r / L)
    mu, r, length, theta = 0.5, 2.0, 120.0, 15.0
    p = length / theta
    assert model.tension_growth_rate(mu, r, p) * length == pytest.approx(
        model.hercules_number(mu, theta, r, length))


def test_inverse_refuses_amplification_below_one():
    with pytest.raises(ValueError, match="must be >= 1"):
        model.inverse_amplification_staple(0.5)


def test_inverse_amplification_undoes_each_law():
    for law in (model.amplification_staple, model.amplification_continuous, model.amplification_eq2):
        for a in (1.0, 3.0, 15.0, 1e4):
            assert law(model.inverse_amplification(a, law)) == pytest.approx(a, rel=1e-9)
    # A(H_c) = t_r / t_0 = 5 with eq. 6b: the H_c validation/rupture compares with
    assert model.inverse_amplification(5.0, model.amplification_continuous) == pytest.approx(2.229, abs=1e-3)
