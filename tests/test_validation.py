"""One small committed point of each validation campaign, rerun from its committed config.toml
and compared with its committed result.json (opt-in: ``pytest -m validation --run-validation``).

The engine is deterministic on one rank: the same config gives the same steps and the same
T_M to all digits, so the comparison is exact. The points are the cheapest committed ones of
each campaign (seconds to a minute and a half of wall time each on one core).
"""

import csv
import importlib.util
import json
import math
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


def test_a_run_checks_case_reruns_to_its_committed_row(tmp_path):
    # run_checks commits no run folders, only results.csv (5 significant digits): its twist_0 case
    spec = importlib.util.spec_from_file_location("run_checks", VALIDATION / "run_checks" / "run_checks.py")
    run_checks = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(run_checks)
    with open(VALIDATION / "run_checks" / "results.csv") as fh:
        row = next(r for r in csv.DictReader(fh) if r["case"] == "twist_0")
    cfg = load_config(overrides=run_checks.COMMON + run_checks.CASES["twist_0"])
    result = run(build(cfg, tmp_path / "twist_0").directory, quiet=True)
    assert sum(v["steps"] for v in result["stages"].values()) == int(row["steps"])
    assert float(f"{result['T_M_over_T0']:.5g}") == float(row["T_M_over_T0"])
    assert math.isclose(result["R"] * 1e3, float(row["R_mm"]), rel_tol=1e-4)
