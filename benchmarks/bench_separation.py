"""Speed-ups of the separation stage on one twisted yarn, side by side (issue 14).

    python benchmarks/bench_separation.py RUN_DIR \
        --variant default= --variant skin_0.3=numerics.neighbor_skin=0.3 \
        [--repeats 3] [--np 1] [-o FILE.json]

RUN_DIR holds a twisted yarn (its twist.restart and a state.json with the stretch and the
twist done). A variant is NAME=OVERRIDES, the overrides ``section.key=value`` joined by
commas (none: today's defaults). For each variant and repeat, RUN_DIR's files are copied
to a scratch folder, its build files are written again with the overrides (a neighbour
skin lives in settings.lmp), and ``yarnmd run`` does the whole
separation stage from the twisted yarn, as a campaign point would. The variants run in
turn, repeat after repeat, so a change of the machine's load hits them alike. Reported
side by side: the separation's wall time (median and every repeat), its steps, the
neighbour-list builds (the history's ``neighbor_builds``), where the probe went back,
ln(T_M/T_0), and (chunk_cost.py) the first repeat's wall time by phase and by ln t. A numerical knob such as the skin changes no force but may change the order
in which LAMMPS sums the contact forces; ln(T_M/T_0) is then compared against the
run-to-run scatter, not for equality. Nothing is asserted.
"""

from __future__ import annotations

import argparse
import json
import shutil
import statistics
import tempfile
from pathlib import Path

import pandas as pd

import chunk_cost  # benchmarks/, next to this script

def rewrite_build(folder: Path, cfg) -> None:
    """The build files for ``cfg``, as ``yarnmd build`` writes them: a numerical knob such as
    the neighbour skin lives in settings.lmp, which a restart does not replace."""
    from yarnmd.beads import BeadModel
    from yarnmd.build import write_build_files
    from yarnmd.geometry import build_geometry

    write_build_files(folder, cfg, build_geometry(cfg.yarn, cfg.protocol.twist_turns), BeadModel.from_config(cfg))


def one_separation(source: Path, overrides: list[str], ranks: int) -> dict:
    from yarnmd.build import BUILD_FILES, CONFIG_FILE
    from yarnmd.config import load_config
    from yarnmd.simulation import copy_stages, run

    folder = Path(tempfile.mkdtemp(prefix="bench-separation-"))
    try:
        for name in BUILD_FILES:
            shutil.copy2(source / name, folder / name)
        # a finished run's folder will do: its separation is left out of the copy
        copy_stages(source, folder, ("stretch", "twist"))
        cfg = load_config(folder / CONFIG_FILE, overrides)
        rewrite_build(folder, cfg)
        r = run(folder, quiet=True, ranks=ranks)
        history = pd.read_csv(folder / "history_separate.csv")
        sep = r["stages"]["separate"]
        chunks = chunk_cost.summary(folder)
        return {"by_phase": chunks["by_phase"], "by_ln_t": chunks["by_ln_t"], "wall_s": r["wall_time_s"]["separate"], "steps": r["steps"]["separate"],
                "neighbor_builds": int(history["neighbor_builds"].sum()), "ln_T_M_over_T0": r["ln_T_M_over_T0"],
                "probes": [round(p["ln_t_separated"], 2) for p in sep.get("probes", [])],
                "quasi_static_start_ln_t": sep.get("quasi_static_start_ln_t") and round(sep["quasi_static_start_ln_t"], 2),
                # the holds schedule: each hold's ln t and outcome, and their length in L/c
                "holds": [f"{h['ln_t']:.3f} {h['outcome']}" for h in sep.get("holds", [])],
                "hold_transits": round(sum(h["transits"] for h in sep.get("holds", [])), 1),
                "holds_bracket_ln_t": sep.get("holds_bracket_ln_t")}
    finally:
        shutil.rmtree(folder, ignore_errors=True)


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("run_dir")
    parser.add_argument("--variant", action="append", required=True, help="NAME=section.key=value,...")
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--np", type=int, default=1)
    parser.add_argument("-o", "--output")
    args = parser.parse_args()
    source = Path(args.run_dir).absolute()
    variants = {}
    for text in args.variant:
        name, _, overrides = text.partition("=")
        variants[name] = [o for o in overrides.split(",") if o]
    runs = {name: [] for name in variants}
    for k in range(args.repeats):
        for name, overrides in variants.items():
            r = one_separation(source, overrides, args.np)
            runs[name].append(r)
            print(f"repeat {k + 1}: {name}: {r['wall_s']:.1f} s, {r['steps']} steps, {r['neighbor_builds']} builds, "
                  f"probe back at {r['probes']}, {len(r['holds'])} holds ({r['hold_transits']} L/c), "
                  f"ln {r['ln_T_M_over_T0']:.3f}", flush=True)
    first = next(iter(runs))
    base = statistics.median(r["wall_s"] for r in runs[first])
    rows = []
    for name, rs in runs.items():
        med = statistics.median(r["wall_s"] for r in rs)
        rows.append({"variant": name, "overrides": variants[name], "median_wall_s": round(med, 2),
                     "repeats_wall_s": [round(r["wall_s"], 2) for r in rs], "steps": [r["steps"] for r in rs],
                     "neighbor_builds": [r["neighbor_builds"] for r in rs], "probes": rs[0]["probes"],
                     "quasi_static_start_ln_t": rs[0]["quasi_static_start_ln_t"],
                     "holds": rs[0]["holds"], "hold_transits": [r["hold_transits"] for r in rs],
                     "holds_bracket_ln_t": rs[0]["holds_bracket_ln_t"],
                     "chunks_of_first_repeat": {"by_phase": rs[0]["by_phase"], "by_ln_t": rs[0]["by_ln_t"]},
                     "ln_T_M_over_T0": [round(r["ln_T_M_over_T0"], 4) for r in rs],
                     f"speedup_vs_{first}": round(base / med, 3)})
    report = {"run_dir": str(args.run_dir), "ranks": args.np, "repeats": args.repeats, "variants": rows}
    text = json.dumps(report, indent=2)
    print(text)
    if args.output:
        Path(args.output).write_text(text + "\n")


if __name__ == "__main__":
    main()
