"""The chain's friction where it cannot ride up: a slider in a groove of two chains and in a
hexagonal cage of six (yarnmd.calibration, ``bed``), on the real LAMMPS contact law."""

import math

import pytest

from yarnmd.calibration import BEDS, calibrate_friction
from yarnmd.config import Config

pytestmark = pytest.mark.lammps


@pytest.mark.parametrize("bed", BEDS)
def test_frictionless_chains_give_no_mean_resistance_in_any_bed(bed):
    # bumps are conservative: over whole spacings they push back as much as forward
    # (measured: |mean| <= 7.2e-4 in the three beds), while each still has bumps (peak 0.12 to 0.23)
    c = calibrate_friction(Config(), 0.0, bed=bed)
    assert abs(c.effective) < 0.003
    assert c.peak > 0.05


def test_the_groove_wedges_the_friction_by_one_over_cos_30_and_the_cage_resists_most():
    chain = calibrate_friction(Config(), 0.5, bed="chain")
    groove = calibrate_friction(Config(), 0.5, bed="groove")
    cage = calibrate_friction(Config(), 0.5, bed="cage")
    # two contacts at +-30 degrees from the load carry q / cos 30 between them (measured 1.138
    # against 1.155: the two chains' bumps are half a spacing apart)
    assert groove.effective / chain.effective == pytest.approx(1 / math.cos(math.radians(30)), rel=0.025)
    # the cage's +x chains stop the slider from riding up: more mean and much more peak friction
    assert cage.effective > groove.effective
    assert cage.peak > groove.peak + 0.1


def test_an_unknown_bed_is_refused_naming_the_choices():
    with pytest.raises(ValueError, match="bed = 'tube': expected one of chain, groove, cage"):
        calibrate_friction(Config(), 0.5, bed="tube")
