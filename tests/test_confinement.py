"""yarnmd.confinement: contact loads from overlaps, against hand-computed Hertz forces."""

import math

import numpy as np
import pandas as pd
import pytest

from yarnmd.beads import hertz_mindlin_stiffness
from yarnmd.confinement import confinement, contact_pairs, hertz_normal_force, layer_summary

D, L_SPACING = 1e-3, 5e-4
E, NU = 1e9, 0.3


def chains(xy, beads=40):
    """Straight chains along z at the given (x, y), same bead phase; fibre k is chain k."""
    positions = np.vstack([np.column_stack([np.full(beads, x), np.full(beads, y), L_SPACING * np.arange(beads)])
                           for x, y in xy])
    fibre = np.repeat(np.arange(len(xy)), beads)
    return positions, fibre


def straight_bonds(fibre, tension):
    ids = np.arange(1, len(fibre))
    same = fibre[ids - 1] == fibre[ids]
    return pd.DataFrame({"atom1": ids[same], "atom2": ids[same] + 1, "tension": tension})


def test_the_hertz_force_is_gran_hertz_history_at_rest():
    kn, _ = hertz_mindlin_stiffness(E, NU)
    delta = 1e-5
    # LAMMPS gran/hertz/history: F = kn delta sqrt(delta R_eff), R_eff = a a / (a + a) = d / 4
    assert hertz_normal_force(np.array([delta]), D, E, NU)[0] == pytest.approx(kn * delta * math.sqrt(delta * D / 4))


def test_two_chains_closer_than_d_touch_bead_to_bead_only():
    s = 0.99 * D  # sqrt(s^2 + l^2) > d: each bead touches the one level with it only
    positions, fibre = chains([(0, 0), (s, 0)])
    i, j, overlap = contact_pairs(positions, fibre, D)
    assert len(i) == 40
    assert np.allclose(overlap, D - s)
    assert np.all(fibre[i] != fibre[j])


def test_beads_of_one_fibre_never_count_as_contacts():
    positions, fibre = chains([(0, 0)])
    assert len(contact_pairs(positions, fibre, D)[0]) == 0


def test_the_load_and_kappa_of_a_bead_between_two_neighbours():
    s = 0.99 * D
    positions, fibre = chains([(-s, 0), (0, 0), (s, 0)])
    brush = np.array([0, 1, 0])[fibre]
    t, theta, length = 2.0, 10.0, 0.1
    table = confinement(positions, fibre, brush, straight_bonds(fibre, t), D, L_SPACING, E, NU,
                        theta, length, friction=0.5)
    f = hertz_normal_force(np.array([D - s]), D, E, NU)[0]
    middle = table[table["fibre"] == 1]
    # two contacts per bead, both with the other brush
    assert np.allclose(middle["load"], 2 * f / L_SPACING)
    assert np.allclose(middle["load_other"], 2 * f / L_SPACING)
    assert (middle["contacts"] == 2).all()
    # own confinement t r theta^2 / L^2 with r from the bundle's axis (here the middle chain's)
    outer = table[table["fibre"] == 2]
    assert np.allclose(outer["own"], t * s * theta ** 2 / length ** 2)
    assert np.allclose(outer["kappa"], 0.5 * (f / L_SPACING) / (t * s * theta ** 2 / length ** 2))


def test_layer_summary_leaves_out_the_ends_and_gives_every_layer_and_all():
    s = 0.99 * D
    positions, fibre = chains([(-s, 0), (0, 0), (s, 0)], beads=100)
    brush = np.array([0, 1, 0])[fibre]
    table = confinement(positions, fibre, brush, straight_bonds(fibre, 1.0), D, L_SPACING, E, NU, 5.0, 0.05, 0.5)
    summary = layer_summary(table, radius=s, ends=0.1).set_index("layer")
    # 80 % of each outer chain's 100 beads lie between the ends, all at r = R
    assert summary.loc["r/R > 0.85", "beads"] == pytest.approx(2 * 80, abs=2)
    inner = (table["z"] > table["z"].min() + 0.1 * np.ptp(table["z"])) & \
            (table["z"] < table["z"].max() - 0.1 * np.ptp(table["z"])) & (table["own"] > 0)
    assert summary.loc["all", "beads"] == inner.sum()
    assert summary.loc["r/R > 0.85", "contacts"] == 1
