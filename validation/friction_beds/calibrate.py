"""Issue 23, point 3: the chain's friction where it cannot ride up.

A slider chain pressed by a line load q on a free chain (which it can ride over), into the
groove of two fixed chains, and into a hexagonal cage of six (yarnmd.calibration, ``bed``),
at the line loads measured at t_M (validation/confinement/layers.csv: the median contact load
per unit length over the whole yarn at mu_m = 0.5, the median over each N's twists) for
N = 20, 40 and 100, at bead spacings d/2, d/3, d/4 and d/8. Reports the mean and the peak of
-F_z / (q l) for each.

    python validation/friction_beds/calibrate.py     # writes friction.csv and table.md beside it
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


def loads_at_t_M() -> pd.DataFrame:
    """The measured line loads at t_M: one row per N and layer, the median over its twists."""
    layers = pd.read_csv(LAYERS)
    at = layers[(layers["frame"] == "at t_M") & layers["layer"].isin(["r/R > 0.85", "all"])]
    return at.groupby(["N", "layer"], as_index=False)["load"].median()


def main() -> None:
    rows = []
    loads = loads_at_t_M()
    loads = loads[loads["N"].isin([20, 40, 100])]
    for spacing_name, fraction in SPACINGS.items():
        for load in loads.itertuples():
            cfg = Config().replace(yarn={"bead_spacing": fraction * 1e-3})
            for bed in BEDS:
                c = calibrate_friction(cfg, MU_M, bed=bed, line_load=float(load.load))
                rows.append({"spacing": spacing_name, "N": load.N, "layer": load.layer, "line_load": load.load,
                             "bed": bed, "mean": c.effective, "peak": c.peak, "worst_case": c.worst_case})
                print(rows[-1], file=sys.stderr, flush=True)
                pd.DataFrame(rows).to_csv(HERE / "friction.csv", index=False, float_format="%.6g")
    df = pd.DataFrame(rows)
    with open(HERE / "table.md", "w") as out:
        out.write(f"Friction of a slider chain at mu_m = {MU_M}: mean and peak of -F_z / (q l) "
                  "(yarnmd.calibration, beds 'chain', 'groove', 'cage'), at the median line load q of "
                  "each N at t_M (validation/confinement/layers.csv).\n\n")
        out.write("| spacing | N | layer | q (N/m) | chain mean | chain peak | groove mean | groove peak "
                  "| cage mean | cage peak | worst case |\n|---|---|---|---|---|---|---|---|---|---|---|\n")
        for (spacing, n, layer), g in df.groupby(["spacing", "N", "layer"], sort=False):
            b = g.set_index("bed")
            out.write(f"| {spacing} | {n} | {layer} | {g['line_load'].iloc[0]:.4g} | "
                      + " | ".join(f"{b.loc[bed, 'mean']:.3f} | {b.loc[bed, 'peak']:.3f}" for bed in BEDS)
                      + f" | {g['worst_case'].iloc[0]:.3f} |\n")


if __name__ == "__main__":
    main()
