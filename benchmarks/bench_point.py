"""Cost of one converged T_M point: wall time and steps, per stage, against N and L/R.

    python benchmarks/bench_point.py [--repeats 3] [--only N40_LR60] [--np 2]

Each case is a twisted yarn at the campaign's settings: mu_m = 0.5, bead spacing d/2, a
twist with nominal mu_m theta^2 R / L = 3 (ln(T_M/T_0) about 2), everything else at the
defaults (gran/hertz/history contacts, the probe loading schedule, timestep 0.3 sqrt(m/k)).
Every repeat is a fresh build and a full ``yarnmd run`` (stretch, twist, separation) in
``benchmarks/runs/<case>_np<ranks>_r<k>/`` (not committed); a finished repeat is not run
again, so the script resumes where it was stopped, and two copies with different
``--only`` cases can run side by side, one per core. ``--table`` collects every finished
repeat into ``point_cost.json`` and prints the median over the repeats and the spread.
Nothing is asserted.
"""

from __future__ import annotations

import argparse
import json
import math
import statistics
from pathlib import Path

HERE = Path(__file__).resolve().parent
CASES = {f"N{n}_LR{lr}": (n, lr) for n in (8, 20, 40) for lr in (30, 60)}
COMMON = ["yarn.bead_spacing=5e-4", "material.friction=0.5", "numerics.dump_interval=0",
          "numerics.calibrate_friction=false"]


def case_overrides(n: int, lr: int) -> list[str]:
    theta = math.sqrt(3.0 * lr / 0.5)  # mu_m theta^2 R / L = 3
    return COMMON + [f"yarn.n_fibres={n}", f"yarn.length_over_radius={lr}",
                     f"protocol.twist_turns={theta / (2 * math.pi):.4f}"]


def run_repeat(case: str, ranks: int, k: int) -> dict:
    import yarnmd
    from yarnmd.simulation import run

    folder = HERE / "runs" / f"{case}_np{ranks}_r{k}"
    result = folder / "result.json"
    if result.exists() and json.loads(result.read_text()).get("status") == "done":
        r = json.loads(result.read_text())
    else:
        if not folder.exists():
            yarnmd.build(yarnmd.load_config(overrides=case_overrides(*CASES[case])), folder)
        r = run(folder, quiet=True, ranks=ranks)
    return {"case": case, "ranks": ranks, "repeat": k, "beads": r["geometry"]["n_beads"],
            "ln_T_M_over_T0": r["ln_T_M_over_T0"], "steps": r["steps"], "wall_time_s": r["wall_time_s"],
            "total_steps": sum(r["steps"].values()), "total_wall_s": sum(r["wall_time_s"].values())}


def collect(ranks: int | None = None) -> list[dict]:
    """Every finished repeat under benchmarks/runs/, as run_repeat returns it."""
    done = []
    for folder in sorted((HERE / "runs").glob("*_np*_r*")):
        result = folder / "result.json"
        if not result.exists() or json.loads(result.read_text()).get("status") != "done":
            continue
        case, np_, k = folder.name.rsplit("_", 2)
        done.append(run_repeat(case, int(np_[2:]), int(k[1:])))
    return done


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--only", nargs="*", choices=list(CASES), default=list(CASES))
    parser.add_argument("--np", type=int, default=1, help="MPI ranks per run")
    parser.add_argument("--table", action="store_true", help="only collect the finished repeats and print the table")
    args = parser.parse_args()
    if not args.table:
        for case in args.only:
            for k in range(args.repeats):
                d = run_repeat(case, args.np, k)  # a finished repeat is read, not run again
                print(f"{case} np{args.np} r{k}: {d['total_wall_s']:.0f} s, {d['total_steps']} steps, "
                      f"ln {d['ln_T_M_over_T0']:.3f}", flush=True)
    done = collect()
    (HERE / "point_cost.json").write_text(json.dumps(done, indent=1) + "\n")
    print(table(done))


def table(done: list[dict]) -> str:
    lines = ["| case | ranks | beads | repeats | total steps | wall (s), median | min-max | stretch + twist (s) "
             "| separate (s) | ln(T_M/T_0), median | min-max |", "|---" * 11 + "|"]
    keys = sorted({(d["case"], d["ranks"]) for d in done}, key=lambda k: (list(CASES).index(k[0]), k[1]))
    for case, ranks in keys:
        ds = [d for d in done if d["case"] == case and d["ranks"] == ranks]
        wall = [d["total_wall_s"] for d in ds]
        ln = [d["ln_T_M_over_T0"] for d in ds]
        prep = statistics.median(d["wall_time_s"]["stretch"] + d["wall_time_s"]["twist"] for d in ds)
        sep = statistics.median(d["wall_time_s"]["separate"] for d in ds)
        lines.append(f"| {case} | {ranks} | {ds[0]['beads']} | {len(ds)} | {statistics.median(d['total_steps'] for d in ds):.0f} "
                     f"| {statistics.median(wall):.0f} | {min(wall):.0f}-{max(wall):.0f} | {prep:.0f} | {sep:.0f} "
                     f"| {statistics.median(ln):.3f} | {min(ln):.3f}-{max(ln):.3f} |")
    return "\n".join(lines)


if __name__ == "__main__":
    main()
