"""The bead-chain friction calibration: a chain of spheres must act like a fibre of friction mu_m."""

import math

import pytest

from yarnmd.calibration import calibrate_friction, worst_case_friction
from yarnmd.config import Config

pytestmark = pytest.mark.lammps


def test_worst_case_bound_of_the_physics_notes():
    # l = a and mu = 0.05 gives 0.31 (PHYSICS.md)
    assert worst_case_friction(0.05, 0.5e-3, 1e-3) == pytest.approx(0.31, abs=0.005)
    assert worst_case_friction(0.3, 1e-9, 1e-3) == pytest.approx(0.3, abs=1e-5)


@pytest.mark.parametrize("mu", [0.05, 0.5])
def test_at_the_default_spacing_the_chain_friction_is_mu_m(mu):
    c = calibrate_friction(Config(), mu)
    assert c.effective == pytest.approx(mu, rel=0.10)
    if mu == 0.05:
        assert c.effective < 0.08
    # the instantaneous ratio swings over the bumps, up to (not beyond) the geometric bound
    assert mu < c.peak <= c.worst_case * 1.02


def test_the_calibration_is_quasi_static():
    cfg = Config()
    fast = calibrate_friction(cfg, 0.5)
    slow = calibrate_friction(cfg, 0.5, slide_speed=fast.slide_speed / 2)
    assert slow.effective == pytest.approx(fast.effective, rel=0.03)


def test_without_friction_there_is_no_mean_friction():
    c = calibrate_friction(Config(), 0.0)
    assert abs(c.effective) < 0.01
    assert math.isnan(c.relative_error)
