"""Threads against ranks for one point (issue 14): 1 rank x 1 thread, 1 rank x 2 threads
(numerics.omp_threads, LAMMPS's OPENMP styles) and 2 ranks x 1 thread, on the same
separation chunks of the same twisted yarn.

    python benchmarks/bench_threads.py RUN_DIR [--chunks 3] [--repeats 3] [-o FILE.json]

RUN_DIR holds a twisted yarn (its twist.restart); it is copied to a scratch folder, so a
running campaign's folder can be measured without touching it. The three ways run in
turn, repeat after repeat (so a change of the machine's load hits all three alike), each
in its own process; the medians and their ratios are printed side by side. Timed as in
bench_driver.py: perf_counter around the chunk loop, start-up excluded. Nothing asserts a
speed.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

HERE = Path(__file__).resolve().parent
WAYS = {"1 rank x 1 thread": (1, 1), "1 rank x 2 threads": (1, 2), "2 ranks x 1 thread": (2, 1)}
KEEP = ("config.toml", "build.json", "state.json", "yarn.data", "in.yarn", "settings.lmp", "twist.restart")


def inner(run_dir: Path, chunks: int, threads: int) -> None:
    sys.path.insert(0, str(HERE))
    from bench_driver import driver_once
    from yarnmd.simulation import Simulation

    original = Simulation.__init__

    def with_threads(self, *a, **kw):
        original(self, *a, **kw)
        self.config = self.config.replace(numerics={"omp_threads": threads})

    Simulation.__init__ = with_threads
    r = driver_once(run_dir, chunks)
    if os.environ.get("PMI_RANK", "0") == "0":
        print(json.dumps(r))


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("run_dir")
    parser.add_argument("--chunks", type=int, default=3)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("-o", "--output")
    parser.add_argument("--inner-threads", type=int, help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.inner_threads:
        inner(Path(args.run_dir), args.chunks, args.inner_threads)
        return
    from yarnmd.engine import child_environment, mpiexec_executable

    scratch = Path(tempfile.mkdtemp(prefix="bench-threads-"))
    for name in KEEP:
        if (Path(args.run_dir) / name).exists():
            shutil.copy2(Path(args.run_dir) / name, scratch / name)
    results = {way: [] for way in WAYS}
    for _ in range(args.repeats):
        for way, (ranks, threads) in WAYS.items():
            cmd = [sys.executable, __file__, str(scratch), "--chunks", str(args.chunks), "--inner-threads", str(threads)]
            if ranks > 1:
                cmd = [mpiexec_executable(), "-np", str(ranks), *cmd]
            env = {**child_environment(), "OMP_NUM_THREADS": str(threads)}
            out = subprocess.run(cmd, env=env, capture_output=True, text=True)
            if out.returncode:
                raise RuntimeError(out.stderr[-2000:])
            results[way].append(json.loads(out.stdout.strip().splitlines()[-1]))
    beads = results["1 rank x 1 thread"][0]["beads"]
    base = statistics.median(r["seconds"] for r in results["1 rank x 1 thread"])
    rows = {}
    for way, runs in results.items():
        med = statistics.median(r["seconds"] for r in runs)
        rows[way] = {"median_s": med, "repeats_s": [round(r["seconds"], 2) for r in runs], "steps": runs[0]["steps"],
                     "bead_steps_per_s": beads * runs[0]["steps"] / med, "speedup": base / med}
    report = {"run_dir": str(args.run_dir), "beads": beads, "chunks": args.chunks, "ways": rows}
    text = json.dumps(report, indent=2)
    print(text)
    if args.output:
        Path(args.output).write_text(text + "\n")
    shutil.rmtree(scratch, ignore_errors=True)


if __name__ == "__main__":
    main()
