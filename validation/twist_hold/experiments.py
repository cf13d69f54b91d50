"""Issue 12: why the amplification levels off at large H. One change at a time, at two
saturated points, against the old protocol.

    python validation/twist_hold/experiments.py run [VARIANT ...] [--jobs 2]
    python validation/twist_hold/experiments.py table

Each variant is a list of ``--set`` overrides on top of its point. Variants that change
only the separation stage branch from one shared twisted yarn (the point's ``base``
folder, after its twist stage: same bead positions, same contact history), so they
differ in that one change only; the others are built and run from scratch. A variant is
done when its folder's ``result.json`` says so; ``run`` skips done ones and resumes the
others, so the campaign survives a stop. ``table`` reads every folder and writes
``table.csv`` and ``table.md``: ln(T_M/T_0), theta and R after the twist and at t_M, the
separation's cost in steps and wall time, and the loading at which a quarter and half of
the fibres slid. The slip of the fibres against their radius comes from the end frames
once, and is kept in ``slips.json`` with a fingerprint of the run (its config.toml and
result.json): ``table`` reads it from there while the run is unchanged, so it needs no
frames, and from the frames of a variant run or rerun since.
"""

from __future__ import annotations

import argparse
import json
import math
import shutil
import subprocess
import sys
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import numpy as np
import pandas as pd

from yarnmd import campaign
from yarnmd.analysis import read_positions
from yarnmd.files import run_file
from yarnmd.measure import slips_from_displacements

HERE = Path(__file__).resolve().parent
RUNS = HERE / "runs"
#: slip_by_radius of every finished variant: {variant: {"fingerprint": ..., "slip": {...}}}
SLIPS = HERE / "slips.json"

GRIPS = "protocol.twist_hold=\"grips\""

#: The two saturated points of issue 12 (yarnmd 0.3's campaign settings: L/R = 60, l = d/2).
POINTS = {
    "N20_mu1": ["yarn.n_fibres=20", "material.friction=1.0", "protocol.twist_turns=3.02"],
    "N40_mu05": ["yarn.n_fibres=40", "material.friction=0.5", "protocol.twist_turns=4.27"],
    # a small twist (H = 1.9), where the old protocol kept 95 % of its twist and gave eq. 2
    "N20_mu1_H2": ["yarn.n_fibres=20", "material.friction=1.0", "protocol.twist_turns=1.51"],
}
COMMON = ["yarn.length_over_radius=60", "yarn.bead_spacing=5e-4", "numerics.dump_interval=0",
          "protocol.loading_schedule=\"constant\"", "numerics.calibrate_friction=false",
          "protocol.twist_hold=\"shear\""]  # the old protocol, pinned: the default became grips

#: Config keys read only by the separation stage: a variant changing only these branches
#: from the point's twisted yarn.
SEPARATION_KEYS = {"protocol.loading_rate", "protocol.sliding_factor", "protocol.loading_schedule",
                   "protocol.probe_loading_rate", "protocol.probe_margin", "protocol.twist_hold",
                   "protocol.max_tension_ratio", "protocol.separation_criterion", "protocol.separation_damping",
                   "protocol.separation_slip"}

#: name: (point, overrides). "base" of each point is the old protocol (s fixed at t_0 r theta / L).
VARIANTS = {
    "N20_mu1/base": ("N20_mu1", []),
    "N20_mu1/grips": ("N20_mu1", ["protocol.twist_hold=\"grips\""]),
    "N20_mu1/tension_current_r": ("N20_mu1", ["protocol.twist_hold=\"tension\""]),
    "N40_mu05/base": ("N40_mu05", []),
    "N20_mu1/grips_rate_x0.5": ("N20_mu1", ["protocol.twist_hold=\"grips\"", "protocol.loading_rate=0.01"]),
    "N40_mu05/grips": ("N40_mu05", ["protocol.twist_hold=\"grips\""]),
    "N20_mu1/grips_probe": ("N20_mu1", ["protocol.twist_hold=\"grips\"", "protocol.loading_schedule=\"probe\""]),
    "N20_mu1/rate_x0.5": ("N20_mu1", ["protocol.loading_rate=0.01"]),
    "N20_mu1/grips_prestrain1e-4": ("N20_mu1", ["protocol.twist_hold=\"grips\"", "protocol.prestrain=1e-4"]),
    "N20_mu1/grips_rate_x2": ("N20_mu1", ["protocol.twist_hold=\"grips\"", "protocol.loading_rate=0.04"]),
    "N20_mu1/tension_current_r_rate_x0.5": ("N20_mu1", ["protocol.twist_hold=\"tension\"", "protocol.loading_rate=0.01"]),
    "N20_mu1/prestrain1e-4": ("N20_mu1", ["protocol.prestrain=1e-4"]),
    # prestrain 1e-4 with the loading rate scaled to the same transverse time: the
    # transverse wave speed sqrt(t_0 / lambda) is sqrt(10) slower, so the rate is 0.02 / sqrt(10)
    "N20_mu1/grips_prestrain1e-4_rate_x0.32": ("N20_mu1", ["protocol.twist_hold=\"grips\"", "protocol.prestrain=1e-4",
                                                          "protocol.loading_rate=0.0063"]),
    # not run yet (each costs 15 to 30 min on one core here)
    "N40_mu05/tension_current_r": ("N40_mu05", ["protocol.twist_hold=\"tension\""]),
    # the tension hold as it is now (lever arm fixed at the separation's start)
    "N20_mu1/tension": ("N20_mu1", ["protocol.twist_hold=\"tension\""]),
    "N40_mu05/tension": ("N40_mu05", ["protocol.twist_hold=\"tension\""]),
    "N40_mu05/grips_rate_x0.5": ("N40_mu05", ["protocol.twist_hold=\"grips\"", "protocol.loading_rate=0.01"]),
    "N20_mu1/grips_spacing_d4": ("N20_mu1", ["protocol.twist_hold=\"grips\"", "yarn.bead_spacing=2.5e-4"]),
    # session 5: the variants of the issue not run before
    "N20_mu1_H2/base": ("N20_mu1_H2", []),
    "N20_mu1_H2/grips": ("N20_mu1_H2", [GRIPS]),
    "N20_mu1_H2/tension": ("N20_mu1_H2", ["protocol.twist_hold=\"tension\""]),
    "N20_mu1_H2/azimuth": ("N20_mu1_H2", ["protocol.twist_hold=\"azimuth\""]),
    "N20_mu1/azimuth": ("N20_mu1", ["protocol.twist_hold=\"azimuth\""]),
    # a weak drag on the absolute bead velocities (the paper's code), damping ratio of the
    # slowest transverse mode (the preparation uses 0.5)
    "N20_mu1/drag_0.01": ("N20_mu1", ["protocol.separation_damping=0.01"]),
    "N20_mu1/drag_0.05": ("N20_mu1", ["protocol.separation_damping=0.05"]),
    "N20_mu1/drag_0.05_rate_x0.5": ("N20_mu1", ["protocol.separation_damping=0.05", "protocol.loading_rate=0.01"]),
    "N20_mu1/grips_drag_0.05": ("N20_mu1", [GRIPS, "protocol.separation_damping=0.05"]),
    # linear ramps: 3 t_0 per L/c is d ln t = 0.02 per L/c at t = 150 t_0 (ln 5), as the
    # exponential ramp has there
    "N20_mu1/grips_linear": ("N20_mu1", [GRIPS, "protocol.loading_schedule=\"linear\"", "protocol.loading_rate=3.0"]),
    "N20_mu1/grips_linear_rate_x0.5": ("N20_mu1", [GRIPS, "protocol.loading_schedule=\"linear\"",
                                                    "protocol.loading_rate=1.5"]),
    # loading past the detection, until the median fibre has slipped L / 10
    "N20_mu1/grips_pull_out": ("N20_mu1", [GRIPS, "protocol.separation_criterion=\"pull_out\"",
                                           "protocol.separation_slip=0.1"]),
    "N20_mu1/grips_rate_x0.25": ("N20_mu1", [GRIPS, "protocol.loading_rate=0.005"]),
    "N40_mu05/azimuth": ("N40_mu05", ["protocol.twist_hold=\"azimuth\""]),
    # linear contact springs (the paper's code), equal to the Hertz ones at the median overlap
    # of N20_mu1/grips at t_M (0.013 d) and after its twist (9.4e-4 d); built and twisted anew
    "N20_mu1/grips_hooke_tM": ("N20_mu1", [GRIPS, "numerics.contact_model=\"hooke/history\"",
                                           "numerics.hooke_overlap=0.013"]),
    "N20_mu1/grips_hooke_twist": ("N20_mu1", [GRIPS, "numerics.contact_model=\"hooke/history\"",
                                              "numerics.hooke_overlap=9.4e-4"]),
}
#: Variants that ran with a version of the code that is gone: 'tension' with the lever arm of
#: each pulled end its current radius (before commit 0bf1686, which fixed it at the radius
#: the end had when the separation started). They cannot be rerun; their folders are the record.
HISTORICAL = {"N20_mu1/tension_current_r", "N20_mu1/tension_current_r_rate_x0.5", "N40_mu05/tension_current_r"}

#: The variants ``run`` runs when none are named (the rest are run by name).
DEFAULT_RUN = [n for n in list(VARIANTS)[:15] if n not in HISTORICAL]


def folder(name: str) -> Path:
    return RUNS / name.replace("/", "__")


def _yarnmd(*args: str) -> None:
    exe = Path(sys.executable).with_name("yarnmd")
    subprocess.run([str(exe), *args], check=True, stdout=subprocess.DEVNULL)


def _done(path: Path) -> bool:
    f = path / "result.json"
    return f.exists() and json.loads(f.read_text()).get("status") == "done"


def _sets(overrides) -> list[str]:
    return [a for o in overrides for a in ("--set", o)]


def _branch(base: Path, target: Path, overrides: list[str]) -> None:
    """A copy of the base folder after its twist stage, with the separation overrides."""
    tmp = target.with_name(target.name + ".branching")
    shutil.rmtree(tmp, ignore_errors=True)
    keep = {"config.toml", "build.json", "in.yarn", "settings.lmp", "yarn.data", "twist.restart",
            "history_stretch.csv", "history_twist.csv", "twist_end.lammpstrj", "stretch_end.lammpstrj",
            "twist_end.lammpstrj.gz", "stretch_end.lammpstrj.gz"}
    tmp.mkdir(parents=True)
    for f in base.iterdir():
        if f.name in keep:
            shutil.copy2(f, tmp / f.name)
    state = json.loads((base / "state.json").read_text())
    state["stages"] = {k: v for k, v in state["stages"].items() if k in ("stretch", "twist")}
    state["order"] = [k for k in state["order"] if k in ("stretch", "twist")]
    (tmp / "state.json").write_text(json.dumps(state))
    config = (tmp / "config.toml").read_text()
    for o in overrides:
        key, value = o.split("=", 1)
        section, field = key.split(".")
        lines, inside, done = [], False, False
        for line in config.splitlines():
            if line.startswith("["):
                inside = line.strip() == f"[{section}]"
            if inside and line.split("=")[0].strip() == field:
                line, done = f"{field} = {value}", True
            lines.append(line)
        if not done:  # a field newer than the base's config.toml: add it to its section
            at = lines.index(f"[{section}]") + 1
            lines.insert(at, f"{field} = {value}")
        config = "\n".join(lines) + "\n"
    (tmp / "config.toml").write_text(config)
    tmp.rename(target)


def _twisted(base: Path) -> bool:
    state = base / "state.json"
    return state.exists() and "twist" in json.loads(state.read_text())["stages"]


def run_variant(name: str) -> str:
    point, overrides = VARIANTS[name]
    target = folder(name)
    if _done(target):
        return f"{name}: done"
    if name in HISTORICAL:
        return f"{name}: ran with code that is gone; not rerun"
    if name.endswith("/base") or target.exists():
        if not target.exists():
            _yarnmd("build", "-o", str(target), *_sets(COMMON + POINTS[point]))
    elif all(o.split("=")[0] in SEPARATION_KEYS for o in overrides):
        base = folder(f"{point}/base")
        while not _twisted(base):  # the base runs in another job: wait for its twist stage
            if (base / "result.json").exists() and json.loads((base / "result.json").read_text()).get(
                    "status") == "failed":
                return f"{name}: {point}/base failed"
            time.sleep(10)
        _branch(base, target, overrides)
    else:
        _yarnmd("build", "-o", str(target), *_sets(COMMON + POINTS[point] + overrides))
    try:
        _yarnmd("run", str(target), "--quiet")
    except subprocess.CalledProcessError:
        return f"{name}: failed (see {target}/result.json)"
    return f"{name}: done"


def run(names: list[str], jobs: int) -> None:
    """Run the variants in the order of VARIANTS (each point's base first), ``jobs`` at a time."""
    names = names or DEFAULT_RUN
    with ThreadPoolExecutor(jobs) as pool:
        for line in pool.map(run_variant, names):
            print(line, flush=True)


def slip_by_radius(path: Path) -> dict:
    """Which fibres slid: each fibre's slip from the end of the twist to the end of the
    separation (along its pull, relative to the other brush, as the separation measures
    it), against its mean distance from the axis after the twist. The paper's model
    (eq. 6a) confines a fibre by its own curvature, r theta^2 / L^2: the fibres near the
    axis hold least and slide first (negative correlation)."""
    x0, fibre, brush = read_positions(run_file(path, "twist_end.lammpstrj"))
    x1, _, _ = read_positions(run_file(path, "separate_end.lammpstrj"))
    counts = np.bincount(fibre)
    r = np.bincount(fibre, np.hypot(*(x0[:, :2] - x0[:, :2].mean(axis=0)).T)) / counts
    dz = np.bincount(fibre, x1[:, 2] - x0[:, 2]) / counts
    fibre_brush = np.array([brush[fibre == k][0] for k in range(len(counts))])
    fibres = pd.DataFrame({"r": r, "slip": slips_from_displacements(dz, fibre_brush)}).sort_values("r")
    length = np.ptp(x0[:, 2])
    half = len(fibres) // 2
    return {"slip_r_correlation": float(np.corrcoef(fibres.r, fibres.slip)[0, 1]),
            "slip_inner_half": float(fibres.slip.iloc[:half].median() / length),
            "slip_outer_half": float(fibres.slip.iloc[half:].median() / length)}


def slips(name: str, path: Path, kept: dict) -> dict:
    """slip_by_radius of a finished variant: as kept in SLIPS while its run is the same
    (same fingerprint), else from its end frames (and kept)."""
    fingerprint = campaign.fingerprint(path)
    if kept.get(name, {}).get("fingerprint") != fingerprint:
        kept[name] = {"fingerprint": fingerprint, "slip": slip_by_radius(path)}
    return kept[name]["slip"]


def _first(history: pd.DataFrame, fraction: float) -> float:
    hit = history[history.sliding_fraction >= fraction]
    return float(math.log(hit.t_over_t0.iloc[0])) if len(hit) else float("nan")


def table() -> pd.DataFrame:
    rows = []
    kept = json.loads(SLIPS.read_text()) if SLIPS.exists() else {}
    for name, (point, overrides) in VARIANTS.items():
        path = folder(name)
        f = path / "result.json"
        if not f.exists():
            if (path / "state.json").exists():  # started and stopped before it finished
                done = list(json.loads((path / "state.json").read_text())["stages"])
                hold = next((o.split("=", 1)[1].strip('"') for o in overrides if o.startswith("protocol.twist_hold")),
                            "shear")
                rows.append({"variant": name, "change": " ".join(overrides), "status": "stopped",
                             "twist_hold": hold, "error": f"stopped; stages done: {', '.join(done)}"})
            continue
        r = json.loads(f.read_text())
        row = {"variant": name, "change": " ".join(overrides) or "(old protocol)", "status": r.get("status"),
               "twist_hold": r["config"]["protocol"].get("twist_hold", "shear")}
        if r.get("status") == "done":
            hist = pd.read_csv(run_file(path, "history_separate.csv"))  # or its committed .gz
            quasi = hist[hist.phase == "quasi-static"] if "phase" in hist else hist
            row.update({
                "ln_TM_T0": r["ln_T_M_over_T0"], "eq2_ln": math.log(r["eq2_T_M_over_T0"]),
                "eq6b_ln": math.log(r["eq6b_T_M_over_T0"]), "H": r["H"],
                "theta_twist": r["theta"], "theta_t_M": r["theta_at_t_M"],
                "R_twist_mm": 1e3 * r["R"], "R_t_M_mm": 1e3 * r["R_at_t_M"],
                "ln_t_quarter_sliding": _first(quasi, 0.25), "ln_t_half_sliding": _first(quasi, 0.5),
                "separate_steps": r["steps"]["separate"], "separate_wall_s": r["wall_time_s"]["separate"],
                **slips(name, path, kept),
            })
        else:
            row["error"] = r.get("error", "")
        rows.append(row)
    SLIPS.write_text(json.dumps(kept, indent=1) + "\n")  # the slip columns in their order
    df = pd.DataFrame(rows)
    df.to_csv(HERE / "table.csv", index=False, float_format="%.5g")
    cols = ["variant", "twist_hold", "ln_TM_T0", "eq2_ln", "eq6b_ln", "H", "theta_twist", "theta_t_M", "R_twist_mm",
            "R_t_M_mm", "ln_t_quarter_sliding", "ln_t_half_sliding", "slip_r_correlation", "slip_inner_half",
            "slip_outer_half", "separate_steps", "separate_wall_s"]
    done = df[df.status == "done"][cols] if "ln_TM_T0" in df else df
    failed = df[df.status != "done"][["variant", "twist_hold", "status", "error"]] if "error" in df else None
    text = done.to_markdown(index=False, floatfmt=".3g") + "\n"
    if failed is not None and len(failed):
        text += "\nVariants that did not finish:\n\n" + failed.to_markdown(index=False) + "\n"
    (HERE / "table.md").write_text(text)
    return df


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    sub = ap.add_subparsers(dest="cmd", required=True)
    r = sub.add_parser("run")
    r.add_argument("names", nargs="*")
    r.add_argument("--jobs", type=int, default=2)
    sub.add_parser("table")
    a = ap.parse_args()
    if a.cmd == "run":
        unknown = [n for n in a.names if n not in VARIANTS]
        if unknown:
            raise SystemExit(f"unknown variants: {unknown}; known: {list(VARIANTS)}")
        run(a.names, a.jobs)
    table()


if __name__ == "__main__":
    main()
