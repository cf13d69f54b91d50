"""Bending stiffness (issue 7): the same twist sweep with B = 0, a tenth of a solid rod's
and a solid rod's bending stiffness. Does bending matter, as the paper claims it barely does?

    python validation/bending/summarize.py

Reads every finished point under runs/points/ (sweep.toml: the end shear fixed, the
protocol of the time) and runs_grips/points/ (sweep_grips.toml: the twist held by grips,
today's default); per twist hold and nominal twist, sets ln(T_M/T_0) with bending beside
the one without. The bending length l_B = sqrt(B / t_0) against the
reduced pitch p = L / theta says how much bending should matter (the normal force of a
helix from bending over the one from tension is about (l_B / p)^2). Writes table.md,
summary.csv and fig_bending.png/.pdf.
"""

from __future__ import annotations

import math
from pathlib import Path

import matplotlib
import numpy as np
import pandas as pd

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from yarnmd import model  # noqa: E402
from yarnmd.plots import save  # noqa: E402
from yarnmd.sweep import point_results  # noqa: E402

HERE = Path(__file__).resolve().parent


ROOTS = ("runs", "runs_grips")


def read_points() -> pd.DataFrame:
    rows = []
    for r in (r for root in ROOTS for r in point_results(HERE / root)):
        cfg = r["config"]
        B = cfg["material"].get("bending_stiffness", 0.0)
        p = r["L"] / r["theta"] if r["theta"] > 1e-9 else math.inf
        rows.append({"point": r["point"], "hold": cfg["protocol"].get("twist_hold", "shear"), "B": B, "turns_nominal": cfg["protocol"]["twist_turns"],
                     "theta_turns": r["theta_turns"], "gamma": r["gamma"], "H": r["H"],
                     "T_M_over_T0": r["T_M_over_T0"], "ln": r["ln_T_M_over_T0"],
                     "eq6b_ln": math.log(r["eq6b_T_M_over_T0"]),
                     "lB_over_p": math.sqrt(B / r["t0"]) / p,
                     "wall_time_s": sum(v or 0 for v in r["wall_time_s"].values())})
    return pd.DataFrame(rows).sort_values(["hold", "B", "turns_nominal"])


def comparison(t: pd.DataFrame) -> pd.DataFrame:
    """One row per twist hold and nominal twist: ln(T_M/T_0) at each B and its change from B = 0."""
    out = []
    for (hold, turns), rows in t.groupby(["hold", "turns_nominal"]):
        base = t[(t.B == 0) & (t.hold == hold)].set_index("turns_nominal")
        row = {"twist hold": hold, "turns (nominal)": turns}
        for _, r in rows.iterrows():
            key = "B = 0" if r.B == 0 else f"B = {r.B:g}"
            row[f"theta (turns), {key}"] = r.theta_turns
            row[f"ln, {key}"] = r.ln
            if r.B and turns in base.index and base.loc[turns, "ln"] > 0.05:
                row[f"change, {key}"] = f"{r.ln / base.loc[turns, 'ln'] - 1:+.1%}"
                row[f"l_B/p, {key}"] = r.lB_over_p
                if r.H <= base.H.max():  # against B = 0 at the same H (linear between its twists)
                    row[f"change at the same H, {key}"] = f"{r.ln / np.interp(r.H, base.H, base.ln) - 1:+.1%}"
        out.append(row)
    return pd.DataFrame(out)


def figure(t: pd.DataFrame) -> None:
    fig, ax = plt.subplots(figsize=(4.2, 3.0), constrained_layout=True)
    for (hold, colour) in (("shear", "tab:grey"), ("grips", "tab:blue")):
        for B, m in zip(sorted(t.B.unique()), "os^"):
            rows = t[(t.hold == hold) & (t.B == B)]
            label = ("no bending" if B == 0 else f"B = {B:g} N m$^2$") + f", {hold}"
            ax.plot(rows.H, rows.ln, m, color=colour, label=label, mfc="none" if B else None)
    h = np.linspace(0, max(1.0, t.H.max() * 1.1), 200)
    ax.plot(h, np.log(model.amplification_continuous(h)), "k-", lw=1, label="eq. 6b")
    ax.plot(h, np.log(model.amplification_eq2(h)), "k--", lw=1, label="eq. 2")
    ax.set_xlabel("$\\mathcal{H} = \\mu\\theta^2 R/L$, $\\mu = 1.13\\,\\mu_m$")
    ax.set_ylabel("$\\ln(T_M/T_0)$")
    ax.legend(fontsize=6)
    save(fig, HERE / "fig_bending", dpi=200)


def main() -> None:
    t = read_points()
    cols = ["hold", "B", "theta_turns", "gamma", "H", "T_M_over_T0", "ln", "eq6b_ln", "lB_over_p", "wall_time_s"]
    text = ("# Bending stiffness: the runs\n\n" + t[cols].to_markdown(index=False, floatfmt=".3g") +
            "\n\n## ln(T_M/T_0) with and without bending, per nominal twist\n\n" +
            comparison(t).to_markdown(index=False, floatfmt=".3g") + "\n")
    (HERE / "table.md").write_text(text)
    t.to_csv(HERE / "summary.csv", index=False, float_format="%.6g")
    figure(t)
    print(text)


if __name__ == "__main__":
    main()
