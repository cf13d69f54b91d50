"""Twist and radius measured from bead positions, on synthetic helices of known theta and R."""

import math

import numpy as np
import pytest

from yarnmd.measure import measure_twist


def helices(theta, radii, length=0.1, beads=400, phases=None, noise=0.0, seed=0):
    rng = np.random.default_rng(seed)
    z = np.linspace(0.0, length, beads)
    phases = rng.random(len(radii)) * 2 * math.pi if phases is None else phases
    pos, fibre = [], []
    for i, (r, p0) in enumerate(zip(radii, phases)):
        phi = p0 + theta * z / length
        pos.append(np.column_stack([r * np.cos(phi), r * np.sin(phi), z]) + rng.normal(scale=noise, size=(beads, 3)))
        fibre.append(np.full(beads, i))
    return np.concatenate(pos), np.concatenate(fibre)


@pytest.mark.parametrize("theta", [0.0, 1.0, 4 * math.pi, -7.5, 30.0])
def test_twist_of_helices_is_recovered(theta):
    # pairs of opposite fibres: the bead centroid is exactly on the axis
    radii = np.array([1e-3, 1e-3, 2.5e-3, 2.5e-3])
    pos, fibre = helices(theta, radii, phases=np.array([0.3, 0.3 + math.pi, 2.0, 2.0 + math.pi]))
    tw = measure_twist(pos + np.array([5e-3, -2e-3, 0.0]), fibre, fibre_diameter=1e-3)  # axis off the origin
    assert tw.twist_angle == pytest.approx(theta, abs=1e-9)
    assert tw.twist_spread == pytest.approx(0.0, abs=1e-9)
    assert tw.length == pytest.approx(0.1)


def test_an_unbalanced_section_moves_the_axis_estimate_only_slightly():
    # the axis is estimated as the bead centroid; with four fibres at unequal radii it is
    # off the true axis, which biases theta by well under 1 %
    radii = np.array([1e-3, 2e-3, 1.5e-3, 2.5e-3])
    pos, fibre = helices(4 * math.pi, radii, phases=np.array([0.0, math.pi / 2, math.pi, 3 * math.pi / 2]))
    assert measure_twist(pos, fibre, fibre_diameter=1e-3).twist_angle == pytest.approx(4 * math.pi, rel=0.01)


def test_radius_is_the_second_moment_radius_and_gamma_and_h_follow():
    radii = np.full(8, 2e-3)
    pos, fibre = helices(3.0, radii, phases=np.arange(8) * math.pi / 4)
    tw = measure_twist(pos, fibre, fibre_diameter=1e-3)
    assert tw.radius == pytest.approx(math.sqrt(2) * 2e-3, rel=1e-6)
    assert tw.twist_rate == pytest.approx(tw.radius * 3.0 / 0.1)
    assert tw.hercules_number(0.5) == pytest.approx(0.5 * 9.0 * tw.radius / 0.1)


def test_a_fibre_on_the_axis_has_no_twist_and_is_left_out():
    pos, fibre = helices(2.0, np.array([0.0, 2e-3, 2e-3]), phases=np.array([0.0, 0.0, math.pi]))
    tw = measure_twist(pos, fibre, fibre_diameter=1e-3)
    assert math.isnan(tw.fibre_twist[0])
    assert tw.twist_angle == pytest.approx(2.0)


def test_noisy_helices_give_a_median_and_a_spread():
    rng = np.random.default_rng(1)
    radii = rng.uniform(1e-3, 3e-3, 20)
    pos, fibre = helices(6.0, radii, noise=2e-5)
    tw = measure_twist(pos, fibre, fibre_diameter=1e-3)
    assert tw.twist_angle == pytest.approx(6.0, rel=0.01)
    assert 0 < tw.twist_spread < 0.05
