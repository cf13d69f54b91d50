"""The confinement of each fibre, measured from one frame: contact normal forces from overlaps.

The paper's argument (eqs. 4 and 5) is a force balance across a fibre: twist puts a fibre
of tension t at radius r into a harmonic potential, a line load t r / p^2 towards the axis
(p = L / theta the reduced pitch), which the contacts with its neighbours balance. With
N_c contacts of random orientation the normal forces f_n add up like a 2-d random walk,
t r / p^2 ~ sqrt(N_c) f_n, and the friction that holds a fibre is dt/dz ~ (N_c / 2) mu_m f_n,
the contacts with the other brush only. So the ratio that sets the effective friction of
eq. 5 is

    kappa = mu_m * sum over the other brush's contacts of f_n / l    /    (t r / p^2)

per unit length of the fibre, and the paper expects kappa = sqrt(N_c) / 2 mu_m ~ mu_m
(N_c ~ 4). A pile-up of pressure from the outer layers would make kappa grow with the
number of layers; bumps of the bead chains do not enter it.

Everything here is measured from a frame's positions, with no LAMMPS: a normal force
depends only on the overlap delta = d - |x_i - x_j| of two beads,
f_n = k_n delta sqrt(delta d / 4) (gran/hertz/history, k_n = (4/3) E*, at rest; the
velocity-dependent damping is left out, which is exact in a yarn at rest and close to it
in a quasi-static loading). The tangential forces need the contact history, which a frame
does not keep; they are not needed for kappa.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from .beads import hertz_mindlin_stiffness


def contact_pairs(positions: np.ndarray, fibre: np.ndarray, fibre_diameter: float):
    """(i, j, overlap) of every pair of beads of different fibres that overlap, i < j.

    positions (M, 3) in m, fibre (M,) the fibre of each bead; overlap = d - |x_i - x_j| > 0, m.
    """
    from MDAnalysis.lib.distances import self_capped_distance

    # a k-d tree: MDAnalysis's grid search, with no box, took over 30 min on a 67,000-bead frame
    pairs, distances = self_capped_distance(positions.astype(np.float64), max_cutoff=fibre_diameter,
                                            method="pkdtree")
    i, j = np.minimum(pairs[:, 0], pairs[:, 1]), np.maximum(pairs[:, 0], pairs[:, 1])
    keep = (fibre[i] != fibre[j]) & (distances < fibre_diameter)
    return i[keep], j[keep], fibre_diameter - distances[keep]


def hertz_normal_force(overlap: np.ndarray, fibre_diameter: float, contact_modulus: float,
                       poisson_ratio: float) -> np.ndarray:
    """Normal force (N) of gran/hertz/history at rest between two beads of diameter d."""
    kn, _ = hertz_mindlin_stiffness(contact_modulus, poisson_ratio)
    return kn * overlap * np.sqrt(overlap * fibre_diameter / 4.0)


def bead_tension(n_beads: int, bonds: pd.DataFrame) -> np.ndarray:
    """The tension (N) at each bead: the mean of its bonds' tensions (columns atom1, atom2,
    tension as yarnmd.tension.read_bond_dump gives them); NaN for a bead with no bond."""
    total = np.zeros(n_beads)
    count = np.zeros(n_beads)
    for column in ("atom1", "atom2"):
        index = bonds[column].to_numpy() - 1
        np.add.at(total, index, bonds["tension"].to_numpy())
        np.add.at(count, index, 1)
    with np.errstate(invalid="ignore", divide="ignore"):
        return total / count


def confinement(positions: np.ndarray, fibre: np.ndarray, brush: np.ndarray, bonds: pd.DataFrame,
                fibre_diameter: float, bead_spacing: float, contact_modulus: float, poisson_ratio: float,
                twist_angle: float, length: float, friction: float) -> pd.DataFrame:
    """One row per bead: its confinement by the contacts against its own t r / p^2.

    Columns: fibre, brush, r (m, from the yarn axis), z (m), tension t (N), own = t r theta^2 / L^2
    (N/m, the fibre's own confining line load, eq. 4's left side), load = the sum of the
    normal forces on the bead per unit length (N/m), load_other = the same from beads of the
    other brush only, contacts = the number of other fibres the bead touches, and
    kappa = friction * load_other / own (the eq. 5 friction of that bead as a multiple of 1,
    i.e. mu / mu_m times mu_m; see the module docstring).
    """
    i, j, overlap = contact_pairs(positions, fibre, fibre_diameter)
    f_n = hertz_normal_force(overlap, fibre_diameter, contact_modulus, poisson_ratio)
    n = len(positions)
    load = np.zeros(n)
    load_other = np.zeros(n)
    np.add.at(load, i, f_n)
    np.add.at(load, j, f_n)
    other = brush[i] != brush[j]
    np.add.at(load_other, i[other], f_n[other])
    np.add.at(load_other, j[other], f_n[other])
    neighbours = pd.DataFrame({"bead": np.concatenate([i, j]), "other": np.concatenate([fibre[j], fibre[i]])})
    contacts = neighbours.drop_duplicates().groupby("bead").size().reindex(range(n), fill_value=0).to_numpy()
    axis = positions[:, :2].mean(axis=0)
    r = np.hypot(positions[:, 0] - axis[0], positions[:, 1] - axis[1])
    t = bead_tension(n, bonds)
    own = t * r * twist_angle ** 2 / length ** 2
    with np.errstate(invalid="ignore", divide="ignore"):
        kappa = friction * load_other / bead_spacing / own
    return pd.DataFrame({"fibre": fibre, "brush": brush, "r": r, "z": positions[:, 2], "tension": t,
                         "own": own, "load": load / bead_spacing, "load_other": load_other / bead_spacing,
                         "contacts": contacts, "kappa": kappa})


def layer_summary(table: pd.DataFrame, radius: float, ends: float = 0.1) -> pd.DataFrame:
    """Medians of the confinement by layer: r / R in (0, 0.7], (0.7, 0.85], (0.85, inf), and all.

    Beads within ``ends`` (a fraction of the yarn's length) of either end are left out: the
    grips and the end forces act there. Columns: layer, beads, own, load, load_other,
    contacts, kappa, load_over_own (the medians, N/m where a load), and kappa_of_sums =
    mu_m sum(load_other) / sum(own) over the layer's beads, the layer's frictional line load
    over its own confinement (``friction`` of the table's kappa, recovered from it).
    """
    z0, z1 = table["z"].min(), table["z"].max()
    span = z1 - z0
    inner = table[(table["z"] > z0 + ends * span) & (table["z"] < z1 - ends * span) & (table["own"] > 0)]
    layer = pd.cut(inner["r"] / radius, [0.0, 0.7, 0.85, np.inf], labels=["r/R <= 0.7", "0.7 < r/R <= 0.85",
                                                                         "r/R > 0.85"])
    rows = []
    groups = list(inner.groupby(layer, observed=True)) + [("all", inner)]
    for name, group in groups:
        rows.append({"layer": name, "beads": len(group), "own": group["own"].median(),
                     "load": group["load"].median(), "load_other": group["load_other"].median(),
                     "contacts": group["contacts"].median(), "kappa": group["kappa"].median(),
                     "load_over_own": (group["load"] / group["own"]).median(),
                     "kappa_of_sums": float((group["kappa"] * group["own"]).sum() / group["own"].sum())})
    return pd.DataFrame(rows)
