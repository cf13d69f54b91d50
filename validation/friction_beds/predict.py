"""Issue 23, point 3, second half: does eq. 6b with the measured bead-chain friction predict
each fig. 2(c) series' ln(T_M/T_0)?

For each committed fig. 2(c) point at mu_m = 0.5 and its N's base rate (the points of
validation/confinement/measure.py), eq. 6b, T_M/T_0 = 2 [(H - 1) e^H + 1] / H^2, is evaluated at
H = mu theta^2 R / L with mu the mean friction measured in validation/friction_beds/table.md
(l = d/2, at the line load of that N; the chain, the groove and the cage), and with the paper's
mu = 1.13 mu_m, beside the measured ln and, where validation/convergence has it, the point's
rate-free ln (converged.csv: the longest holds, else the probe's zero-rate line).

    python validation/friction_beds/predict.py     # writes prediction.md beside it
"""

import json
import math
from pathlib import Path

import pandas as pd

from yarnmd import model

HERE = Path(__file__).resolve().parent
POINTS = HERE.parent / "fig2c" / "runs" / "points"
CONVERGED = HERE.parent / "convergence" / "converged.csv"
NAMES = [n for n in (HERE.parent / "confinement" / "measure.py").read_text().split('"')
         if n.startswith(("n_fibres=20_", "n_fibres=40_", "n_fibres=100_"))]  # N = 10 has no measured load


def main() -> None:
    friction = pd.read_csv(HERE / "friction.csv")
    friction = friction[(friction["spacing"] == "d/2") & (friction["layer"] == "all")]
    # the rate-free ln of the same points, where the convergence study has one (holds, or the
    # probe's zero-rate line)
    converged = pd.read_csv(CONVERGED).set_index(["N", "turns"])["ln_rate_free"]
    rows = []
    for name in NAMES:
        r = json.loads((POINTS / name / "result.json").read_text())
        shape = r["H_mu_m"] / r["mu_m"]  # theta^2 R / L, measured after the twist
        key = (r["N"], r["config"]["protocol"]["twist_turns"])
        row = {"N": r["N"], "H_mu_m": r["H_mu_m"], "ln": r["ln_T_M_over_T0"],
               "ln_rate_free": float(converged.get(key, float("nan"))),
               "paper (1.13 mu_m)": math.log(model.amplification_continuous(1.13 * r["mu_m"] * shape))}
        for bed in ("chain", "groove", "cage"):
            m = friction[(friction["N"] == r["N"]) & (friction["bed"] == bed)]["mean"]
            row[bed] = math.log(model.amplification_continuous(float(m.iloc[0]) * shape)) if len(m) else float("nan")
        rows.append(row)
    with open(HERE / "prediction.md", "w") as out:
        out.write("ln(T_M/T_0) measured and from eq. 6b at the measured mean friction of a chain on a chain, in a "
                  "groove and in a cage (l = d/2, at each N's line load at t_M), and at the paper's 1.13 mu_m; "
                  "mu_m = 0.5, H = mu_m theta^2 R / L. 'ln rate-free': the same point's rate-free ln from "
                  "validation/convergence/converged.csv (the longest holds, else the probe's zero-rate line).\n\n")
        out.write("| N | H | ln measured | eq. 6b, chain | groove | cage | paper's 1.13 mu_m | measured / cage | "
                  "ln rate-free | rate-free / cage |\n")
        out.write("|---|---|---|---|---|---|---|---|---|---|\n")
        for r in rows:
            cage = r["cage"]
            out.write(f"| {r['N']} | {r['H_mu_m']:.2f} | {r['ln']:.3f} | {r['chain']:.3f} | {r['groove']:.3f} | "
                      + (f"{cage:.3f} | " if not math.isnan(cage) else "- | ")
                      + f"{r['paper (1.13 mu_m)']:.3f} | "
                      + (f"{r['ln'] / cage:.2f} | " if not math.isnan(cage) else "- | ")
                      + (f"{r['ln_rate_free']:.3f} | {r['ln_rate_free'] / cage:.2f} |\n"
                         if not math.isnan(r["ln_rate_free"]) else "- | - |\n"))


if __name__ == "__main__":
    main()
