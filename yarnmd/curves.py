"""Force-displacement curves as tensile testers export them: read one, write one.

No LAMMPS and no physics here: a file in, SI arrays out (and back). A tester's export is
a text table with, above the numbers, some lines of test metadata, a row of column names
and often a row of units; the numbers are separated by commas, semicolons, tabs or spaces,
and written with a decimal point or a decimal comma. :func:`read_curve` finds the layout
itself:

- the separator and the decimal mark are the first of (;  ,), (;  .), (tab ,), (tab .),
  (spaces .), (spaces ,), (comma .) under which the last lines of the file split into
  the same number (>= 2) of numbers;
- the numbers run from the first line of numbers to the last (a row between them that
  does not parse is an error naming its line, never skipped); lines above are the header,
  lines below (an "end of test") are ignored;
- the column names are the last non-numeric line above the numbers with as many fields;
  the line between it and the numbers, if any, is the units row; a name may instead
  carry its unit, as in ``Load (N)`` or ``Force[kN]``;
- a column is chosen by its name (case-insensitive, with or without its unit) or by its
  1-based position; its unit is the manifest's, or the file's, and the two must agree.

pandas parses the numbers. Every error is a :class:`CurveError` of one line that names the
file and the line, the column or the unit at fault.
"""

from __future__ import annotations

import io
import re
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd

from .errors import YarnmdError

#: Length units a tester writes, in m.
LENGTH_UNITS = {"m": 1.0, "cm": 1e-2, "mm": 1e-3, "um": 1e-6, "µm": 1e-6, "μm": 1e-6, "in": 0.0254}
#: Force units a tester writes, in N.
FORCE_UNITS = {"N": 1.0, "kN": 1e3, "mN": 1e-3, "cN": 1e-2, "gf": 9.80665e-3, "kgf": 9.80665, "lbf": 4.4482216152605}

#: (separator, decimal mark) tried in this order; None is any run of spaces or tabs.
LAYOUTS = [(";", ","), (";", "."), ("\t", ","), ("\t", "."), (None, "."), (None, ","), (",", ".")]
#: A curve needs at least this many rows to have a peak.
MIN_ROWS = 20

_STARTS_LIKE_A_NUMBER = re.compile(r'^\s*["\']?[-+]?[.,]?\d')
_UNIT_IN_NAME = re.compile(r"^(.*?)\s*[\(\[]\s*([^()\[\]]+?)\s*[\)\]]\s*$")


class CurveError(YarnmdError, ValueError):
    """A curve file that cannot be read as asked; the message names the file and what is wrong."""

    exit_status = 2


@dataclass(frozen=True)
class Curve:
    """One traction test: grip displacement (m) and force (N), shape (n,) each, in file order."""

    path: Path
    displacement: np.ndarray
    force: np.ndarray
    columns: tuple[str, str]          # the names of the two columns read
    units: tuple[str, str]            # their units as written (or as the manifest gave them)
    header: list[str] = field(default_factory=list)  # the lines above the numbers


def _fields(line: str, sep: str | None) -> list[str]:
    parts = line.split(sep) if sep is not None else line.split()
    return [p.strip().strip('"').strip("'").strip() for p in parts]


def _number(text: str, decimal: str) -> bool:
    if decimal == ",":
        if "." in text:
            return False
        text = text.replace(",", ".")
    try:
        float(text)
    except ValueError:
        return False
    return True


def _numeric(line: str, sep: str | None, decimal: str, width: int | None = None) -> bool:
    f = _fields(line, sep)
    return len(f) >= 2 and (width is None or len(f) == width) and all(_number(x, decimal) for x in f)


def _layout(name: str, lines: list[str]) -> tuple[str | None, str, int]:
    # the last lines that start like a number (a trailer such as "End of test" is not one)
    tail = [ln for ln in lines if _STARTS_LIKE_A_NUMBER.match(ln)][-10:]
    for sep, decimal in LAYOUTS:
        widths = {len(_fields(ln, sep)) for ln in tail}
        if len(widths) == 1 and all(_numeric(ln, sep, decimal) for ln in tail):
            return sep, decimal, widths.pop()
    if not tail:
        raise CurveError(f"{name}: no line of numbers in it (it is empty or holds only text)")
    raise CurveError(f"{name}: its last lines of numbers are not a table (fields separated by ';', ',', tabs or "
                     f"spaces, with a decimal point or comma): {tail[-1][:60]!r}")


def _unit_key(unit: str, table: dict) -> str | None:
    u = unit.strip().strip("()[]").strip()
    for key in table:
        if u == key or u.lower() == key.lower() and key not in ("mN", "MN"):
            return key
    return None


def _split_name(name: str) -> tuple[str, str | None]:
    m = _UNIT_IN_NAME.match(name)
    return (m.group(1), m.group(2)) if m else (name, None)


def read_curve(path: str | Path, displacement: str | int, force: str | int, displacement_unit: str | None = None,
               force_unit: str | None = None) -> Curve:
    """Read one test's displacement and force columns from a tester's export (see the module doc).

    displacement, force: a column name or its 1-based position; the units are the
    manifest's (``mm``, ``N``, ...: the keys of LENGTH_UNITS and FORCE_UNITS) or, when
    None, the file's own.
    """
    path = Path(path)
    name = path.name
    try:
        raw = path.read_bytes()
    except FileNotFoundError:
        raise CurveError(f"{path}: no such file") from None
    try:
        text = raw.decode("utf-8-sig")
    except UnicodeDecodeError:
        text = raw.decode("latin-1")  # Windows testers write cp1252 (a µ, a °)
    lines = text.splitlines()
    sep, decimal, width = _layout(name, lines)
    numeric = [_numeric(ln, sep, decimal, width) for ln in lines]
    start = numeric.index(True)
    last = len(numeric) - 1 - numeric[::-1].index(True)
    for i in range(start, last + 1):
        if lines[i].strip() and not numeric[i]:
            f = _fields(lines[i], sep)
            what = (f"has {len(f)} fields, not {width}" if len(f) != width else
                    f"{next(x for x in f if not _number(x, decimal))!r} is not a number")
            raise CurveError(f"{name}: line {i + 1}: {what} (the numbers run from line {start + 1} to {last + 1})")
    header = lines[:start]
    names, units = _header_rows(header, sep, decimal, width)
    columns = []
    for role, wanted, unit, table in (("displacement", displacement, displacement_unit, LENGTH_UNITS),
                                      ("force", force, force_unit, FORCE_UNITS)):
        columns.append(_column(name, role, wanted, unit, table, names, units, width))
    data = pd.read_csv(io.StringIO("\n".join(lines[start:last + 1])), sep=sep if sep is not None else r"\s+",
                       decimal=decimal, header=None, engine="python", skip_blank_lines=True, quotechar='"')
    if len(data) < MIN_ROWS:
        raise CurveError(f"{name}: {len(data)} rows of numbers; a curve needs at least {MIN_ROWS}")
    (di, dname, dunit), (fi, fname, funit) = columns
    x = data.iloc[:, di].to_numpy(float) * LENGTH_UNITS[dunit]
    f = data.iloc[:, fi].to_numpy(float) * FORCE_UNITS[funit]
    return Curve(path=path, displacement=x, force=f, columns=(dname, fname), units=(dunit, funit), header=header)


def _header_rows(header, sep, decimal, width) -> tuple[list[str] | None, list[str] | None]:
    """(names, units) from the lines above the numbers; None where the file has none."""
    rows = [_fields(ln, sep) for ln in header if ln.strip()][-2:]
    rows = [r for r in rows if len(r) == width and not all(_number(x, decimal) for x in r)]

    def unit_like(u: str) -> bool:
        return (not u.strip("()[] ") or u.strip().startswith(("(", "[")) or _unit_key(u, LENGTH_UNITS) is not None
                or _unit_key(u, FORCE_UNITS) is not None or u.strip() in ("s", "min", "%"))

    if len(rows) == 2 and all(unit_like(u) for u in rows[1]):
        return rows[0], rows[1]
    if rows:
        return rows[-1], None
    return None, None


def _column(name, role, wanted, unit, table, names, units, width) -> tuple[int, str, str]:
    """(0-based index, name, unit key) of one column; CurveError naming the file otherwise."""
    if isinstance(wanted, int) and not isinstance(wanted, bool):
        if not 1 <= wanted <= width:
            raise CurveError(f"{name}: {role} column {wanted}: the file has {width} columns (1 to {width})")
        index = wanted - 1
    else:
        if names is None:
            raise CurveError(f"{name}: no row of column names above the numbers; give the {role} column by its "
                             f"position (1 to {width})")
        plain = [_split_name(n)[0].lower() for n in names]
        key = str(wanted).strip().lower()
        hits = [i for i, n in enumerate(names) if n.lower() == key] or [i for i, p in enumerate(plain) if p == key]
        if not hits:
            raise CurveError(f"{name}: no {role} column {wanted!r}; its columns are "
                             + ", ".join(repr(n) for n in names))
        index = hits[0]
    column = names[index] if names else f"column {index + 1}"
    in_file = units[index] if units else (_split_name(names[index])[1] if names else None)
    file_key = _unit_key(in_file, table) if in_file else None
    if in_file and in_file.strip("()[] ") and file_key is None and unit is None:
        raise CurveError(f"{name}: column {column!r} is in {in_file!r}, which yarnmd does not know as a "
                         f"{'length' if table is LENGTH_UNITS else 'force'}; allowed: {', '.join(table)}")
    if unit is not None:
        given = _unit_key(unit, table)
        if given is None:
            raise CurveError(f"{name}: {role}_unit = {unit!r} is not a {'length' if table is LENGTH_UNITS else 'force'}"
                             f" unit; allowed: {', '.join(table)}")
        if file_key is not None and file_key != given:
            raise CurveError(f"{name}: column {column!r} is in {file_key} by the file, but the manifest says "
                             f"{role}_unit = {unit!r}")
        return index, column, given
    if file_key is None:
        raise CurveError(f"{name}: the unit of column {column!r} is not in the file; give {role}_unit in the "
                         f"manifest (one of {', '.join(table)})")
    return index, column, file_key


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
