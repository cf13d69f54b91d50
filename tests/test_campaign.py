"""yarnmd.campaign: the analysed-runs cache, series, fits and the quasi-static pairing."""

import json
import math
import shutil

import numpy as np
import pandas as pd
import pytest

from yarnmd import campaign
from yarnmd.analysis import Analysis
from yarnmd.report import write_analysis


def test_fit_line_gives_the_textbook_slope_intercept_and_errors():
    rng = np.random.default_rng(1)
    x = np.linspace(0.01, 0.05, 9)
    y = 3.0 * x + 0.2 + rng.normal(0, 0.01, x.size)
    fit = campaign.fit_line(x, y)
    # a naive reference: the normal equations and the covariance s^2 (A^T A)^-1
    A = np.column_stack([x, np.ones_like(x)])
    coef = np.linalg.solve(A.T @ A, A.T @ y)
    s2 = np.sum((y - A @ coef) ** 2) / (x.size - 2)
    cov = s2 * np.linalg.inv(A.T @ A)
    assert fit["slope"] == pytest.approx(coef[0], rel=1e-10)
    assert fit["intercept"] == pytest.approx(coef[1], rel=1e-10)
    assert fit["slope_stderr"] == pytest.approx(math.sqrt(cov[0, 0]), rel=1e-10)
    assert fit["intercept_stderr"] == pytest.approx(math.sqrt(cov[1, 1]), rel=1e-10)
    assert fit["n"] == 9
    # two points fix a line but not its errors
    two = campaign.fit_line([1.0, 2.0], [1.0, 3.0])
    assert two["slope"] == pytest.approx(2.0) and two["intercept"] == pytest.approx(-1.0)
    assert math.isnan(two["slope_stderr"]) and math.isnan(two["intercept_stderr"])


def test_fit_through_origin_gives_the_slope_and_its_error():
    x = np.array([1.0, 2.0, 3.0, 4.0])
    y = np.array([2.1, 3.9, 6.2, 7.8])
    slope, err, n = campaign.fit_through_origin(x, y)
    assert slope == pytest.approx(np.sum(x * y) / np.sum(x * x), rel=1e-12)
    assert err == pytest.approx(math.sqrt(np.sum((y - slope * x) ** 2) / 3 / np.sum(x * x)), rel=1e-12)
    assert n == 4


def runs_table():
    """Six runs: one point at three rates, another at one, and a third at two rates with another probe."""
    return pd.DataFrame({
        "twist_hold": ["grips"] * 6, "N": [20, 20, 20, 20, 40, 40], "mu_m": [0.5] * 6,
        "theta_nominal": [19.0, 19.0, 19.0, 23.2, 19.0, 19.0],
        "loading_rate": [0.04, 0.02, 0.01, 0.02, 0.02, 0.01], "probe": [1, 1, 1, 1, 1, 2],
        "ln_T_M_over_T0": [1.10, 1.05, 1.03, 1.40, 1.20, 1.15]})


def test_quasi_static_pairs_set_each_run_beside_the_same_point_at_twice_its_rate():
    pairs = campaign.quasi_static_pairs(runs_table(), ["twist_hold", "N", "mu_m", "theta_nominal", "probe"])
    # N = 20 at 19 rad: 0.02 against 0.04 and 0.01 against 0.02; nothing else (N = 40's two
    # rates ran with different probes, and 23.2 rad ran at one rate)
    got = sorted(zip(pairs["N"], pairs["loading_rate_slow"], pairs["loading_rate_fast"]))
    assert got == [(20, 0.01, 0.02), (20, 0.02, 0.04)]
    fast = pairs.set_index("loading_rate_slow")["ln_T_M_over_T0_fast"]
    assert fast[0.01] == 1.05 and fast[0.02] == 1.10


def test_series_group_runs_by_hold_n_friction_and_rate():
    groups = campaign.series(runs_table())
    assert list(groups) == [("grips", 20, 0.5, 0.01), ("grips", 20, 0.5, 0.02), ("grips", 20, 0.5, 0.04),
                            ("grips", 40, 0.5, 0.01), ("grips", 40, 0.5, 0.02)]
    assert len(groups[("grips", 20, 0.5, 0.02)]) == 2
    assert list(campaign.series(runs_table(), ["N"])) == [(20,), (40,)]


@pytest.fixture(scope="module")
def tiny_campaign(tmp_path_factory):
    """A campaign folder with a twisted tiny run, an untwisted one and an unfinished one."""
    from yarnmd.build import build
    from yarnmd.config import load_config
    from yarnmd.simulation import run

    root = tmp_path_factory.mktemp("campaign") / "mine"
    tiny = ["yarn.n_fibres=4", "yarn.length_over_radius=20", "yarn.bead_spacing=2.5e-4",
            "numerics.dump_interval=0", "numerics.calibrate_friction=false",
            "numerics.compress_dumps=false"]  # plain frames, which the test removes by name
    for name, extra in (("twisted", ["protocol.twist_turns=1"]), ("straight", ["protocol.twist_turns=0"])):
        run(build(load_config(overrides=tiny + extra), root / "runs" / "points" / name).directory, quiet=True)
    build(load_config(overrides=tiny), root / "runs" / "points" / "unfinished")
    return root


@pytest.mark.lammps
def test_a_loaded_campaign_is_the_analysis_of_its_runs_to_the_last_digit(tiny_campaign, tmp_path):
    root = tmp_path / "mine"
    shutil.copytree(tiny_campaign, root)
    direct = Analysis([root / "runs" / "points" / "*"]).compute()
    campaign.write_cache(root)
    # the frames are not needed any more, but for the most twisted run's (the yarn figure)
    (root / "runs" / "points" / "straight" / "separate_end.lammpstrj").unlink()
    (root / "runs" / "points" / "straight" / "separate_end_bonds.dump").unlink()
    assert campaign.frame_needed(root) == root / "runs" / "points" / "twisted" / "twist_end.lammpstrj"
    # a run without all its frames (here its twist_end only) cannot be analysed again:
    # named, not counted as differing
    assert campaign.reanalyse(root) == ["runs/points/straight: frames not here, not checked"]
    # and writing the cache again keeps its row: the same bytes
    before = (root / campaign.CACHE).read_bytes()
    assert campaign.write_cache(root).read_bytes() == before
    loaded = campaign.load_campaign(root)
    pd.testing.assert_frame_equal(loaded.table, direct.table, check_exact=True)
    assert loaded.skipped == direct.skipped and "not finished" in loaded.skipped[0][1]
    assert json.dumps(loaded.fit.as_dict()) == json.dumps(direct.fit.as_dict())  # NaN errors too
    for mine, theirs in zip(loaded.rows, direct.rows):
        pd.testing.assert_frame_equal(mine["_exponents"], theirs["_exponents"], check_exact=True)
        pd.testing.assert_frame_equal(mine["_history"], theirs["_history"], check_exact=True)
    most = next(r for r in loaded.rows if "_positions" in r)
    assert most["run"].endswith("twisted")
    # the report and tables of yarnmd analyze come out the same
    write_analysis(loaded, tmp_path / "from_cache", figures=False)
    write_analysis(direct, tmp_path / "from_runs", figures=False)
    for name in ("results.csv", "fit.json", "report.md"):
        assert (tmp_path / "from_cache" / name).read_text() == (tmp_path / "from_runs" / name).read_text()
    # the same runs give the same cache, byte for byte
    first = (root / campaign.CACHE).read_bytes()
    shutil.copytree(tiny_campaign / "runs", tmp_path / "again" / "runs")
    assert campaign.write_cache(tmp_path / "again").read_bytes() == first
    assert campaign.reanalyse(tmp_path / "again") == []


@pytest.mark.lammps
def test_a_cache_that_no_longer_matches_its_runs_is_refused_naming_the_run(tiny_campaign, tmp_path):
    root = tmp_path / "mine"
    shutil.copytree(tiny_campaign, root)
    with pytest.raises(campaign.CacheError, match="no campaign cache"):
        campaign.load_campaign(root)
    campaign.write_cache(root)
    result = root / "runs" / "points" / "twisted" / "result.json"
    data = json.loads(result.read_text())
    data["T_M_over_T0"] *= 10  # a run edited or rerun after the cache was written
    result.write_text(json.dumps(data))
    with pytest.raises(campaign.CacheError, match="runs/points/twisted: changed since"):
        campaign.load_campaign(root)
    campaign.write_cache(root)
    shutil.copytree(root / "runs" / "points" / "straight", root / "runs" / "points" / "added")
    assert campaign.check_cache(root) == ["runs/points/added: on disk, not in the cache"]
    shutil.rmtree(root / "runs" / "points" / "added")
    shutil.rmtree(root / "runs" / "points" / "unfinished")
    assert campaign.check_cache(root) == ["runs/points/unfinished: in the cache, not on disk"]
