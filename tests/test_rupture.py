"""Fibre rupture (material.rupture_strain): the backbone breaks at eps_r, the broken bonds are
counted, and each run says whether it failed by sliding or by breaking (4-fibre yarn, 1 turn;
unbreakable, it slides at T_M/T_0 = 2.05)."""

import pytest

from yarnmd.build import build
from yarnmd.config import load_config
from yarnmd.errors import ConfigError, YarnmdError
from yarnmd.simulation import run

pytestmark = pytest.mark.lammps

TINY = ["yarn.n_fibres=4", "yarn.length_over_radius=20", "yarn.bead_spacing=2.5e-4", "numerics.dump_interval=0",
        "numerics.calibrate_friction=false", "protocol.twist_turns=1"]


def _run(tmp_path, name, *overrides):
    return run(build(load_config(overrides=TINY + list(overrides)), tmp_path / name).directory, quiet=True)


def test_weak_fibres_break_and_cap_T_M_at_the_rupture_tension(tmp_path):
    r = _run(tmp_path, "weak", "material.rupture_strain=1.8e-3")  # t_r = 1.8 t_0 < the sliding peak
    assert r["failure_mode"] == "breaking" and r["broken_bonds"] > 0
    assert r["T_M_over_T0"] == pytest.approx(1.8, rel=0.05)


def test_strong_fibres_slide_as_if_they_could_not_break(tmp_path):
    unbreakable = _run(tmp_path, "unbreakable")
    strong = _run(tmp_path, "strong", "material.rupture_strain=1e-2")  # t_r = 10 t_0
    assert unbreakable["failure_mode"] == strong["failure_mode"] == "sliding"
    assert strong["broken_bonds"] == 0
    assert strong["ln_T_M_over_T0"] == pytest.approx(unbreakable["ln_T_M_over_T0"], rel=0.01)
    assert strong["T_M_over_T0"] > 1.8  # so the weak fibres above did cap it


def test_fibres_too_weak_for_the_twist_fail_in_the_twist_and_say_so(tmp_path):
    with pytest.raises(YarnmdError, match="stage twist: .* backbone bonds broke before the separation"):
        _run(tmp_path, "too_weak", "material.rupture_strain=1.5e-3")


def test_a_rupture_strain_below_the_prestrain_is_refused():
    with pytest.raises(ConfigError, match="material.rupture_strain = 0.0005: must exceed protocol.prestrain"):
        load_config(overrides=["material.rupture_strain=5e-4"])
