"""Force-displacement curves as tensile testers export them: read one, write one.

No LAMMPS and no physics here: a file in, SI arrays out (and back). :mod:`yarnmd.testers`
reads the file's encoding, layout and blocks of numbers; :func:`read_curve` then picks

- the block: the only one that has both columns, or the manifest's ``specimen`` (its
  name or its position from 1) where a file holds several specimens or blocks;
- the two columns: by the manifest's name (case-insensitive, with or without its unit) or
  1-based position, or else by the names testers give them (:data:`FORCE_NAMES`,
  :data:`DISPLACEMENT_NAMES`, in English, German, French, Italian, Polish and Japanese); a
  name met by two columns is refused, and the choice is said in :attr:`Curve.notes`;
- their units: the manifest's, or the file's, and the two must agree.

Every sample must be a finite number: a ``nan``, an ``inf`` or an empty cell is refused in
one line naming the file, the line and the value. A force negative throughout (a frame
that records tension as negative) has its sign flipped, and a displacement that only
decreases too, each with a note. Every error is a :class:`CurveError` of one line.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .errors import CurveError  # noqa: F401 (raised here; defined in errors for yarnmd.testers)
from .testers import FORCE_UNITS, LENGTH_UNITS, MIN_ROWS, Block, read_export, split_name, unit_key

#: The names testers give the force column, lower case, without units.
FORCE_NAMES = ("load", "force", "kraft", "standardkraft", "carico", "forza", "charge", "obciążenie", "siła",
               "試験力")
#: The names testers give the displacement column, lower case, without units.
DISPLACEMENT_NAMES = ("extension", "displacement", "crosshead", "stroke", "traversenweg", "verformung", "weg",
                      "corsa", "spostamento", "déplacement", "przemieszczenie", "ストローク")


@dataclass(frozen=True)
class Curve:
    """One traction test: grip displacement (m) and force (N), shape (n,) each, in file order."""

    path: Path
    displacement: np.ndarray
    force: np.ndarray
    columns: tuple[str, str]          # the names of the two columns read
    units: tuple[str, str]            # their units as written (or as the manifest gave them)
    header: list[str] = field(default_factory=list)  # the lines above the numbers
    lines: np.ndarray | None = None   # the 1-based file line of each sample, shape (n,)
    notes: tuple[str, ...] = ()       # what was chosen or changed, one line each
    encoding: str = "utf-8"
    software: str | None = None       # as the file's header names it


def read_curve(path: str | Path, displacement: str | int | None = None, force: str | int | None = None,
               displacement_unit: str | None = None, force_unit: str | None = None,
               specimen: str | int | None = None) -> Curve:
    """Read one test's displacement and force columns from a tester's export (see the module doc).

    displacement, force: a column name or its 1-based position, or None to find it by its
    name; units: the manifest's (``mm``, ``N``, ...: the keys of LENGTH_UNITS and
    FORCE_UNITS) or, when None, the file's own; specimen: a block's name or 1-based position.
    """
    export = read_export(path)
    name = export.path.name
    what = "specimens" if export.side_by_side or len(export.blocks) > 1 and not _mts_blocks(export) else "blocks"
    wanted = ((displacement, displacement_unit, LENGTH_UNITS, DISPLACEMENT_NAMES),
              (force, force_unit, FORCE_UNITS, FORCE_NAMES))
    if specimen is not None:
        k = _pick(name, export.blocks, specimen, what)
        block = export.blocks[k]
        columns = [_column(name, role, w, u, t, vocab, block) for role, (w, u, t, vocab) in
                   zip(("displacement", "force"), wanted)]
    else:
        found, first_error = [], None
        for k, block in enumerate(export.blocks):
            try:
                found.append((k, block, [_column(name, role, w, u, t, vocab, block) for role, (w, u, t, vocab) in
                                         zip(("displacement", "force"), wanted)]))
            except CurveError as exc:
                first_error = first_error or exc
        if not found:
            raise first_error
        if len(found) > 1:
            raise CurveError(f"{name}: holds {len(found)} {what} with these columns ("
                             + ", ".join(f"{k + 1}: {b.label!r}" for k, b, _ in found)
                             + f"); choose one with specimen = 1 to {len(export.blocks)} (or its name) in the manifest")
        k, block, columns = found[0]
    if len(block.values) < MIN_ROWS:
        raise CurveError(f"{name}: {block.label!r} has {len(block.values)} rows of numbers; a curve needs at least "
                         f"{MIN_ROWS}")
    (di, dname, dunit, dauto), (fi, fname, funit, fauto) = columns
    x = _finite(name, block, di, "displacement", dunit, LENGTH_UNITS)
    f = _finite(name, block, fi, "force", funit, FORCE_UNITS)
    where = f"{what[:-1]} {k + 1} of {len(export.blocks)} ({block.label!r}), " if len(export.blocks) > 1 else ""
    how = "found by their names" if dauto and fauto else "found by its name" if dauto or fauto else "as named"
    notes = [f"{name}: {where}columns {dname!r} ({dunit}) and {fname!r} ({funit}), {how}; read as {export.encoding}"
             + (f", {export.software}" if export.software else "") + f"; {export.layout}"]
    low, high = np.percentile(f, [1, 99])  # not fooled by a spike
    if low < 0 and high <= 0.1 * -low:
        notes.append(f"{name}: the force {fname!r} is negative throughout (from {f.min():.4g} to {f.max():.4g} N): "
                     "read as a tension, its sign flipped")
        f = -f
    low, high = np.percentile(x - x[0], [1, 99])
    if low < 0 and high <= 0.1 * -low:
        notes.append(f"{name}: the displacement {dname!r} decreases throughout: its sign flipped")
        x = -x
    return Curve(path=export.path, displacement=x, force=f, columns=(dname, fname), units=(dunit, funit),
                 header=block.header, lines=block.lines, notes=tuple(notes), encoding=export.encoding,
                 software=export.software)


def _mts_blocks(export) -> bool:
    """Whether the blocks are an MTS 793 file's (of different widths), not specimens."""
    return len({b.width for b in export.blocks}) > 1


def _pick(name: str, blocks: list[Block], specimen, what: str) -> int:
    labels = ", ".join(f"{k + 1}: {b.label!r}" for k, b in enumerate(blocks))
    if isinstance(specimen, int):
        if not 1 <= specimen <= len(blocks):
            raise CurveError(f"{name}: specimen = {specimen}: the file holds {len(blocks)} {what} ({labels})")
        return specimen - 1
    hits = [k for k, b in enumerate(blocks) if b.label.strip().lower() == str(specimen).strip().lower()]
    if len(hits) != 1:
        raise CurveError(f"{name}: specimen = {specimen!r}: {'no' if not hits else len(hits)} {what} of that name; "
                         f"its {what} are {labels}")
    return hits[0]


def _finite(name: str, block: Block, index: int, role: str, unit: str, table: dict) -> np.ndarray:
    """One column in SI units; CurveError on the first sample that is not a finite number."""
    raw = block.values[:, index]
    si = raw * table[unit]
    bad = np.flatnonzero(~np.isfinite(si))
    if bad.size:
        i = int(bad[0])
        value = "an empty cell" if block.empty[i, index] else f"{raw[i]:g} {unit}"
        raise CurveError(f"{name}: line {block.lines[i]}: the {role} is {value}: every sample must be a finite "
                         f"number ({bad.size} such sample{'s' if bad.size > 1 else ''} in the file)")
    return si


def _by_name(name: str, role: str, names: list[str] | None, width: int, vocab) -> int:
    """The column named like a ``role`` column by testers; CurveError if none or several."""
    if names is None:
        raise CurveError(f"{name}: no row of column names above the numbers; give {role}_column in the manifest "
                         f"by its position (1 to {width})")
    plain = [" ".join(split_name(n)[0].lower().split()) for n in names]
    hits = [i for i, p in enumerate(plain) if p in vocab] or [
        i for i, p in enumerate(plain) if any(re.search(rf"(?<!\w){re.escape(t)}(?!\w)", p) for t in vocab)]
    if not hits:
        raise CurveError(f"{name}: no column is named like a {role} ({', '.join(vocab[:5])}, ...); its columns are "
                         + ", ".join(repr(n) for n in names) + f"; give {role}_column in the manifest")
    if len(hits) > 1:
        raise CurveError(f"{name}: {len(hits)} columns could be the {role}: " + ", ".join(repr(names[i]) for i in hits)
                         + f"; give {role}_column in the manifest")
    return hits[0]


def _column(name, role, wanted, unit, table, vocab, block: Block) -> tuple[int, str, str, bool]:
    """(0-based index, name, unit key, found by its name) of one column of ``block``;
    CurveError naming the file otherwise."""
    names, units, width = block.names, block.units, block.width
    auto = wanted is None
    if auto:
        index = _by_name(name, role, names, width, vocab)
    elif isinstance(wanted, int) and not isinstance(wanted, bool):
        if not 1 <= wanted <= width:
            raise CurveError(f"{name}: {role} column {wanted}: the file has {width} columns (1 to {width})")
        index = wanted - 1
    else:
        if names is None:
            raise CurveError(f"{name}: no row of column names above the numbers; give the {role} column by its "
                             f"position (1 to {width})")
        plain = [split_name(n)[0].lower() for n in names]
        key = str(wanted).strip().lower()
        hits = [i for i, n in enumerate(names) if n.lower() == key] or [i for i, p in enumerate(plain) if p == key]
        if not hits:
            raise CurveError(f"{name}: no {role} column {wanted!r}; its columns are "
                             + ", ".join(repr(n) for n in names))
        index = hits[0]
    column = names[index] if names else f"column {index + 1}"
    in_file = units[index] if units else (split_name(names[index])[1] if names else None)
    file_key = unit_key(in_file, table) if in_file else None
    if in_file and in_file.strip("()[] ") and file_key is None and unit is None:
        raise CurveError(f"{name}: column {column!r} is in {in_file!r}, which yarnmd does not know as a "
                         f"{'length' if table is LENGTH_UNITS else 'force'}; allowed: {', '.join(table)}")
    if unit is not None:
        given = unit_key(unit, table)
        if given is None:
            raise CurveError(f"{name}: {role}_unit = {unit!r} is not a {'length' if table is LENGTH_UNITS else 'force'}"
                             f" unit; allowed: {', '.join(table)}")
        if file_key is not None and file_key != given:
            raise CurveError(f"{name}: column {column!r} is in {file_key} by the file, but the manifest says "
                             f"{role}_unit = {unit!r}")
        return index, column, given, auto
    if file_key is None:
        raise CurveError(f"{name}: the unit of column {column!r} is not in the file; give {role}_unit in the "
                         f"manifest (one of {', '.join(table)})")
    return index, column, file_key, auto


def write_curve(path: str | Path, displacement, force, header: list[str] | None = None, time=None) -> Path:
    """Write a curve as a tester exports it: metadata lines, a names row, a units row, then
    comma-separated numbers (displacement in mm, force in N; seconds if ``time`` is given).
    The numbers keep 7 significant digits."""
    from .files import atomic_write_text

    path = Path(path)
    lines = list(header or [])
    cols = {"Extension": (np.asarray(displacement, float) * 1e3, "(mm)"), "Load": (np.asarray(force, float), "(N)")}
    if time is not None:
        cols = {"Time": (np.asarray(time, float), "(s)"), **cols}
    lines.append(",".join(f'"{k}"' for k in cols))
    lines.append(",".join(f'"{u}"' for _, u in cols.values()))
    values = np.column_stack([v for v, _ in cols.values()])
    lines += [",".join(f"{v:.7g}" for v in row) for row in values]
    atomic_write_text(path, "\n".join(lines) + "\n")
    return path
