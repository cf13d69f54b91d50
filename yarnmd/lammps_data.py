"""LAMMPS data file of a yarn (``atom_style bpm/sphere``), written from a YarnGeometry.

Columns of the Atoms section: ``id mol type diameter density x y z`` with the molecule ID
the fibre (1..N) and the type the brush (1 = A, 2 = B). One bond type, the backbone.
The writer takes a path or an open text file, so tests can round-trip through StringIO.

With bending stiffness (``beads.angle_stiffness`` > 0) the atom style is ``hybrid
bpm/sphere angle``: the Atoms columns become ``id type x y z mol diameter density``
(:data:`ATOM_STYLE_BENDING`), and an Angles section lists each pair of successive bonds.
"""

from __future__ import annotations

import io
from pathlib import Path
from typing import TextIO

import numpy as np

from .beads import BeadModel
from .geometry import YarnGeometry

#: The Atoms columns, as MDAnalysis wants them: ``DATAParser(..., atom_style=ATOM_STYLE)``.
ATOM_STYLE = "id resid type diameter density x y z"
ATOM_STYLE_BENDING = "id type x y z resid diameter density"


def write_data(target: str | Path | TextIO, geometry: YarnGeometry, beads: BeadModel) -> None:
    """Write the data file to ``target`` (a path or an open text file)."""
    if isinstance(target, (str, Path)):
        with open(target, "w") as fh:
            write_data(fh, geometry, beads)
        return
    g = geometry
    margin = 2.0 * g.fibre_diameter
    lo = g.positions.min(axis=0) - margin
    hi = g.positions.max(axis=0) + margin
    bonds = g.bonds
    bending = beads.angle_stiffness > 0
    angles = g.angles if bending else np.zeros((0, 3), int)
    fh = target
    fh.write(f"yarnmd yarn: {g.n_fibres} fibres, {g.n_beads} beads (units si)\n\n")
    fh.write(f"{g.n_beads} atoms\n2 atom types\n{len(bonds)} bonds\n1 bond types\n")
    if bending:
        fh.write(f"{len(angles)} angles\n1 angle types\n")
    fh.write("\n")
    for axis, (a, b) in zip("xyz", zip(lo, hi)):
        fh.write(f"{a:.10g} {b:.10g} {axis}lo {axis}hi\n")
    ids = np.arange(1, g.n_beads + 1)
    mol, kind = g.fibre + 1, g.brush[g.fibre] + 1
    size, density = np.full(g.n_beads, g.fibre_diameter), np.full(g.n_beads, beads.bead_density)
    x, y, z = g.positions.T
    if bending:
        fh.write("\nAtoms # hybrid\n\n")
        table = np.column_stack([ids, kind, x, y, z, mol, size, density])
        fmt = ["%d", "%d", "%.12g", "%.12g", "%.12g", "%d", "%.10g", "%.10g"]
    else:
        fh.write("\nAtoms # bpm/sphere\n\n")
        table = np.column_stack([ids, mol, kind, size, density, x, y, z])
        fmt = ["%d", "%d", "%d", "%.10g", "%.10g", "%.12g", "%.12g", "%.12g"]
    buf = io.StringIO()
    np.savetxt(buf, table, fmt=fmt)
    fh.write(buf.getvalue())
    fh.write("\nBonds\n\n")
    buf = io.StringIO()
    np.savetxt(buf, np.column_stack([np.arange(1, len(bonds) + 1), np.ones(len(bonds), int), bonds + 1]),
               fmt="%d")
    fh.write(buf.getvalue())
    if bending:
        fh.write("\nAngles\n\n")
        buf = io.StringIO()
        np.savetxt(buf, np.column_stack([np.arange(1, len(angles) + 1), np.ones(len(angles), int), angles + 1]),
                   fmt="%d")
        fh.write(buf.getvalue())
