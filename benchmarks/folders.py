"""A copy of a twisted run folder whose separation is still to run, for the benchmarks that
drive the separation stage by hand (bench_driver.py, bench_checkpoint.py)."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

#: What a separation starts from: the build, the run state and the two stages before it.
TWISTED = ("config.toml", "build.json", "in.yarn", "settings.lmp", "yarn.data", "state.json", "stretch.restart",
           "twist.restart")


def twisted_copy(run_dir: Path, into: Path) -> Path:
    """Copy the twisted (or finished) run folder ``run_dir`` into ``into``/its name, with the
    separation marked not done in its state.json, so that ``Simulation.check_folder`` accepts
    it; return the copy's path. The original folder is not touched."""
    copy = Path(into) / Path(run_dir).name
    copy.mkdir()
    for name in TWISTED:
        shutil.copy2(Path(run_dir) / name, copy / name)
    state = json.loads((copy / "state.json").read_text())
    for key in ("stages", "checksums"):
        state[key].pop("separate", None)
    state["order"] = [name for name in state["order"] if name != "separate"]
    (copy / "state.json").write_text(json.dumps(state))
    return copy
