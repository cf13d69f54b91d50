"""The speed-ups of issue 6 do not change the answer (tiny yarns, 360 beads, 1 turn).

Each lever is set against its reference on the same twisted yarn: the gran/hertz/history
contact law against pair granular, the probe loading schedule against a constant rate.
The bound is the issue's: ln(T_M/T_0) within 5 %. Grips (twist_control = 'grips') are
checked for what they promise: the ends turn by exactly the nominal angle.
"""

import math

import numpy as np
import pytest

from yarnmd.build import build
from yarnmd.config import load_config
from yarnmd.geometry import build_geometry
from yarnmd.simulation import run

pytestmark = pytest.mark.lammps

TINY = ["yarn.n_fibres=4", "yarn.length_over_radius=20", "numerics.dump_interval=0",
        "numerics.calibrate_friction=false", "protocol.twist_turns=1"]


def _run(tmp_path, name, *overrides):
    b = build(load_config(overrides=TINY + list(overrides)), tmp_path / name)
    return run(b.directory, quiet=True), b.directory


@pytest.fixture(scope="module")
def pairs(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("speedups")
    reference = ["numerics.contact_model=granular", "protocol.loading_schedule=constant"]
    return {
        "reference": _run(tmp, "reference", *reference)[0],
        "hertz_history": _run(tmp, "hertz_history", "protocol.loading_schedule=constant")[0],
        "probe": _run(tmp, "probe", "numerics.contact_model=granular")[0],
    }


def test_the_fast_contact_law_gives_the_same_amplification(pairs):
    ref, fast = pairs["reference"]["ln_T_M_over_T0"], pairs["hertz_history"]["ln_T_M_over_T0"]
    assert ref > 0.3  # a twisted case, not 1 against 1
    assert fast == pytest.approx(ref, rel=0.05)


def test_the_probe_schedule_gives_the_same_amplification_in_fewer_steps(pairs):
    ref, probe = pairs["reference"], pairs["probe"]
    assert probe["ln_T_M_over_T0"] == pytest.approx(ref["ln_T_M_over_T0"], rel=0.05)
    sep = probe["stages"]["separate"]
    # the probe separated above where the quasi-static loading started, and t_M was found
    # by the quasi-static loading, above its start
    (p,) = sep["probes"]
    assert sep["quasi_static_start_ln_t"] <= p["ln_t_separated"] - 0.6 + 1e-9
    assert sep["quasi_static_start_ln_t"] < probe["ln_T_M_over_T0"]
    assert probe["steps"]["separate"] < ref["steps"]["separate"]


def test_the_probe_schedule_invents_no_amplification_without_twist(tmp_path):
    r, _ = _run(tmp_path, "untwisted", "protocol.twist_turns=0")
    assert r["T_M_over_T0"] == pytest.approx(1.0, abs=0.10)


def _frame(path):
    lines = path.read_text().splitlines()
    start = lines.index("ITEM: ATOMS id mol type xu yu zu fx fy fz") + 1
    atoms = np.array([line.split() for line in lines[start:]], float)
    return atoms[np.argsort(atoms[:, 0])][:, 3:6]


def test_grips_turn_the_ends_by_exactly_the_nominal_twist(tmp_path):
    r, folder = _run(tmp_path, "grips", "protocol.twist_control=grips", "protocol.twist_turns=0.7",
                     "material.friction=0.2")
    assert r["status"] == "done"
    g = build_geometry(load_config(folder / "config.toml").yarn)
    before, after = _frame(folder / "stretch_end.lammpstrj"), _frame(folder / "twist_end.lammpstrj")
    centre = before[:, :2].mean(axis=0)

    def azimuth(x, ends):
        d = x[ends, :2] - centre
        return np.arctan2(d[:, 1], d[:, 0])

    def turned(ends):
        a = azimuth(after, ends) - azimuth(before, ends)
        return (a + math.pi) % (2 * math.pi) - math.pi

    half = 0.7 * math.pi  # theta / 2
    assert np.allclose(turned(g.top_ends), half, atol=1e-6)
    assert np.allclose(turned(g.bottom_ends), -half, atol=1e-6)
    # and the radius of every end is what it was: grips turn, they do not pull inward
    radius = lambda x, ends: np.hypot(*(x[ends, :2] - centre).T)
    assert np.allclose(radius(after, g.top_ends), radius(before, g.top_ends), rtol=1e-6)
    assert r["ln_T_M_over_T0"] > 0.1
