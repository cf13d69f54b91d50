"""Twisting by clamps (protocol.twist_control = "clamps"): the ends keep their height and
turn by +-theta/2, so the yarn keeps its length and a fibre at radius r stretches by about
(r theta / L)^2 / 2: the elongation behind the paper's optimal radius."""

import math

import numpy as np
import pytest

from yarnmd.analysis import read_positions
from yarnmd.files import run_file
from yarnmd.build import build
from yarnmd.config import load_config
from yarnmd.errors import ConfigError
from yarnmd.measure import measure_twist
from yarnmd.simulation import run

TINY = ["yarn.n_fibres=4", "yarn.length_over_radius=20", "yarn.bead_spacing=5e-4", "numerics.dump_interval=0",
        "numerics.calibrate_friction=false", "protocol.separation=displacement", "protocol.twist_control=clamps",
        "protocol.separation_slip=0.02"]


def test_clamps_need_the_displacement_protocol():
    with pytest.raises(ConfigError, match="protocol.twist_control.*displacement"):
        load_config(overrides=["protocol.twist_control=clamps"])


@pytest.mark.lammps
def test_clamps_twist_to_the_nominal_angle_and_stretch_the_fibres_by_gamma_squared_over_two(tmp_path):
    r = run(build(load_config(overrides=TINY + ["protocol.twist_turns=1"]), tmp_path / "clamped").directory,
            quiet=True)
    assert r["theta_turns"] == pytest.approx(1.0, rel=0.05)  # the clamps set the angle, not a torque
    positions, fibre, _ = read_positions(run_file(tmp_path / "clamped", "twist_end.lammpstrj"))
    tw = measure_twist(positions, fibre, 1e-3)
    chains = positions.reshape(4, -1, 3)
    contour = np.sum(np.linalg.norm(np.diff(chains, axis=1), axis=2), axis=1)
    strain = contour / ((chains.shape[1] - 1) * 5e-4) - 1
    helix = (1 + 1e-3) * np.sqrt(1 + (tw.fibre_radius * tw.fibre_twist / tw.length) ** 2) - 1
    assert np.all(strain > 3e-3)  # several times the prestrain 1e-3
    assert strain == pytest.approx(helix, rel=0.15)
    assert r["T_M_over_T0"] > 1.5 and r["failure_mode"] == "sliding"


@pytest.mark.lammps
def test_a_yarn_locked_by_clamped_twist_breaks_near_the_rupture_force_and_the_run_ends(tmp_path):
    """At gamma = 0.38 the twisted yarn holds more than its fibres: the grips stretch them to
    rupture (t_r = 15 t_0); the run stops 2 L/c after the first break, with T_M near T_r."""
    over = TINY + ["protocol.twist_turns=1.2", "protocol.prestrain=6.7e-3", "material.rupture_strain=0.1"]
    r = run(build(load_config(overrides=over), tmp_path / "locked").directory, quiet=True)
    assert r["broken_bonds_in_twist"] == 0 and r["broken_bonds"] > 0
    assert r["failure_mode"] == "breaking"
    assert r["T_M_over_T0"] / (0.1 / 6.7e-3) == pytest.approx(1.0, abs=0.25)
