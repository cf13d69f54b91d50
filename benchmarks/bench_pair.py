"""Two points on the two cores: at once on one rank each, or one after another on two ranks.

    python benchmarks/bench_pair.py [--repeats 2]      # writes pair.json, prints the table

Issue 23's lever "two points at once on the two cores". The pair is the default yarn (the
README's `yarnmd run`) at its 2 turns and at 1.5 turns. Three ways to run it, each repeat from
fresh build folders under ``benchmarks/runs/pair_<way>_r<k>_<point>/`` (not committed):

- ``serial_np1``: one point after the other, one rank each (one core idle): the reference;
- ``together_np1``: both at once, one rank each, one per core;
- ``serial_np2``: one point after the other, two ranks each.

The wall time of the pair is taken around the ``yarnmd run`` processes (so it includes Python's
and MPI's start-up), beside each point's ln(T_M/T_0): one rank gives the same numbers whether
the other core is busy or not, two ranks sum the forces in another order and so give another
trajectory. The machine must be otherwise idle. Nothing is asserted.
"""

from __future__ import annotations

import argparse
import json
import shutil
import statistics
import subprocess
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
POINTS = {"2turns": [], "1.5turns": ["protocol.twist_turns=1.5"]}
COMMON = ["numerics.dump_interval=0"]
WAYS = ("serial_np1", "together_np1", "serial_np2")
YARNMD = [str(Path(sys.executable).parent / "yarnmd")]  # the console script beside this Python


def _build(folder: Path, overrides: list[str]) -> None:
    if folder.exists():
        shutil.rmtree(folder)
    args = [a for o in COMMON + overrides for a in ("--set", o)]
    subprocess.run(YARNMD + ["build", "-o", str(folder), *args], check=True, stdout=subprocess.DEVNULL)


def _run(folder: Path, ranks: int) -> subprocess.Popen:
    return subprocess.Popen(YARNMD + ["run", str(folder), "--np", str(ranks), "--quiet"],
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)


def _wait(proc: subprocess.Popen) -> None:
    _, err = proc.communicate()
    if proc.returncode != 0:
        raise RuntimeError(f"yarnmd run failed ({proc.returncode}): {err.strip()}")


def run_pair(way: str, k: int) -> dict:
    folders = {name: HERE / "runs" / f"pair_{way}_r{k}_{name}" for name in POINTS}
    for name, folder in folders.items():
        _build(folder, POINTS[name])
    ranks = 2 if way == "serial_np2" else 1
    start = time.perf_counter()
    if way == "together_np1":
        procs = [_run(f, ranks) for f in folders.values()]
        for p in procs:
            _wait(p)
    else:
        for f in folders.values():
            _wait(_run(f, ranks))
    wall = time.perf_counter() - start
    results = {name: json.loads((f / "result.json").read_text()) for name, f in folders.items()}
    return {"way": way, "repeat": k, "pair_wall_s": wall,
            "ln": {name: r["ln_T_M_over_T0"] for name, r in results.items()},
            "point_wall_s": {name: sum(r["wall_time_s"].values()) for name, r in results.items()}}


def table(rows: list[dict]) -> str:
    ref = statistics.median(r["pair_wall_s"] for r in rows if r["way"] == "serial_np1")
    lines = ["| way | repeats | pair wall (s), median | min-max | pairs per hour, against serial_np1 | "
             + " | ".join(f"ln at {name}" for name in POINTS) + " |",
             "|---|---|---|---|---|" + "---|" * len(POINTS)]
    for way in WAYS:
        mine = [r for r in rows if r["way"] == way]
        walls = [r["pair_wall_s"] for r in mine]
        med = statistics.median(walls)
        lns = [", ".join(sorted({f"{r['ln'][name]:.3f}" for r in mine})) for name in POINTS]
        lines.append(f"| {way} | {len(mine)} | {med:.1f} | {min(walls):.1f}-{max(walls):.1f} | "
                     f"{ref / med:.2f}x | " + " | ".join(lns) + " |")
    return "\n".join(lines)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=2)
    args = parser.parse_args(argv)
    rows = []
    for k in range(args.repeats):  # the ways interleaved, so a slow spell of the machine hits each
        for way in WAYS:
            rows.append(run_pair(way, k))
            print(json.dumps(rows[-1]), file=sys.stderr, flush=True)
            (HERE / "pair.json").write_text(json.dumps(rows, indent=1) + "\n")
    print(table(rows))
    return 0


if __name__ == "__main__":
    sys.exit(main())
