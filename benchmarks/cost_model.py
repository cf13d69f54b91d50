"""The cost of a T_M point, from the runs validation/ committed (issue 14): a model and its check.

    python benchmarks/cost_model.py            # table, extrapolation, cost_model.json

A bead chain with spacing l = d/2 in a yarn of radius R = (d/2) sqrt(N/phi) has
L/l = (L/R) sqrt(N/phi) beads per fibre, so

    beads            B = N (L/R) sqrt(N/phi)
    steps per L/c    S = (L/l) / f,   f = timestep_fraction (0.3): dt = f l / c
    wall time        W = B S (n_stretch + n_twist + n_separate) / v

with n the transit times L/c of each stage and v the bead-steps per second of one core.
Everything but v and the n is geometry. The n are read from every twisted run of the
fig. 2(c) campaign held by grips at the default loading rate (validation/fig2c), v from
the same runs (they ran two at a time, one per core, as a campaign does). The model
then predicts each run's wall time; the table gives the ratio measured / predicted.
Nothing here is timed anew: it reads result.json files.
"""

from __future__ import annotations

import glob
import json
import math
from pathlib import Path

import numpy as np
import pandas as pd

ROOT = Path(__file__).resolve().parent.parent
PHI = 0.8
FRACTION = 0.3


def runs() -> pd.DataFrame:
    rows = []
    for f in sorted(glob.glob(str(ROOT / "validation" / "fig2c" / "runs" / "**" / "result.json"), recursive=True)):
        r = json.loads(Path(f).read_text())
        c = r["config"]
        p = c["protocol"]
        if (r.get("status") != "done" or p.get("twist_hold") != "grips" or p.get("loading_rate") != 0.02
                or p.get("twist_ramp_time", 0) or c["numerics"].get("mpi_ranks", 1) != 1
                or c["yarn"]["packing_fraction"] != PHI):
            continue
        b = r["beads"]
        spt = b["transit_time"] / b["timestep"]
        wall = r["wall_time_s"]
        if any(v is None for v in wall.values()):
            continue
        rows.append({"N": c["yarn"]["n_fibres"], "L_over_R": c["yarn"]["length_over_radius"],
                     "beads": r["geometry"]["n_beads"], "steps_per_transit": spt,
                     "ln": r["ln_T_M_over_T0"], "H": r["H"],
                     **{f"n_{k}": r["steps"][k] / spt for k in ("stretch", "twist", "separate")},
                     "steps": sum(r["steps"].values()), "wall_s": sum(wall.values()),
                     "run": str(Path(f).parent.relative_to(ROOT))})
    t = pd.DataFrame(rows)
    t["bead_steps_per_s"] = t["beads"] * t["steps"] / t["wall_s"]
    return t


def predicted_beads(n, l_over_r, phi=PHI):
    return n * l_over_r * math.sqrt(n / phi)


def main() -> None:
    t = runs()
    twisted = t[t["ln"] > 0.3]
    v = float(twisted["bead_steps_per_s"].median())
    n_st, n_tw = float(twisted["n_stretch"].median()), float(twisted["n_twist"].median())
    # the separation's transits grow with ln(T_M/T_0): a line through the twisted runs
    slope, intercept = np.polyfit(twisted["ln"], twisted["n_separate"], 1)
    t["predicted_s"] = t["beads"] * t["steps_per_transit"] * (
        n_st + n_tw + np.where(t["ln"] > 0.3, intercept + slope * t["ln"], t["n_separate"])) / v
    t["measured_over_predicted"] = t["wall_s"] / t["predicted_s"]
    by_n = t[t["ln"] > 0.3].groupby("N").agg(runs=("ln", "size"), beads=("beads", "median"),
                                             ln=("ln", "median"), n_twist=("n_twist", "median"),
                                             n_separate=("n_separate", "median"),
                                             wall_min=("wall_s", lambda s: s.median() / 60),
                                             ratio=("measured_over_predicted", "median"),
                                             ratio_lo=("measured_over_predicted", "min"),
                                             ratio_hi=("measured_over_predicted", "max"))
    print(f"v = {v:.3g} bead-steps/s per core (median of {len(twisted)} twisted runs); transits: stretch {n_st:.1f}, "
          f"twist {n_tw:.1f}, separation {intercept:.1f} + {slope:.1f} ln(T_M/T_0)")
    print(by_n.round(2).to_string())
    # extrapolation, on paper
    ext = []
    for n, lr, ln in ((20, 60, 3), (40, 60, 4), (100, 60, 4), (1000, 60, 4)):
        beads = predicted_beads(n, lr)
        spt = lr * math.sqrt(n / PHI) / FRACTION
        transits = n_st + n_tw + intercept + slope * ln
        core_s = beads * spt * transits / v
        ext.append({"N": n, "L_over_R": lr, "ln": ln, "beads": round(beads), "steps": round(spt * transits),
                    "core_hours": core_s / 3600})
    ext = pd.DataFrame(ext)
    print(ext.round(3).to_string(index=False))
    out = {"bead_steps_per_s_per_core": v, "transits": {"stretch": n_st, "twist": n_tw,
                                                        "separate_intercept": intercept, "separate_per_ln": slope},
           "by_N": by_n.reset_index().to_dict(orient="records"), "extrapolation": ext.to_dict(orient="records")}
    (ROOT / "benchmarks" / "cost_model.json").write_text(json.dumps(out, indent=2) + "\n")


if __name__ == "__main__":
    main()
