"""The neighbour-list skin (numerics.neighbor_skin) against the cost of a separation (issue 14).

    python benchmarks/bench_skin.py RUN_DIR [--skins 0.1 0.2 0.3] [--repeats 3] [--np 1] [-o FILE.json]

RUN_DIR holds a twisted yarn (its twist.restart and a state.json with the stretch and the
twist done). For each skin (a fraction of the fibre diameter d) and repeat, its files are
copied to a scratch folder, config.toml gets the skin, and ``yarnmd run`` does the whole
separation stage from the twisted yarn, as a campaign point would. The skins run in turn,
repeat after repeat, so a change of the machine's load hits them alike. Reported side by
side: the separation's wall time (median and every repeat), its steps, the neighbour-list
builds (the history's ``neighbor_builds``) and ln(T_M/T_0). The skin changes no force, but
it changes the order in which LAMMPS sums the contact forces, so the runs differ in their
last digits and then grow apart as any two runs of a many-body system do: ln(T_M/T_0) is
compared against the run-to-run scatter, not for equality. Nothing is asserted.
"""

from __future__ import annotations

import argparse
import json
import shutil
import statistics
import tempfile
from pathlib import Path

import pandas as pd

KEEP = ("config.toml", "build.json", "state.json", "yarn.data", "in.yarn", "settings.lmp", "stretch.restart",
        "twist.restart", "history_stretch.csv", "history_twist.csv")


def one_separation(source: Path, skin: float, ranks: int) -> dict:
    from yarnmd.build import CONFIG_FILE
    from yarnmd.config import load_config
    from yarnmd.simulation import run

    folder = Path(tempfile.mkdtemp(prefix=f"bench-skin-{skin:g}-"))
    try:
        for name in KEEP:
            if (source / name).exists():
                shutil.copy2(source / name, folder / name)
        cfg = load_config(folder / CONFIG_FILE).replace(numerics={"neighbor_skin": skin})
        (folder / CONFIG_FILE).write_text(cfg.to_toml())
        r = run(folder, quiet=True, ranks=ranks)
        history = pd.read_csv(folder / "history_separate.csv")
        return {"skin_d": skin, "wall_s": r["wall_time_s"]["separate"], "steps": r["steps"]["separate"],
                "neighbor_builds": int(history["neighbor_builds"].sum()), "ln_T_M_over_T0": r["ln_T_M_over_T0"]}
    finally:
        shutil.rmtree(folder, ignore_errors=True)


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("run_dir")
    parser.add_argument("--skins", type=float, nargs="+", default=[0.1, 0.2, 0.3])
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--np", type=int, default=1)
    parser.add_argument("-o", "--output")
    args = parser.parse_args()
    source = Path(args.run_dir).absolute()
    runs = {skin: [] for skin in args.skins}
    for k in range(args.repeats):
        for skin in args.skins:
            r = one_separation(source, skin, args.np)
            runs[skin].append(r)
            print(f"repeat {k + 1}: skin {skin:g} d: {r['wall_s']:.1f} s, {r['steps']} steps, "
                  f"{r['neighbor_builds']} builds, ln {r['ln_T_M_over_T0']:.3f}", flush=True)
    base = statistics.median(r["wall_s"] for r in runs[args.skins[0]])
    rows = []
    for skin, rs in runs.items():
        med = statistics.median(r["wall_s"] for r in rs)
        rows.append({"skin_d": skin, "median_wall_s": round(med, 2), "repeats_wall_s": [round(r["wall_s"], 2) for r in rs],
                     "steps": [r["steps"] for r in rs], "neighbor_builds": [r["neighbor_builds"] for r in rs],
                     "ln_T_M_over_T0": [round(r["ln_T_M_over_T0"], 4) for r in rs],
                     "speedup_vs_first": round(base / med, 3)})
    report = {"run_dir": str(args.run_dir), "ranks": args.np, "repeats": args.repeats, "skins": rows}
    text = json.dumps(report, indent=2)
    print(text)
    if args.output:
        Path(args.output).write_text(text + "\n")


if __name__ == "__main__":
    main()
