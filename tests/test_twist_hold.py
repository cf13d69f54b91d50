"""How the twist is held under load (protocol.twist_hold), on the 4-fibre yarn (360 beads).

With the orthoradial end force s fixed at t_0 r theta / L while the pulled ends go to t,
a static helix must flatten: the yarn untwists under load and amplifies less. Grips on
the pulled ends (held in x, y) keep the twist, and so does an s that grows with t.
"""

import math

import pytest

from yarnmd.build import build
from yarnmd.config import load_config
from yarnmd.simulation import run

pytestmark = pytest.mark.lammps

TINY = ["yarn.n_fibres=4", "yarn.length_over_radius=20", "yarn.bead_spacing=2.5e-4", "numerics.dump_interval=0",
        "numerics.calibrate_friction=false", "protocol.loading_schedule=constant"]


def _run(tmp, name, *overrides):
    return run(build(load_config(overrides=TINY + list(overrides)), tmp / name).directory, quiet=True)


@pytest.fixture(scope="module")
def holds(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("holds")
    return {h: _run(tmp, h, "protocol.twist_turns=1", f"protocol.twist_hold={h}")
            for h in ("shear", "tension", "grips", "grips_no_s", "grips_all", "azimuth")}


def _kept(r):
    return r["theta_at_t_M"] / r["theta"]


def test_a_fixed_end_shear_lets_the_yarn_untwist_under_load(holds):
    # measured: theta at t_M is 0.914 of theta after the twist (ln T_M/T_0 = 0.71)
    assert _kept(holds["shear"]) < 0.95


@pytest.mark.parametrize("hold", ["grips", "tension"])
def test_grips_and_a_shear_growing_with_tension_keep_the_twist(holds, hold):
    # measured: 0.998 (grips) and 0.989 (tension)
    assert _kept(holds[hold]) > 0.98
    # the same twisted yarn, kept twisted, amplifies more: ln 1.00 and 0.96 against 0.71
    assert holds[hold]["ln_T_M_over_T0"] > 1.2 * holds["shear"]["ln_T_M_over_T0"]


def test_holding_the_pulled_ends_azimuth_alone_keeps_the_twist(holds):
    # measured: 0.993 (ln 0.86); the ends stay free to move in and out
    assert _kept(holds["azimuth"]) > 0.98


def test_gripping_the_free_ends_too_keeps_the_twist_and_the_amplification(holds):
    # measured: 0.999 (ln 1.10 against the grips' 1.00); the free ends lose s but are held in x and y
    assert _kept(holds["grips_all"]) > 0.98
    assert holds["grips_all"]["ln_T_M_over_T0"] > 1.2 * holds["shear"]["ln_T_M_over_T0"]


def test_taking_the_free_ends_s_away_lets_them_untwist_and_lowers_the_amplification(holds):
    # measured: twist kept 0.984 against the grips' 0.998 and the fixed shear's 0.914;
    # ln 0.890 against the grips' 1.000
    assert _kept(holds["shear"]) < _kept(holds["grips_no_s"]) < _kept(holds["grips"]) - 0.01
    assert holds["grips_no_s"]["ln_T_M_over_T0"] < holds["grips"]["ln_T_M_over_T0"] - 0.05


def test_doubling_the_free_ends_tension_doubles_t_M_as_a_capstan_would(tmp_path, holds):
    # protocol.free_end_tension = 2: the free ends' t_0 and s doubled for the separation. T_M a
    # multiple of the free ends' tension (eq. 5) moves ln(t_M / t_0) by ln 2 = 0.693; measured
    # 1.689 against the grips' 1.000, a rise of 0.689. A T_M = A f + B with B = 0.1 T_M(1) would
    # rise by 0.642, and an unapplied factor by 0.
    doubled = _run(tmp_path, "doubled", "protocol.twist_turns=1", "protocol.twist_hold=grips",
                   "protocol.free_end_tension=2")
    assert doubled["theta"] == holds["grips"]["theta"]  # the same twisted yarn
    rise = doubled["ln_T_M_over_T0"] - holds["grips"]["ln_T_M_over_T0"]
    assert rise == pytest.approx(math.log(2), abs=0.03)


def test_the_holds_start_from_the_same_twisted_yarn(holds):
    thetas = {h: r["theta"] for h, r in holds.items()}
    assert len(set(thetas.values())) == 1, thetas


@pytest.mark.parametrize("overrides", [["protocol.twist_turns=0"], ["protocol.twist_turns=1", "material.friction=0"]],
                         ids=["untwisted", "frictionless"])
def test_grips_invent_no_amplification(tmp_path, overrides):
    # measured: 1.06 (untwisted; the chunk granularity of the detection) and 1.02 (no friction)
    r = _run(tmp_path, "g", "protocol.twist_hold=grips", *overrides)
    assert r["T_M_over_T0"] == pytest.approx(1.0, abs=0.10)


def test_with_grips_t_M_converges_as_the_loading_rate_falls(tmp_path):
    # measured on this yarn (constant schedule): ln = 1.079, 1.000, 0.955 at 0.04, 0.02, 0.01
    # per L/c: each halving moves ln by less (-7.4 %, then -4.5 %), and by < 5 % at the default
    ln = {rate: _run(tmp_path, f"rate{rate}", "protocol.twist_turns=1", "protocol.twist_hold=grips",
                     f"protocol.loading_rate={rate}")["ln_T_M_over_T0"] for rate in (0.04, 0.02, 0.01)}
    fast, default, slow = ln[0.04] / ln[0.02] - 1, ln[0.02], ln[0.01] / ln[0.02] - 1
    assert default > 0.5  # a twisted, amplifying yarn
    assert abs(slow) < 0.05
    assert abs(slow) < abs(fast)
