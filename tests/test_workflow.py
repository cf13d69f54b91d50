"""The Snakemake sweep: runs locally, reruns only what is missing, keeps going past a failure,
and its Slurm profile builds the same graph in a dry run."""

import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from yarnmd.errors import ConfigError
from yarnmd.sweep import load_sweep

pytest.importorskip("snakemake")

ROOT = Path(__file__).resolve().parent.parent
SNAKEFILE = ROOT / "workflows" / "Snakefile"
SNAKEMAKE = [sys.executable, "-m", "snakemake", "-s", str(SNAKEFILE)]
TINY = '["yarn.n_fibres=4", "yarn.length_over_radius=20", "yarn.bead_spacing=2.5e-4", "numerics.dump_interval=0", ' \
       '"numerics.calibrate_friction=false"]'


def write_sweep(folder, twists, timesteps="[0.0]"):
    path = folder / "sweep.toml"
    path.write_text(f'[sweep]\nroot = "runs"\nset = {TINY}\n\n[vary]\n"protocol.twist_turns" = {twists}\n'
                    f'"numerics.timestep" = {timesteps}\n')
    return path


def snakemake(folder, *args):
    return subprocess.run(SNAKEMAKE + ["--config", "sweep=sweep.toml", *args], cwd=folder, capture_output=True,
                          text=True, timeout=600)


def jobs_run(proc) -> int:
    """How many points Snakemake started: its "rule point:" or "localrule point:" lines
    (not "Error in rule point:", which reports a failure of one of them)."""
    return len(re.findall(r"^(?:local)?rule point:\s*$", proc.stdout + proc.stderr, flags=re.M))


@pytest.mark.lammps
def test_local_sweep_runs_reruns_nothing_then_only_the_new_point(tmp_path):
    write_sweep(tmp_path, "[0, 1]")
    first = snakemake(tmp_path, "--cores", "2")
    assert first.returncode == 0, first.stderr[-3000:]
    assert jobs_run(first) == 2
    points = sorted(p.name for p in (tmp_path / "runs" / "points").iterdir())
    assert points == sorted(p.name for p in load_sweep(tmp_path / "sweep.toml").points())
    assert (tmp_path / "runs" / "analysis" / "results.csv").read_text().count("\n") == 3  # header + 2 runs
    again = snakemake(tmp_path, "--cores", "2")
    assert again.returncode == 0 and "Nothing to be done" in again.stdout + again.stderr
    write_sweep(tmp_path, "[0, 1, 0.5]")
    more = snakemake(tmp_path, "--cores", "2")
    assert more.returncode == 0, more.stderr[-3000:]
    assert jobs_run(more) == 1


@pytest.mark.lammps
def test_a_failing_point_does_not_stop_the_sweep_and_keeps_its_files(tmp_path):
    write_sweep(tmp_path, "[0]", timesteps="[0.0, 3e-7]")  # the second timestep blows up
    proc = snakemake(tmp_path, "--cores", "2", "--keep-going")
    assert proc.returncode != 0
    out = proc.stdout + proc.stderr
    assert "1 of 2 points not done: twist_turns=0_timestep=3e-07_" in out
    (failed,) = [p for p in (tmp_path / "runs" / "points").iterdir() if "3e-07" in p.name]
    for name in ("config.toml", "yarn.data", "log.lammps", "result.json"):
        assert (failed / name).exists(), name  # nothing of a failed point is deleted
    report = (tmp_path / "runs" / "analysis-partial" / "report.md").read_text()
    assert f"skipped ../points/{failed.name}: failed: stage stretch: " in report  # named from the report's folder
    # the good point is done and analysed
    assert (tmp_path / "runs" / "analysis-partial" / "results.csv").read_text().count("\n") == 2
    # the partial analysis does not pass for the finished one: the next invocation
    # tries the failed point again (and only that one)
    assert not (tmp_path / "runs" / "analysis" / "report.md").exists()
    again = snakemake(tmp_path, "--cores", "2", "--keep-going")
    assert jobs_run(again) == 1 and "Nothing to be done" not in again.stdout + again.stderr


def test_slurm_profile_builds_the_graph_in_a_dry_run(tmp_path):
    pytest.importorskip("snakemake_executor_plugin_slurm")
    write_sweep(tmp_path, "[0, 1, 2]")
    shutil.copytree(ROOT / "workflows" / "profiles", tmp_path / "profiles")
    proc = snakemake(tmp_path, "--profile", "profiles/slurm", "--dry-run")
    assert proc.returncode == 0, proc.stderr[-3000:]
    out = proc.stdout + proc.stderr
    counts = dict(re.findall(r"^(point|analyze|all)\s+(\d+)$", out, flags=re.M))
    assert counts == {"point": "3", "analyze": "1", "all": "1"}
    assert "slurm_partition=compute" in out and "runtime=240" in out
    assert not (tmp_path / "runs" / "points").exists() or not any((tmp_path / "runs" / "points").iterdir())


def test_a_bad_value_in_a_sweep_is_refused_before_anything_runs(tmp_path):
    path = write_sweep(tmp_path, "[0, -1]")
    with pytest.raises(ConfigError, match="protocol.twist_turns = -1"):
        load_sweep(path)
    (tmp_path / "typo.toml").write_text('[sweep]\nroots = "x"\n')
    with pytest.raises(ConfigError, match="sweep.roots"):
        load_sweep(tmp_path / "typo.toml")


def test_point_names_are_reproducible_and_name_the_varied_values(tmp_path):
    a = [p.name for p in load_sweep(write_sweep(tmp_path, "[0, 1.5]")).points()]
    b = [p.name for p in load_sweep(write_sweep(tmp_path, "[0, 1.5]")).points()]
    assert a == b and a[1].startswith("twist_turns=1.5_timestep=0_")


def test_a_value_with_a_slash_does_not_make_a_subfolder(tmp_path):
    sweep = tmp_path / "s.toml"
    sweep.write_text('[sweep]\nroot = "runs"\n[vary]\n"numerics.contact_model" = ["granular", "hertz/history"]\n')
    names = [p.name for p in load_sweep(sweep).points()]
    assert names[1].startswith("contact_model=hertz-history_") and all("/" not in n for n in names)


@pytest.mark.lammps
def test_a_second_sweep_file_into_the_same_root_runs_its_points(tmp_path):
    write_sweep(tmp_path, "[0]")
    assert snakemake(tmp_path, "--cores", "2").returncode == 0
    other = tmp_path / "other"
    other.mkdir()
    (other / "sweep.toml").write_text((tmp_path / "sweep.toml").read_text().replace('root = "runs"', 'root = "../runs"')
                                      .replace("[0]", "[0.5]"))
    proc = snakemake(other, "--cores", "2")
    assert proc.returncode == 0, proc.stderr[-3000:]
    assert jobs_run(proc) == 1
    assert (tmp_path / "runs" / "analysis" / "results.csv").read_text().count("\n") == 3  # both points
