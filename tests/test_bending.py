"""Bending stiffness (material.bending_stiffness): angle_style cosine with K = B / l on each
pair of successive bonds, so a bent fibre stores B delta^2 / (2 l) per joint."""

import os

import pytest

from yarnmd.beads import BeadModel
from yarnmd.build import INPUT_FILE, build
from yarnmd.config import load_config
from yarnmd.errors import ConfigError

ROD = 4.9e-5  # N m^2: E pi d^4 / 64 of the default fibre (E = 1 GPa, d = 1 mm)
SMALL = ["yarn.n_fibres=2", "yarn.length=0.01", "yarn.bead_spacing=5e-4", "protocol.twist_turns=0"]


def test_bending_with_rupture_is_refused_in_one_line():
    with pytest.raises(ConfigError, match="material.bending_stiffness.*rupture_strain"):
        load_config(overrides=[f"material.bending_stiffness={ROD}", "material.rupture_strain=5e-3"])


def test_the_timestep_follows_the_stiffer_bending_mode():
    plain = BeadModel.from_config(load_config(overrides=SMALL))
    stiff = BeadModel.from_config(load_config(overrides=SMALL + [f"material.bending_stiffness={ROD}"]))
    # at l = d/2 the zigzag mode of a solid rod, 16 B / l^3, is (d / l)^2 = 4 times the axial k
    assert stiff.angle_stiffness == pytest.approx(ROD / 5e-4)
    assert stiff.timestep == pytest.approx(plain.timestep / 2, rel=0.01)


@pytest.mark.lammps
def test_a_bent_bead_stores_the_bending_energy_of_a_rod(in_tmp):
    """Move one bead of a straight fibre sideways by u: three joints bend, by 2u/l at the bead
    and u/l at its neighbours, so the energy is (B / 2 l) (4 + 1 + 1) u^2 / l^2 = 3 B u^2 / l^3."""
    from yarnmd.engine import new_lammps

    b = build(load_config(overrides=SMALL + [f"material.bending_stiffness={ROD}"]), "out")
    text = (b.directory / INPUT_FILE).read_text()
    assert "atom_style      hybrid bpm/sphere angle" in text and "angle_style     cosine" in text
    lmp = new_lammps()
    os.chdir(b.directory)
    lmp.commands_string(text)
    lmp.command("run 0")
    assert lmp.get_thermo("pe") == pytest.approx(0.0, abs=1e-15)  # straight: no bending energy
    l, u = 5e-4, 1e-6
    lmp.commands_string(f"group bead id 10\ndisplace_atoms bead move {u} 0 0 units box\nrun 0")
    angle_energy = lmp.get_thermo("eangle")
    assert angle_energy == pytest.approx(3 * ROD * u ** 2 / l ** 3, rel=1e-3)
    # the same bead without bending stiffness: no restoring energy at this order
    plain = build(load_config(overrides=SMALL), "../plain")
    assert "angle" not in (plain.directory / "yarn.data").read_text().split("Atoms")[0]
