"""Tension along the fibres from the bond forces, and a direct check of eq. 5.

At the onset of separation (the end of the separation stage) each run writes the force
of every backbone bond (``<stage>_end_bonds.dump``; LAMMPS's bond/local force is minus
the tension). Along a helical fibre at radius r and reduced pitch p = L / theta, eq. 5 of
the paper says dt/dz = mu r t / p^2: ln t is linear in z with slope mu r / p^2. The
paper could only assume this; here it is measured.

For each fibre: t(z) at the bond midpoints, the fibre's mean radius r, its own twist
theta_i and so p_i = L / theta_i, and the slope of ln t against z fitted over the inner
80 % of the fibre (the ends carry the applied forces). The ratio of |d ln t / dz| to
r / p^2 is the fibre's mu of eq. 5.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from .files import read_text


#: A fibre twisted by less than this (rad) over the yarn counts as untwisted.
UNTWISTED = 0.1


def read_bond_dump(path: str | Path) -> pd.DataFrame:
    """A ``write_dump local`` file of the bonds (``property/local batom1 batom2``, ``bond/local dist force``).

    Columns: atom1, atom2 (1-based atom IDs), length (m; NaN where the file has no
    ``c_bond_force[1]``), tension (N, = -force). The columns are found by their names in the
    ``ITEM: ENTRIES`` line (yarnmd writes ``index c_bond_atoms[1] c_bond_atoms[2]
    c_bond_force[1] c_bond_force[2]``; validation/slim_frames.py keeps the atoms and the force
    alone); a header without those names is read as ``index atom1 atom2 length force``.
    """
    lines = read_text(path).splitlines()
    start = next(i for i, line in enumerate(lines) if line.startswith("ITEM: ENTRIES")) + 1
    names = lines[start - 1].split()[2:]
    data = np.loadtxt(lines[start:], ndmin=2)
    named = {"c_bond_atoms[1]", "c_bond_atoms[2]", "c_bond_force[2]"} <= set(names)
    col = {n: i for i, n in enumerate(names)} if named else {
        "c_bond_atoms[1]": 1, "c_bond_atoms[2]": 2, "c_bond_force[1]": 3, "c_bond_force[2]": 4}
    length = data[:, col["c_bond_force[1]"]] if "c_bond_force[1]" in col else np.full(len(data), np.nan)
    return pd.DataFrame({"atom1": data[:, col["c_bond_atoms[1]"]].astype(int),
                         "atom2": data[:, col["c_bond_atoms[2]"]].astype(int),
                         "length": length, "tension": -data[:, col["c_bond_force[2]"]]})


def tension_profiles(positions: np.ndarray, fibre: np.ndarray, bonds: pd.DataFrame) -> pd.DataFrame:
    """Tension at each bond midpoint: columns fibre, z, r (distance from the yarn axis), tension.

    positions (M, 3) in atom-ID order, fibre (M,) fibre index of each atom.
    """
    i = bonds["atom1"].to_numpy() - 1
    j = bonds["atom2"].to_numpy() - 1
    mid = 0.5 * (positions[i] + positions[j])
    axis = positions[:, :2].mean(axis=0)
    r = np.sqrt(np.sum((mid[:, :2] - axis) ** 2, axis=1))
    return pd.DataFrame({"fibre": fibre[i], "z": mid[:, 2], "r": r,
                         "tension": bonds["tension"].to_numpy()}).sort_values(["fibre", "z"], ignore_index=True)


def local_exponents(profiles: pd.DataFrame, fibre_twist: np.ndarray, length: float,
                    brush: np.ndarray | None = None, inner: float = 0.8) -> pd.DataFrame:
    """Per fibre: r, p, the fitted d ln t / dz, r / p^2 and their ratio, the mu of eq. 5.

    fibre_twist: (N,) theta_i (rad) of each fibre; length: L (m). Fibres whose tension is
    not positive along the fitted part, or whose twist is unknown, get NaN.
    """
    rows = []
    for k, f in profiles.groupby("fibre"):
        z, t = f["z"].to_numpy(), f["tension"].to_numpy()
        lo, hi = np.quantile(z, [(1 - inner) / 2, (1 + inner) / 2])
        sel = (z >= lo) & (z <= hi)
        theta = fibre_twist[k] if k < len(fibre_twist) else np.nan
        # an untwisted fibre has no pitch, and eq. 5 says nothing about it
        p = length / abs(theta) if np.isfinite(theta) and abs(theta) > UNTWISTED else np.nan
        slope = np.nan
        if sel.sum() >= 3 and np.all(t[sel] > 0):
            slope = np.polyfit(z[sel], np.log(t[sel]), 1)[0]
        r = float(f["r"].mean())
        curvature = r / p ** 2 if np.isfinite(p) else np.nan
        rows.append({"fibre": int(k), "brush": "AB"[int(brush[k])] if brush is not None else "",
                     "r": r, "p": p, "dlnt_dz": slope, "r_over_p2": curvature,
                     "mu_eq5": abs(slope) / curvature if curvature and np.isfinite(curvature) else np.nan,
                     "t_min": float(t.min()), "t_max": float(t.max())})
    return pd.DataFrame(rows)
