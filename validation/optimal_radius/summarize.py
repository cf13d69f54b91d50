"""The optimal radius (issue 7, item 4): at fixed fibres and yarn length, which radius R
makes the strongest yarn, and is it near the paper's R_opt = 2 mu eps_r L / H_c?

    python validation/optimal_radius/summarize.py

Reads every finished point under runs/points/ (yarns twisted by clamps at fixed length,
then pulled apart by grips), and reports per N: each twist's T_M / T_r, with T_r = N t_r / 2
the rupture force of one brush, the bonds broken in the twist and the failure mode; then
the strongest yarn of each radius. R_opt uses mu = 1.13 mu_m and H_c from A(H_c) = t_r / t_0
(eq. 6b). Writes table.md, summary.csv and fig_optimal_radius.png/.pdf.
"""

from __future__ import annotations

import json
from pathlib import Path

import matplotlib
import numpy as np
import pandas as pd

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from yarnmd import model  # noqa: E402
from yarnmd.plots import save  # noqa: E402

HERE = Path(__file__).resolve().parent


def read_points() -> pd.DataFrame:
    rows = []
    for path in sorted((HERE / "runs" / "points").glob("*/result.json")):
        r = json.loads(path.read_text())
        cfg = r["config"]
        row = {"point": path.parent.name, "N": cfg["yarn"]["n_fibres"], "seed": cfg["yarn"]["seed"],
               "turns_nominal": cfg["protocol"]["twist_turns"], "status": r.get("status")}
        if r.get("status") == "done":
            ratio = r["rupture_strain"] / cfg["protocol"]["prestrain"]  # t_r / t_0
            row.update({"R_mm": r["R"] * 1e3, "theta_turns": r["theta_turns"], "gamma": r["gamma"], "H": r["H"],
                        "T_M_over_T0": r["T_M_over_T0"], "T_M_over_T_r": r["T_M_over_T0"] / ratio,
                        "broken_in_twist": r["broken_bonds_in_twist"], "broken": r["broken_bonds"],
                        "failure_mode": r["failure_mode"], "t_r_over_t0": ratio, "mu_m": r["mu_m"],
                        "eps_r": r["rupture_strain"], "L": r["L"]})
        else:
            print(f"not done {path.parent.name}: {r.get('status')}: {r.get('error')}")
        rows.append(row)
    return pd.DataFrame(rows).sort_values(["N", "seed", "turns_nominal"])


def main() -> None:
    t = read_points()
    done = t[t.status == "done"]
    first = done.iloc[0]
    h_c = model.inverse_amplification(first.t_r_over_t0, model.amplification_continuous)
    mu = model.MU_OVER_MU_M_SIMULATION * first.mu_m
    r_opt = 2 * mu * first.eps_r * first.L / h_c * 1e3
    cols = ["seed", "theta_turns", "gamma", "H", "T_M_over_T0", "T_M_over_T_r", "broken_in_twist", "broken", "failure_mode"]
    parts = [f"# The optimal radius: the runs\n\nt_r / t_0 = {first.t_r_over_t0:.3g}; eq. 6b gives H_c = {h_c:.3g}; "
             f"R_opt = 2 mu eps_r L / H_c = {r_opt:.3g} mm (mu = 1.13 mu_m, L = {first.L * 1e3:.3g} mm).\n"]
    best = []
    for n, rows in t.groupby("N"):
        ok = rows[rows.status == "done"]
        parts.append(f"## N = {n}, R = {ok.R_mm.median():.3g} mm\n")
        parts.append(ok[cols].to_markdown(index=False, floatfmt=".3g") + "\n")
        failed = rows[rows.status != "done"]
        if len(failed):
            parts.append("not done: " + ", ".join(f"{x:g} turns" for x in failed.turns_nominal) + "\n")
        main = ok[ok.seed == 1]
        top = main.loc[main.T_M_over_T_r.idxmax()]
        others = ok[ok.seed != 1]  # run at gamma = 0.28, near every radius's peak
        best.append({"N": n, "R_mm": ok.R_mm.median(), "R_over_R_opt": ok.R_mm.median() / r_opt,
                     "strongest T_M/T_r (seed 1)": top.T_M_over_T_r, "at gamma": top.gamma, "at H": top.H,
                     "its broken bonds in twist": top.broken_in_twist,
                     "other seeds, gamma = 0.28": ", ".join(f"{x:.2f}" for x in others.T_M_over_T_r) or "-",
                     "largest gamma without twist breaks": ok[ok.broken_in_twist == 0].gamma.max()})
    best = pd.DataFrame(best)
    parts.append("## The strongest yarn of each radius\n\n" + best.to_markdown(index=False, floatfmt=".3g") + "\n")
    text = "\n".join(parts)
    (HERE / "table.md").write_text(text)
    t.to_csv(HERE / "summary.csv", index=False, float_format="%.6g")

    fig, (a, b) = plt.subplots(1, 2, figsize=(7.0, 2.9), constrained_layout=True)
    for n, rows in done.groupby("N"):
        main = rows[rows.seed == 1].sort_values("gamma")
        line, = a.plot(main.gamma, main.T_M_over_T_r, "o-", ms=4, label=f"N = {n}, R = {rows.R_mm.median():.2g} mm")
        others = rows[rows.seed != 1]
        a.plot(others.gamma, others.T_M_over_T_r, "o", mfc="none", ms=4, color=line.get_color())
        broke = rows[rows.broken_in_twist > 0]
        a.plot(broke.gamma, broke.T_M_over_T_r, "x", color="k", ms=6)
    a.axvline(np.sqrt(2 * (first.eps_r - first.eps_r / first.t_r_over_t0)), color="grey", ls=":", lw=1)
    a.set_xlabel("twist rate $\\gamma = R\\theta/L$ (measured)")
    a.set_ylabel("$T_M / T_r$")
    a.legend(fontsize=6, title="x: fibres broke in the twist; open: other seeds", title_fontsize=6)
    b.plot(best.R_mm, best["strongest T_M/T_r (seed 1)"], "o-")
    b.axvline(r_opt, color="k", ls="--", lw=1, label=f"$R_{{opt}}$ = {r_opt:.2g} mm")
    b.set_xlabel("yarn radius $R$ (mm)")
    b.set_ylabel("strongest $T_M / T_r$ over the twists")
    for _, row in best.iterrows():  # the other arrangements, at gamma = 0.28
        values = [float(x) for x in row["other seeds, gamma = 0.28"].split(", ") if x != "-"]
        b.plot([row.R_mm] * len(values), values, "o", mfc="none", color="tab:blue")
    b.legend(fontsize=6)
    save(fig, HERE / "fig_optimal_radius", dpi=200)
    print(text)


if __name__ == "__main__":
    main()
