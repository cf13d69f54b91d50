"""Start a point from another point's stretch and twist stages (issue 12, sweep_12 and 13).

    python validation/fig2c/copy_twist.py SWEEP NAME FROM_FOLDER

Builds NAME of SWEEP if it is not built yet, checks that its yarn.data and settings.lmp are
those of FROM_FOLDER (the same yarn, the same system settings; only the yarnmd version in the
header may differ) and that FROM_FOLDER's stretch and twist are done, then copies those stages'
files and their part of state.json. The copied point then runs only its separation, which is
the stage its config changes (the loading rate); `yarnmd run` resumes it as any other.
"""

from __future__ import annotations

import json
import shutil
import sys
from pathlib import Path

from yarnmd.build import build
from yarnmd.sweep import load_sweep

STAGES = ("stretch", "twist")


def body(path: Path) -> list[str]:
    return [line for line in path.read_text().splitlines() if not line.startswith("# yarnmd ")]


def main(sweep_file: str, name: str, source: str) -> None:
    sweep = load_sweep(sweep_file)
    folder, source = sweep.points_dir / name, Path(source)
    if not (folder / "config.toml").exists():
        build(sweep.point(name).config, folder)
    if (folder / "state.json").exists():
        sys.exit(f"{folder}: has a state.json already; nothing copied")
    for f in ("yarn.data", "settings.lmp"):
        if body(folder / f) != body(source / f):
            sys.exit(f"{folder / f} differs from {source / f}: not the same yarn; nothing copied")
    state = json.loads((source / "state.json").read_text())
    if state["order"][:len(STAGES)] != list(STAGES):
        sys.exit(f"{source}: its stretch and twist are not done ({state['order']}); nothing copied")
    for stage in STAGES:
        for f in (f"{stage}.restart", f"history_{stage}.csv", f"{stage}_end.lammpstrj", f"{stage}_end_bonds.dump"):
            if (source / f).exists():
                shutil.copy2(source / f, folder / f)
    copied = {"stages": {s: state["stages"][s] for s in STAGES}, "order": list(STAGES),
              **{k: v for k, v in state.items() if k not in ("stages", "order")}}
    (folder / "state.json").write_text(json.dumps(copied, indent=2) + "\n")
    print(f"{folder}: stretch and twist copied from {source}")


if __name__ == "__main__":
    if len(sys.argv) != 4:
        sys.exit(__doc__)
    main(*sys.argv[1:])
