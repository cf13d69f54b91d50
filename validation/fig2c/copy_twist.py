"""Start a point from another point's stretch and twist stages (issue 12, sweep_12 and 13).

    python validation/fig2c/copy_twist.py SWEEP NAME FROM_FOLDER

Builds NAME of SWEEP if it is not built yet, checks that its yarn.data and settings.lmp are
those of FROM_FOLDER (the same yarn, the same system settings; only the yarnmd version in the
header may differ), then copies FROM_FOLDER's finished stretch and twist
(`yarnmd.simulation.copy_stages`). The copied point then runs only its separation, which is
the stage its config changes (the loading rate); `yarnmd run` resumes it as any other.
"""

from __future__ import annotations

import sys
from pathlib import Path

from yarnmd.build import build
from yarnmd.simulation import RunFolderError, copy_stages
from yarnmd.sweep import load_sweep

STAGES = ("stretch", "twist")


def body(path: Path) -> list[str]:
    return [line for line in path.read_text().splitlines() if not line.startswith("# yarnmd ")]


def main(sweep_file: str, name: str, source: str) -> None:
    sweep = load_sweep(sweep_file)
    folder, source = sweep.points_dir / name, Path(source)
    if not (folder / "config.toml").exists():
        build(sweep.point(name).config, folder)
    for f in ("yarn.data", "settings.lmp"):
        if body(folder / f) != body(source / f):
            sys.exit(f"{folder / f} differs from {source / f}: not the same yarn; nothing copied")
    try:
        copy_stages(source, folder, STAGES)
    except RunFolderError as exc:
        sys.exit(str(exc))
    print(f"{folder}: stretch and twist copied from {source}")


if __name__ == "__main__":
    if len(sys.argv) != 4:
        sys.exit(__doc__)
    main(*sys.argv[1:])
