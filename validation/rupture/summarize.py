"""Fibre rupture (issue 7): T_M against H and where the failure mode changes (H_c), per series.

    python validation/rupture/summarize.py

Reads every finished point under runs/points/, groups the points into series by
(N, rupture strain eps_r), and for each series prints a table sorted by H and locates the
simulated H_c: between the last sliding run below the first breaking run and that breaking
run. Beside it the paper's estimate A(H_c) = t_r / t_0 with eq. 6b and eq. 2, and the
ceiling, the median T_M / t_r over the breaking runs. H uses mu = 1.13 mu_m.
Writes table.md, summary.csv and fig1e_rupture.png/.pdf beside this file.
"""

from __future__ import annotations

from pathlib import Path

import matplotlib
import numpy as np
import pandas as pd

from yarnmd.model import amplification_continuous, inverse_amplification
from yarnmd.plots import save
from yarnmd.sweep import point_results

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

HERE = Path(__file__).resolve().parent


#: each root's numerics: sweep.toml to sweep_3.toml (l = d/2, prestrain 1e-3, the probe at 0.02 per L/c),
#: and sweep_preset.toml (issue 23's `--preset paper`: l = d/3, prestrain 1e-4, holds of 40 L/c)
ROOTS = {"runs": "d/2, 1e-3, probe", "runs_preset": "preset"}


def load_runs():
    rows = []
    for root, numerics in ROOTS.items():
        rows += load_root(HERE / root, numerics)
    return pd.DataFrame(rows).sort_values(["numerics", "twist_hold", "N", "eps_r", "H"], ignore_index=True)


def load_root(root: Path, numerics: str) -> list[dict]:
    rows = []
    for r in point_results(root):
        name = r["point"]
        if r.get("rupture_strain") is None:
            print(f"skipped {name}: no rupture_strain")
            continue
        prestrain = r["config"]["protocol"]["prestrain"]
        t_r = r["rupture_strain"] / prestrain
        rows.append({
            # yarnmd before 0.4 held the twist by a fixed end shear; 0.4's sweep_3 by grips
            "twist_hold": r["config"]["protocol"].get("twist_hold", "shear"), "numerics": numerics,
            "L_over_R": r["config"]["yarn"]["length_over_radius"], "run": name, "N": r["N"], "mu_m": r["mu_m"], "eps_r": r["rupture_strain"],
            "prestrain": prestrain, "t_r_over_t0": t_r,
            "theta_turns": r["theta_turns"], "gamma": r["gamma"], "H": r["H"],
            "T_M_over_T0": r["T_M_over_T0"], "T_M_over_t_r": r["T_M_over_T0"] / t_r,
            "failure_mode": r["failure_mode"], "broken_bonds": r["broken_bonds"],
        })
    return rows


def locate_h_c(s):
    """Last sliding H below the first breaking H, that first breaking H, and the exceptions."""
    breaking = s[s.failure_mode == "breaking"]
    sliding = s[s.failure_mode == "sliding"]
    if breaking.empty:
        return np.nan, np.nan, sliding.iloc[0:0]
    first_break = breaking.H.min()
    below = sliding[sliding.H < first_break]
    last_slide = below.H.max() if len(below) else np.nan
    return last_slide, first_break, sliding[sliding.H > first_break]


def main():
    runs = load_runs()
    print(f"{len(runs)} finished runs")
    runs.to_csv(HERE / "summary.csv", index=False, float_format="%.6g")
    columns = {"theta_turns": "theta (turns)", "gamma": "gamma", "H": "H", "T_M_over_T0": "T_M/T_0",
               "T_M_over_t_r": "T_M/t_r", "failure_mode": "failure mode", "broken_bonds": "broken bonds"}
    sections, summary = [], []
    for (numerics, hold, n, eps_r), s in runs.groupby(["numerics", "twist_hold", "N", "eps_r"]):
        t_r = s.t_r_over_t0.iloc[0]
        assert np.allclose(s.t_r_over_t0, t_r), f"N={n}, eps_r={eps_r:g}: mixed prestrains"
        last_slide, first_break, exceptions = locate_h_c(s)
        if np.isnan(first_break):
            where = "no breaking run"
        else:
            where = f"H_c between {last_slide:.3g} (sliding) and {first_break:.3g} (breaking)"
        if len(exceptions):
            where += "; sliding above the first breaking run (exceptions): " + ", ".join(
                f"H = {e.H:.3g} (T_M/T_0 = {e.T_M_over_T0:.3g})" for e in exceptions.itertuples())
        title = (f"## {numerics}, twist hold {hold}: N = {n}, L/R = {s.L_over_R.iloc[0]:g}, eps_r = {eps_r:g} "
                 f"(t_r = {t_r:g} t_0, mu_m = {s.mu_m.iloc[0]:g})")
        shown = s[list(columns)].copy()
        numeric = ["theta_turns", "gamma", "H"]  # the untwisted runs carry round-off like 1e-17
        shown[numeric] = shown[numeric].where(shown[numeric].abs() > 1e-9, 0.0)
        table = shown.rename(columns=columns).to_markdown(index=False, floatfmt=".3g")
        sections.append(f"{title}\n\n{table}\n\n{where}\n")
        summary.append({
            "numerics": numerics, "twist hold": hold, "N": n, "L/R": s.L_over_R.iloc[0], "eps_r": eps_r, "t_r/t_0": t_r,
            "last sliding H": last_slide, "first breaking H": first_break,
            "eq. 6b H_c": inverse_amplification(t_r, amplification_continuous),
            "eq. 2 H_c": np.log(t_r) / 0.75,
            "ceiling T_M/t_r (median)": s[s.failure_mode == "breaking"].T_M_over_t_r.median(),
            "runs": len(s),
        })
    summary = pd.DataFrame(summary)
    summary_md = (summary.astype(object).where(summary.notna(), None)
                  .to_markdown(index=False, floatfmt=".3g", missingval="–"))
    text = "\n".join(sections) + f"\n## H_c summary\n\n{summary_md}\n"
    (HERE / "table.md").write_text(text)
    print(text)
    plot(runs)


def plot(runs):
    fig, ax = plt.subplots(figsize=(6, 4.2))
    for i, ((numerics, hold, n, eps_r), s) in enumerate(runs.groupby(["numerics", "twist_hold", "N", "eps_r"])):
        colour = f"C{i}"
        t_r = s.t_r_over_t0.iloc[0]
        label = f"{numerics}, {hold}, N = {n}, $\\epsilon_r$ = {eps_r:g}"
        slide, brk = s[s.failure_mode == "sliding"], s[s.failure_mode == "breaking"]
        if len(slide):
            ax.plot(slide.H, slide.T_M_over_T0, "o", color=colour, label=f"{label}, sliding")
        if len(brk):
            ax.plot(brk.H, brk.T_M_over_T0, "o", mfc="none", color=colour, label=f"{label}, breaking")
        ax.axhline(t_r, ls="--", lw=0.8, color=colour)
    h = np.linspace(0, runs.H.max() * 1.05, 400)
    ax.plot(h, amplification_continuous(h), "k-", lw=1, label="eq. 6b")
    ax.set_yscale("log")
    ax.set_ylim(0.8, 2 * runs.t_r_over_t0.max())
    ax.set_xlabel(r"$\mathcal{H} = \mu\theta^2R/L$, $\mu = 1.13\,\mu_m$")
    ax.set_ylabel(r"$T_M/T_0$")
    ax.legend(fontsize=6, loc="upper left", bbox_to_anchor=(1.01, 1), frameon=False)
    fig.tight_layout()
    save(fig, HERE / "fig1e_rupture", dpi=200)


if __name__ == "__main__":
    main()
