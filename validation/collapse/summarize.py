"""Per-series numbers for the collapse campaign: run after the sweep (or on its partial results).

    python validation/collapse/summarize.py

Reads the analysed rows of every point under runs/points/ from the campaign's cache,
analysed_runs.jsonl.gz (yarnmd.campaign; ``python validation/cache_runs.py collapse`` writes
it again from the run folders), writes yarnmd analyze's tables, figures and report into
analysis/, then prints and writes summary.json and series_table.md: alpha per (N, mu_m) series and
overall against the paper's 0.85, the spread between N values, and the L/R slope.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from yarnmd import campaign
from yarnmd.analysis import PAPER_ALPHA, fit_twist_law
from yarnmd.report import relative_to_folder, write_analysis

HERE = Path(__file__).resolve().parent


def main():
    a = campaign.load_campaign(HERE)
    write_analysis(a, HERE / "analysis")
    table = a.table
    twist_series = table[np.isclose(table["L_over_R_nominal"], 60)]
    series = {}
    for (n, mu), rows in campaign.series(twist_series, ["N", "mu_m"]).items():
        fit = fit_twist_law(rows)
        series[f"N={n}, mu_m={mu:g}"] = {**fit.as_dict(), "points": len(rows),
                                          "ln_max": float(rows["ln_T_M_over_T0"].max())}
    overall = fit_twist_law(twist_series).as_dict() if len(twist_series) else None
    by_n = {f"N={n}": fit.alpha for (n,), fit in campaign.series_fits(twist_series, ["N"]).items()}
    # the N check: N = 20 against N = 40, over the frictions both have
    both = twist_series[twist_series["N"].isin([20, 40])]
    common = set(both[both["N"] == 20]["mu_m"]) & set(both[both["N"] == 40]["mu_m"])
    pair = {f"N={n}": fit_twist_law(rows[rows["mu_m"].isin(common)]).alpha for (n,), rows in campaign.series(both, ["N"]).items()}
    n20_vs_n40 = ({"mu_m": sorted(common), **pair,
                   "spread": abs(pair["N=20"] - pair["N=40"]) / np.mean(list(pair.values()))}
                  if len(pair) == 2 and common else None)
    # fig. 2(b): every (N, mu_m, nominal twist) run at two or more lengths
    slopes = []
    for (n, mu, theta), rows in campaign.series(table, ["N", "mu_m", "theta_nominal"]).items():
        if rows["L_over_R_nominal"].nunique() < 2:
            continue
        # the paper: ln(T_M/T_0) = gamma^2 g(L/R) with g ~ L/R, i.e. ln ~ theta^2 R / L at fixed theta
        fit = campaign.fit_line(1.0 / rows["L_over_R"].to_numpy(), rows["ln_T_M_over_T0"].to_numpy())
        slopes.append({"N": int(n), "mu_m": float(mu), "theta_nominal": float(theta),
                       "ln_vs_R_over_L_slope": fit["slope"], "intercept": fit["intercept"],
                       "eq2_slope": float(PAPER_ALPHA * mu * rows["theta"].median() ** 2),
                       "points": rows[["L_over_R", "theta", "gamma", "ln_T_M_over_T0", "yarnmd"]].to_dict("records")})
    summary = {"paper_alpha": PAPER_ALPHA, "series": series, "overall": overall, "alpha_by_N": by_n,
               "N_spread": (max(by_n.values()) - min(by_n.values())) / np.mean(list(by_n.values()))
               if len(by_n) >= 2 else None,
               "N20_vs_N40": n20_vs_n40,
               "length_scaling": slopes, "skipped": [{"run": relative_to_folder(r, HERE), "reason": w} for r, w in a.skipped],
               "points_done": len(table)}
    (HERE / "summary.json").write_text(json.dumps(summary, indent=2, default=float) + "\n")
    print(json.dumps(summary, indent=2, default=float))
    lines = ["| series | points | max ln(T_M/T_0) | alpha | +- | alpha / 0.85 | rms vs eq. 2 | rms vs eq. 6b |",
             "|---|---|---|---|---|---|---|---|"]
    for name, f in list(series.items()) + ([("all, L/R = 60", {**overall, "points": len(twist_series),
                                                                "ln_max": float(twist_series["ln_T_M_over_T0"].max())})]
                                           if overall else []):
        lines.append(f"| {name} | {f['points']} | {f['ln_max']:.2f} | {f['alpha']:.3f} | {f['alpha_stderr']:.3f} | "
                     f"{f['alpha_over_paper']:.0%} | {f['rms_residual_eq2']:.2f} | {f['rms_residual_eq6b']:.2f} |")
    (HERE / "series_table.md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
