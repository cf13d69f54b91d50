"""Where the time of a rate-free t_M goes: every committed run of the holds schedule (issue 23).

    python benchmarks/holds_cost.py          # the table below; holds_cost.json

The holds schedule (yarnmd.loading.Holds) finds t_M as the largest tension under which the
yarn comes to rest: holds stepping up from t_0 until one slides, then bisection in ln t to
``hold_ln_tolerance``, then a slide confirmed from the largest rest. A hold's cost is its
length in transit times L/c, and at one yarn a transit costs about the same at every tension
(the preset's N = 20 point: 2.49 s a chunk of 0.5 L/c below ln t = 1, 2.28 s from 1 to 2,
benchmarks/chunk_cost.py on its folder). So each run's separation splits, by its holds'
transits, into

- *climb*: the holds that rested below the first one that slid;
- *search*: the holds from the first slide until the bracket is as narrow as the tolerance;
- *confirm*: the holds after that (a slide reloaded from the largest rest, and the steps up
  again when it rests there).

Nothing is timed anew: it reads the committed result.json files (one run each, two at a time
on the two cores, as the campaigns ran). The probe's cost beside it is that of the same
yarn's probe run at 0.02 per L/c, where one was committed.
"""

from __future__ import annotations

import glob
import json
from pathlib import Path

import pandas as pd

ROOT = Path(__file__).resolve().parent.parent


def phases(holds: list[dict], tolerance: float) -> dict[str, float]:
    """Transit times of the climb, the search and the confirmation of one run's holds."""
    out = {"climb": 0.0, "search": 0.0, "confirm": 0.0}
    lo, hi, slid_once, narrow = 0.0, None, False, False
    for h in holds:
        phase = "confirm" if narrow else ("search" if slid_once or h["outcome"] != "rests" else "climb")
        out[phase] += h["transits"]
        if h["outcome"] != "rests":
            slid_once, hi = True, h["ln_t"]
        else:
            lo = h["ln_t"]
        narrow = narrow or (hi is not None and hi - lo <= tolerance + 1e-12)
    return out


def holds_runs():
    """(result.json path, the result, its separate stage) of every committed run of the holds
    schedule that finished, in path order."""
    for path in sorted(glob.glob(str(ROOT / "validation" / "*" / "runs" / "points" / "*" / "result.json"))):
        r = json.loads(Path(path).read_text())
        sep = r.get("stages", {}).get("separate", {})
        if r.get("status") == "done" and "holds" in sep:
            yield Path(path), r, sep


def runs() -> pd.DataFrame:
    rows = []
    for path, r, sep in holds_runs():
        c = r["config"]
        split = phases(sep["holds"], sep["hold_ln_tolerance"])
        transits = sum(h["transits"] for h in sep["holds"])
        rows.append({"N": c["yarn"]["n_fibres"], "turns": c["protocol"]["twist_turns"],
                     "l_over_d": round(c["yarn"]["fibre_diameter"] / c["yarn"]["bead_spacing"]),
                     "prestrain": c["protocol"]["prestrain"], "hold_time": sep["hold_time"], "seed": c["yarn"]["seed"],
                     "ln": r["ln_T_M_over_T0"], "holds": len(sep["holds"]), "transits": transits, **split,
                     "separate_s": r["wall_time_s"]["separate"],
                     "total_s": sum(r["wall_time_s"].values()),
                     "s_per_transit": r["wall_time_s"]["separate"] / transits,
                     "run": str(Path(path).parent.relative_to(ROOT))})
    return pd.DataFrame(rows).sort_values(["N", "l_over_d", "prestrain", "hold_time", "seed", "turns"])


def main() -> None:
    t = runs()
    print("| N | d/l | prestrain | hold (L/c) | seed | turns | ln | holds | transits | climb | search | confirm "
          "| separation (min) | s per L/c | whole run (min) |")
    print("|---" * 15 + "|")
    for r in t.itertuples():
        print(f"| {r.N} | {r.l_over_d} | {r.prestrain:g} | {r.hold_time:g} | {r.seed} | {r.turns} | {r.ln:.3f} | {r.holds} | "
              f"{r.transits:.0f} | {r.climb / r.transits:.0%} | {r.search / r.transits:.0%} | "
              f"{r.confirm / r.transits:.0%} | {r.separate_s / 60:.1f} | {r.s_per_transit:.2f} | {r.total_s / 60:.1f} |")
    total = t[["climb", "search", "confirm"]].sum()
    print(f"\nover {len(t)} runs: climb {total['climb'] / total.sum():.0%}, search {total['search'] / total.sum():.0%}, "
          f"confirm {total['confirm'] / total.sum():.0%} of the holds' transits")
    t.to_json(Path(__file__).with_name("holds_cost.json"), orient="records", indent=1)


if __name__ == "__main__":
    main()
