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
  :mod:`yarnmd.tension`).

Across runs, :func:`fit_twist_law` fits ln(T_M/T_0) = alpha mu_m theta^2 R / L through the
origin and compares alpha with the paper's simulation value 0.75 x 1.13 = 0.85.

    a = Analysis(["runs/*"]).compute()
    a.table            # pandas DataFrame, one row per run
    a.fit.verdict      # one line
"""

from __future__ import annotations

import glob
import json
import math
import warnings
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd

from . import model
from .build import config_hash
from .config import Config, read_toml
from .files import read_text, run_file
from .measure import measure_twist, peak_tension, slips_from_displacements

#: The paper's collapse coefficient for its simulations, ln(T_M/T_0) = 0.75 H with
#: mu = 1.13 mu_m, written as alpha in ln(T_M/T_0) = alpha mu_m theta^2 R / L.
PAPER_ALPHA = model.EQ2_SLOPE * model.MU_OVER_MU_M_SIMULATION
#: Runs with mu_m theta^2 R / L below this count as untwisted in the fit's run count.
TWISTED = 0.05

#: The keys ``yarnmd analyze --json`` prints for every run, at least.
JSON_KEYS = ["run", "N", "L", "R", "mu_m", "theta", "gamma", "H", "t0", "t_M", "T_M_over_T0"]


class SkipRun(Exception):
    """A run that cannot be analysed; the message says why."""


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


def check_dump(path: Path) -> None:
    """Raise SkipRun naming ``path`` and what is wrong unless it is whole LAMMPS dump frames
    (``dump custom`` or ``write_dump local``): a run killed while a dump was written, or a
    full disk, leaves a file cut short, which MDAnalysis reports only as an IndexError."""
    name = path.name
    try:
        text = read_text(path)
    except UnicodeDecodeError:
        raise SkipRun(f"{name} is not a text dump (not UTF-8)") from None
    except (OSError, EOFError) as exc:  # a gzipped copy cut short, or not gzip at all
        raise SkipRun(f"{name} cannot be read: {exc}") from None
    if not text:
        raise SkipRun(f"{name} is empty")
    if not text.endswith("\n"):
        raise SkipRun(f"{name} is truncated: its last line is cut short")
    lines = text.splitlines()
    i, frame = 0, 1
    while i < len(lines):
        head = lines[i:i + 9]  # TIMESTEP, its value, NUMBER OF ..., the count, BOX BOUNDS and 3 lines, the columns
        if head[0] != "ITEM: TIMESTEP":
            raise SkipRun(f"{name}: line {i + 1} is {head[0][:40]!r}, not the ITEM: TIMESTEP of a LAMMPS dump frame")
        if len(head) < 9:
            raise SkipRun(f"{name} is truncated: it ends inside the header of frame {frame}")
        if (not head[2].startswith("ITEM: NUMBER OF ") or not head[4].startswith("ITEM: BOX BOUNDS")
                or not head[8].startswith("ITEM: ")):
            raise SkipRun(f"{name}: the header of frame {frame} (line {i + 1}) is not that of a LAMMPS dump")
        what = head[2].removeprefix("ITEM: NUMBER OF ").lower()
        if not head[3].strip().isdigit():
            raise SkipRun(f"{name}: line {i + 4}: the number of {what} is {head[3]!r}, not a count")
        count, columns = int(head[3]), len(head[8].split()) - 2
        body = lines[i + 9:i + 9 + count]
        if len(body) < count:
            raise SkipRun(f"{name} is truncated: frame {frame} has {len(body)} of its {count} lines of {what}")
        for k, line in enumerate(body):
            if len(line.split()) != columns:
                raise SkipRun(f"{name}: line {i + 10 + k} has {len(line.split())} of {columns} columns")
        i, frame = i + 9 + count, frame + 1


def read_positions(dump: Path):
    """(positions (M, 3) in m, fibre index (M,), brush index (M,)) of a one-frame dump."""
    import MDAnalysis as mda

    check_dump(dump)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        try:
            u = mda.Universe(str(dump), format="LAMMPSDUMP", lammps_coordinate_convention="unwrapped")
        except Exception as exc:  # MDAnalysis raises what its parsers meet, over several lines
            first = str(exc).strip().splitlines()[-1] if str(exc).strip() else type(exc).__name__
            raise SkipRun(f"{dump.name} cannot be read by MDAnalysis: {first}") from None
        u.trajectory[-1]
        order = np.argsort(u.atoms.ids)
        positions = u.atoms.positions[order].astype(float)
        fibre = u.atoms.resids[order].astype(int) - 1
        brush = u.atoms.types[order].astype(int) - 1
    return positions, fibre, brush


def _json_object(path: Path) -> dict:
    """The JSON object in ``path``; SkipRun naming the file and what is wrong otherwise."""
    try:
        data = json.loads(path.read_text())
    except json.JSONDecodeError as exc:
        raise SkipRun(f"{path.name} is not valid JSON ({exc})") from None
    except UnicodeDecodeError:
        raise SkipRun(f"{path.name} is not text (not UTF-8)") from None
    if not isinstance(data, dict):
        kind = {list: "an array", str: "a string", bool: "a boolean", type(None): "null"}.get(type(data), "a number")
        raise SkipRun(f"{path.name} is JSON but {kind}, not the object yarnmd writes")
    return data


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
        done = list(_json_object(state).get("stages") or []) if state.exists() else []
        raise SkipRun(f"not finished (stages done: {', '.join(done) or 'none'})")
    result = _json_object(result_file)
    if result.get("status") != "done":
        raise SkipRun(f"{result.get('status', 'unknown status')}: {result.get('error', 'no reason recorded')}")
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
    history = pd.read_csv(files["history_separate.csv"])
    beads = result["beads"]
    t0 = beads["stretching_tension"]
    n = cfg.yarn.n_fibres
    T_0 = model.reference_tension(n, t0, staple=staple)
    if cfg.protocol.separation == "force":
        t_M = float(history["t"].iloc[-1])
        ratio = t_M / t0
    else:
        T_M = peak_tension(history["T"])
        ratio = T_M / T_0
        t_M = t0 * ratio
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


def slope_through_origin(x, y) -> tuple[float, float, int]:
    """(slope, standard error, n) of y = slope x by least squares through the origin; the error
    from the residuals with n - 1 degrees of freedom (NaN below two points)."""
    x, y = np.asarray(x, float), np.asarray(y, float)
    n = len(x)
    sxx = float(np.sum(x * x))
    if n == 0 or sxx == 0:
        return float("nan"), float("nan"), n
    slope = float(np.sum(x * y) / sxx)
    stderr = math.sqrt(float(np.sum((y - slope * x) ** 2)) / (n - 1) / sxx) if n >= 2 else float("nan")
    return slope, stderr, n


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
        continuous = [r for r in self.rows if r["fibres"] == "continuous"]
        # eq. 2's twist law is for two brushes of continuous fibres; staple runs compare with eq. 7b
        self._fit = fit_twist_law(pd.DataFrame(continuous)) if continuous else None
        return self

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

    def write(self, out: str | Path, figures: bool = True) -> Path:
        """results.csv, fit.json, figures and report.md into ``out``; returns the report path."""
        from .files import atomic_write_json, atomic_write_text

        out = Path(out)
        out.mkdir(parents=True, exist_ok=True)
        atomic_write_text(out / "results.csv", self.table.to_csv(index=False, float_format="%.6g"))
        atomic_write_json(out / "fit.json", {"fit": self.fit.as_dict() if self.fit else None,
                                             "skipped": [{"run": r, "reason": why} for r, why in self.skipped]})
        made = []
        if figures and self.rows:
            from . import plots

            made = plots.analysis_figures(self, out)
        from .report import write_report

        return write_report(self, out, made)
