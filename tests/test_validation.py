"""One small committed point of each validation campaign, rerun from its committed config.toml
and compared with its committed result.json (opt-in: ``pytest -m validation --run-validation``).

The engine is deterministic on one rank: the same config gives the same steps and the same
T_M to all digits, so the comparison is exact. The points are the cheapest committed ones of
each campaign (seconds to a minute and a half of wall time each on one core).
"""

import json
from pathlib import Path

import pytest

from yarnmd.build import build
from yarnmd.config import load_config
from yarnmd.simulation import run

pytestmark = [pytest.mark.validation, pytest.mark.lammps]

VALIDATION = Path(__file__).resolve().parent.parent / "validation"

#: campaign -> one committed run folder (relative to validation/<campaign>/runs)
POINTS = {
    "bending": "points/twist_turns=0_0f92bc9f",
    "collapse": "points/n_fibres=10_friction=0.5_twist_turns=0_0a9d6591",
    "fig2c": "points/n_fibres=10_friction=0.5_twist_turns=0_9258de14",
    "optimal_radius": "points/n_fibres=4_twist_turns=1.01_0320c771",
    "rupture": "points/n_fibres=10_rupture_strain=0.003_twist_turns=0_71702362",
    "speedups": "points/twist_turns=0_loading_schedule=constant_e46ba235",
    "staple": "points/twist_turns=0_de72fdbc",
    "twist_hold": "N20_mu1_H2__base",
}

#: what must come out the same, to all digits
SAME = ("theta", "R", "t_M", "T_M_over_T0", "broken_bonds", "failure_mode")


@pytest.mark.parametrize("campaign", sorted(POINTS))
def test_a_committed_point_reruns_to_its_committed_result(campaign, tmp_path):
    source = VALIDATION / campaign / "runs" / POINTS[campaign]
    committed = json.loads((source / "result.json").read_text())
    cfg = load_config(source / "config.toml")
    result = run(build(cfg, tmp_path / "point").directory, quiet=True)
    assert result["status"] == "done"
    # the stretch and the twist take the same steps; the separation may run on past the peak
    # for another number of chunks (its stopping rule changed since yarnmd 0.1.0: collapse's
    # point took 2124 steps then, 4248 now, with the same T_M to all digits)
    for stage in ("stretch", "twist"):
        assert result["stages"][stage]["steps"] == committed["stages"][stage]["steps"], stage
    for key in SAME:
        if key in committed:
            assert result[key] == committed[key], key


def test_a_run_checks_run_reruns_to_its_committed_result(tmp_path):
    # run_checks/results.csv is yarnmd 0.1.0's (its twist_0 case took 32499 steps then, 24975
    # now, with the same T_M/T_0 = 1.0618 to its 5 digits); readme_runs/ holds the campaign's
    # runs made with today's code, whole: the 4-fibre yarn with rotating beads is the cheapest
    source = VALIDATION / "run_checks" / "readme_runs" / "four_fibre_rotating"
    committed = json.loads((source / "result.json").read_text())
    result = run(build(load_config(source / "config.toml"), tmp_path / "point").directory, quiet=True)
    assert result["status"] == "done"
    for stage in ("stretch", "twist", "separate"):
        assert result["stages"][stage]["steps"] == committed["stages"][stage]["steps"], stage
    for key in SAME:
        if key in committed:
            assert result[key] == committed[key], key
