"""A build never replaces a folder a run is writing, two builds into one folder never both
succeed, and analyze refuses a result whose folder was rebuilt (issue 13, item 3)."""

import errno
import json
import os
import shutil
import subprocess
import sys

import pytest

import importlib
from yarnmd.build import build, config_hash

build_module = importlib.import_module("yarnmd.build")
from yarnmd.cli import main
from yarnmd.config import load_config
from yarnmd.errors import YarnmdError
from yarnmd.files import atomic_write_text
from yarnmd.run_folder import FolderLock, copy_stages

SMALL = ["yarn.n_fibres=4", "yarn.length=0.02"]
TINY = ["yarn.n_fibres=4", "yarn.length_over_radius=20", "yarn.bead_spacing=2.5e-4", "numerics.dump_interval=0",
        "numerics.calibrate_friction=false"]


def test_build_force_refuses_a_folder_a_run_holds(in_tmp, capsys):
    b = build(load_config(overrides=SMALL), "F")
    before = (b.directory / "config.toml").read_text()
    # a yarnmd run in another process holds the folder's lock
    holder = subprocess.Popen([sys.executable, "-c",
                               "import sys, time; from pathlib import Path; from yarnmd.simulation import FolderLock\n"
                               "with FolderLock(Path('F').absolute()):\n print('locked', flush=True); time.sleep(60)"],
                              stdout=subprocess.PIPE, text=True)
    try:
        assert holder.stdout.readline() == "locked\n"
        status = main(["build", "--force", "-o", "F", "--set", "yarn.n_fibres=4", "--set", "yarn.length=0.02",
                       "--set", "protocol.twist_turns=0"])
    finally:
        holder.kill()
        holder.wait()
    err = capsys.readouterr().err
    assert status == 1
    assert err == (f"yarnmd: build: 'F' is in use by yarnmd run, pid {holder.pid}; --force does not replace a folder "
                   "that is running: wait for the run to finish or stop it first\n")
    assert (b.directory / "config.toml").read_text() == before
    # once the run is gone, --force replaces the folder
    assert main(["build", "--force", "-o", "F", *[a for o in SMALL + ["protocol.twist_turns=0"] for a in ("--set", o)]]) == 0
    assert "twist_turns = 0" in (in_tmp / "F" / "config.toml").read_text()


def test_build_force_into_a_folder_locked_in_this_process_is_refused_too(in_tmp):
    b = build(load_config(overrides=SMALL), "F")
    with FolderLock(b.directory.absolute()):
        with pytest.raises(YarnmdError, match="is in use by yarnmd run, pid"):
            build(load_config(overrides=SMALL + ["yarn.seed=2"]), "F", force=True)
    assert "seed = 2" not in (b.directory / "config.toml").read_text()


def test_of_two_builds_into_one_folder_at_once_only_one_succeeds(in_tmp, monkeypatch):
    write = build_module.write_build_files
    second = {}

    def and_another_build_meanwhile(folder, cfg, *args, **kwargs):
        write(folder, cfg, *args, **kwargs)
        if not second:  # while the first build writes its files, a second one into the same folder runs to its end
            second["started"] = True
            second["build"] = build(load_config(overrides=SMALL + ["yarn.seed=2"]), "F")

    monkeypatch.setattr(build_module, "write_build_files", and_another_build_meanwhile)
    with pytest.raises(YarnmdError, match=r"^build: 'F' was built by another yarnmd build meanwhile; "):
        build(load_config(overrides=SMALL), "F")
    assert "seed = 2" in (in_tmp / "F" / "config.toml").read_text()  # the one that said built is what is there
    assert sorted(p.name for p in in_tmp.iterdir()) == ["F"]  # and the loser left nothing behind


@pytest.mark.lammps
def test_analyze_refuses_a_result_whose_folder_was_rebuilt(in_tmp, capsys):
    from yarnmd.simulation import run

    b = build(load_config(overrides=TINY + ["protocol.twist_turns=1"]), "r")
    run(b.directory, quiet=True)
    result = json.loads((b.directory / "result.json").read_text())
    assert result["config_hash"] == config_hash(load_config(b.directory / "config.toml"))
    assert main(["analyze", "r", "-o", "out", "--no-figures", "--json"]) == 0
    capsys.readouterr()
    # rebuilt with another twist over the finished run: config.toml and result.json now disagree
    keep = {p.name: p.read_bytes() for p in b.directory.iterdir() if p.is_file() and p.name != "config.toml"}
    build(load_config(overrides=TINY + ["protocol.twist_turns=0"]), "r2")
    for name, data in keep.items():
        (in_tmp / "r2" / name).write_bytes(data)
    capsys.readouterr()
    assert main(["analyze", "r2", "-o", "out", "--no-figures", "--json"]) == 1
    reason = capsys.readouterr().err.splitlines()[0].removeprefix("skipped r2: ")
    new = config_hash(load_config(in_tmp / "r2" / "config.toml"))
    assert reason == (f"result.json is of another config (hash {result['config_hash']}) than config.toml (hash "
                      f"{new}): the folder was rebuilt after its run; run it again")
    # a result written before the key existed is taken as it is
    del result["config_hash"]
    (b.directory / "result.json").write_text(json.dumps(result))
    assert main(["analyze", "r", "-o", "out", "--no-figures", "--json"]) == 0


@pytest.mark.parametrize("umask, mode", [(0o022, 0o644), (0o027, 0o640)])
def test_atomic_writes_follow_the_umask(tmp_path, umask, mode):
    """Issue 24, point 5: mkstemp made every file yarnmd wrote 0600."""
    old = os.umask(umask)
    try:
        atomic_write_text(tmp_path / "result.json", "{}\n")
    finally:
        os.umask(old)
    assert (tmp_path / "result.json").stat().st_mode & 0o777 == mode


def test_a_write_into_a_folder_renamed_meanwhile_lands_there_and_leaves_no_temporary_file(tmp_path, monkeypatch):
    folder = tmp_path / "run"
    folder.mkdir()
    fsync = os.fsync

    def renamed_meanwhile(fd):
        if folder.exists():
            folder.rename(tmp_path / "renamed")  # a user's mv while the run writes its history
        fsync(fd)

    monkeypatch.setattr(os, "fsync", renamed_meanwhile)
    atomic_write_text(folder / "history_twist.csv", "t\n1\n")
    assert sorted(p.name for p in (tmp_path / "renamed").iterdir()) == ["history_twist.csv"]
    assert (tmp_path / "renamed" / "history_twist.csv").read_text() == "t\n1\n"


def test_a_write_to_a_full_disk_names_the_file_and_leaves_no_temporary_file(tmp_path, monkeypatch):
    def full(fd):
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))

    monkeypatch.setattr(os, "fsync", full)
    with pytest.raises(OSError) as exc:
        atomic_write_text(tmp_path / "history_separate.csv", "t\n")
    assert exc.value.filename == str(tmp_path / "history_separate.csv") and exc.value.errno == errno.ENOSPC
    assert list(tmp_path.iterdir()) == []


@pytest.fixture(scope="module")
def finished(tmp_path_factory):
    """A tiny twisted run, run to its end under umask 022 (one run for the tests below)."""
    from yarnmd.simulation import run

    old = os.umask(0o022)
    try:
        b = build(load_config(overrides=TINY + ["protocol.twist_turns=1"]), tmp_path_factory.mktemp("finished") / "r")
        run(b.directory, quiet=True)
    finally:
        os.umask(old)
    return b.directory


def _seeded(finished, folder, stages):
    """A build of ``finished``'s yarn in ``folder`` whose first ``stages`` are ``finished``'s."""
    b = build(load_config(finished / "config.toml"), folder)
    copy_stages(finished, b.directory, stages)
    return b.directory


@pytest.mark.lammps
def test_a_run_under_umask_022_leaves_files_and_a_folder_others_can_read(finished):
    modes = {p.name: p.stat().st_mode & 0o777 for p in [finished, *finished.iterdir()]}
    assert modes.pop("r") == 0o755
    assert {"state.json", "result.json", "history_separate.csv", "twist.restart"} <= set(modes)
    assert {name: mode & 0o044 for name, mode in modes.items()} == {name: 0o044 for name in modes}


@pytest.mark.lammps
def test_a_run_of_a_finished_folder_whose_config_was_edited_is_refused_writing_nothing(finished, tmp_path, capsys):
    """Issue 24, point 2: it rewrote result.json with the new config and its hash over the old stages."""
    folder = tmp_path / "edited"
    shutil.copytree(finished, folder)
    cfg = load_config(folder / "config.toml")
    (folder / "config.toml").write_text(cfg.replace(material={"friction": 0.2}).to_toml())
    before = {p.name: p.read_bytes() for p in folder.iterdir() if p.name != ".yarnmd.lock"}
    assert main(["run", str(folder), "--quiet"]) == 1
    err = capsys.readouterr().err
    assert err == (f"yarnmd: run: {str(folder / 'config.toml')!r} was edited after the stages stretch, twist, "
                   f"separate ran (config hash {config_hash(load_config(folder / 'config.toml'))}, theirs "
                   f"{config_hash(cfg)}); restore it, or build a new folder for the new config (nothing written)\n")
    assert {p.name: p.read_bytes() for p in folder.iterdir() if p.name != ".yarnmd.lock"} == before
    # put back, it runs (and rewrites the same result)
    (folder / "config.toml").write_bytes((finished / "config.toml").read_bytes())
    assert main(["run", str(folder), "--quiet"]) == 0


@pytest.mark.lammps
@pytest.mark.parametrize("ranks", [1, 2])
def test_a_damaged_stage_file_is_refused_naming_it_before_lammps_reads_it(finished, tmp_path, ranks):
    """Issue 24, point 4: a stretch.restart with a few flipped bytes ended the resume in a
    segmentation fault (exit 139, on two ranks "exit status 11"), nothing in result.json."""
    folder = _seeded(finished, tmp_path / "damaged", ("stretch",))
    restart = folder / "stretch.restart"
    data = bytearray(restart.read_bytes())
    for i in range(len(data) // 2, len(data) // 2 + 4):
        data[i] ^= 0xFF
    restart.write_bytes(bytes(data))
    state = (folder / "state.json").read_bytes()
    proc = subprocess.run([sys.executable, "-m", "yarnmd.cli", "run", str(folder), "--np", str(ranks), "--quiet"],
                          capture_output=True, text=True, timeout=600)
    assert (proc.returncode, proc.stderr) == (1, (
        f"yarnmd: run: {str(restart)!r} is damaged: its sha256 differs from the one stage stretch recorded when it "
        "wrote it (state.json); restore it, or rebuild the folder with yarnmd build --force\n"))
    assert (folder / "state.json").read_bytes() == state and not (folder / "result.json").exists()
    assert not (folder / "log.lammps").exists()  # LAMMPS never started


@pytest.mark.lammps
def test_a_missing_restart_is_refused_naming_it_and_removed_end_frames_are_not(finished, tmp_path, capsys):
    folder = _seeded(finished, tmp_path / "missing", ("stretch", "twist"))
    (folder / "stretch_end.lammpstrj.gz").unlink()  # gzipped by default; not read again: a campaign may drop it
    (folder / "twist.restart").unlink()  # read by the separation
    assert main(["run", str(folder), "--quiet"]) == 1
    assert capsys.readouterr().err == (f"yarnmd: run: {str(folder / 'twist.restart')!r} is missing; stage twist "
                                       "wrote it (state.json); restore it, or rebuild the folder with yarnmd build "
                                       "--force\n")
    assert not (folder / "result.json").exists()


@pytest.mark.lammps
def test_a_full_disk_mid_run_names_the_file_it_could_not_write(finished, tmp_path, capsys, monkeypatch):
    folder = _seeded(finished, tmp_path / "full", ("stretch", "twist"))
    fsync = os.fsync

    def full_for_the_history(fd):
        if "history_separate" in os.readlink(f"/proc/self/fd/{fd}"):
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
        fsync(fd)

    monkeypatch.setattr(os, "fsync", full_for_the_history)
    assert main(["run", str(folder), "--quiet"]) == 1
    assert capsys.readouterr().err == (f"yarnmd: stage separate: {str(folder / 'history_separate.csv')!r}: "
                                       "No space left on device\n")
    assert not [p.name for p in folder.iterdir() if p.name.endswith(".tmp")]
    assert json.loads((folder / "result.json").read_text())["failed_stage"] == "separate"
