"""All of yarnmd's matplotlib: the paper's figures from an analysis.

Each function takes ``ax=None`` (a new figure sized for a paper column when None) and
returns the Axes. :func:`analysis_figures` draws them all and saves PNG and PDF.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from . import model

COLUMN = (3.4, 2.6)  # inches: one column of a two-column journal


def _axes(ax, size=COLUMN):
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    if ax is None:
        fig, ax = plt.subplots(figsize=size, constrained_layout=True)
    return ax


def _groups(table):
    """(label, rows) per (mu_m, N), with a marker each."""
    markers = "o^svD<>p*h"
    for i, ((mu, n), rows) in enumerate(table.groupby(["mu_m", "N"])):
        yield f"$\\mu_m$ = {mu:g}, N = {n}", rows, markers[i % len(markers)]


def plot_histories(rows, ax=None):
    """Applied tension t/t_0 against time (force mode) or grip force T/T_0 against grip
    displacement (displacement mode), one curve per run (the paper's fig. 1d). The runs
    must share one separation mode: time and displacement make different axes."""
    from .analysis import shown_twist

    modes = {r["separation"] for r in rows}
    if len(modes) > 1:
        raise ValueError(f"plot_histories: runs of separation modes {sorted(modes)}: draw each mode on its own axes")
    ax = _axes(ax)
    probed = False
    for r in rows:
        h = r["_history"]
        label = f"{shown_twist(r)['theta_turns']:.2g} turns, $\\mu_m$ = {r['mu_m']:g}"
        if r["separation"] == "force":
            time_ms = (h["time"] - h["time"].iloc[0]) * 1e3
            if "phase" in h and (h["phase"] == "probe").any():
                # the 'probe' schedule: the fast probe dashed, the quasi-static loading solid
                probe = (h["phase"] == "probe").to_numpy()
                line, = ax.plot(time_ms[~probe], h["t_over_t0"][~probe], label=label)
                ax.plot(time_ms[probe], h["t_over_t0"][probe], "--", lw=0.8, color=line.get_color())
                probed = True
            else:
                ax.plot(time_ms, h["t_over_t0"], label=label)
        else:
            ax.plot(h["displacement"] * 1e3, h["T_over_T0"], label=label)
    if modes == {"displacement"}:
        ax.set_xlabel("grip displacement (mm)")
        ax.set_ylabel("grip force $T/T_0$")
    else:
        ax.set_xlabel("time since separation began $\\tau$ (ms)")
        ax.set_ylabel("applied tension $t/t_0$")
    if probed:
        ax.set_title("dashed: fast probe", fontsize=7)
    if len(rows) <= 8:  # beyond that a legend would cover the curves
        ax.legend(fontsize=6)
    return ax


def _legend(ax):
    """A legend inside the axes when short; beside them, so it covers no point, when long."""
    if len(ax.get_legend_handles_labels()[1]) > 6:
        ax.legend(fontsize=6, loc="upper left", bbox_to_anchor=(1.02, 1.0), borderaxespad=0.0)
    else:
        ax.legend(fontsize=6)


def _grouped(table, x, y, xlabel, ylabel, ax=None, line="", sort=False):
    """y against x, one marker per (mu_m, N) group."""
    ax = _axes(ax)
    for label, rows, m in _groups(table):
        rows = rows.sort_values(x) if sort else rows
        values = rows[x] if isinstance(x, str) else x(rows)
        ax.plot(values, rows[y], m + line, label=label)
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    _legend(ax)
    return ax


def plot_peak_against_twist(table, ax=None):
    """T_M/T_0 against the measured twist in turns (the paper's fig. 1e)."""
    ax = _grouped(table, "theta_turns", "T_M_over_T0", "twist $\\theta/2\\pi$ (turns, measured)", "$T_M/T_0$",
                  ax, line=":", sort=True)
    from matplotlib.ticker import LogLocator, NullFormatter, ScalarFormatter

    ax.set_yscale("log")
    ax.yaxis.set_major_locator(LogLocator(subs=(1.0, 2.0, 5.0)))
    ax.yaxis.set_major_formatter(ScalarFormatter())
    ax.yaxis.set_minor_formatter(NullFormatter())
    return ax


def plot_against_gamma_squared(table, ax=None):
    """ln(T_M/T_0) against gamma^2 (the paper's fig. 2a)."""
    return _grouped(table, lambda rows: rows["gamma"] ** 2, "ln_T_M_over_T0", "$\\gamma^2 = (R\\theta/L)^2$",
                    "$\\ln(T_M/T_0)$", ax)


def plot_against_length(table, ax=None):
    """ln(T_M/T_0) against L/R (the paper's fig. 2b)."""
    return _grouped(table, "L_over_R", "ln_T_M_over_T0", "$L/R$", "$\\ln(T_M/T_0)$", ax)


def plot_collapse(table, fit=None, ax=None):
    """ln(T_M/T_0) against H with eq. 2 (dashed) and eq. 6b (plain), by mu_m and N (fig. 2c)."""
    ax = _axes(ax)
    for label, rows, m in _groups(table):
        ax.plot(rows["H"], rows["ln_T_M_over_T0"], m, label=label)
    h = np.linspace(0, max(1.0, float(table["H"].max()) * 1.1), 200)
    ax.plot(h, np.log(model.amplification_eq2(h)), "k--", lw=1, label="eq. 2: 0.75 $\\mathcal{H}$")
    ax.plot(h, np.log(model.amplification_continuous(h)), "k-", lw=1, label="eq. 6b")
    if fit is not None and np.isfinite(fit.alpha):
        ax.plot(h, fit.alpha / model.MU_OVER_MU_M_SIMULATION * h, color="tab:red", lw=1,
                label=f"fit: $\\alpha$ = {fit.alpha:.2f}")
    ax.set_xlabel("$\\mathcal{H} = \\mu\\theta^2 R/L$, $\\mu = 1.13\\,\\mu_m$")
    ax.set_ylabel("$\\ln(T_M/T_0)$")
    _legend(ax)
    return ax


def plot_staple(table, ax=None):
    """ln(T_M / N t_0) of staple yarns against H = mu R Lf / p^2, with eq. 7b's ln A(H)."""
    ax = _axes(ax)
    for label, rows, m in _groups(table):
        ax.plot(rows["H"], rows["ln_T_M_over_T0"], m, label=label)
    h = np.linspace(0, max(1.0, float(table["H"].max()) * 1.1), 200)
    ax.plot(h, np.log(model.amplification_staple(h)), "k-", lw=1, label="eq. 7b: $A(\\mathcal{H})$")
    ax.set_xlabel("$\\mathcal{H} = \\mu R \\mathcal{L}/p^2$, $\\mu = 1.13\\,\\mu_m$")
    ax.set_ylabel("$\\ln(T_M/N t_0)$")
    _legend(ax)
    return ax


def plot_yarn(positions, brush, ax=None):
    """Side view of a twisted yarn, beads coloured by brush (fig. 2g; note the scales)."""
    ax = _axes(ax, size=(3.4, 1.4))
    x = positions[:, 0] - positions[:, 0].mean()
    z = positions[:, 2] - positions[:, 2].min()
    for k, colour in ((0, "tab:blue"), (1, "tab:orange")):
        sel = brush == k
        ax.scatter(z[sel] * 1e3, x[sel] * 1e3, s=0.5, color=colour, label=f"brush {'AB'[k]}", linewidths=0)
    ax.set_xlabel("$z$ (mm)")
    ax.set_ylabel("$x$ (mm)")
    ax.legend(fontsize=6, markerscale=8, loc="upper right")
    return ax


def plot_tension_exponents(exponents, ax=None):
    """|d ln t/dz| against r/p^2 per fibre, with eq. 5's lines for mu = 1.13 mu_m (dashed).

    One colour per mu_m; filled: the half of each run's fibres that slid most by t_M
    (eq. 5 is about a sliding fibre), open: the others (with a ``slip`` column; else all
    filled)."""
    import pandas as pd

    ax = _axes(ax)
    # an untwisted fibre has no pitch, so no point: a mu_m with no point has no legend entry
    exponents = exponents[np.isfinite(exponents["r_over_p2"]) & np.isfinite(exponents["dlnt_dz"])]
    x = np.linspace(0, (float(np.nanmax(exponents["r_over_p2"])) if len(exponents) else 1.0) * 1.05, 50)
    for k, (mu, e) in enumerate(exponents.groupby("mu_m")):
        colour = f"C{k}"
        if "slip" in e:
            sliding = e.groupby("run")["slip"].transform(lambda s: s >= s.median()).astype(bool)
        else:
            sliding = pd.Series(True, index=e.index)
        ax.plot(e["r_over_p2"][sliding], e["dlnt_dz"][sliding].abs(), "o", ms=2.5, color=colour,
                label=f"$\\mu_m$ = {mu:g}, sliding half")
        ax.plot(e["r_over_p2"][~sliding], e["dlnt_dz"][~sliding].abs(), "o", ms=2.5, mfc="none", mew=0.5,
                color=colour)
        ax.plot(x, model.MU_OVER_MU_M_SIMULATION * mu * x, "--", color=colour, lw=1)
    ax.set_xlabel("$r/p^2$ (1/m)")
    ax.set_ylabel("$|d\\ln t/dz|$ (1/m)")
    ax.set_title("eq. 5, dashed: $\\mu = 1.13\\,\\mu_m$; open: fibres that held", fontsize=7)
    ax.legend(fontsize=5)
    return ax


def save(ax, path: Path, dpi: int = 300) -> list[Path]:
    """Save the figure of ``ax`` (an Axes or a Figure) as PNG (``dpi``) and PDF, and close it;
    returns the paths. The PDF has no creation date, so the same runs give the same bytes (a
    committed figure changes only when what it shows does)."""
    from matplotlib.figure import Figure

    fig = ax if isinstance(ax, Figure) else ax.figure
    paths = [path.with_suffix(".png"), path.with_suffix(".pdf")]
    fig.savefig(paths[0], dpi=dpi)
    fig.savefig(paths[1], metadata={"CreationDate": None})
    import matplotlib.pyplot as plt

    plt.close(fig)
    return paths


def analysis_figures(analysis, out: Path) -> list[Path]:
    """Every figure of an analysis into ``out``; returns the PNG paths. An untwisted run's
    twist, gamma and H are plotted as 0 (:func:`yarnmd.analysis.shown_twist`). Fig. 1(d) is
    drawn per separation mode: fig1d_histories, and fig1d_histories_displacement beside it
    when force and displacement runs are analysed together."""
    import pandas as pd

    from .analysis import shown_twist

    made = []
    by_mode = {mode: [r for r in analysis.rows if r["separation"] == mode] for mode in ("force", "displacement")}
    by_mode = {mode: rows for mode, rows in by_mode.items() if rows}
    for k, (mode, rows) in enumerate(by_mode.items()):
        made += save(plot_histories(rows), out / ("fig1d_histories" if k == 0 else f"fig1d_histories_{mode}"))[:1]
    shown = shown_twist(analysis.table)
    made += save(plot_peak_against_twist(shown), out / "fig1e_peak_vs_twist")[:1]
    table = shown[shown["fibres"] == "continuous"]
    if len(table):
        made += save(plot_against_gamma_squared(table), out / "fig2a_ln_vs_gamma2")[:1]
        if table["L_over_R_nominal"].round(6).nunique() > 1:  # runs built at different L/R
            made += save(plot_against_length(table), out / "fig2b_ln_vs_L_over_R")[:1]
        made += save(plot_collapse(table, analysis.fit), out / "fig2c_collapse")[:1]
    staple = shown[shown["fibres"] == "staple"]
    if len(staple):
        made += save(plot_staple(staple), out / "eq7b_staple")[:1]
    most = max(analysis.rows, key=lambda r: abs(r["theta"]))
    made += save(plot_yarn(*most["_positions"]), out / "fig2g_yarn")[:1]
    exps = [r["_exponents"].assign(run=r["run"], mu_m=r["mu_m"]) for r in analysis.rows
            if "_exponents" in r and shown_twist(r)["theta"] > 0]
    if exps:
        made += save(plot_tension_exponents(pd.concat(exps, ignore_index=True)), out / "eq5_tension_exponents")[:1]
    return made


# ---------------------------------------------------------------------------------------
# measured traction tests (yarnmd.experiments): open symbols, one marker per series

def _series(table):
    markers = "vDs^o<>ph*"
    for i, (name, rows) in enumerate(table.groupby("series", sort=False)):
        yield name, rows, markers[i % len(markers)], f"C{i % 10}"


def plot_traction_curves(experiments, series: str, ax=None):
    """Force against displacement for the tests of one series, T_M (o) and T_r (x) marked (fig. 1d)."""
    ax = _axes(ax)
    rows = experiments.table[experiments.table["series"] == series].sort_values("twist_turns")
    for k, (_, r) in enumerate(rows.iterrows()):
        c = experiments.curves[(r["series"], r["test"])]
        x = (c.displacement - c.displacement[0]) * 1e3
        line, = ax.plot(x, c.force, lw=0.6, label=f"{r['twist_turns']:g} turns")
        ax.plot(r["displacement_at_peak"] * 1e3, r["T_M"], "o", ms=3, mfc="none", color=line.get_color())
        if np.isfinite(r["T_r"]):
            ax.plot(r["displacement_at_rupture"] * 1e3, r["T_r"], "x", ms=4, color=line.get_color())
    ax.set_xlabel("displacement (mm)")
    ax.set_ylabel("traction force (N)")
    ax.set_title(f"{series}: o $T_M$, x $T_r$", fontsize=7)
    _legend(ax)
    return ax


def plot_measured_peak_against_twist(table, ax=None):
    """T_M against the twist in turns per series, T_r of the broken tests dashed (fig. 1e)."""
    ax = _axes(ax)
    for name, rows, m, colour in _series(table):
        rows = rows.sort_values("twist_turns")
        ax.errorbar(rows["twist_turns"], rows["T_M"], yerr=rows["T_M_error"], fmt=m + ":", ms=3.5, mfc="none",
                    color=colour, lw=0.8, label=name)
        broken = rows["T_r"].dropna()
        if len(broken):
            ax.axhline(float(broken.median()), ls="--", lw=0.8, color=colour)
    ax.set_yscale("log")
    ax.set_xlabel("twist $\\theta/2\\pi$ (turns)")
    ax.set_ylabel("$T_M$ (N); dashed: $T_r$")
    _legend(ax)
    return ax


def _fit_lines(ax, fits, law, x_max, colours):
    for f in fits:
        if f.law == law and f.series in colours and np.isfinite(f.slope):
            xs = np.array([0.0, x_max])
            ax.plot(xs, f.slope * xs, "-", lw=0.8, color=colours[f.series])


def plot_measured_against_gamma_squared(experiments, ax=None):
    """ln(T_M/T_0) against gamma^2, with each series' fit through the origin (fig. 2a)."""
    ax = _axes(ax)
    table = experiments.table
    colours = {}
    for name, rows, m, colour in _series(table[table["T0"].notna()]):
        colours[name] = colour
        fit = rows[rows["in_fit"] | (rows["twist_turns"] == 0)]
        ax.plot(fit["gamma"] ** 2, fit["ln_T_M_over_T0"], m, ms=3.5, mfc="none", color=colour, label=name)
        out = rows[rows["capped_by_rupture"]]
        ax.plot(out["gamma"] ** 2, out["ln_T_M_over_T0"], "x", ms=4, color=colour)
    _fit_lines(ax, experiments.fits, "fig2a", float((table["gamma"] ** 2).max()) * 1.05, colours)
    ax.set_xlabel("$\\gamma^2 = (R\\theta/L)^2$")
    ax.set_title("x: broken at the peak, not fitted", fontsize=7)
    ax.set_ylabel("$\\ln(T_M/T_0)$")
    _legend(ax)
    return ax


def plot_measured_against_length(experiments, ax=None):
    """ln(T_M/T_0)/gamma^2 against L/R for the series at one twist and several L, with each
    one's fit through the origin (fig. 2b)."""
    ax = _axes(ax)
    table = experiments.table
    colours = {}
    twisted = table[table["in_fit"]]
    in_l = {f.series for f in experiments.fits if f.law == "fig2b"}
    if in_l:  # as the paper's fig. 2(b): the series at one twist and several L
        twisted = twisted[twisted["series"].isin(in_l)]
    for name, rows, m, colour in _series(twisted):
        colours[name] = colour
        ax.plot(rows["L_over_R"], rows["ln_T_M_over_T0"] / rows["gamma"] ** 2, m, ms=3.5, mfc="none",
                color=colour, label=name)
    _fit_lines(ax, experiments.fits, "fig2b", float(twisted["L_over_R"].max()) * 1.05 if len(twisted) else 1.0,
               colours)
    ax.set_xlabel("$L/R$")
    ax.set_ylabel("$\\ln(T_M/T_0)/\\gamma^2$")
    _legend(ax)
    return ax


def plot_measured_collapse(experiments, simulations=None, ax=None):
    """ln(T_M/T_0) against H: the tests open, each series at its own mu/mu_m; yarnmd runs
    filled (``yarnmd analyze`` results, mu = 1.13 mu_m); eq. 2 dashed, eq. 6b plain (fig. 2c)."""
    ax = _axes(ax, size=(4.2, 3.0))
    table = experiments.table
    h_max = 1.0
    for name, rows, m, colour in _series(table[table["mu_m"].notna() & table["T0"].notna()]):
        ratio, source = experiments.mu_over_mu_m(name)
        H = ratio * rows["mu_m"] * rows["theta"] ** 2 * rows["R"] / rows["L"]
        fit = rows["in_fit"] | (rows["twist_turns"] == 0)
        ax.plot(H[fit], rows["ln_T_M_over_T0"][fit], m, ms=3.5, mfc="none", color=colour,
                label=f"{name}: $\\mu$ = {ratio:.2f} $\\mu_m$ ({source})")
        ax.plot(H[~fit], rows["ln_T_M_over_T0"][~fit], "x", ms=4, color=colour)
        h_max = max(h_max, float(H.max()))
    if simulations is not None and len(simulations):
        for k, ((mu, n), rows) in enumerate(simulations.groupby(["mu_m", "N"])):
            ax.plot(rows["H"], rows["ln_T_M_over_T0"], "o^svDp*h<>"[k % 10], ms=3.5, color=f"C{(k + 5) % 10}",
                    mec="k", mew=0.3,
                    label=f"yarnmd: $\\mu_m$ = {mu:g}, N = {n} ($\\mu$ = 1.13 $\\mu_m$)")
            h_max = max(h_max, float(rows["H"].max()))
    h = np.linspace(0, h_max * 1.05, 200)
    ax.plot(h, np.log(model.amplification_eq2(h)), "k--", lw=1, label="eq. 2: 0.75 $\\mathcal{H}$")
    ax.plot(h, np.log(model.amplification_continuous(h)), "k-", lw=1, label="eq. 6b")
    ax.set_xlabel("$\\mathcal{H} = \\mu\\theta^2 R/L$; x: broken at the peak")
    ax.set_ylabel("$\\ln(T_M/T_0)$")
    _legend(ax)
    return ax


def experiment_figures(experiments, out: Path, simulations=None) -> list[Path]:
    """Figs. 1(d) (one per series), 1(e), 2(a), 2(b) and 2(c) of measured tests into ``out``."""
    import re

    made = []
    for name in experiments.table["series"].unique():
        slug = re.sub(r"[^A-Za-z0-9]+", "_", name).strip("_")
        made += save(plot_traction_curves(experiments, name), out / f"fig1d_{slug}")[:1]
    made += save(plot_measured_peak_against_twist(experiments.table), out / "fig1e_peak_vs_twist")[:1]
    laws = {f.law for f in experiments.fits}
    if "fig2a" in laws:
        made += save(plot_measured_against_gamma_squared(experiments), out / "fig2a_ln_vs_gamma2")[:1]
    if "fig2b" in laws:
        made += save(plot_measured_against_length(experiments), out / "fig2b_g_vs_L_over_R")[:1]
    made += save(plot_measured_collapse(experiments, simulations), out / "fig2c_collapse")[:1]
    return made
