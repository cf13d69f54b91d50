"""Where a force separation's wall time went, chunk by chunk (issue 14).

    python benchmarks/chunk_cost.py RUN_DIR [RUN_DIR ...] [-o FILE.json]

Each run chunk of the separation is one LAMMPS ``run`` command, so LAMMPS's own "Loop
time" lines in RUN_DIR/log.lammps (or log.lammps.gz), the last ones of the log, pair one
to one with the rows of history_separate.csv(.gz). Per run this prints the wall time by
phase (probe, settle, quasi-static) and by ln(t / t_0) band, with the transit times L/c
spent and, when the history has them (yarnmd >= 0.7), the neighbour-list builds. The
separation's start-up (reading restarts, set-up runs of 0 steps) is outside the chunks.
Nothing is asserted.
"""

from __future__ import annotations

import argparse
import gzip
import json
import math
import re
from pathlib import Path

import pandas as pd

LOOP = re.compile(r"Loop time of ([0-9.eE+-]+) on \d+ procs for (\d+) steps")


def _text(path: Path) -> str:
    if path.exists():
        return path.read_text()
    return gzip.open(path.with_name(path.name + ".gz"), "rt").read()


def separation_chunks(run_dir: Path) -> pd.DataFrame:
    """history_separate with each chunk's LAMMPS loop time (s) and ln(t / t_0)."""
    history_file = run_dir / "history_separate.csv"
    history = pd.read_csv(history_file if history_file.exists() else history_file.with_name("history_separate.csv.gz"))
    loops = [(float(t), int(s)) for t, s in LOOP.findall(_text(run_dir / "log.lammps")) if int(s) > 0]
    if len(loops) < len(history):
        raise SystemExit(f"{run_dir}: {len(loops)} run chunks in log.lammps for {len(history)} history rows")
    history["loop_s"] = [t for t, _ in loops[-len(history):]]
    history["chunk_steps"] = [s for _, s in loops[-len(history):]]
    history["ln_t"] = [math.log(x) for x in history["t_over_t0"]]
    return history


def summary(run_dir: Path) -> dict:
    h = separation_chunks(run_dir)
    result = json.loads((run_dir / "result.json").read_text())
    transit_steps = result["beads"]["transit_time"] / result["beads"]["timestep"]
    bands = pd.cut(h["ln_t"], [-1, 1, 2, 3, 4, 5, 6, 8], labels=["<1", "1-2", "2-3", "3-4", "4-5", "5-6", ">6"])
    out = {"run": run_dir.name, "ln_T_M_over_T0": result["ln_T_M_over_T0"], "chunks": len(h),
           "loop_s": round(float(h["loop_s"].sum()), 1), "separate_wall_s": round(result["wall_time_s"]["separate"], 1)}
    for key, groups in (("by_phase", h.groupby("phase", sort=False)), ("by_ln_t", h.groupby(bands, observed=True))):
        out[key] = {}
        for name, g in groups:
            row = {"chunks": len(g), "transits": round(g["chunk_steps"].sum() / transit_steps, 1),
                   "loop_s": round(float(g["loop_s"].sum()), 1),
                   "s_per_chunk": round(float(g["loop_s"].median()), 2)}
            if "neighbor_builds" in g:
                row["builds_per_chunk"] = round(float(g["neighbor_builds"].median()), 1)
            out[key][str(name)] = row
    return out


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("run_dirs", nargs="+")
    parser.add_argument("-o", "--output")
    args = parser.parse_args()
    reports = [summary(Path(d)) for d in args.run_dirs]
    for r in reports:
        print(f"{r['run']}: ln(T_M/T_0) {r['ln_T_M_over_T0']:.3f}, {r['chunks']} chunks, "
              f"{r['loop_s']:.0f} s in the chunks of {r['separate_wall_s']:.0f} s")
        for key in ("by_phase", "by_ln_t"):
            for name, row in r[key].items():
                print(f"  {key[3:]:>6} {name:>12}: " + ", ".join(f"{k} {v}" for k, v in row.items()))
    if args.output:
        Path(args.output).write_text(json.dumps(reports, indent=2) + "\n")


if __name__ == "__main__":
    main()
