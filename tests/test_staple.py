"""Staple yarns (yarn.fibres = "staple"): fibres of length Lf, three per lane end to end, the
middle one crossing z = 0 with its ends spread uniformly, separated across that plane."""

import math

import numpy as np
import pytest

from yarnmd.build import build
from yarnmd.config import Yarn, load_config
from yarnmd.errors import ConfigError
from yarnmd.geometry import build_geometry
from yarnmd.measure import measure_twist
from yarnmd.simulation import run

STAPLE = ["yarn.fibres=staple", "protocol.separation=displacement"]


def test_every_section_holds_n_fibres_and_the_crossing_ends_are_spread_uniformly():
    g = build_geometry(Yarn(fibres="staple", n_fibres=40, bead_spacing=5e-4))
    lf = g.length
    bottom, top = g.positions[g.bottom_ends, 2], g.positions[g.top_ends, 2]
    assert g.n_fibres == 120 and g.n_crossing == 40
    assert np.allclose(top - bottom, lf)  # every fibre has the length Lf
    for z in np.linspace(-0.99 * lf, 0.99 * lf, 41):
        present = np.sum((bottom <= z) & (top >= z))
        assert present >= 40 - np.sum(np.abs(bottom - z) < g.fibre_diameter) - np.sum(np.abs(top - z) < g.fibre_diameter)
    # the crossing fibres: ends on the short side at z_e uniform in [0, Lf/2], N/2 rising
    crossing = g.crossing
    centre = 0.5 * (bottom + top)[crossing]
    z_e = lf / 2 - np.abs(centre)
    assert np.all((z_e >= 0) & (z_e <= lf / 2))
    rising = g.brush[crossing] == 1
    assert rising.sum() == 20 and np.all((centre > 0) == rising)
    for half in (rising, ~rising):  # one end in each twentieth of [0, Lf/2], on each side
        stratum = np.floor(np.sort(z_e[half]) / (lf / 2) * 20)
        assert np.array_equal(stratum, np.arange(20))
    # the upper half is the rising fibres and the upper fillers
    assert np.all(g.brush[~crossing] == (0.5 * (bottom + top)[~crossing] > 0))


def test_a_staple_yarn_is_built_with_the_nominal_twist_per_fibre_length():
    g = build_geometry(Yarn(fibres="staple", n_fibres=20, bead_spacing=5e-4), twist_turns=1.5)
    tw = measure_twist(g.positions, g.fibre, g.fibre_diameter, fibre_length=True)
    assert tw.length == pytest.approx(g.length, rel=1e-9)
    # (the measuring axis is the centroid of all beads, a little off the lanes' axis)
    assert tw.twist_angle == pytest.approx(2 * math.pi * 1.5, rel=1e-3)
    assert tw.twist_spread < 1e-2


def test_a_staple_yarn_must_separate_by_displacement():
    with pytest.raises(ConfigError, match="protocol.separation.*'force'.*staple"):
        load_config(overrides=["yarn.fibres=staple"])
    with pytest.raises(ConfigError, match="yarn.fibres"):
        load_config(overrides=["yarn.fibres=short"])


TINY = STAPLE + ["yarn.n_fibres=10", "yarn.length_over_radius=20", "yarn.bead_spacing=5e-4",
                 "numerics.dump_interval=0", "numerics.calibrate_friction=false", "protocol.separation_slip=0.02"]


@pytest.fixture(scope="module")
def staple_runs(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("staple")
    return {turns: run(build(load_config(overrides=TINY + [f"protocol.twist_turns={turns}"]),
                             tmp / f"turns{turns}").directory, quiet=True) for turns in (0, 1)}


@pytest.mark.lammps
def test_an_untwisted_staple_yarn_holds_only_the_tension_of_its_fibres(staple_runs):
    r = staple_runs[0]
    # no twist, no confinement: the plane carries N t_0 and no more (A(0) = 1)
    assert r["fibres"] == "staple" and r["N"] == 10
    assert r["T_M_over_T0"] == pytest.approx(1.0, abs=0.08)
    assert r["eq7b_T_M_over_T0"] == pytest.approx(1.0)


@pytest.mark.lammps
def test_twist_amplifies_the_tension_a_staple_yarn_holds(staple_runs):
    r = staple_runs[1]
    assert r["theta_turns"] == pytest.approx(1, rel=0.1)  # built twisted, held by the end forces
    assert r["H"] > 0.3
    assert r["T_M_over_T0"] > staple_runs[0]["T_M_over_T0"] + 0.15


def test_yarnmd_build_of_a_staple_yarn_says_what_eq_7b_predicts(in_tmp, capsys):
    from yarnmd.cli import main

    assert main(["build", "--set", "yarn.fibres=staple", "--set", "protocol.separation=displacement",
                 "--set", "yarn.n_fibres=4", "--set", "yarn.length=0.03", "-o", "out"]) == 0
    out = capsys.readouterr().out
    assert "12 fibres" in out and "4 fibres per section" in out and "eq. 7b predicts T_M/(N t_0) = A(H)" in out
