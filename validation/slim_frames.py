"""Slim the end frames that validation/ commits to what their readers use, losing no digit they read.

validation/confinement/measure.py (and the tests of yarnmd analyze) read committed end frames.
Their readers use, of a ``dump custom`` frame, the ids, fibres, brushes and unwrapped
positions, which MDAnalysis holds as float32; of a bond dump, the bonds' atoms and forces
(yarnmd.tension.read_bond_dump finds the columns by name). So each committed frame keeps
``id mol type xu yu zu`` with the positions printed as the float32 MDAnalysis makes of them, to
the 9 digits that give that float32 back (the forces fx fy fz are dropped), and each bond dump
keeps ``c_bond_atoms[1] c_bond_atoms[2] c_bond_force[2]`` as written (the index and the bond
lengths are dropped). Issue 24, point 13: this takes the frames validation/confinement reads from
25.4 MB to about 15 MB; what it measures comes out the same to all digits.

    python validation/slim_frames.py FILE.lammpstrj.gz|FILE_bonds.dump.gz ...   # in place, idempotent
"""

import gzip
import sys
from pathlib import Path

import numpy as np

FRAME_COLUMNS = ["id", "mol", "type", "xu", "yu", "zu"]
BOND_COLUMNS = ["c_bond_atoms[1]", "c_bond_atoms[2]", "c_bond_force[2]"]


def slim(text: str, columns: list[str], header: str, float32: tuple[str, ...] = ()) -> str:
    """``text`` (one or more dump frames) with only ``columns`` after each ``header`` line."""
    out, keep, f32 = [], None, []
    for line in text.splitlines():
        if line.startswith(header):
            names = line.split()[2:]
            keep = [names.index(c) for c in columns]
            f32 = [c in float32 for c in columns]
            out.append(" ".join(line.split()[:2] + columns))
        elif line.startswith("ITEM: "):
            keep = None
            out.append(line)
        elif keep is not None:
            fields = line.split()
            out.append(" ".join("%.9g" % np.float32(float(fields[k])) if f else fields[k]
                                for k, f in zip(keep, f32)))
        else:
            out.append(line)
    return "\n".join(out) + "\n"


def slim_file(path: Path) -> None:
    text = gzip.decompress(path.read_bytes()).decode()
    if path.name.endswith("_bonds.dump.gz"):
        new = slim(text, BOND_COLUMNS, "ITEM: ENTRIES")
    else:
        new = slim(text, FRAME_COLUMNS, "ITEM: ATOMS", float32=("xu", "yu", "zu"))
    if new != text:
        path.write_bytes(gzip.compress(new.encode(), 9, mtime=0))


if __name__ == "__main__":
    for name in sys.argv[1:]:
        slim_file(Path(name))
