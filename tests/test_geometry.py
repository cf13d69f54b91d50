"""Geometry: packing without overlap, brushes, bead chains; pure numpy."""

import numpy as np
import pytest

from yarnmd.config import Yarn
from yarnmd.errors import GeometryError
from yarnmd.geometry import build_geometry, pack_fibres, yarn_radius


@pytest.mark.parametrize("n, phi", [(2, 0.8), (10, 0.8), (20, 0.8), (40, 0.8), (40, 0.9069), (100, 0.8)])
def test_fibres_do_not_overlap_and_sit_inside_the_nominal_radius(n, phi):
    yarn = Yarn(n_fibres=n, packing_fraction=phi)
    g = build_geometry(yarn)
    c = g.centres
    dist = np.sqrt(((c[:, None] - c[None]) ** 2).sum(-1))
    np.fill_diagonal(dist, np.inf)
    assert dist.min() >= yarn.fibre_diameter * (1 - 1e-8)
    assert np.sqrt((c ** 2).sum(1)).max() <= yarn.radius * (1 + 1e-12)


def test_realised_radius_and_packing_fraction_are_consistent():
    g = build_geometry(Yarn(n_fibres=40))
    assert g.radius == pytest.approx(yarn_radius(g.centres, axis=np.zeros(2)))
    assert g.packing_fraction == pytest.approx(40 * 0.5e-3 ** 2 / g.radius ** 2)


@pytest.mark.parametrize("n, seeds", [(20, (1, 2, 3, 4)), (40, (1, 2))])
def test_the_realised_radius_exceeds_the_nominal_one_by_half_a_fibre_radius(n, seeds):
    # the packing presses the outer fibres against the wall at R, so the second-moment radius
    # exceeds R by a rim layer of about 0.44 a whatever N: measured over seeds 1 to 30 (10 at N = 100),
    # mean 0.434 (N = 20), 0.435 (40), 0.445 (100), each seed 0.15 to 0.81 a (std 0.13 a); at seed 1
    # R / R_nominal = 1.070 (N = 20) and 1.058 (N = 40). Fibres placed uniformly in the disc,
    # unrelaxed, give 0 +- 0.3 a at N = 20.
    excess = []
    for seed in seeds:
        g = build_geometry(Yarn(n_fibres=n, seed=seed))
        excess.append((g.radius - g.nominal_radius) / (g.fibre_diameter / 2))
    assert all(0.1 < e < 0.85 for e in excess), excess
    assert np.mean(excess) == pytest.approx(0.44, abs=0.15)


def test_yarn_radius_of_a_uniform_disc_is_its_radius():
    rng = np.random.default_rng(0)
    r = 3.0 * np.sqrt(rng.random(200000))
    phi = rng.random(200000) * 2 * np.pi
    assert yarn_radius(np.column_stack([r * np.cos(phi), r * np.sin(phi)])) == pytest.approx(3.0, rel=5e-3)


def test_same_seed_same_yarn_other_seed_other_yarn():
    a, b, c = (build_geometry(Yarn(seed=s)) for s in (7, 7, 8))
    assert np.array_equal(a.positions, b.positions) and np.array_equal(a.brush, b.brush)
    assert not np.allclose(a.centres, c.centres)


def test_two_brushes_of_half_the_fibres_mixed_across_the_section():
    for seed in range(5):
        g = build_geometry(Yarn(n_fibres=40, seed=seed))
        assert np.bincount(g.brush).tolist() == [20, 20]
        # mixed: each brush is spread over the section, its centroid near the axis
        for k in (0, 1):
            members = g.centres[g.brush == k]
            assert np.linalg.norm(members.mean(0)) < 0.4 * g.radius
            assert yarn_radius(members, axis=np.zeros(2)) > 0.7 * g.radius


def test_each_fibre_is_a_straight_chain_along_z_at_the_bead_spacing():
    yarn = Yarn(n_fibres=6, length=0.02, bead_spacing=2e-4)
    g = build_geometry(yarn)
    per = g.n_beads // 6
    pos = g.positions.reshape(6, per, 3)
    assert np.allclose(np.diff(pos[..., 2], axis=1), 2e-4)
    assert np.allclose(pos[..., :2], g.centres[:, None, :])
    assert per == 101
    # random phases de-correlate the bumps of neighbouring chains
    assert np.ptp(pos[:, 0, 2]) > 0 and pos[:, 0, 2].max() < 2e-4
    assert np.array_equal(g.bottom_ends, np.arange(6) * per)
    assert np.array_equal(g.top_ends, np.arange(6) * per + per - 1)


def test_bonds_join_neighbours_within_a_fibre_only():
    g = build_geometry(Yarn(n_fibres=4, length=0.01))
    b = g.bonds
    assert len(b) == g.n_beads - 4
    assert np.all(g.fibre[b[:, 0]] == g.fibre[b[:, 1]])
    assert np.all(b[:, 1] == b[:, 0] + 1)


def test_impossible_packing_is_refused():
    # at most 7 points with mutual distance >= 2 fit in a disc of radius 2
    with pytest.raises(GeometryError, match="lower yarn.packing_fraction"):
        pack_fibres(8, 1.0, 2.0, np.random.default_rng(0), max_sweeps=2000)
