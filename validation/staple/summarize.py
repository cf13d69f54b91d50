"""Staple yarns (issue 7): T_M / (N t_0) against H = mu R Lf / p^2, beside eq. 7b's A(H).

    python validation/staple/summarize.py

Reads every finished point under runs/points/ (the d/2 numerics, sweep.toml and sweep_2.toml)
and runs_preset/points/ (``--preset paper``, sweep_preset.toml), groups them into series by
(numerics, N, seed, grip speed), prints a table per series and the checks: the untwisted yarn (A(0) = 1),
the quasi-static check (each other grip speed at 2 turns against the root's reference speed) and the scatter between two
arrangements of fibre ends (seeds 1 and 2). H uses mu = 1.13 mu_m, the measured twist per
fibre length and the measured R. Writes table.md, summary.csv and fig4_staple.png/.pdf.
"""

from __future__ import annotations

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
# each root's numerics, and the grip speed (units of c) its checks compare the others with
ROOTS = {"runs": ("d/2, 1e-3", 1e-4), "runs_preset": ("preset", 1e-5)}


def read_points() -> pd.DataFrame:
    rows = []
    for root, (numerics, reference_speed) in ROOTS.items():
        rows += read_root(HERE / root, numerics, reference_speed)
    t = pd.DataFrame(rows)
    t["ln"] = np.log(t["T_M_over_NT0"])
    t["eq7b_ln"] = np.log(t["eq7b"])
    return t.sort_values(["numerics", "N", "seed", "grip_speed", "H"])


def read_root(root: Path, numerics: str, reference_speed: float) -> list[dict]:
    rows = []
    for r in point_results(root) if root.is_dir() else []:
        cfg = r["config"]
        rows.append({"numerics": numerics, "reference_speed": reference_speed,
                     "point": r["point"], "N": r["N"], "seed": cfg["yarn"]["seed"],
                     "grip_speed": cfg["protocol"]["grip_speed"], "mu_m": r["mu_m"],
                     "turns_nominal": cfg["protocol"]["twist_turns"], "theta_turns": r["theta_turns"],
                     "theta_spread": r["theta_spread"], "gamma": r["gamma"], "H": r["H"],
                     "Lf_over_R": r["L"] / r["R"], "T_M_over_NT0": r["T_M_over_T0"],
                     "eq7b": r["eq7b_T_M_over_T0"],
                     # the fibres' mean strain at the end of the twist stage (the stretch only starts it)
                     "strain_over_prestrain": r["stages"]["twist"].get("strain", float("nan")) / cfg["protocol"]["prestrain"],
                     "wall_time_s": sum(v or 0 for v in r["wall_time_s"].values())})
    return rows


def series_tables(t: pd.DataFrame) -> str:
    cols = {"theta_turns": "theta (turns)", "theta_spread": "spread (rad)", "gamma": "gamma", "H": "H",
            "T_M_over_NT0": "T_M/(N t_0)", "eq7b": "A(H), eq. 7b", "ln": "ln", "eq7b_ln": "eq. 7b ln",
            "strain_over_prestrain": "strain/prestrain after twist"}
    parts = []
    for (numerics, n, seed, v), rows in t.groupby(["numerics", "N", "seed", "grip_speed"], sort=False):
        parts.append(f"## {numerics}: N = {n}, seed {seed}, grip speed {v:g} c, Lf/R = {rows['Lf_over_R'].median():.3g}\n")
        parts.append(rows[list(cols)].rename(columns=cols).to_markdown(index=False, floatfmt=".3g") + "\n")
    return "\n".join(parts)


def checks(t: pd.DataFrame) -> list[str]:
    lines = []
    for numerics, rows in t.groupby("numerics", sort=False):
        lines += [f"{numerics}: {x}" for x in checks_of(rows)]
    return lines


def checks_of(t: pd.DataFrame) -> list[str]:
    """The checks of one numerics' runs, against its reference grip speed."""
    lines = []
    reference = t.reference_speed.iloc[0]
    main = t[(t.seed == 1) & (t.grip_speed == reference)]
    for n, rows in main.groupby("N"):
        zero = rows[rows.turns_nominal == 0]
        if len(zero):
            lines.append(f"N = {n}, untwisted: T_M/(N t_0) = {zero.T_M_over_NT0.iloc[0]:.3f} (eq. 7b: 1)")
        twisted = rows[rows.H > 0.3]
        if len(twisted):
            ratio = twisted.ln / twisted.eq7b_ln
            lines.append(f"N = {n}, H > 0.3 ({len(twisted)} runs): ln(T_M/N t_0) / ln A(H) from "
                         f"{ratio.min():.2f} to {ratio.max():.2f}, median {ratio.median():.2f}")
    for _, s in t[t.grip_speed != reference].iterrows():
        ref = main[(main.N == s.N) & (main.turns_nominal == s.turns_nominal)]
        if len(ref):
            lines.append(f"grip speed {s.grip_speed / reference:g} times {reference:g} c, N = {s.N}, {s.turns_nominal:g} turns: T_M/(N t_0) = "
                         f"{s.T_M_over_NT0:.3f} against {ref.T_M_over_NT0.iloc[0]:.3f} "
                         f"({s.ln / ref.ln.iloc[0] - 1:+.1%} in ln)")
    for _, s in t[t.seed == 2].iterrows():
        ref = main[(main.N == s.N) & (main.turns_nominal == s.turns_nominal)]
        if len(ref):
            lines.append(f"seed 2 against seed 1, N = {s.N}, {s.turns_nominal:g} turns: {s.T_M_over_NT0:.3f} "
                         f"against {ref.T_M_over_NT0.iloc[0]:.3f} (H {s.H:.2f} against {ref.H.iloc[0]:.2f})")
    at_two = t[(t.turns_nominal == 2.0) & (t.grip_speed == reference)]
    for n, rows in at_two.groupby("N"):
        if len(rows) < 2:
            continue
        eq6b = np.log(model.amplification_continuous(rows.H))
        lines.append(f"N = {n}, 2 turns, {len(rows)} arrangements of fibre ends (seeds "
                     f"{', '.join(str(x) for x in rows.seed)}): T_M/(N t_0) = "
                     f"{', '.join(f'{x:.2f}' for x in rows.T_M_over_NT0)}; ln {rows.ln.mean():.2f} +- {rows.ln.std():.2f} "
                     f"(sd) at H = {rows.H.mean():.2f} +- {rows.H.std():.2f}; eq. 7b ln {rows.eq7b_ln.mean():.2f}, "
                     f"eq. 6b (two brushes) ln {eq6b.mean():.2f}")
    return lines


def figure(t: pd.DataFrame) -> None:
    fig, ax = plt.subplots(figsize=(5.4, 3.0), constrained_layout=True)
    for ((numerics, n, v), rows), m in zip(t.groupby(["numerics", "N", "grip_speed"], sort=False), "o^sDv<>ph*"):
        label = f"{numerics}, N = {n}" + (f", grip {v:g} c" if v != rows.reference_speed.iloc[0] else "")
        first = rows[rows.seed == 1]
        line, = ax.plot(first.H, first.T_M_over_NT0, m, label=label + " (seed 1)")
        other = rows[rows.seed != 1]
        if len(other):
            ax.plot(other.H, other.T_M_over_NT0, m, mfc="none", color=line.get_color(),
                    label=label + ", other seeds")
    h = np.linspace(0, max(1.0, t.H.max() * 1.1), 200)
    ax.plot(h, model.amplification_staple(h), "k-", lw=1, label="eq. 7b: $A(\\mathcal{H})$")
    ax.plot(h, model.amplification_continuous(h), "k:", lw=1, label="eq. 6b (two brushes)")
    ax.set_yscale("log")
    ax.set_ylim(0.8, max(3.0, t.T_M_over_NT0.max() * 1.3))
    ax.set_xlabel("$\\mathcal{H} = \\mu R \\mathcal{L}/p^2$, $\\mu = 1.13\\,\\mu_m$")
    ax.set_ylabel("$T_M / N t_0$")
    from matplotlib.ticker import NullFormatter, ScalarFormatter

    ax.yaxis.set_major_formatter(ScalarFormatter())
    ax.yaxis.set_minor_formatter(NullFormatter())
    ax.set_yticks([1, 2, 3, 5, 10])
    ax.legend(fontsize=6, loc="upper left", bbox_to_anchor=(1.02, 1.0), borderaxespad=0.0)
    save(fig, HERE / "fig4_staple", dpi=200)


def main() -> None:
    t = read_points()
    lines = checks(t)
    text = "# Staple yarns: the runs\n\n" + series_tables(t) + "\n## Checks\n\n" + "\n".join(f"- {x}" for x in lines) + "\n"
    (HERE / "table.md").write_text(text)
    t.to_csv(HERE / "summary.csv", index=False, float_format="%.6g")
    figure(t)
    print(text)


if __name__ == "__main__":
    main()
