"""Failures of the file system and of files a user edited: one line ``yarnmd: ...`` naming
the path and the cause, never a traceback (issue 13, item 4)."""

import json
import os
import tempfile
from contextlib import contextmanager
from pathlib import Path

import pytest

from yarnmd.build import build
from yarnmd.cli import main
from yarnmd.config import load_config

SMALL = ["yarn.n_fibres=4", "yarn.length=0.02"]
SETS = [a for o in SMALL for a in ("--set", o)]
NOBODY = 65534


@pytest.fixture
def shared_tmp():
    """A temporary folder that user nobody can enter (pytest's tmp_path is root's, 0700)."""
    base = Path(tempfile.mkdtemp(prefix="yarnmd-ro-"))
    base.chmod(0o777)
    # what the code under test imports lazily, imported while root can still read the interpreter's library
    from yarnmd.simulation import Simulation

    Simulation(build(load_config(overrides=SMALL), base / "warm-up").directory)
    yield base
    for root, dirs, _ in os.walk(base):
        for d in dirs:
            os.chmod(os.path.join(root, d), 0o755)
    import shutil

    shutil.rmtree(base, ignore_errors=True)


@contextmanager
def read_only_for_me(*folders):
    """Make ``folders`` read-only, and, when the tests run as root (which ignores modes), act as
    user nobody meanwhile, so that the kernel refuses writes as it would for any user."""
    for f in folders:
        if os.geteuid() == 0:
            for p in [Path(f), *Path(f).rglob("*")]:
                os.chown(p, NOBODY, NOBODY)
        os.chmod(f, 0o555)
    was = os.geteuid()
    if was == 0:
        os.seteuid(NOBODY)
    try:
        yield
    finally:
        if was == 0:
            os.seteuid(0)
        for f in folders:
            os.chmod(f, 0o755)


def one_line(err: str) -> str:
    assert err.count("\n") == 1 and err.startswith("yarnmd: ") and "Traceback" not in err, err
    return err


def test_a_build_into_a_read_only_parent_fails_in_one_line(shared_tmp, capsys):
    parent = shared_tmp / "ro"
    parent.mkdir()
    with read_only_for_me(parent):
        status = main(["build", "-o", str(parent / "out"), *SETS])
    err = one_line(capsys.readouterr().err)
    assert status == 1
    assert f"cannot create {str(parent / 'out')!r} in {str(parent)!r}: Permission denied" in err


def test_a_run_of_a_read_only_folder_fails_in_one_line(shared_tmp, capsys):
    b = build(load_config(overrides=SMALL), shared_tmp / "built")
    with read_only_for_me(b.directory):
        status = main(["run", str(b.directory), "--quiet"])
    err = one_line(capsys.readouterr().err)
    assert status == 1, err
    assert str(b.directory / ".yarnmd.lock") in err and "Permission denied" in err and "must be writable" in err


def test_analyze_output_that_is_a_file_is_refused_before_reading_runs(in_tmp, capsys):
    build(load_config(overrides=SMALL), "r")
    (in_tmp / "out.txt").write_text("notes\n")
    assert main(["analyze", "r", "-o", "out.txt", "--no-figures"]) == 2
    err = one_line(capsys.readouterr().err)
    assert err == ("yarnmd: analyze: -o 'out.txt' is a file; -o names a folder for results.csv, fit.json, "
                   "figures and report.md\n")
    assert (in_tmp / "out.txt").read_text() == "notes\n"


@pytest.mark.parametrize("text, kind", [("[1, 2]", "an array"), ('"done"', "a string"), ("3", "a number"),
                                        ("null", "null")])
def test_a_result_json_that_is_not_an_object_is_skipped_naming_it(in_tmp, capsys, text, kind):
    b = build(load_config(overrides=SMALL), "r")
    (b.directory / "result.json").write_text(text)
    assert main(["analyze", "r", "-o", "out", "--no-figures"]) == 1
    captured = capsys.readouterr()
    assert "Traceback" not in captured.err
    assert f"result.json is JSON but {kind}, not the object yarnmd writes" in captured.out + captured.err
    assert f"skipped r: result.json is JSON but {kind}, not the object yarnmd writes\n" in captured.err
    assert not (in_tmp / "out").exists()  # nothing analysed, nothing written


def test_a_run_whose_state_json_is_not_an_object_fails_in_one_line(in_tmp, capsys):
    b = build(load_config(overrides=SMALL), "r")
    (b.directory / "state.json").write_text("[]")
    assert main(["run", "r", "--quiet"]) == 1
    err = one_line(capsys.readouterr().err)
    assert f"{str(b.directory.absolute() / 'state.json')!r} is JSON but not an object (list)" in err


TINY = ["yarn.n_fibres=4", "yarn.length_over_radius=20", "yarn.bead_spacing=2.5e-4", "numerics.dump_interval=0",
        "numerics.calibrate_friction=false"]


@pytest.mark.lammps
def test_a_folder_made_read_only_mid_run_fails_in_one_line_naming_the_stage(shared_tmp, capsys, monkeypatch):
    import yarnmd.engine
    from yarnmd.run_folder import RunState

    b = build(load_config(overrides=TINY), shared_tmp / "mid")
    mark_done, new_lammps = RunState.mark_done, yarnmd.engine.new_lammps
    was = os.geteuid()
    stretched = []

    def then_read_only(self, stage, results):
        mark_done(self, stage, results)
        if stage == "stretch":  # the folder turns read-only between two stages, as a user's chmod would
            for p in [b.directory, *b.directory.rglob("*")]:
                if was == 0:
                    os.chown(p, NOBODY, NOBODY)
            b.directory.chmod(0o555)
            stretched.append(stage)

    def then_as_nobody(*args, **kwargs):
        # root writes anywhere, so root becomes nobody, once the twist's LAMMPS is loaded: the
        # library and the interpreter may sit under a folder nobody cannot enter (mktemp -d)
        lmp = new_lammps(*args, **kwargs)
        if stretched and was == 0:
            os.seteuid(NOBODY)
        return lmp

    monkeypatch.setattr(RunState, "mark_done", then_read_only)
    monkeypatch.setattr(yarnmd.engine, "new_lammps", then_as_nobody)
    monkeypatch.chdir(shared_tmp)  # a working directory nobody can come back to, wherever the checkout is
    try:
        status = main(["run", str(b.directory), "--quiet"])
    finally:
        if was == 0:
            os.seteuid(0)
        b.directory.chmod(0o755)
    err = one_line(capsys.readouterr().err)
    assert status == 1
    assert err == f"yarnmd: stage twist: {str(b.directory / 'history_twist.csv')!r}: Permission denied\n"
    assert "stretch" in json.loads((b.directory / "state.json").read_text())["stages"]


@pytest.mark.lammps
def test_a_failure_to_write_mid_run_is_recorded_in_result_json(in_tmp, capsys):
    b = build(load_config(overrides=TINY), "mid")
    (b.directory / "history_twist.csv").mkdir()  # what the twist stage will write is a folder
    assert main(["run", "mid", "--quiet"]) == 1
    err = one_line(capsys.readouterr().err)
    assert "stage twist: " in err and "history_twist.csv" in err and "Is a directory" in err, err
    result = json.loads((b.directory / "result.json").read_text())
    assert result["status"] == "failed" and result["failed_stage"] == "twist"
    assert "history_twist.csv" in result["error"] and "Is a directory" in result["error"]
