"""Issue 23, point 3: the chain's friction where it cannot ride up.

A slider chain pressed by a line load q on a free chain (which it can ride over), into the
groove of two fixed chains, and into a hexagonal cage of six (yarnmd.calibration, ``bed``),
at the line loads measured at t_M (validation/confinement/layers.csv: the median contact load
per unit length over the whole yarn at mu_m = 0.5, the median over each N's twists) for
N = 20, 40 and 100, at bead spacings d/2, d/3, d/4 and d/8, at mu_m = 0.5; and at mu_m = 0.2 and
1 at the same spacings for N = 20 and 40, the other fig. 2(c) series (at mu_m = 0.5's loads: no frames at t_M
were kept for those series, and at mu_m = 0.5 the means move by at most 0.005 over loads from 84
to 1518 N/m). Reports the mean and the peak of -F_z / (q l) for each.

    python validation/friction_beds/calibrate.py     # writes friction.csv and table.md beside it

Rows already in friction.csv are kept, not run again (the calibrations are deterministic: d/2
and d/3 came out the same to the digit when d/4 and d/8 were added), so a stopped run resumes.
"""

import sys
from pathlib import Path

import pandas as pd

from yarnmd.calibration import BEDS, calibrate_friction
from yarnmd.config import Config

HERE = Path(__file__).resolve().parent
LAYERS = HERE.parent / "confinement" / "layers.csv"
SPACINGS = {"d/2": 0.5, "d/3": 1 / 3, "d/4": 1 / 4, "d/8": 1 / 8}
MU_M = 0.5
#: the other fig. 2(c) frictions, calibrated for N = 20 and 40
OTHER_MU_M = (0.2, 1.0)
KEY = ["mu_m", "spacing", "N", "layer", "bed"]


def loads_at_t_M() -> pd.DataFrame:
    """The measured line loads at t_M: one row per N and layer, the median over its twists."""
    layers = pd.read_csv(LAYERS)
    at = layers[(layers["frame"] == "at t_M") & layers["layer"].isin(["r/R > 0.85", "all"])]
    return at.groupby(["N", "layer"], as_index=False)["load"].median()


def cases(loads: pd.DataFrame):
    """(mu_m, spacing name, its fraction of d, load row): mu_m = 0.5 at every spacing and N, the
    other frictions at every spacing for N = 20 and 40."""
    for spacing_name, fraction in SPACINGS.items():
        for load in loads.itertuples():
            yield MU_M, spacing_name, fraction, load
    for mu in OTHER_MU_M:
        for spacing_name, fraction in SPACINGS.items():
            for load in loads[loads["N"].isin([20, 40])].itertuples():
                yield mu, spacing_name, fraction, load


def main() -> None:
    csv_path = HERE / "friction.csv"
    rows = pd.read_csv(csv_path).to_dict("records") if csv_path.exists() else []
    done = {tuple(r[k] for k in KEY) for r in rows}
    loads = loads_at_t_M()
    loads = loads[loads["N"].isin([20, 40, 100])]
    for mu, spacing_name, fraction, load in cases(loads):
        cfg = Config().replace(yarn={"bead_spacing": fraction * 1e-3})
        for bed in BEDS:
            if (mu, spacing_name, load.N, load.layer, bed) in done:
                continue
            c = calibrate_friction(cfg, mu, bed=bed, line_load=float(load.load))
            rows.append({"mu_m": mu, "spacing": spacing_name, "N": load.N, "layer": load.layer,
                         "line_load": load.load, "bed": bed, "mean": c.effective, "peak": c.peak,
                         "worst_case": c.worst_case})
            print(rows[-1], file=sys.stderr, flush=True)
            pd.DataFrame(rows)[KEY[:4] + ["line_load", "bed", "mean", "peak", "worst_case"]].to_csv(
                csv_path, index=False, float_format="%.6g")
    df = pd.DataFrame(rows)
    with open(HERE / "table.md", "w") as out:
        out.write("Friction of a slider chain: mean and peak of -F_z / (q l) "
                  "(yarnmd.calibration, beds 'chain', 'groove', 'cage'), at the median line load q of "
                  "each N at t_M (validation/confinement/layers.csv).\n\n")
        out.write("| mu_m | spacing | N | layer | q (N/m) | chain mean | chain peak | groove mean | groove peak "
                  "| cage mean | cage peak | worst case |\n|---|---|---|---|---|---|---|---|---|---|---|---|\n")
        for (mu, spacing, n, layer), g in df.groupby(["mu_m", "spacing", "N", "layer"], sort=False):
            b = g.set_index("bed")
            out.write(f"| {mu:g} | {spacing} | {n} | {layer} | {g['line_load'].iloc[0]:.4g} | "
                      + " | ".join(f"{b.loc[bed, 'mean']:.3f} | {b.loc[bed, 'peak']:.3f}" for bed in BEDS)
                      + f" | {g['worst_case'].iloc[0]:.3f} |\n")


if __name__ == "__main__":
    main()
