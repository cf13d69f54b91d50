"""What validation/ commits: every summary's inputs for every committed point, and no plain frames.

A campaign's summary reads small per-run products only: result.json (bending, optimal_radius,
rupture, speedups, staple), the analysed-runs cache with the separation histories and one end
frame (fig2c, collapse: yarnmd.campaign), the histories (twist_hold). The large end frames need
not be committed, and none is committed uncompressed.
"""

import subprocess
import sys
from pathlib import Path

import pytest

from yarnmd import campaign
from yarnmd.files import run_file

ROOT = Path(__file__).resolve().parents[1]
VALIDATION = ROOT / "validation"
sys.path.insert(0, str(VALIDATION))
from cache_runs import CAMPAIGNS  # noqa: E402
from slim_frames import slim_file  # noqa: E402

#: Campaigns whose summaries read each point's result.json (through yarnmd.sweep.point_results or alike).
RESULT_READERS = ("bending", "optimal_radius", "rupture", "speedups", "staple")


def committed(under: str = "validation") -> list[str]:
    """The files git tracks under ``under`` (skips the test outside a git checkout)."""
    try:
        out = subprocess.run(["git", "ls-files", "-z", "--", under], cwd=ROOT, capture_output=True, check=True)
    except (OSError, subprocess.CalledProcessError):
        pytest.skip("not a git checkout")
    return [f for f in out.stdout.decode().split("\0") if f]


def committed_points(name: str) -> list[Path]:
    """The run folders of campaign ``name`` that git tracks (those with a config.toml)."""
    return sorted({(ROOT / f).parent for f in committed(f"validation/{name}") if f.endswith("/config.toml")
                   and "/runs" in f})


@pytest.mark.parametrize("name", sorted(CAMPAIGNS))
def test_every_committed_point_of_a_cached_campaign_is_in_its_cache_with_its_history(name):
    root = VALIDATION / name
    assert campaign.check_cache(root) == []  # each run folder there, none changed since the cache
    _, entries = campaign.read_cache(root)
    cached = {root / e["run"] for e in entries}
    assert set(committed_points(name)) <= cached
    done = [root / e["run"] for e in entries if "row" in e]
    assert len(done) >= 40
    for folder in done:
        assert run_file(folder, "history_separate.csv").exists(), folder
    assert campaign.frame_needed(root).exists()


@pytest.mark.parametrize("name", RESULT_READERS)
def test_every_committed_point_of_a_result_reading_campaign_has_its_result(name):
    points = committed_points(name)
    assert points
    for folder in points:
        assert (folder / "result.json").exists(), folder


def test_twist_hold_table_inputs_exist_for_every_finished_variant():
    import json

    kept = json.loads((VALIDATION / "twist_hold" / "slips.json").read_text())
    fingerprints = {v["fingerprint"] for v in kept.values()}
    results = [ROOT / f for f in committed("validation/twist_hold") if f.endswith("/result.json")]
    assert len(results) >= 20
    for f in results:
        if json.loads(f.read_text()).get("status") == "done":
            assert run_file(f.parent, "history_separate.csv").exists(), f.parent
            # its slip against radius kept, for the run as it is (experiments.py table needs no frames)
            assert campaign.fingerprint(f.parent) in fingerprints, f.parent


def test_no_run_frame_is_committed_uncompressed():
    plain = [f for f in committed() if "/runs" in f and f.endswith((".lammpstrj", ".dump"))]
    assert plain == [], f"{len(plain)} uncompressed frames, e.g. {plain[:3]}"


#: Issue 24, point 13: what a clone carries of validation/ (bytes git tracks)
VALIDATION_BUDGET = 40e6
CAMPAIGN_BUDGET = 20e6


def test_validation_and_each_campaign_stay_within_their_size_budget():
    sizes: dict[str, int] = {}
    for f in committed():
        campaign_name = f.split("/")[1]
        sizes[campaign_name] = sizes.get(campaign_name, 0) + (ROOT / f).stat().st_size
    assert sum(sizes.values()) < VALIDATION_BUDGET, sizes
    assert {c: s for c, s in sizes.items() if s >= CAMPAIGN_BUDGET} == {}


def test_every_frame_the_confinement_study_reads_is_committed():
    sys.path.insert(0, str(VALIDATION / "confinement"))
    from measure import NAMES, POINTS

    tracked = set(committed("validation/fig2c"))
    for name in NAMES:
        for frame in ("twist_end.lammpstrj.gz", "separate_end.lammpstrj.gz", "separate_end_bonds.dump.gz"):
            assert str((POINTS / name / frame).relative_to(ROOT)) in tracked, (name, frame)


def test_slimming_a_frame_and_a_bond_dump_changes_nothing_their_readers_read(tmp_path):
    # validation/slim_frames.py keeps the positions as the float32 MDAnalysis reads and the bonds'
    # atoms and forces as written; checked here on a committed run's frames as yarnmd wrote them
    import shutil

    import numpy as np

    from yarnmd.run_output import read_positions
    from yarnmd.tension import read_bond_dump

    source = VALIDATION / "fig2c" / "runs" / "points" / "n_fibres=10_friction=0.5_twist_turns=2.14_f2957227"
    frame, bonds = tmp_path / "separate_end.lammpstrj.gz", tmp_path / "separate_end_bonds.dump.gz"
    shutil.copy(source / frame.name, frame)
    shutil.copy(source / bonds.name, bonds)
    positions, dump = read_positions(frame), read_bond_dump(bonds)
    assert "fx" in gzip_text(frame) and "c_bond_force[1]" in gzip_text(bonds)  # as yarnmd writes them
    slim_file(frame)
    slim_file(bonds)
    assert "fx" not in gzip_text(frame) and "c_bond_force[1]" not in gzip_text(bonds)
    for before, after in zip(positions, read_positions(frame)):
        assert np.array_equal(before, after)
    slimmed = read_bond_dump(bonds)
    for column in ("atom1", "atom2", "tension"):
        assert np.array_equal(dump[column].to_numpy(), slimmed[column].to_numpy()), column
    assert slimmed["length"].isna().all()


def gzip_text(path: Path) -> str:
    import gzip

    return gzip.decompress(path.read_bytes()).decode()


def test_every_committed_analysis_names_its_runs_by_paths_that_resolve_on_any_clone():
    # yarnmd analyze writes each run's path relative to its output folder; an absolute path of the
    # machine that ran it (as /work/main/... once was) names nothing on another clone
    tables = [ROOT / f for f in committed() if f.endswith("results.csv")]
    checked = 0
    for table in tables:
        with open(table) as f:
            header = f.readline().rstrip("\n").split(",")
            if header[0] != "run":
                continue
            for line in f:
                run = line.split(",", 1)[0]
                assert not Path(run).is_absolute() and (table.parent / run / "config.toml").exists(), (table, run)
                checked += 1
    assert checked > 200
    for path in committed():
        if path.endswith((".json", ".md", ".csv")):
            assert "/work/main" not in (ROOT / path).read_text(errors="replace"), path
