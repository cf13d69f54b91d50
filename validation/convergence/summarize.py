"""Issue 23, point 1: the convergence study, one numerical choice at a time from one base.

The base is fig. 2(c)'s N = 20 and N = 40 series at mu_m = 0.5 (validation/fig2c: seed 1,
l = d/2, prestrain 1e-3, contact modulus 1e9 Pa, grips, the probe schedule at 0.02 per L/c,
L/R = 60). Each sweep_*.toml here changes one of these. For each setting this writes its
points (table.md), fits of ln(T_M/T_0) against H = mu_m theta^2 R / L (fig. 2(c)'s axis, theta
and R measured after the twist) through the origin and with a free intercept
(fits.md), the change of ln from the base point of the same twist (changes.md), ln under
each loading rate and the holds (rates.md), and one figure (fig_convergence.png) of ln
against H for every setting.

    python validation/convergence/summarize.py
"""

import json
from pathlib import Path

import numpy as np
import pandas as pd

from yarnmd.fits import line_fit, slope_through_origin

HERE = Path(__file__).resolve().parent
FIG2C = HERE.parent / "fig2c" / "runs" / "points"
#: the base points: fig. 2(c)'s seed-1 series at mu_m = 0.5 (their configs hash as the
#: convergence sweeps' points with the one change undone)
BASE = {20: ["n_fibres=20_friction=0.5_twist_turns=2.14_05143e09", "n_fibres=20_friction=0.5_twist_turns=3.02_c0a3837b",
             "n_fibres=20_friction=0.5_twist_turns=3.7_89eda12d", "n_fibres=20_friction=0.5_twist_turns=4.27_da431b88"],
        40: ["n_fibres=40_friction=0.5_twist_turns=2.14_fb28d72b", "n_fibres=40_friction=0.5_twist_turns=3.02_022ec517",
             "n_fibres=40_friction=0.5_twist_turns=3.7_563e612a", "n_fibres=40_friction=0.5_twist_turns=4.27_c81a2a78"]}
ZERO_TWIST = {20: "n_fibres=20_friction=0.5_twist_turns=0_7f2bd4af", 40: "n_fibres=40_friction=0.5_twist_turns=0_01643590"}


def setting_of(name: str) -> str:
    """The one changed value of a convergence point, from its folder name: 'seed=2', ..."""
    parts = name.split("_")[:-1]  # drop the hash
    text = "_".join(parts)
    for prefix in ("n_fibres=20_", "n_fibres=40_"):
        text = text.removeprefix(prefix)
    return text.split("_twist_turns=")[0] or "base"


def point_row(folder: Path, setting: str) -> dict | None:
    path = folder / "result.json"
    if not path.exists():
        return None
    r = json.loads(path.read_text())
    if r.get("status") != "done" or r.get("ln_T_M_over_T0") is None:
        return None
    return {"setting": setting, "N": r["N"], "turns": r["config"]["protocol"]["twist_turns"],
            "H": r["H_mu_m"], "ln": r["ln_T_M_over_T0"], "theta_turns": r["theta_turns"],
            "separate_s": r["wall_time_s"]["separate"], "twist_s": r["wall_time_s"]["twist"],
            "point": folder.name}


#: fig. 2(c)'s runs of the base series at half the rate, 0.01 per L/c (the rate's first step)
HALF_RATE = {20: "n_fibres=20_loading_rate=0.01_friction=0.5_twist_turns=*", 40: "n_fibres=40_loading_rate=0.01_friction=0.5_twist_turns=*"}


def load_points() -> pd.DataFrame:
    rows = []
    for n, names in BASE.items():
        rows += [point_row(FIG2C / name, "base") for name in names]
        rows += [point_row(folder, "loading_rate=0.01") for folder in sorted(FIG2C.glob(HALF_RATE[n]))]
    for folder in sorted((HERE / "runs" / "points").glob("*")):
        rows.append(point_row(folder, setting_of(folder.name)))
    return pd.DataFrame([r for r in rows if r is not None])


def fits(h: np.ndarray, ln: np.ndarray) -> dict:
    """Least squares through the origin (alpha) and with a free intercept (slope, intercept),
    each with its standard error (yarnmd.fits); left out (NaN) below two points through the origin
    and below three with an intercept, where a fit has no error."""
    nan = float("nan")
    alpha, alpha_se, n = slope_through_origin(h, ln) if len(h) >= 2 else (nan, nan, len(h))
    line = line_fit(h, ln)
    free = len(h) >= 3
    return {"points": n, "alpha": alpha, "alpha_se": alpha_se, "slope": line.slope if free else nan,
            "slope_se": line.slope_stderr, "intercept": line.intercept if free else nan,
            "intercept_se": line.intercept_stderr}


def fmt(x, se=None, digits=3) -> str:
    if x is None or (isinstance(x, float) and np.isnan(x)):
        return "-"
    return f"{x:.{digits}f}" + (f" +- {se:.{digits}f}" if se is not None and not np.isnan(se) else "")


def main() -> None:
    df = load_points().sort_values(["N", "setting", "turns"])
    df["ln_over_H"] = df["ln"] / df["H"]
    with open(HERE / "table.md", "w") as out:
        out.write("| N | setting | turns | theta (turns) | H | ln(T_M/T_0) | ln / H | twist (s) | separation (s) |\n")
        out.write("|---|---|---|---|---|---|---|---|---|\n")
        for r in df.itertuples():
            out.write(f"| {r.N} | {r.setting} | {r.turns} | {r.theta_turns:.3f} | {r.H:.3f} | {r.ln:.3f} | "
                      f"{r.ln_over_H:.3f} | {r.twist_s:.0f} | {r.separate_s:.0f} |\n")
    rows = []
    for (n, setting), g in df.groupby(["N", "setting"]):
        rows.append({"N": n, "setting": setting, **fits(g["H"].to_numpy(), g["ln"].to_numpy())})
    fit_table = pd.DataFrame(rows)
    with open(HERE / "fits.md", "w") as out:
        out.write("Fits of ln(T_M/T_0) against H per setting (twisted points only; zero twist gives "
                  "ln = 0.06 at N = 20 and 40 with this detection).\n\n")
        out.write("| N | setting | points | alpha (through 0) | slope (free) | intercept (free) |\n|---|---|---|---|---|---|\n")
        for r in rows:
            out.write(f"| {r['N']} | {r['setting']} | {r['points']} | {fmt(r.get('alpha'), r.get('alpha_se'))} | "
                      f"{fmt(r.get('slope'), r.get('slope_se'))} | {fmt(r.get('intercept'), r.get('intercept_se'))} |\n")
    base = df[df["setting"] == "base"].set_index(["N", "turns"])
    with open(HERE / "changes.md", "w") as out:
        out.write("Change of ln(T_M/T_0) from the base point of the same N and nominal twist (the H of each "
                  "run is its own measured one).\n\n| N | setting | turns | H (base) | H | ln (base) | ln | change in ln | relative |\n")
        out.write("|---|---|---|---|---|---|---|---|---|\n")
        for r in df[df["setting"] != "base"].itertuples():
            if (r.N, r.turns) not in base.index:
                continue
            b = base.loc[(r.N, r.turns)]
            out.write(f"| {r.N} | {r.setting} | {r.turns} | {b['H']:.3f} | {r.H:.3f} | {b['ln']:.3f} | {r.ln:.3f} | "
                      f"{r.ln - b['ln']:+.3f} | {(r.ln - b['ln']) / b['ln']:+.1%} |\n")
    write_rates(df)
    df.to_csv(HERE / "points.csv", index=False, float_format="%.6g")
    fit_table.to_csv(HERE / "fits.csv", index=False, float_format="%.6g")
    plot(df, fit_table)


#: the loading of each rate column: the probe's quasi-static rate (per L/c) or the holds' time (L/c)
RATE_COLUMNS = {"base": "probe 0.02", "loading_rate=0.01": "probe 0.01", "loading_rate=0.005": "probe 0.005",
                "loading_schedule=holds": "holds 20 L/c", "loading_schedule=holds_hold_time=40": "holds 40 L/c"}


#: the holds columns, the longest first
HOLDS_LONGEST_FIRST = ("loading_schedule=holds_hold_time=40", "loading_schedule=holds")


def write_rates(df: pd.DataFrame) -> None:
    """rates.md: ln(T_M/T_0) of each point at every loading it ran with, and the probe's rates
    extrapolated to zero along the straight line through the two slowest."""
    sub = df[df["setting"].isin(RATE_COLUMNS)]
    table = sub.pivot_table(index=["N", "turns"], columns="setting", values="ln")
    h = sub[sub["setting"] == "base"].set_index(["N", "turns"])["H"]
    rates = {"base": 0.02, "loading_rate=0.01": 0.01, "loading_rate=0.005": 0.005}
    with open(HERE / "rates.md", "w") as out:
        out.write("ln(T_M/T_0) of each point under each loading (N, mu_m = 0.5, seed 1); 'to zero': the probe's "
                  "two slowest rates extrapolated linearly in the rate to 0.\n\n")
        cols = [c for c in RATE_COLUMNS if c in table.columns]
        out.write("| N | turns | H | " + " | ".join(RATE_COLUMNS[c] for c in cols) + " | probe to zero |\n")
        out.write("|---" * (4 + len(cols)) + "|\n")
        for (n, turns), row in table.iterrows():
            probe = sorted((rates[c], row[c]) for c in rates if c in row and not np.isnan(row[c]))
            zero = probe[0][1] - probe[0][0] * (probe[1][1] - probe[0][1]) / (probe[1][0] - probe[0][0]) \
                if len(probe) >= 2 else float("nan")
            out.write(f"| {n} | {turns} | {h.get((n, turns), float('nan')):.3f} | "
                      + " | ".join(fmt(row.get(c)) for c in cols) + f" | {fmt(zero)} |\n")
        out.write("\nThe rate-free series of each N: at each twist the longest holds that ran; fits of ln against H.\n\n"
                  "| N | points | alpha (through 0) | slope (free) | intercept (free) |\n|---|---|---|---|---|\n")
        for n, g in table.groupby(level="N"):
            longest = [next((row[c] for c in HOLDS_LONGEST_FIRST if c in row and not np.isnan(row[c])), np.nan)
                       for _, row in g.iterrows()]
            x = np.array([h.get(key, np.nan) for key in g.index])
            ok = ~np.isnan(np.array(longest)) & ~np.isnan(x)
            if ok.sum() >= 2:
                f = fits(x[ok], np.array(longest)[ok])
                out.write(f"| {n} | {f['points']} | {fmt(f['alpha'], f['alpha_se'])} | {fmt(f['slope'], f['slope_se'])} | "
                          f"{fmt(f['intercept'], f['intercept_se'])} |\n")


def plot(df: pd.DataFrame, fit_table: pd.DataFrame) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from yarnmd.plots import save

    fig, axes = plt.subplots(1, 2, figsize=(11, 4.5), sharey=True)
    for ax, n in zip(axes, (20, 40)):
        sub = df[df["N"] == n]
        h = np.linspace(0, max(6.0, sub["H"].max() if len(sub) else 6.0), 50)
        ax.plot(h, 0.85 * h, "k:", lw=1, label="paper: 0.85 H")
        for k, (setting, g) in enumerate(sub.groupby("setting")):
            color = f"C{k}"
            ax.plot(g["H"], g["ln"], "o", color=color, label=setting)
            f = fit_table[(fit_table["N"] == n) & (fit_table["setting"] == setting)].iloc[0]
            if not np.isnan(f["alpha"]):
                ax.plot(h, f["alpha"] * h, "--", color=color, lw=0.8)
            if not np.isnan(f["slope"]):
                ax.plot(h, f["slope"] * h + f["intercept"], "-", color=color, lw=0.8)
        ax.set_title(f"N = {n}, mu_m = 0.5 (dashed: through 0; solid: free intercept)", fontsize=9)
        ax.set_xlabel("H = mu_m theta^2 R / L (theta, R after the twist)")
        ax.legend(fontsize=7)
    axes[0].set_ylabel("ln(T_M / T_0)")
    fig.tight_layout()
    save(fig, HERE / "fig_convergence.png", dpi=120)


if __name__ == "__main__":
    main()
