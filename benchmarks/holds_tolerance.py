"""What a wider bracket would save: every committed holds run replayed at a larger tolerance.

    python benchmarks/holds_tolerance.py          # the table below; holds_tolerance.json

The holds schedule (yarnmd.loading.Holds) steps up from t_0 (or a first guess) until a hold
slides, then bisects in ln t between the largest rest (lo) and the smallest slide (hi). It
stops once hi - lo <= ``hold_ln_tolerance`` and the slide at hi was loaded from lo. Until the
bracket is first that narrow, the targets do not depend on the tolerance: the climb doubles its
step and the bisection halves the bracket, whatever the tolerance. So a run at a larger
tolerance makes the same holds as the committed run up to the first hold after which
hi - lo <= that tolerance. If the slide at hi was loaded from lo there, the larger tolerance
stops there, and its t_M and its cost are read off the committed holds: an exact replay, no
new run. If not, it would load hi again from lo, a hold the committed run did not make: the
replay says so and gives nothing for that run.

Nothing is timed anew; the cost is the holds' length in transits L/c (at one yarn a transit
costs about the same at every tension: benchmarks/holds_cost.py).
"""

from __future__ import annotations

import sys
from pathlib import Path

import pandas as pd

sys.path.insert(0, str(Path(__file__).resolve().parent))
from holds_cost import ROOT, holds_runs  # noqa: E402

TOLERANCES = (0.1, 0.2)


def replay(holds: list[dict], tolerance: float) -> dict | None:
    """The committed holds up to where a run at ``tolerance`` would stop: its bracket, t_M (the
    middle, ln t) and transits; None where it would make a hold the committed run did not."""
    lo, hi, hi_from, transits = 0.0, None, None, 0.0
    for h in holds:
        transits += h["transits"]
        if h["outcome"] != "rests":
            hi, hi_from = h["ln_t"], h["from_ln_t"]
        else:
            lo = h["ln_t"]
            if hi is not None and lo >= hi - 1e-12:
                hi = None
        if hi is not None and hi - lo <= tolerance + 1e-12:
            if hi_from >= lo - 1e-12:
                return {"lo": lo, "hi": hi, "ln": 0.5 * (lo + hi), "transits": transits}
            return None
    return None


def runs() -> pd.DataFrame:
    rows = []
    for path, r, sep in holds_runs():
        c, holds = r["config"], sep["holds"]
        row = {"N": c["yarn"]["n_fibres"], "turns": c["protocol"]["twist_turns"], "seed": c["yarn"]["seed"],
               "d_over_l": round(c["yarn"]["fibre_diameter"] / c["yarn"]["bead_spacing"]),
               "prestrain": c["protocol"]["prestrain"], "mu_m": c["material"]["friction"],
               "tolerance": sep["hold_ln_tolerance"], "ln": r["ln_T_M_over_T0"],
               "transits": sum(h["transits"] for h in holds), "point": path.parent.name}
        for tol in TOLERANCES:
            got = replay(holds, tol)
            row[f"ln_{tol:g}"] = None if got is None else got["ln"]
            row[f"transits_{tol:g}"] = None if got is None else got["transits"]
        rows.append(row)
    return pd.DataFrame(rows)


def main() -> None:
    df = runs()
    (ROOT / "benchmarks" / "holds_tolerance.json").write_text(df.to_json(orient="records", indent=1) + "\n")
    print("| N | d/l | prestrain | mu_m | seed | turns | ln (0.05) | transits | "
          + " | ".join(f"ln ({t:g}) | change | transits saved" for t in TOLERANCES) + " |")
    print("|---" * (8 + 3 * len(TOLERANCES)) + "|")
    for _, r in df.sort_values(["N", "d_over_l", "prestrain", "mu_m", "seed", "turns"]).iterrows():
        cells = []
        for t in TOLERANCES:
            ln, tr = r[f"ln_{t:g}"], r[f"transits_{t:g}"]
            cells += (["-", "-", "-"] if pd.isna(ln)
                      else [f"{ln:.3f}", f"{ln - r['ln']:+.3f}", f"{1 - tr / r['transits']:.0%}"])
        print(f"| {r['N']} | {r['d_over_l']} | {r['prestrain']:g} | {r['mu_m']:g} | {r['seed']} | {r['turns']} | "
              f"{r['ln']:.3f} | {r['transits']:.0f} | " + " | ".join(cells) + " |")
    for t in TOLERANCES:
        ok = df.dropna(subset=[f"ln_{t:g}"])
        change = (ok[f"ln_{t:g}"] - ok["ln"]).abs()
        saved = 1 - ok[f"transits_{t:g}"].sum() / ok["transits"].sum()
        print(f"\ntolerance {t:g}: {len(ok)} of {len(df)} runs replay exactly; |change in ln| median "
              f"{change.median():.3f}, largest {change.max():.3f}; transits saved {saved:.0%} over those runs")


if __name__ == "__main__":
    main()
