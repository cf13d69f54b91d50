"""What ``yarnmd analyze`` and ``yarnmd experiment`` write: the tables, the fits, the figures
and a one-page Markdown report with the verdict.

The report depends on the analyses (:mod:`yarnmd.analysis`, :mod:`yarnmd.experiments`) and
not the other way round: they compute, this module writes.

    a = Analysis(["runs/*"]).compute()
    write_analysis(a, "analysis")      # results.csv, fit.json, figures, report.md
"""

from __future__ import annotations

import os
from pathlib import Path

from .analysis import PAPER_ALPHA, NothingAnalysed, shown_twist
from .experiments import PAPER_MU_OVER_MU_M_LABORATORY, read_simulations
from .files import atomic_write_json, atomic_write_text

COLUMNS = [("run", "run", "{}"), ("N", "N", "{}"), ("mu_m", "mu_m", "{:g}"), ("L_over_R", "L/R", "{:.3g}"),
           ("theta_turns", "theta (turns)", "{:.3g}"), ("theta_spread", "spread (rad)", "{:.2g}"),
           ("gamma", "gamma", "{:.3g}"), ("H", "H", "{:.3g}"), ("T_M_over_T0", "T_M/T_0", "{:.4g}"),
           ("ln_T_M_over_T0", "ln", "{:.3f}"), ("eq2_ln", "eq. 2 ln", "{:.3f}"), ("eq6b_ln", "eq. 6b ln", "{:.3f}"),
           ("eq7b_ln", "eq. 7b ln", "{:.3f}"),
           ("mu_eq5", "mu (eq. 5)", "{:.3g}"), ("mu_eq5_sliding", "mu (eq. 5, sliding half)", "{:.3g}"),
           ("slip_r_correlation", "corr(r, slip)", "{:.2f}")]


def markdown_table(table) -> str:
    # a column no run has a value in (eq. 7b for brushes, eqs. 2 and 6b for staple yarns) is left out
    cols = [c for c in COLUMNS if c[0] in table.columns and table[c[0]].notna().any()]
    lines = ["| " + " | ".join(c[1] for c in cols) + " |", "|" + "---|" * len(cols)]
    for _, row in table.iterrows():
        cells = []
        for key, _, fmt in cols:
            value = row[key]
            cells.append(Path(value).name if key == "run" else fmt.format(value))
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


def summary_lines(analysis, folder: Path | None = None) -> list[str]:
    """The lines the CLI prints and the report opens with (the report, in ``folder``, names the
    skipped runs by their paths relative to it)."""
    fit = analysis.fit
    lines = []
    if fit is not None:
        lines.append(f"verdict: {fit.verdict}")
        lines.append(f"residuals of ln(T_M/T_0): rms {fit.rms_eq2:.3f} against eq. 2, "
                     f"{fit.rms_eq6b:.3f} against eq. 6b")
    staple = analysis.table[analysis.table["fibres"] == "staple"] if analysis.rows else []
    if len(staple):
        residual = staple["ln_T_M_over_T0"] - staple["eq7b_ln"]
        lines.append(f"staple yarns ({len(staple)} runs): ln(T_M / N t_0) - ln A(H) of eq. 7b: rms "
                     f"{float((residual ** 2).mean() ** 0.5):.3f}, from {residual.min():+.3f} to {residual.max():+.3f}")
    for run, why in analysis.skipped:
        lines.append(f"skipped {run if folder is None else relative_to_folder(run, folder)}: {why}")
    return lines


def relative_to_folder(run: str | Path, out: Path) -> str:
    """``run`` as a path relative to the folder ``out`` (as ``../runs/points/x``), so that an
    analysis written into a repository names its runs the same on every clone."""
    return os.path.relpath(Path(run).absolute(), out.absolute())


def write_analysis(analysis, out: str | Path, figures: bool = True) -> Path:
    """results.csv, fit.json, the figures and report.md of ``analysis`` (an
    :class:`yarnmd.analysis.Analysis` after ``compute()``) into the folder ``out``; returns the
    report's path. results.csv and fit.json name each run by its path relative to ``out``.
    Raises :class:`yarnmd.analysis.NothingAnalysed`, writing nothing, when no
    run was analysed, so a bad pattern does not overwrite a good analysis."""
    if not analysis.rows:
        raise NothingAnalysed(analysis.skipped)
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    table = analysis.table.assign(run=[relative_to_folder(run, out) for run in analysis.table["run"]])
    atomic_write_text(out / "results.csv", table.to_csv(index=False, float_format="%.6g"))
    atomic_write_json(out / "fit.json", {"fit": analysis.fit.as_dict() if analysis.fit else None,
                                         "skipped": [{"run": relative_to_folder(r, out), "reason": why}
                                                     for r, why in analysis.skipped]})
    made = []
    if figures:
        from . import plots

        made = plots.analysis_figures(analysis, out)
    return write_report(analysis, out, made)


def write_report(analysis, out: Path, figures: list[Path]) -> Path:
    """report.md of ``analysis`` into ``out``, linking the PNG ``figures``; returns its path."""
    parts = ["# yarnmd analysis", ""]
    parts += [f"- {line}" for line in summary_lines(analysis, out)] + [""]
    fit = analysis.fit
    if analysis.rows:
        parts += ["## Runs", "", markdown_table(shown_twist(analysis.table)), "",
                  "theta is measured from the bead positions after the twist (median over fibres; spread: half "
                  "the interquartile range); H = mu theta^2 R / L with mu = 1.13 mu_m; mu (eq. 5) is the median "
                  "over fibres of |d ln t / dz| / (r / p^2) from the bond tensions at t_M. For a staple yarn, L is "
                  "the fibre length Lf (so H = mu R Lf / p^2), theta the twist over one fibre length and "
                  "T_0 = N t_0 (eq. 7b).", ""]
    if fit is not None:
        parts += ["## Fit", "",
                  f"ln(T_M/T_0) = alpha mu_m theta^2 R / L through the origin over {fit.n_runs} runs "
                  f"({fit.n_twisted} twisted): alpha = {fit.alpha:.4f} +- {fit.stderr:.4f} (standard error), "
                  f"{fit.ratio_to_paper:.1%} of the paper's 0.75 x 1.13 = {PAPER_ALPHA:.4f}. It agrees only when "
                  f"{PAPER_ALPHA:.4f} lies "
                  "within two standard errors and alpha within 15 % of it.", ""]
    if figures:
        parts += ["## Figures", ""]
        parts += [f"![{p.stem}]({p.name})" for p in figures] + [""]
        parts += ["Each figure is also saved as PDF beside its PNG.", ""]
    path = out / "report.md"
    atomic_write_text(path, "\n".join(parts))
    return path


# ---------------------------------------------------------------------------------------
# measured traction tests (yarnmd.experiments)

EXPERIMENT_COLUMNS = [("series", "series", "{}"), ("test", "test", "{}"), ("twist_turns", "turns", "{:g}"),
                      ("L_over_R", "L/R", "{:.3g}"), ("gamma", "gamma", "{:.3g}"), ("T_M", "T_M (N)", "{:.4g}"),
                      ("T_M_error", "+-", "{:.2g}"), ("T_r", "T_r (N)", "{:.4g}"), ("failure_mode", "failure", "{}"),
                      ("T0", "T_0 (N)", "{:.4g}"), ("ln_T_M_over_T0", "ln(T_M/T_0)", "{:.3f}"),
                      ("H_paper", "H (0.63 mu_m)", "{:.3g}"), ("in_fit", "fitted", "{}")]

LAWS = {"fig2a": "fig. 2(a): ln(T_M/T_0) = g gamma^2, g = 0.75 mu L/R",
        "fig2b": "fig. 2(b): ln(T_M/T_0)/gamma^2 = h L/R, h = 0.75 mu",
        "mu": "fig. 2(c): ln(T_M/T_0) = 0.75 (mu/mu_m) mu_m theta^2 R/L"}


def experiment_summary_lines(experiments) -> list[str]:
    """The lines ``yarnmd experiment`` prints and its report opens with."""
    t = experiments.table
    lines = [f"{len(t)} tests in {t['series'].nunique()} series; {int(t['in_fit'].sum())} twisted tests that "
             f"failed by sliding are fitted, {int(t['capped_by_rupture'].sum())} broke at their peak (left out)"]
    for name, rows in t.groupby("series", sort=False):
        lines.append(f"{name}: T_0 = {rows['T0'].iloc[0]:.4g} N ({rows['T0_source'].iloc[0]})")
    fit = experiments.fit
    if fit is not None:
        lines.append(f"mu/mu_m = {fit.slope:.3f} +- {fit.stderr:.3f} from {fit.n} tests"
                     f"{' over all series' if fit.series == 'all' else ''} (the paper's laboratory yarns: "
                     f"{PAPER_MU_OVER_MU_M_LABORATORY}; its simulations: 1.13)")
    else:
        lines.append("mu/mu_m: no fit (no series with friction given and two twisted tests)")
    return lines


def write_experiments(experiments, out: str | Path, figures: bool = True, simulations=()) -> Path:
    """results.csv, fits.json, the figures and report.md of ``experiments`` (an
    :class:`yarnmd.experiments.Experiments` after ``compute()``) into the folder ``out``; returns
    the report's path. ``simulations``: folders written by ``yarnmd analyze`` (their
    results.csv) to set beside the tests on fig. 2(c)."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    atomic_write_text(out / "results.csv", experiments.table.to_csv(index=False, float_format="%.6g"))
    atomic_write_json(out / "fits.json", {"fits": [f.as_dict() for f in experiments.fits],
                                          "paper_mu_over_mu_m": PAPER_MU_OVER_MU_M_LABORATORY})
    made = []
    if figures:
        from . import plots

        made = plots.experiment_figures(experiments, out, read_simulations(simulations))
    return write_experiment_report(experiments, out, made)


def write_experiment_report(experiments, out: Path, figures: list[Path]) -> Path:
    """report.md of ``experiments`` into ``out``, linking the PNG ``figures``; returns its path."""
    t = experiments.table
    cols = [c for c in EXPERIMENT_COLUMNS if c[0] in t.columns]
    rows = ["| " + " | ".join(c[1] for c in cols) + " |", "|" + "---|" * len(cols)]
    for _, r in t.iterrows():
        rows.append("| " + " | ".join("" if isinstance(r[k], float) and r[k] != r[k] else fmt.format(r[k])
                                      for k, _, fmt in cols) + " |")
    fits = ["| law | series | slope | +- | tests | mu/mu_m | +- |", "|---|---|---|---|---|---|---|"]
    for f in experiments.fits:
        fits.append(f"| {f.law} | {f.series} | {f.slope:.4g} | {f.stderr:.2g} | {f.n} | "
                    f"{f.mu_over_mu_m:.3f} | {f.mu_over_mu_m_stderr:.3f} |")
    smoothing = sorted(set(t["smoothing"]))
    parts = ["# yarnmd experiment report", "", f"Manifest: `{experiments.manifest}`", ""]
    parts += [f"- {line}" for line in experiment_summary_lines(experiments)] + [""]
    parts += ["## Tests", "", "\n".join(rows), "",
              f"T_M: the vertex of a parabola fitted to the raw points where the force's running mean over "
              f"{', '.join(map(str, smoothing))} samples is within 2 % of its maximum, +- its standard error "
              "(peak = \"running_mean\": the largest running mean; peak = \"max\": the largest sample). T_r: the "
              "force just before the first fall of "
              "the running mean by more than rupture_drop T_M; a test that broke while at its peak has T_M = T_r "
              "and is not fitted. H (0.63 mu_m) uses the paper's laboratory mu.", "",
              "## Files", "", *[f"- {note}" for note in experiments.notes], "",
              "## Fits", "", "Through the origin, over the fitted tests, with standard errors.", "",
              *[f"- {v}" for v in LAWS.values()], "", "\n".join(fits), ""]
    if figures:
        parts += ["## Figures", ""] + [f"![{p.stem}]({p.name})" for p in figures] + [""]
        parts += ["Each figure is also saved as PDF beside its PNG.", ""]
    path = out / "report.md"
    atomic_write_text(path, "\n".join(parts))
    return path
