"""yarnmd run on tiny yarns (360 beads): physical facts, resume after SIGKILL, locking, failures."""

import json
import math
import os
import signal
import subprocess
import sys
import time

import pytest

from yarnmd.build import build
from yarnmd.config import load_config
from yarnmd.errors import YarnmdError
from yarnmd.simulation import RESULT_FILE, STATE_FILE, FolderLock, run

pytestmark = pytest.mark.lammps

TINY = ["yarn.n_fibres=4", "yarn.length_over_radius=20", "numerics.dump_interval=0"]


def _run(tmp_path, name, *overrides):
    b = build(load_config(overrides=TINY + list(overrides)), tmp_path / name)
    return run(b.directory, quiet=True)


def test_zero_twist_gives_no_amplification(tmp_path):
    r = _run(tmp_path, "untwisted", "protocol.twist_turns=0")
    assert r["status"] == "done"
    assert abs(r["theta"]) < 1e-6
    assert r["T_M_over_T0"] == pytest.approx(1.0, abs=0.10)


@pytest.mark.slow
def test_twist_with_friction_amplifies_and_without_friction_does_not(tmp_path):
    twisted = _run(tmp_path, "twisted", "protocol.twist_turns=1")
    frictionless = _run(tmp_path, "frictionless", "protocol.twist_turns=1", "material.friction=0")
    # the twist is measured, not taken from the config, and it is a real twist
    assert 0.5 * 2 * math.pi < twisted["theta"] < 1.2 * 2 * math.pi
    # friction amplifies: ln(T_M/T_0) of the order of the paper's 0.75 H
    assert twisted["ln_T_M_over_T0"] > 0.3
    assert twisted["ln_T_M_over_T0"] == pytest.approx(0.75 * twisted["H"], rel=0.5)
    # no friction, no amplification, whatever the twist
    assert frictionless["T_M_over_T0"] == pytest.approx(1.0, abs=0.10)


def test_a_run_killed_during_a_stage_resumes_from_the_last_stage_and_agrees(tmp_path):
    overrides = ["protocol.twist_turns=0"]
    reference = _run(tmp_path, "reference", *overrides)
    b = build(load_config(overrides=TINY + overrides), tmp_path / "killed")
    proc = subprocess.Popen([sys.executable, "-m", "yarnmd.cli", "run", str(b.directory), "--quiet"],
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    state = b.directory / STATE_FILE
    deadline = time.time() + 120
    while time.time() < deadline and proc.poll() is None:
        if state.exists() and "stretch" in json.loads(state.read_text())["stages"]:
            break
        time.sleep(0.05)
    assert proc.poll() is None, "the run ended before it could be killed"
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait()
    done = json.loads(state.read_text())["stages"]
    assert "stretch" in done and "separate" not in done
    stretch_steps = done["stretch"]["steps"]
    resumed = run(b.directory, quiet=True)
    # the stretch was not redone, and the result is the uninterrupted one
    assert resumed["stages"]["stretch"]["steps"] == stretch_steps
    assert resumed["T_M_over_T0"] == pytest.approx(reference["T_M_over_T0"], rel=0.02)
    json.loads((b.directory / RESULT_FILE).read_text())  # complete, valid JSON


def test_a_folder_in_use_is_refused(tmp_path):
    b = build(load_config(overrides=TINY), tmp_path / "busy")
    with FolderLock(b.directory.absolute()):
        with pytest.raises(YarnmdError, match="is in use by yarnmd run, pid"):
            run(b.directory, quiet=True)


def test_an_unstable_run_fails_naming_the_stage_and_records_it(tmp_path):
    b = build(load_config(overrides=TINY + ["numerics.timestep=2e-6"]), tmp_path / "unstable")
    with pytest.raises(YarnmdError, match=r"^stage stretch: "):
        run(b.directory, quiet=True)
    result = json.loads((b.directory / RESULT_FILE).read_text())
    assert result["status"] == "failed" and result["failed_stage"] == "stretch"
    assert (b.directory / "log.lammps").exists()


def test_run_on_a_folder_that_is_not_a_build_is_refused(tmp_path):
    with pytest.raises(YarnmdError, match="is not a build folder"):
        run(tmp_path, quiet=True)
