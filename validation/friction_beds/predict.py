"""Issue 23, point 3, second half: does eq. 6b with the measured bead-chain friction predict
each fig. 2(c) series' ln(T_M/T_0)?

For each committed fig. 2(c) point at mu_m = 0.5 and its N's base rate (the points of
validation/confinement/measure.py), and each point of the mu_m = 0.2 and 1 series at N = 20 and
40 (OTHER_SERIES), eq. 6b, T_M/T_0 = 2 [(H - 1) e^H + 1] / H^2, is evaluated at
H = mu theta^2 R / L with mu the mean friction measured in validation/friction_beds/table.md
(l = d/2, at the line load of that N, and at that mu_m; the chain, the groove and the cage), and with the paper's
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
#: fig2c's series at mu_m = 0.2 and 1, N = 20 and 40, at their base rate (0.02 per L/c), as
#: validation/fig2c/summarize.py forms them: at N = 20, mu_m = 0.2 the 5.85-turn point twisted at
#: once, the 6.75-turn one twisted by a ramp (its run twisted at once ran away)
OTHER_SERIES = [f"n_fibres={n}_friction={mu}_twist_turns={turns}" for n, mu, turns in (
    (20, 0.2, "3.38_6e02c167"), (20, 0.2, "4.77_d1953252"), (20, 0.2, "5.85_5227b9ac"), (20, 0.2, "6.75_9a06b992"),
    (20, 1, "1.51_578f462f"), (20, 1, "2.14_4ea8ac5b"), (20, 1, "2.62_b26b1f42"), (20, 1, "3.02_41654a57"),
    (40, 0.2, "3.38_1f1ea098"), (40, 0.2, "4.77_cab0d969"), (40, 0.2, "5.85_55c056cd"), (40, 0.2, "6.75_f2c0a9d4"),
    (40, 1, "1.51_45dc7877"), (40, 1, "2.14_a05ddad4"), (40, 1, "2.62_cfbd8b6a"), (40, 1, "3.02_160e85ea"))]


def main() -> None:
    friction = pd.read_csv(HERE / "friction.csv")
    friction = friction[(friction["spacing"] == "d/2") & (friction["layer"] == "all")]
    # the rate-free ln of the same points, where the convergence study has one (holds, or the
    # probe's zero-rate line)
    converged = pd.read_csv(CONVERGED).set_index(["N", "turns"])["ln_rate_free"]
    rows = []
    for name in NAMES + OTHER_SERIES:
        r = json.loads((POINTS / name / "result.json").read_text())
        shape = r["H_mu_m"] / r["mu_m"]  # theta^2 R / L, measured after the twist
        key = (r["N"], r["config"]["protocol"]["twist_turns"])
        rate_free = converged.get(key, float("nan")) if r["mu_m"] == 0.5 else float("nan")
        row = {"N": r["N"], "mu_m": r["mu_m"], "H_mu_m": r["H_mu_m"], "ln": r["ln_T_M_over_T0"],
               "ln_rate_free": float(rate_free),
               "paper (1.13 mu_m)": math.log(model.amplification_continuous(1.13 * r["mu_m"] * shape))}
        for bed in ("chain", "groove", "cage"):
            m = friction[(friction["N"] == r["N"]) & (friction["bed"] == bed)
                         & (friction["mu_m"] == r["mu_m"])]["mean"]
            row[bed] = math.log(model.amplification_continuous(float(m.iloc[0]) * shape)) if len(m) else float("nan")
        rows.append(row)
    with open(HERE / "prediction.md", "w") as out:
        out.write("ln(T_M/T_0) measured and from eq. 6b at the measured mean friction of a chain on a chain, in a "
                  "groove and in a cage (l = d/2, at the point's mu_m and at each N's line load at t_M, measured "
                  "at mu_m = 0.5), and at the paper's 1.13 mu_m; H = mu_m theta^2 R / L. 'ln rate-free': the "
                  "same point's rate-free ln from validation/convergence/converged.csv (the longest holds, else "
                  "the probe's zero-rate line; mu_m = 0.5 only).\n\n")
        out.write("| N | mu_m | H | ln measured | eq. 6b, chain | groove | cage | paper's 1.13 mu_m | measured / cage | "
                  "ln rate-free | rate-free / cage |\n")
        out.write("|---|---|---|---|---|---|---|---|---|---|---|\n")
        for r in rows:
            cage = r["cage"]
            out.write(f"| {r['N']} | {r['mu_m']:g} | {r['H_mu_m']:.2f} | {r['ln']:.3f} | {r['chain']:.3f} | {r['groove']:.3f} | "
                      + (f"{cage:.3f} | " if not math.isnan(cage) else "- | ")
                      + f"{r['paper (1.13 mu_m)']:.3f} | "
                      + (f"{r['ln'] / cage:.2f} | " if not math.isnan(cage) else "- | ")
                      + (f"{r['ln_rate_free']:.3f} | {r['ln_rate_free'] / cage:.2f} |\n"
                         if not math.isnan(r["ln_rate_free"]) else "- | - |\n"))


if __name__ == "__main__":
    main()
