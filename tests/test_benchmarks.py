"""The benchmarks that drive the separation by hand run on a twisted folder, and leave it as it
was: they work on a copy (benchmarks/folders.py). Nothing here times anything."""

import json
import subprocess
import sys
from pathlib import Path

import pytest

from yarnmd.build import build
from yarnmd.config import load_config
from yarnmd.run_folder import sha256
from yarnmd.simulation import run

pytestmark = pytest.mark.lammps

BENCHMARKS = Path(__file__).resolve().parent.parent / "benchmarks"
TINY = ["yarn.n_fibres=4", "yarn.length_over_radius=20", "yarn.bead_spacing=2.5e-4", "numerics.dump_interval=0",
        "numerics.calibrate_friction=false", "protocol.twist_turns=1"]


@pytest.fixture(scope="module")
def finished(tmp_path_factory):
    b = build(load_config(overrides=TINY), tmp_path_factory.mktemp("bench") / "tiny")
    run(b.directory, quiet=True)
    return b.directory


def _digest(folder: Path) -> dict:
    return {p.name: sha256(p) for p in sorted(folder.iterdir()) if p.is_file()}


def test_the_checkpoint_benchmark_times_chunks_and_checkpoints_of_a_finished_folder_without_touching_it(finished, tmp_path):
    before = _digest(finished)
    out = tmp_path / "checkpoint.json"
    subprocess.run([sys.executable, str(BENCHMARKS / "bench_checkpoint.py"), str(finished), "--chunks", "1",
                    "--repeats", "2", "--output", str(out)], check=True, capture_output=True, text=True)
    r = json.loads(out.read_text())
    assert r["beads"] == 360 and len(r["chunk_s"]) == len(r["checkpoint_s"]) == 2 and r["snapshot_bytes"] > 0
    assert _digest(finished) == before


def test_the_driver_benchmark_runs_the_same_steps_bare_and_driven_without_touching_the_folder(finished):
    before = _digest(finished)
    proc = subprocess.run([sys.executable, str(BENCHMARKS / "bench_driver.py"), str(finished), "--chunks", "1",
                           "--repeats", "1"], check=True, capture_output=True, text=True)
    rows = json.loads(proc.stdout)
    assert rows["beads"] == 360
    assert rows["bare"]["steps"] == rows["driver"]["steps"] == rows["driver_2_ranks"]["steps"] > 0
    assert _digest(finished) == before
