"""How the fibres are confined: the normal contact forces on each fibre, against the paper's estimate.

    python validation/twist_hold/contacts.py            # the runs of RUNS, from their restarts
    python validation/twist_hold/contacts.py --table    # contacts.md from contacts.csv

The paper's model (eqs. 3-5) confines a fibre by its *own* tension: its curvature gives
a confining force t r / p^2 per length, and the contacts that balance it add up as a
random walk, so their normal forces sum to about sqrt(N_c) t r / p^2 (N_c contacts; 2.1
for the 4.5 neighbour fibres of these yarns). If instead the contact forces add up from
the surface inwards like a pressure (each layer pushed in by all the tension outside it),
an inner fibre is squeezed by many times its own confining force, and more so the more
layers lie outside it.

For each run's restart (``twist.restart``, after the twist, every fibre at t_0;
``separate.restart``, at the end of the separation), LAMMPS computes every contact's
force (``compute pair/local``); its normal part, summed over each fibre's contacts with
other fibres and divided by the fibre's length, is set against t r / p^2 (t: the fibre's
mean bond tension, r: its mean radius, p = L / theta_i). The restarts are not committed
(large): ``experiments.py run NAME`` makes them again. contacts.csv and contacts.md are.
"""

from __future__ import annotations

import argparse
import json
import os
import re
import sys
from pathlib import Path

import numpy as np
import pandas as pd

HERE = Path(__file__).resolve().parent
FIG2C = HERE.parent / "fig2c" / "runs" / "points"
#: The two points of this folder, and one twist at mu_m = 0.5 across N from validation/fig2c
RUNS = [HERE / "runs" / "N20_mu1__grips", HERE / "runs" / "N40_mu05__grips",
        FIG2C / "n_fibres=10_friction=0.5_twist_turns=3.02_e8501be7",
        FIG2C / "n_fibres=20_friction=0.5_twist_turns=3.02_c0a3837b",
        FIG2C / "n_fibres=40_friction=0.5_twist_turns=3.7_563e612a",
        FIG2C / "n_fibres=100_friction=0.5_twist_turns=3.02_fbd8907e"]
BINS = [0.0, 0.5, 0.7, 0.85, 1.2]


def _local(lmp, compute: str, columns: int) -> np.ndarray:
    from yarnmd.engine import lammps_module

    lammps = lammps_module()
    LMP_STYLE_LOCAL, LMP_TYPE_ARRAY, LMP_TYPE_VECTOR = (lammps.LMP_STYLE_LOCAL, lammps.LMP_TYPE_ARRAY,
                                                         lammps.LMP_TYPE_VECTOR)

    kind = LMP_TYPE_ARRAY if columns > 1 else LMP_TYPE_VECTOR
    return np.array(lmp.numpy.extract_compute(compute, LMP_STYLE_LOCAL, kind))


def fibre_contacts(run: Path, restart: str) -> pd.DataFrame:
    from yarnmd.engine import new_lammps

    result = json.loads((run / "result.json").read_text())
    if "separate" not in result["stages"]:  # a run still going: its twisted yarn only
        result["stages"]["separate"] = {"twist_at_t_M": {}}
    result.setdefault("R", result["stages"]["twist"]["twist"]["R"])
    result.setdefault("t0", result["beads"]["stretching_tension"])
    here = os.getcwd()
    os.chdir(run)  # LAMMPS reads settings.lmp and the restart by names relative to the run folder
    try:
        lmp = new_lammps()  # with the MPI library the wheel needs loaded first
        lmp.command(f"read_restart {restart}")
        lmp.file("settings.lmp")
        lmp.commands_string("compute contact_force all pair/local fx fy fz\ncompute contact_pair all property/local patom1 patom2\n"
                    "compute bond_force all bond/local force\ncompute bond_pair all property/local batom1 batom2\n"
                    "run 0")
        force, pair = _local(lmp, "contact_force", 3), _local(lmp, "contact_pair", 2).astype(int) - 1
        bond_tension, bond = -_local(lmp, "bond_force", 1), _local(lmp, "bond_pair", 2).astype(int) - 1
        ids = lmp.numpy.extract_atom("id")
        order = np.argsort(ids)
        x = np.array(lmp.numpy.extract_atom("x"))[order]
        fibre = np.array(lmp.numpy.extract_atom("molecule"))[order].astype(int) - 1
        lmp.close()
    finally:
        os.chdir(here)
    # atom IDs are 1..M, so index = ID - 1
    d = x[pair[:, 0]] - x[pair[:, 1]]
    normal = np.abs(np.einsum("ij,ij->i", force, d)) / np.linalg.norm(d, axis=1)
    n = fibre.max() + 1
    total = np.bincount(fibre[pair[:, 0]], normal, minlength=n) + np.bincount(fibre[pair[:, 1]], normal, minlength=n)
    tension = np.bincount(fibre[bond[:, 0]], bond_tension, minlength=n) / np.bincount(fibre[bond[:, 0]], minlength=n)
    length = x[:, 2].max() - x[:, 2].min()
    centre = x[:, :2].mean(axis=0)
    r = np.array([np.hypot(*(x[fibre == k, :2] - centre).T).mean() for k in range(n)])
    twist = (result["stages"]["separate"]["twist_at_t_M"] if restart.startswith("separate")
             else result["stages"]["twist"]["twist"])
    theta = np.array([v if v is not None else twist["theta"] for v in twist.get("theta_per_fibre") or [None] * n],
                     dtype=float)
    own = tension * r * theta ** 2 / length ** 2  # t r / p^2, N per m
    t0 = result["t0"]
    return pd.DataFrame({"run": re.sub(r"_[0-9a-f]{8}$", "", run.name), "state": restart.split(".")[0], "N": n, "fibre": np.arange(n),
                         "r_over_R": r / result["R"], "t_over_t0": tension / t0,
                         "normal_per_length_over_t0": total / length / t0,
                         "normal_over_own_confinement": total / length / own})


def table(frame: pd.DataFrame) -> str:
    frame = frame.assign(layer=pd.cut(frame["r_over_R"], BINS, labels=["r/R < 0.5", "0.5 - 0.7", "0.7 - 0.85", "> 0.85"]))
    g = frame.groupby(["run", "state", "layer"], observed=True).agg(
        fibres=("fibre", "size"), t_over_t0=("t_over_t0", "median"),
        normal_per_length_over_t0=("normal_per_length_over_t0", "median"),
        normal_over_own_confinement=("normal_over_own_confinement", "median")).reset_index()
    return g.to_markdown(index=False, floatfmt=".3g")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--table", action="store_true", help="only write contacts.md from contacts.csv")
    a = ap.parse_args()
    if not a.table:
        frames = [fibre_contacts(run, restart) for run in RUNS for restart in ("twist.restart", "separate.restart")
                  if (run / restart).exists() and (run / "result.json").exists()]
        pd.concat(frames).to_csv(HERE / "contacts.csv", index=False, float_format="%.5g")
    text = table(pd.read_csv(HERE / "contacts.csv"))
    (HERE / "contacts.md").write_text("Median per radial layer; see contacts.py.\n\n" + text + "\n")
    print(text)


if __name__ == "__main__":
    sys.exit(main())
