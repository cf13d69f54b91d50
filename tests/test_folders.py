"""A build never replaces a folder a run is writing, two builds into one folder never both
succeed, and analyze refuses a result whose folder was rebuilt (issue 13, item 3)."""

import json
import subprocess
import sys

import pytest

import importlib
from yarnmd.build import build, config_hash

build_module = importlib.import_module("yarnmd.build")
from yarnmd.cli import main
from yarnmd.config import load_config
from yarnmd.errors import YarnmdError
from yarnmd.simulation import FolderLock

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
