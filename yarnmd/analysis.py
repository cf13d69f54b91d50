"""``yarnmd analyze``: from run folders to T_M against H, checked against the paper.

No LAMMPS here. For each run folder:

- ``result.json`` says whether the run is done (partial and failed runs are listed with
  the reason and skipped);
- the twist theta (per fibre, median and spread), the radius R, gamma and H are
  recomputed from the positions in ``twist_end.lammpstrj`` (read with MDAnalysis), and
  again at t_M from ``separate_end.lammpstrj``;
- t_0 and t_M come from ``history_separate.csv`` (read with pandas): in force mode t_M is
  the applied tension when the brushes separated, in displacement mode T_M is the peak
  of the grip force averaged over 2 L/c (:func:`yarnmd.measure.peak_tension`), for a
  staple yarn the tension across the separation plane;
- the tension profile along each fibre comes from ``separate_end_bonds.dump`` (see
  :mod:`yarnmd.tension`);
- every file is checked before it is used (:mod:`yarnmd.run_output`: whole lines, finite
  numbers, the types yarnmd writes), and T_M/T_0 from the history against result.json's
  to T_M_AGREEMENT, so a damaged or edited file skips the run with one line, never a wrong row.

Across runs, :func:`fit_twist_law` fits ln(T_M/T_0) = alpha mu_m theta^2 R / L through the
origin and compares alpha with the paper's simulation value 0.75 x 1.13 = 0.85.

    a = Analysis(["runs/*"]).compute()
    a.table            # pandas DataFrame, one row per run
    a.fit.verdict      # one line
"""

from __future__ import annotations

import glob
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd

from . import model
from .build import config_hash
from .config import Config, read_toml
from .errors import YarnmdError
from .files import run_file
from .fits import slope_through_origin
from .measure import PEAK_WINDOW_CHUNKS, largest_running_mean, measure_twist, slips_from_displacements
from .run_output import SkipRun, check_dump, check_result, json_object, read_history, read_positions

#: The paper's collapse coefficient for its simulations, ln(T_M/T_0) = 0.75 H with
#: mu = 1.13 mu_m, written as alpha in ln(T_M/T_0) = alpha mu_m theta^2 R / L.
PAPER_ALPHA = model.EQ2_SLOPE * model.MU_OVER_MU_M_SIMULATION
#: Runs with mu_m theta^2 R / L below this count as untwisted in the fit's run count.
TWISTED = 0.05

#: The keys ``yarnmd analyze --json`` prints for every run, at least.
JSON_KEYS = ["run", "N", "L", "R", "mu_m", "theta", "gamma", "H", "t0", "t_M", "T_M_over_T0"]


#: A measured |theta| below this (rad) is shown and plotted as 0, and so are gamma and H.
#: On the 34 committed untwisted runs the measurement gives at most 6.1e-16 rad, the roundoff
#: of the azimuth fit in double precision; this is a million times that, and 10^8 times below
#: tension.UNTWISTED. The tables keep the measured value.
ZERO_TWIST = 1e-9
#: The columns :func:`shown_twist` sets to 0 on an untwisted run.
TWIST_COLUMNS = ("theta", "theta_spread", "theta_turns", "theta_at_t_M", "gamma", "H", "H_mu_m")
#: The largest relative difference allowed between T_M/T_0 recomputed from
#: history_separate.csv and the one in result.json: the history is written to 10 significant
#: digits, and the 300 committed runs agree to 4.7e-10 at most.
T_M_AGREEMENT = 1e-9
#: The columns analyze reads from history_separate.csv, by separation mode.
HISTORY_COLUMNS = {"force": ("time", "t", "t_over_t0"), "displacement": ("time", "displacement", "T", "T_over_T0")}


class NothingAnalysed(YarnmdError):
    """No run could be analysed, so nothing is written; ``skipped``: (run, reason) pairs."""

    def __init__(self, skipped):
        self.skipped = list(skipped)
        super().__init__(f"analyze: nothing analysed ({len(self.skipped)} folder(s) skipped); nothing written")


def shown_twist(values):
    """``values`` (the results table, one of its rows, or a result.json) as shown and plotted:
    a copy with the twist and what follows from it (TWIST_COLUMNS) set to 0 where the measured
    |theta| is below ZERO_TWIST, the numerical noise of an untwisted yarn."""
    if isinstance(values, pd.DataFrame):
        out = values.copy()
        if "theta" in out:
            untwisted = out["theta"].abs() < ZERO_TWIST
            for col in TWIST_COLUMNS:
                if col in out:
                    out.loc[untwisted, col] = 0.0
        return out
    out = dict(values)
    theta = out.get("theta")
    if isinstance(theta, (int, float)) and abs(theta) < ZERO_TWIST:
        out.update({col: 0.0 for col in TWIST_COLUMNS if isinstance(out.get(col), (int, float))})
    return out


def find_runs(patterns) -> list[Path]:
    """Expand folders and glob patterns into run folders (those with a config.toml)."""
    found = []
    for pattern in patterns:
        matches = sorted(glob.glob(str(pattern))) or [str(pattern)]
        for m in matches:
            p = Path(m)
            if p not in found:
                found.append(p)
    return found


def peak_from_history(history: pd.DataFrame, mode: str, t0: float, T_0: float) -> tuple[float, str]:
    """(T_M/T_0, the lines of history_separate.csv it comes from): in force mode the applied
    tension of the last row over t_0, in displacement mode the peak of the grip force over
    T_0 (:func:`yarnmd.measure.peak_tension`, a running mean over PEAK_WINDOW_CHUNKS rows)."""
    if mode == "force":
        return float(history["t"].iloc[-1]) / t0, f"line {len(history) + 1}"
    T_M, first = largest_running_mean(history["T"], PEAK_WINDOW_CHUNKS)
    last = min(first + PEAK_WINDOW_CHUNKS, len(history)) + 1
    return T_M / T_0, f"lines {first + 2} to {last}"


def analyze_run(folder: str | Path, profiles: bool = True) -> dict:
    """One row of the results table for the run in ``folder``; raises SkipRun if it cannot."""
    folder = Path(folder)
    if not folder.is_dir():
        raise SkipRun("not a folder")
    if not (folder / "config.toml").exists():
        raise SkipRun("not a yarnmd build folder (no config.toml)")
    result_file = folder / "result.json"
    if not result_file.exists():
        state = folder / "state.json"
        done = list(json_object(state).get("stages") or []) if state.exists() else []
        raise SkipRun(f"not finished (stages done: {', '.join(done) or 'none'})")
    result = json_object(result_file)
    if result.get("status") != "done":
        raise SkipRun(f"{result.get('status', 'unknown status')}: {result.get('error', 'no reason recorded')}")
    check_result(result)
    # the files as a run wrote them, or their gzipped copies (as validation/ commits them)
    files = {name: run_file(folder, name) for name in ("twist_end.lammpstrj", "separate_end.lammpstrj",
                                                       "history_separate.csv", "separate_end_bonds.dump")}
    for name in ("twist_end.lammpstrj", "separate_end.lammpstrj", "history_separate.csv"):
        if not files[name].exists():
            raise SkipRun(f"{name} is missing")
    raw_config = read_toml(folder / "config.toml")
    cfg = Config.from_dict(raw_config)
    ran = result.get("config_hash")  # results written before result.json had the key are taken as they are
    if ran is not None and ran != config_hash(cfg):
        raise SkipRun(f"result.json is of another config (hash {ran}) than config.toml (hash {config_hash(cfg)}): "
                      "the folder was rebuilt after its run; run it again")
    d = cfg.yarn.fibre_diameter
    staple = cfg.yarn.staple
    positions, fibre, brush = read_positions(files["twist_end.lammpstrj"])
    twist = measure_twist(positions, fibre, d, fibre_length=staple)
    at_peak_positions, _, _ = read_positions(files["separate_end.lammpstrj"])
    at_peak = measure_twist(at_peak_positions, fibre, d, fibre_length=staple)
    mode = cfg.protocol.separation
    history = read_history(files["history_separate.csv"], HISTORY_COLUMNS[mode])
    t0 = result["beads"]["stretching_tension"]
    n = cfg.yarn.n_fibres
    T_0 = model.reference_tension(n, t0, staple=staple)
    ratio, lines = peak_from_history(history, mode, t0, T_0)
    t_M = float(history["t"].iloc[-1]) if mode == "force" else t0 * ratio
    recorded = result.get("T_M_over_T0")  # results written before result.json had the key are taken as they are
    if recorded is not None and abs(ratio / recorded - 1) > T_M_AGREEMENT:
        raise SkipRun(f"{files['history_separate.csv'].name}: T_M/T_0 = {ratio:.10g} from {lines}, but result.json "
                      f"has {recorded:.10g}: the history is not the one this run wrote")
    mu_m = cfg.material.friction
    theta, R, L = twist.twist_angle, twist.radius, twist.length
    H = float(model.hercules_number(model.MU_OVER_MU_M_SIMULATION * mu_m, theta, R, L))
    cal = (result.get("friction_calibration") or {}).get("mu_m") or {}
    row = {
        "run": str(folder), "yarnmd": result.get("versions", {}).get("yarnmd"),
        "fibres": "staple" if staple else "continuous", **_numerics_used(raw_config),
        "separation": cfg.protocol.separation, "loading_rate": cfg.protocol.loading_rate,
        # the probe schedule's own settings (the probe's sliding threshold: sliding_factor when unset)
        "probe_sliding_factor": cfg.protocol.probe_sliding_factor or cfg.protocol.sliding_factor,
        "probe_max_strain": math.nan if cfg.protocol.probe_max_strain is None else cfg.protocol.probe_max_strain,
        "N": n, "L": L, "R": R, "L_over_R": L / R,
        "L_over_R_nominal": cfg.yarn.yarn_length / cfg.yarn.radius,
        "packing_fraction_nominal": cfg.yarn.packing_fraction,
        "packing_fraction": n * (d / 2) ** 2 / R ** 2,  # N a^2 / R^2 with the measured R
        "mu_m": mu_m, "mu_eff_chain": cal.get("effective", float("nan")),
        "theta": theta, "theta_spread": twist.twist_spread, "theta_turns": theta / (2 * math.pi),
        "theta_nominal": 2 * math.pi * cfg.protocol.twist_turns, "theta_at_t_M": at_peak.twist_angle,
        "gamma": twist.twist_rate, "H": H, "H_mu_m": float(model.hercules_number(mu_m, theta, R, L)),
        "failure_mode": result.get("failure_mode", "sliding"), "broken_bonds": result.get("broken_bonds", 0),
        "t0": t0, "t_M": t_M, "T_M_over_T0": ratio, "ln_T_M_over_T0": math.log(ratio),
        # the paper's models: eqs. 2 and 6b for two brushes, eq. 7b for staple fibres
        "eq2_ln": math.nan if staple else math.log(model.amplification_eq2(H)),
        "eq6b_ln": math.nan if staple else math.log(model.amplification_continuous(H)),
        "eq7b_ln": math.log(model.amplification_staple(H)) if staple else math.nan,
        "steps": sum(result["steps"].values()), "wall_time_s": sum(v or 0 for v in result["wall_time_s"].values()),
    }
    if profiles and not staple and files["separate_end_bonds.dump"].exists():
        from .tension import UNTWISTED, local_exponents, read_bond_dump, tension_profiles

        check_dump(files["separate_end_bonds.dump"])
        bonds = read_bond_dump(files["separate_end_bonds.dump"])
        fibre_brush = np.array([brush[fibre == k][0] for k in range(n)])
        exps = local_exponents(tension_profiles(at_peak_positions, fibre, bonds), at_peak.fibre_twist, L,
                               brush=fibre_brush)
        row["mu_eq5"] = float(np.nanmedian(exps["mu_eq5"])) if exps["mu_eq5"].notna().any() else float("nan")
        # Which fibres slid: each fibre's axial displacement from the twisted yarn to t_M,
        # along its pull and relative to the other brush (as the separation measures it). t_M
        # is where half of them slide; eq. 5 holds on a sliding fibre, whose friction is
        # fully mobilised, so its mu is the median over the half that slid most.
        dz = np.bincount(fibre, at_peak_positions[:, 2] - positions[:, 2], minlength=n) / np.bincount(fibre)
        slip = slips_from_displacements(dz, fibre_brush) / L
        exps["slip"] = slip[exps["fibre"].to_numpy()]
        sliding = exps[exps["slip"] >= exps["slip"].median()]["mu_eq5"]
        row["mu_eq5_sliding"] = float(np.nanmedian(sliding)) if sliding.notna().any() else float("nan")
        # > 0: the outer fibres slid first; the paper's model (eq. 6a) has the inner ones first
        row["slip_r_correlation"] = (float(np.corrcoef(exps["r"], exps["slip"])[0, 1])
                                     if twist.twist_angle > UNTWISTED else float("nan"))
        row["_exponents"] = exps
    row["_history"] = history
    row["_positions"] = (positions, brush)
    return row


@dataclass
class TwistLawFit:
    """ln(T_M/T_0) = alpha mu_m theta^2 R / L, fitted through the origin by least squares."""

    alpha: float
    stderr: float
    n_runs: int
    n_twisted: int
    rms_eq2: float     # rms of ln(T_M/T_0) - ln(eq. 2)
    rms_eq6b: float    # rms of ln(T_M/T_0) - ln(eq. 6b)

    @property
    def ratio_to_paper(self) -> float:
        return self.alpha / PAPER_ALPHA

    @property
    def agrees(self) -> bool:
        """The paper's 0.85 within alpha +- 2 stderr, and alpha within 15 % of it."""
        if self.n_twisted < 2 or not math.isfinite(self.stderr):
            return False
        return abs(self.alpha - PAPER_ALPHA) <= 2 * self.stderr and abs(self.ratio_to_paper - 1) <= 0.15

    @property
    def verdict(self) -> str:
        if self.n_twisted < 2:
            return (f"cannot tell: {self.n_twisted} twisted run(s); the twist law needs at least two "
                    f"(alpha = {self.alpha:.3g} from what there is)")
        numbers = (f"alpha = {self.alpha:.3f} +- {self.stderr:.3f} from {self.n_runs} runs, "
                   f"{self.ratio_to_paper:.0%} of the paper's {PAPER_ALPHA:.3f}")
        if self.agrees:
            return f"agrees with eq. 2: {numbers}"
        return f"disagrees with eq. 2: {numbers}"

    def as_dict(self) -> dict:
        return {"alpha": self.alpha, "alpha_stderr": self.stderr, "alpha_over_paper": self.ratio_to_paper,
                "paper_alpha": PAPER_ALPHA, "n_runs": self.n_runs, "n_twisted": self.n_twisted,
                "rms_residual_eq2": self.rms_eq2, "rms_residual_eq6b": self.rms_eq6b,
                "agrees": self.agrees, "verdict": self.verdict}


#: What yarnmd 0.1.0 ran with before the config had these fields.
_BEFORE_THE_FIELD = {("numerics", "contact_model"): "granular", ("protocol", "loading_schedule"): "constant",
                     ("protocol", "twist_hold"): "shear", ("protocol", "prestrain"): 1e-3,
                     ("protocol", "twist_ramp_time"): 0.0, ("protocol", "separation_damping"): 0.0,
                     ("protocol", "separation_criterion"): "sliding"}


def _numerics_used(raw_config: dict) -> dict:
    """The contact law, loading schedule, twist hold and other protocol choices a run used,
    from its config.toml as read; a config written by yarnmd 0.1.0 has none of these fields
    and ran pair_style granular at a constant loading rate, one before 0.4.0 held the twist
    by a fixed end shear, one before 0.5.0 had neither twist ramp nor separation drag."""
    return {key: raw_config.get(section, {}).get(key, legacy) for (section, key), legacy in _BEFORE_THE_FIELD.items()}


def fit_twist_law(table: pd.DataFrame) -> TwistLawFit:
    """Fit alpha over the runs of ``table`` (columns mu_m, theta, R, L, ln_T_M_over_T0, eq2_ln, eq6b_ln)."""
    x = (table["mu_m"] * table["theta"] ** 2 * table["R"] / table["L"]).to_numpy(float)
    y = table["ln_T_M_over_T0"].to_numpy(float)
    n = len(x)
    tw = x > TWISTED
    # untwisted runs constrain nothing: without a twisted run there is no alpha. They add
    # nothing to a slope through the origin either, but would shrink its standard error
    # (more degrees of freedom for the same residuals): alpha and its error are the twisted runs'.
    alpha, stderr, twisted = slope_through_origin(x[tw], y[tw])
    rms = lambda r: float(np.sqrt(np.mean(np.square(r)))) if n else float("nan")  # noqa: E731
    return TwistLawFit(alpha=alpha, stderr=stderr, n_runs=n, n_twisted=twisted,
                       rms_eq2=rms(y - table["eq2_ln"].to_numpy(float)),
                       rms_eq6b=rms(y - table["eq6b_ln"].to_numpy(float)))


def continuous_fit(rows: list[dict]) -> TwistLawFit | None:
    """The twist law fitted over the runs of continuous fibres among ``rows`` (None if none):
    eq. 2 is for two brushes of continuous fibres; staple runs compare with eq. 7b."""
    continuous = [r for r in rows if r["fibres"] == "continuous"]
    return fit_twist_law(pd.DataFrame(continuous)) if continuous else None


@dataclass
class Analysis:
    """The analysis of a set of run folders. ``compute()`` returns self; results after it."""

    patterns: list
    profiles: bool = True
    rows: list = field(default_factory=list, init=False)
    skipped: list = field(default_factory=list, init=False)
    _fit: TwistLawFit | None = field(default=None, init=False)

    def compute(self) -> "Analysis":
        self.rows, self.skipped = [], []
        for folder in find_runs(self.patterns):
            try:
                self.rows.append(analyze_run(folder, profiles=self.profiles))
            except SkipRun as exc:
                self.skipped.append((str(folder), str(exc)))
            except (OSError, ValueError, KeyError, IndexError) as exc:
                self.skipped.append((str(folder), f"unreadable: {type(exc).__name__}: {exc}"))
        self._fit = continuous_fit(self.rows)
        return self

    @classmethod
    def from_rows(cls, rows: list[dict], skipped: list) -> "Analysis":
        """The analysis of rows made before (:mod:`yarnmd.campaign` keeps them), computed."""
        a = cls(patterns=[])
        a.rows, a.skipped = list(rows), list(skipped)
        a._fit = continuous_fit(a.rows)
        return a

    def _need(self):
        if self._fit is None and not self.rows and not self.skipped:
            raise RuntimeError("Analysis.compute() has not been called")

    @property
    def table(self) -> pd.DataFrame:
        """One row per analysed run (public columns only)."""
        self._need()
        return pd.DataFrame([{k: v for k, v in r.items() if not k.startswith("_")} for r in self.rows])

    @property
    def fit(self) -> TwistLawFit | None:
        self._need()
        return self._fit

    def json_records(self) -> list[dict]:
        return [{k: v for k, v in r.items() if not k.startswith("_")} for r in self.rows]
