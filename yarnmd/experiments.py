"""``yarnmd experiment``: measured traction tests beside the simulations (the paper's figs. 1d-2c).

No LAMMPS here. A manifest (TOML, :mod:`yarnmd.manifest`) lists the tests; each is one
tester export read by :func:`yarnmd.curves.read_curve`, whose force may hold no isolated
spike (:func:`refuse_spikes`). From each curve (:func:`yarnmd.peaks.find_peak`):

- **T_M**, the peak: the force is smoothed by a centred running mean over ``smoothing``
  samples only to find where the peak is; T_M is then the vertex of a parabola fitted by
  least squares to the raw points where that running mean lies within 2 % of its maximum
  (or 3 noise errors, if wider), and its error is the vertex's standard error from the
  fit. ``peak = "running_mean"`` takes the largest running mean instead (as ``yarnmd
  analyze`` does on a simulated curve; its error sigma / sqrt(smoothing) leaves out the
  upward bias of the largest of many noisy means); ``peak = "max"`` takes the largest
  sample (docs/experiments.md gives each rule's measured bias).
- **T_r**, a rupture (the paper's point C): the first fall of the running mean by more
  than ``rupture_drop`` T_M within ``smoothing`` samples, far faster than the slow decay of
  a sliding yarn. T_r is the force just before the fall (a straight line fitted to the
  ``smoothing`` raw points before it); the failure mode is then "breaking", else
  "sliding". When the yarn broke while the force was still at its peak, T_M is T_r
  (``capped_by_rupture``): such a T_M is a rupture force, not a friction peak, and stays
  out of the fits.
- **T_0** per series, the traction force at vanishing twist, as the paper defines it: the
  mean T_M of the series' zero-twist tests, or the manifest's ``T0_N``; without either,
  the intercept of ln T_M against theta^2 R / L over the series' tests, and the table says
  so in ``T0_source``.

The fits are through the origin, over the twisted tests that failed by sliding, with
standard errors that add to the residuals' (:func:`yarnmd.fits.slope_through_origin`)
the error of each series' T_0, which moves all its ln(T_M/T_0) alike:

- fig. 2(a): ln(T_M/T_0) = g gamma^2 per series at one L/R, so g = 0.75 mu L / R;
- fig. 2(b): ln(T_M/T_0) / gamma^2 = h L/R per series at one twist, so h = 0.75 mu;
- fig. 2(c): ln(T_M/T_0) = 0.75 (mu/mu_m) mu_m theta^2 R / L, per series with mu_m known
  and over all of them; the paper found mu/mu_m = 0.63 for its laboratory yarns.

    e = Experiments("tests.toml").compute()
    e.table          # pandas DataFrame, one row per test
    e.fit            # the mu/mu_m fit over all series
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd

from . import model
from .curves import Curve, CurveError, read_curve
from .fits import slope_through_origin
from .manifest import FIELDS, ManifestError, TractionTest, read_manifest  # noqa: F401 (the manifest's API)
from .peaks import Peak, find_peak, isolated_spikes, line_fit, running_mean  # noqa: F401 (the peak's API)

#: mu = 0.63 mu_m for the paper's laboratory yarns (after eq. 2).
PAPER_MU_OVER_MU_M_LABORATORY = 0.63

# ---------------------------------------------------------------------------------------
# the fits

@dataclass(frozen=True)
class LawFit:
    """A slope through the origin: y = slope x over n tests, with its standard error."""

    series: str
    law: str       # "fig2a", "fig2b" or "mu"
    slope: float
    stderr: float
    n: int
    mu_over_mu_m: float = float("nan")        # what the slope says of mu / mu_m, where mu_m is known
    mu_over_mu_m_stderr: float = float("nan")

    def as_dict(self) -> dict:
        return dict(self.__dict__)


def _slope_fit(rows: pd.DataFrame, x, y, weight=None) -> tuple[float, float, int]:
    """y = slope x through the origin over ``rows``, where y = weight (ln T_M - ln T_0): the
    error adds, to the residuals', each series' T_0 error, which moves all its y alike."""
    x, y = np.asarray(x, float), np.asarray(y, float)
    c = np.ones_like(x) if weight is None else np.asarray(weight, float)
    slope, stderr, n = slope_through_origin(x, y)
    sxx = float(np.sum(x * x))
    var = stderr ** 2 if math.isfinite(stderr) else 0.0
    series = rows["series"].to_numpy()
    ln_t0_error = (rows["T0_error"] / rows["T0"]).to_numpy(float)
    for name in dict.fromkeys(series):
        sel = series == name
        var += (float(np.sum(x[sel] * c[sel])) / sxx * ln_t0_error[sel][0]) ** 2
    return slope, math.sqrt(var) if n >= 2 else float("nan"), n


def _fits(table: pd.DataFrame) -> list[LawFit]:
    fits = []
    used = table[table["in_fit"]]
    for sname, rows in used.groupby("series", sort=False):
        mu_m = rows["mu_m"].iloc[0]
        # fig. 2(a): at the series' most common L/R, ln(T_M/T_0) against gamma^2
        lr = rows["L_over_R"].round(6)
        at = rows[lr == lr.mode().iloc[0]]
        if at["twist_turns"].nunique() >= 2:
            g, se, n = _slope_fit(at, at["gamma"] ** 2, at["ln_T_M_over_T0"])
            r_over_l = 1.0 / at["L_over_R"].iloc[0]
            mu = g * r_over_l / model.EQ2_SLOPE
            fits.append(LawFit(sname, "fig2a", g, se, n, mu / mu_m if mu_m else float("nan"),
                               se * r_over_l / model.EQ2_SLOPE / mu_m if mu_m else float("nan")))
        # fig. 2(b): at the series' most common twist, ln(T_M/T_0) / gamma^2 against L/R
        tw = rows["twist_turns"].round(6)
        at = rows[tw == tw.mode().iloc[0]]
        if at["L_over_R"].round(6).nunique() >= 2:
            h, se, n = _slope_fit(at, at["L_over_R"], at["ln_T_M_over_T0"] / at["gamma"] ** 2,
                                  weight=1.0 / at["gamma"] ** 2)
            fits.append(LawFit(sname, "fig2b", h, se, n, h / model.EQ2_SLOPE / mu_m if mu_m else float("nan"),
                               se / model.EQ2_SLOPE / mu_m if mu_m else float("nan")))
    known = used[used["mu_m"].notna() & (used["mu_m"] > 0)]
    groups = list(known.groupby("series", sort=False))
    if len(groups) > 1:
        groups.append(("all", known))
    for sname, rows in groups:
        if len(rows) >= 2:
            x = model.EQ2_SLOPE * rows["mu_m"] * rows["theta"] ** 2 * rows["R"] / rows["L"]
            k, se, n = _slope_fit(rows, x, rows["ln_T_M_over_T0"])
            fits.append(LawFit(sname, "mu", k, se, n, k, se))
    return fits


# ---------------------------------------------------------------------------------------
# the set of tests

@dataclass
class Experiments:
    """The analysis of a manifest's tests. ``compute()`` returns self; results after it."""

    manifest: str | Path
    tests: list = field(default_factory=list, init=False)
    curves: dict = field(default_factory=dict, init=False)
    notes: list = field(default_factory=list, init=False)  # per file: the columns chosen, what was changed
    _table: pd.DataFrame | None = field(default=None, init=False)
    _fits: list = field(default_factory=list, init=False)

    def compute(self) -> "Experiments":
        self.tests = read_manifest(self.manifest)
        errors, rows = [], []
        for t in self.tests:
            try:
                v = t.values
                curve = read_curve(t.path, v["displacement_column"], v["force_column"], v["displacement_unit"],
                                   v["force_unit"], v["specimen"])
                refuse_spikes(curve)
            except CurveError as exc:
                errors.append(str(exc))
                continue
            self.notes += curve.notes
            self.curves[(t.series, t.name)] = curve
            rows.append(self._row(t, curve))
        if errors:  # every bad file at once, one line each
            raise CurveError("\n".join(errors))
        table = pd.DataFrame(rows)
        self._table = _with_reference_tension(table)
        self._fits = _fits(self._table)
        return self

    @staticmethod
    def _row(t: TractionTest, curve: Curve) -> dict:
        v = t.values
        p = find_peak(curve.displacement, curve.force, v["smoothing"], v["rupture_drop"], v["peak"])
        R, L, theta = t.radius, t.length, t.twist_angle
        mu_m = v["friction"] if v["friction"] is not None else float("nan")
        return {"series": t.series, "test": t.name, "file": str(t.path), "fibre": v["fibre"], "N": v["n_fibres"],
                "d": v["fibre_diameter_mm"] * 1e-3 if v["fibre_diameter_mm"] else float("nan"), "R": R, "L": L,
                "L_over_R": L / R, "twist_turns": v["twist_turns"], "theta": theta,
                "gamma": model.twist_rate(theta, R, L), "mu_m": mu_m,
                "speed": v["speed_mm_per_min"] * 1e-3 / 60 if v["speed_mm_per_min"] else float("nan"),
                "T_M": p.T_M, "T_M_error": p.T_M_error, "displacement_at_peak": p.displacement_at_peak,
                "T_r": p.T_r, "T_r_error": p.T_r_error, "displacement_at_rupture": p.displacement_at_rupture,
                "failure_mode": p.failure_mode, "capped_by_rupture": p.capped_by_rupture, "peak_method": p.method,
                "smoothing": v["smoothing"], "noise": p.noise, "T0_given": v["T0_N"] or float("nan")}

    def _need(self):
        if self._table is None:
            raise RuntimeError("Experiments.compute() has not been called")

    @property
    def table(self) -> pd.DataFrame:
        """One row per test."""
        self._need()
        return self._table

    @property
    def fits(self) -> list[LawFit]:
        """Every fit: fig. 2(a) and 2(b) per series, mu/mu_m per series and over all."""
        self._need()
        return self._fits

    @property
    def fit(self) -> LawFit | None:
        """The mu/mu_m fit over all series with mu_m known (or the one series' fit)."""
        mus = [f for f in self.fits if f.law == "mu"]
        return next((f for f in mus if f.series == "all"), mus[0] if mus else None)

    def mu_over_mu_m(self, series: str) -> tuple[float, str]:
        """The mu/mu_m that places ``series`` on fig. 2(c), and where it comes from: the
        series' own fit, else the fit over all, else the paper's 0.63."""
        for name in (series, "all"):
            f = next((f for f in self.fits if f.law == "mu" and f.series == name), None)
            if f is not None and math.isfinite(f.slope):
                return f.slope, "fitted" if name == series else "fitted over all series"
        return PAPER_MU_OVER_MU_M_LABORATORY, "the paper's"

    def json_records(self) -> list[dict]:
        return self.table.to_dict(orient="records")

    def simulation_overrides(self, test: str, match: str = "friction") -> list[str]:
        """yarnmd config overrides (``section.key=value``) for the same test in simulation."""
        return simulation_overrides(self._find(test), self, match)

    def _find(self, name: str) -> TractionTest:
        self._need()
        hits = [t for t in self.tests if t.name == name or f"{t.series}/{t.name}" == name]
        if not hits:
            raise ManifestError(f"{Path(self.manifest).name}: no test {name!r}; its tests are "
                                + ", ".join(repr(t.name) for t in self.tests))
        if len(hits) > 1:
            raise ManifestError(f"{Path(self.manifest).name}: {name!r} names {len(hits)} tests; write SERIES/NAME")
        return hits[0]


def refuse_spikes(curve: Curve) -> None:
    """A CurveError naming the line of the first isolated spike of the force, if it has any
    (:func:`yarnmd.peaks.isolated_spikes`): one glitch of the tester can move T_M many times."""
    spikes = isolated_spikes(curve.force)
    if spikes.size:
        i = int(spikes[0])
        near = np.median(curve.force[max(0, i - 2):i + 3])
        line = f"line {curve.lines[i]}" if curve.lines is not None else f"sample {i + 1}"
        raise CurveError(f"{curve.path.name}: {line}: the force {curve.force[i]:.6g} N is an isolated spike (its "
                         f"neighbours are near {near:.4g} N; {spikes.size} such sample{'s' if spikes.size > 1 else ''}"
                         "); refused: delete the row, or check the tester's signal")


def _with_reference_tension(table: pd.DataFrame) -> pd.DataFrame:
    """T_0, its error and source, ln(T_M/T_0) and H for every test (see the module doc).

    T_0's error is what a fit must carry, for an error in T_0 shifts every ln(T_M/T_0) of
    its series alike: from several zero-twist tests, their standard error; from one, the
    series' test-to-test scatter (the residual spread of ln T_M about a line in
    theta^2 R / L), since one test cannot show its own; fitted, the intercept's error."""
    table = table.copy()
    table["T0"], table["T0_error"], table["T0_source"] = np.nan, np.nan, ""
    for sname, rows in table.groupby("series", sort=False):
        idx = rows.index
        sliding = rows[~rows["capped_by_rupture"]]
        zero = sliding[sliding["twist_turns"] == 0]
        x = (sliding["theta"] ** 2 * sliding["R"] / sliding["L"]).to_numpy(float)
        a, a_err, scatter = line_fit(x, np.log(sliding["T_M"].to_numpy(float)), at=0.0)
        if rows["T0_given"].notna().any():
            t0, err, src = float(rows["T0_given"].dropna().iloc[0]), 0.0, "given"
        elif len(zero) > 1:
            t0 = float(zero["T_M"].mean())
            err = float(zero["T_M"].std(ddof=1)) / math.sqrt(len(zero))
            src = f"zero-twist tests ({len(zero)}), +- their standard error"
        elif len(zero) == 1:
            t0 = float(zero["T_M"].iloc[0])
            if math.isfinite(scatter):
                err, src = t0 * scatter, f"zero-twist test (1), +- the series' scatter ({scatter:.1%})"
            else:
                err, src = float(zero["T_M_error"].iloc[0]), "zero-twist test (1), +- its peak's error only"
        elif math.isfinite(a):
            t0, err, src = math.exp(a), math.exp(a) * a_err, "fitted: intercept of ln T_M against theta^2 R / L " \
                                                              "(no zero-twist test)"
        else:
            t0, err, src = float("nan"), float("nan"), "none: no zero-twist test, and too few twists to fit one"
        table.loc[idx, "T0"], table.loc[idx, "T0_error"], table.loc[idx, "T0_source"] = t0, err, src
    table["T_M_over_T0"] = table["T_M"] / table["T0"]
    table["ln_T_M_over_T0"] = np.log(table["T_M_over_T0"])
    table["ln_error"] = np.hypot(table["T_M_error"] / table["T_M"], table["T0_error"] / table["T0"])
    table["in_fit"] = (~table["capped_by_rupture"]) & (table["twist_turns"] > 0) & table["T0"].notna()
    mu = PAPER_MU_OVER_MU_M_LABORATORY * table["mu_m"]
    table["H_paper"] = model.hercules_number(mu, table["theta"], table["R"], table["L"])
    table["eq2_ln"] = model.EQ2_SLOPE * table["H_paper"]
    return table


# ---------------------------------------------------------------------------------------
# simulations beside the tests

def read_simulations(folders) -> pd.DataFrame | None:
    """The results.csv tables of ``yarnmd analyze`` output folders, stacked (None if none)."""
    tables = []
    for folder in folders:
        path = Path(folder) / "results.csv" if Path(folder).is_dir() else Path(folder)
        if not path.exists():
            raise ManifestError(f"{folder}: no results.csv; give a folder written by yarnmd analyze")
        t = pd.read_csv(path)
        missing = [c for c in ("H", "ln_T_M_over_T0", "mu_m", "N") if c not in t.columns]
        if missing:
            raise ManifestError(f"{path}: column {missing[0]!r} is missing; is it a yarnmd analyze results.csv?")
        tables.append(t)
    return pd.concat(tables, ignore_index=True) if tables else None


#: The experiments' protocol in yarnmd: twisted by the clamps, pulled apart at constant grip speed.
EXPERIMENT_PROTOCOL = ["protocol.separation=\"displacement\"", "protocol.twist_control=\"clamps\""]


def simulation_overrides(test: TractionTest, experiments: Experiments | None = None,
                         match: str = "friction") -> list[str]:
    """The config of the same test in yarnmd, as ``section.key=value`` overrides.

    Kept: N, L/R, the twist in turns (so gamma), the packing fraction N (d/2)^2 / R^2 when
    d is known (within yarnmd's 0.9069), and either mu_m (``match="friction"``: the same
    fibres) or H (``match="hercules"``: mu_m scaled by (mu/mu_m of the test) / 1.13, so that
    the simulation sits at the test's H on fig. 2(c)). Not kept: the sizes in metres (yarnmd's
    fibre_diameter), the fibres' stiffness, density and bending, t_0 (yarnmd's prestrain), and
    the test speed: the grips move at yarnmd's quasi-static protocol.grip_speed.
    """
    if match not in ("friction", "hercules"):
        raise ManifestError(f"match = {match!r}: must be 'friction' (keep mu_m) or 'hercules' (keep H)")
    v = test.values
    n = v["n_fibres"]
    if n < 2 or n % 2:
        raise ManifestError(f"test {test.name!r}: n_fibres = {n}: a yarnmd yarn has two brushes of N/2 fibres, "
                            "so N must be even and >= 2")
    if v["friction"] is None:
        raise ManifestError(f"test {test.name!r}: friction (mu_m) is not given; a simulation needs it")
    mu_m = v["friction"]
    if match == "hercules":
        ratio = experiments.mu_over_mu_m(test.series)[0] if experiments is not None \
            else PAPER_MU_OVER_MU_M_LABORATORY
        mu_m = v["friction"] * ratio / model.MU_OVER_MU_M_SIMULATION
    out = [f"yarn.n_fibres={n}", f"yarn.length_over_radius={test.length / test.radius:.6g}",
           f"protocol.twist_turns={v['twist_turns']:.6g}", f"material.friction={mu_m:.6g}", *EXPERIMENT_PROTOCOL]
    if v["fibre_diameter_mm"]:
        phi = n * (v["fibre_diameter_mm"] / 2) ** 2 / v["radius_mm"] ** 2
        out.insert(1, f"yarn.packing_fraction={min(phi, 0.9069):.4g}")
    return out


def export_run_curve(run: str | Path, path: str | Path | None = None) -> tuple[Path, Path]:
    """Write a finished displacement-mode run's grip force against grip displacement as a
    tester's export (:func:`yarnmd.curves.write_curve`), and beside it a manifest that reads it
    back with the run's own peak rule (the largest running mean over
    :data:`yarnmd.measure.PEAK_WINDOW_CHUNKS` rows) and T_0. Returns (curve, manifest)."""
    from . import __version__
    from .run_output import SkipRun, json_object
    from .config import Config, read_toml
    from .curves import write_curve
    from .files import atomic_write_text, run_file
    from .measure import PEAK_WINDOW_CHUNKS

    run = Path(run)
    if not (run / "config.toml").exists():
        raise ManifestError(f"{run}: not a yarnmd run folder (no config.toml)")
    cfg = Config.from_dict(read_toml(run / "config.toml"))
    if cfg.protocol.separation != "displacement":
        raise ManifestError(f"{run}: protocol.separation = {cfg.protocol.separation!r}: only a 'displacement' run "
                            "has a force-displacement curve (a 'force' run raises the tension, not the grips)")
    try:
        result = json_object(run / "result.json") if (run / "result.json").exists() else {}
    except SkipRun as exc:
        raise ManifestError(f"{run}: {exc}") from None
    if result.get("status") != "done":
        raise ManifestError(f"{run}: the run is not finished (no result.json with status done)")
    history = pd.read_csv(run_file(run, "history_separate.csv"))
    path = Path(path) if path is not None else run / "traction_curve.csv"
    t0 = result["T_0"] if "T_0" in result else model.reference_tension(
        cfg.yarn.n_fibres, result["beads"]["stretching_tension"], staple=cfg.yarn.staple)
    header = [f'"Specimen label","yarnmd run {run.name}"', f'"Software","yarnmd {__version__}"',
              f'"Grip speed","{cfg.protocol.grip_speed:g}","c"', f'"T_0","{t0:.7g}","N"', ""]
    write_curve(path, history["displacement"], history["T"], header=header,
                time=history["time"] - history["time"].iloc[0])
    g = (result.get("geometry") or {})
    radius = result.get("R") or g.get("radius_m") or cfg.yarn.radius
    length = result.get("L") or g.get("length_m") or cfg.yarn.yarn_length
    turns = result.get("theta_turns", cfg.protocol.twist_turns)
    manifest = path.with_suffix(".toml")
    atomic_write_text(manifest, "\n".join([
        f"# The force-displacement curve of yarnmd run {run}, as a tester would export it.",
        f"# peak = running_mean over {PEAK_WINDOW_CHUNKS} rows is yarnmd analyze's own peak rule (2 L/c).",
        "[[series]]", f'name = "yarnmd {run.name}"', 'fibre = "simulated"', f"n_fibres = {cfg.yarn.n_fibres}",
        f"fibre_diameter_mm = {cfg.yarn.fibre_diameter * 1e3:.7g}", f"radius_mm = {radius * 1e3:.7g}",
        f"length_mm = {length * 1e3:.7g}", f"friction = {cfg.material.friction:g}", f"T0_N = {t0:.7g}",
        'displacement_column = "Extension"', 'force_column = "Load"', 'peak = "running_mean"',
        f"smoothing = {PEAK_WINDOW_CHUNKS}",
        f'tests = [{{file = "{path.name}", twist_turns = {turns:.6g}}}]', ""]))
    return path, manifest
