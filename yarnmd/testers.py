"""Tester exports as text: their encoding, their layout, and the tables of numbers in them.

No physics and no choice of columns here (that is :mod:`yarnmd.curves`): a file in, its
blocks of numbers out, each with its column names and units where the file gives them.

- **Refused at once**, in one line naming the layout: an xlsx or zip archive, an Excel
  97-2003 ``.xls``, any other binary file, XML and JSON, and a transposed table (one
  quantity per row).
- **The encoding**: UTF-8 (with or without a BOM) when the bytes are UTF-8, else what
  charset-normalizer detects (cp1252, latin-1, cp1250, Shift-JIS, ...); :attr:`Export.encoding`
  says which.
- **The separator and the decimal mark**: the first of (;  ,), (;  .), (tab ,), (tab .),
  (spaces .), (spaces ,), (comma .) under which the last lines of the file that start like
  a number split into the same number (>= 2) of numbers. Fields may be quoted and padded
  with spaces; numbers may have exponents or a leading dot (``.335``); an empty cell is NaN.
- **Blocks**: runs of lines of numbers of one width. One line that does not parse between
  two runs of the same width is an error naming its line, never skipped; runs separated by
  a header (two lines or more, or a line with another number of fields) are separate
  blocks (the specimens of a Bluehill file, the blocks of an MTS 793 ``.dat``). Runs shorter
  than :data:`MIN_ROWS` are metadata (above a block) or a trailer (below the last).
- **Names and units** of a block: the last non-numeric line above it with as many fields is
  the names row; a row of units between it and the numbers, if any, gives the units; a name
  may instead carry its unit (``Load (N)``, ``Force[kN]``, ``Kraft in N``, ``F / N``).
  Names repeated with a period (``Time, Force, Stroke, Time, Force, Stroke``) are
  specimens side by side (Shimadzu Trapezium), split into one block each, labelled by the
  row above the names.
"""

from __future__ import annotations

import csv
import re
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .errors import CurveError

#: Length units a tester writes, in m.
LENGTH_UNITS = {"m": 1.0, "cm": 1e-2, "mm": 1e-3, "um": 1e-6, "µm": 1e-6, "μm": 1e-6, "in": 0.0254}
#: Force units a tester writes, in N.
FORCE_UNITS = {"N": 1.0, "kN": 1e3, "mN": 1e-3, "cN": 1e-2, "gf": 9.80665e-3, "kgf": 9.80665, "lbf": 4.4482216152605}
#: Other units a units row holds (time, strain, stress, temperature).
OTHER_UNITS = {"s", "sec", "ms", "min", "h", "%", "-", "mm/mm", "mpa", "gpa", "kpa", "pa", "n/mm²", "n/mm2", "°c",
               "n/tex", "cn/tex", "1", "秒", "hz", "v", "mv", "c", "k", "rad", "deg", "°"}
#: (separator, decimal mark) tried in this order; None is any run of spaces or tabs.
LAYOUTS = [(";", ","), (";", "."), ("\t", ","), ("\t", "."), (None, "."), (None, ","), (",", ".")]
#: The code pages a tester's software writes, where not UTF-8 (a file of mostly digits is too
#: short a text for charset-normalizer to tell, say, cp1250 from the Baltic cp1257 or cp775).
ENCODINGS = {"cp1252": "cp1252 (Western, = latin-1 in letters)", "cp1250": "cp1250 (Central European)",
             "cp1251": "cp1251 (Cyrillic)", "cp1253": "cp1253 (Greek)", "cp1254": "cp1254 (Turkish)",
             "cp932": "cp932 (Shift-JIS)", "gb18030": "gb18030 (Chinese)", "cp949": "cp949 (Korean)",
             "big5": "big5 (Chinese)"}
#: The separators in words.
SEPARATOR_NAMES = {None: "space", ";": "semicolon", ",": "comma", "\t": "tab"}
#: A block needs at least this many rows to be a curve.
MIN_ROWS = 20
#: Where a header names the software that wrote the file (and its version, if it says).
SOFTWARE = re.compile(r"((?:testXpert|Bluehill|(?:MTS )?TestSuite|TRAPEZIUM|MTS ?793|TestWorks)[^;,|\t\"\r\n]*)",
                      re.IGNORECASE)

_STARTS_LIKE_A_NUMBER = re.compile(r'^\s*["\']?\s*[-+]?[.,]?\d')
_UNIT_IN_NAME = re.compile(r"^(.*?)\s*(?:[\(\[]\s*([^()\[\]]+?)\s*[\)\]]|\s+in\s+(\S+)|\s+/\s*(\S+))\s*$")


@dataclass(frozen=True)
class Block:
    """One table of numbers in an export: a specimen, or one block of an MTS 793 file.

    ``values`` has shape (rows, width), NaN for an empty cell; ``lines`` the 1-based file
    line of each row, shape (rows,); ``names`` and ``units`` (width,) or None where the
    file has none."""

    label: str
    values: np.ndarray
    lines: np.ndarray
    names: list[str] | None
    units: list[str] | None
    header: list[str] = field(default_factory=list)
    empty: np.ndarray | None = None  # (rows, width): the cells that were empty (NaN in values)

    @property
    def width(self) -> int:
        return self.values.shape[1]


@dataclass(frozen=True)
class Export:
    """A tester's export read as text: its blocks of numbers, the encoding it was read in,
    the software its header names (or None) and the layout found, in words."""

    path: Path
    encoding: str
    software: str | None
    layout: str
    blocks: list[Block]
    side_by_side: bool


def unit_key(unit: str, table: dict) -> str | None:
    """The key of ``table`` that ``unit`` names (case-insensitive but for mN), or None."""
    u = unit.strip().strip("()[]").strip()
    for key in table:
        if u == key or u.lower() == key.lower() and key not in ("mN", "MN"):
            return key
    return None


def split_name(name: str) -> tuple[str, str | None]:
    """(name, unit) of a column name that carries its unit (``Load (N)``), else (name, None)."""
    m = _UNIT_IN_NAME.match(name)
    if not m:
        return name, None
    unit = next(g for g in m.groups()[1:] if g)
    if m.group(3) or m.group(4):  # "Kraft in N", "F / N": only a known unit makes it one
        if unit_key(unit, LENGTH_UNITS) is None and unit_key(unit, FORCE_UNITS) is None \
                and unit.lower() not in OTHER_UNITS:
            return name, None
    return m.group(1), unit


def refuse_unsupported(name: str, raw: bytes) -> None:
    """A CurveError naming the layout, for files that are not text tables."""
    if raw.startswith(b"PK\x03\x04"):
        raise CurveError(f"{name}: an xlsx workbook or zip archive, not a text export; export the test from the "
                         "tester's software as CSV or TXT (or save the sheet as CSV)")
    if raw.startswith(b"\xd0\xcf\x11\xe0"):
        raise CurveError(f"{name}: an Excel 97-2003 (.xls) workbook, not a text export; save the sheet as CSV")
    if b"\x00" in raw[:4096] and not raw.startswith((b"\xff\xfe", b"\xfe\xff")):
        raise CurveError(f"{name}: a binary file (a raw data file of the tester's software?), not a text export; "
                         "export the test as CSV or TXT")


def decode(raw: bytes) -> tuple[str, str]:
    """(text, encoding name): UTF-8 (BOM or not) when the bytes are UTF-8, else what
    charset-normalizer finds among the code pages of :data:`ENCODINGS`, the first of them
    where several read the same text (latin-1 if it finds none)."""
    if raw.startswith(b"\xef\xbb\xbf"):
        return raw[3:].decode("utf-8"), "utf-8 with BOM"
    if raw.startswith((b"\xff\xfe", b"\xfe\xff")):
        return raw.decode("utf-16"), "utf-16"
    try:
        return raw.decode("utf-8"), "utf-8"
    except UnicodeDecodeError:
        pass
    from charset_normalizer import from_bytes

    best = from_bytes(raw, cp_isolation=list(ENCODINGS)).best()
    if best is None:
        return raw.decode("latin-1"), "latin-1 (no encoding detected)"
    encoding = next((e for e in ENCODINGS if e in best.could_be_from_charset), best.encoding)
    return raw.decode(encoding), ENCODINGS.get(encoding, encoding)


def split_fields(line: str, sep: str | None) -> list[str]:
    """The fields of one line, unquoted and stripped of padding."""
    if sep is None:
        parts = line.split()
    elif '"' in line:
        parts = next(csv.reader([line], delimiter=sep, skipinitialspace=True))
    else:
        parts = line.split(sep)
    return [p.strip().strip('"').strip("'").strip() for p in parts]


def to_number(text: str, decimal: str) -> float | None:
    """The number ``text`` writes with the decimal mark ``decimal``, NaN for an empty cell,
    None if it is not a number."""
    if not text:
        return float("nan")
    if decimal == ",":
        if "." in text:
            return None
        text = text.replace(",", ".")
    if "_" in text:
        return None
    try:
        return float(text)
    except ValueError:
        return None


def numbers(fields: list[str], decimal: str) -> list[float] | None:
    """The fields as numbers, if they are a row of numbers (>= 2 of them, the rest empty)."""
    values = [to_number(x, decimal) for x in fields]
    if any(v is None for v in values) or sum(bool(x) for x in fields) < 2:
        return None
    return values


def refuse_transposed(name: str, lines: list[str]) -> None:
    """A CurveError if the file holds one quantity per row: two lines or more that begin
    with a name and run on with more than MIN_ROWS numbers."""
    for sep in (";", "\t", ","):
        rows = [split_fields(ln, sep) for ln in lines if ln.count(sep) >= MIN_ROWS]
        named = [r for r in rows if to_number(r[0], ".") is None and (numbers(r[1:], ",") or numbers(r[1:], "."))]
        if len(named) >= 2:
            raise CurveError(f"{name}: a transposed table (one quantity per row, {len(named[0])} fields across), "
                             "which yarnmd does not read; transpose it so that each quantity is a column")


def find_layout(name: str, lines: list[str]) -> tuple[str | None, str]:
    """(separator, decimal mark) of the table at the end of the file (see the module doc)."""
    tail = [ln for ln in lines if _STARTS_LIKE_A_NUMBER.match(ln)][-10:]
    for sep, decimal in LAYOUTS:
        rows = [split_fields(ln, sep) for ln in tail]
        if tail and len({len(r) for r in rows}) == 1 and all(numbers(r, decimal) for r in rows):
            return sep, decimal
    refuse_transposed(name, lines)
    if not tail:
        raise CurveError(f"{name}: no line of numbers in it (it is empty or holds only text)")
    raise CurveError(f"{name}: its last lines of numbers are not a table (fields separated by ';', ',', tabs or "
                     f"spaces, with a decimal point or comma): {tail[-1][:60]!r}")


def _is_units_row(row: list[str]) -> bool:
    def unit_like(u: str) -> bool:
        u = u.strip()
        return (not u.strip("()[] ") or u.startswith(("(", "[")) or unit_key(u, LENGTH_UNITS) is not None
                or unit_key(u, FORCE_UNITS) is not None or u.lower() in OTHER_UNITS)
    return all(unit_like(u) for u in row)


def header_rows(header: list[list[str]], width: int, decimal: str) -> tuple[list[str] | None, list[str] | None, int]:
    """(names, units, rows used) from the rows of fields above a block; None where the file
    has none. Trailing empty fields beyond the block's width are dropped."""
    rows = []
    for r in header[-2:]:
        while len(r) > width and not r[-1]:
            r = r[:-1]
        rows.append(r)
    if len(rows) == 2 and all(len(r) == width for r in rows) and _is_units_row(rows[1]) \
            and not _is_units_row(rows[0]):
        return rows[0], rows[1], 2
    if rows and len(rows[-1]) == width and not numbers(rows[-1], decimal) and not _is_units_row(rows[-1]):
        return rows[-1], None, 1
    return None, None, 0


def _runs(name: str, lines: list[str], sep, decimal) -> list[dict]:
    """Runs of rows of numbers of one width, each with the non-numeric lines above it."""
    runs, gap = [], []
    for i, line in enumerate(lines):
        if not line.strip():
            continue
        f = split_fields(line, sep)
        row = numbers(f, decimal)
        if row is None:
            gap.append((i, f))
            continue
        last = runs[-1] if runs else None
        if last is not None and not gap and len(row) == last["width"]:
            last["rows"].append(row)
            last["lines"].append(i + 1)
            last["empty"].append([not x for x in f])
            continue
        if last is not None and len(last["rows"]) >= 1:
            span = f"(the numbers run from line {last['lines'][0]} to {i + 1})"
            if not gap:
                raise CurveError(f"{name}: line {i + 1}: has {len(row)} fields, not {last['width']} {span}")
            if len(gap) == 1 and len(row) == last["width"] and (
                    len(gap[0][1]) == last["width"] or _STARTS_LIKE_A_NUMBER.match(lines[gap[0][0]])):
                j, g = gap[0]
                what = (f"has {len(g)} fields, not {last['width']}" if len(g) != last["width"] else
                        f"{next(x for x in g if to_number(x, decimal) is None)!r} is not a number")
                raise CurveError(f"{name}: line {j + 1}: {what} {span}")
        runs.append({"width": len(row), "rows": [row], "lines": [i + 1], "header": gap, "empty": [[not x for x in f]]})
        gap = []
    return runs


def _label(header: list[list[str]], used: int, k: int, what: str) -> str:
    above = [r for r in header[:len(header) - used] if any(r)]
    if above:
        text = " ".join(x for x in above[-1] if x)
        if text and len(text) <= 60 and not SOFTWARE.search(text):
            return text
    return f"{what} {k}"


def _side_by_side(block: Block, header: list[list[str]], used: int) -> list[Block] | None:
    names, width = block.names, block.width
    if names is None:
        return None
    low = [n.lower() for n in names]
    for period in range(2, width // 2 + 1):
        if width % period or any(low[j] != low[j % period] for j in range(width)):
            continue
        above = header[len(header) - used - 1] if len(header) > used else []
        out = []
        for s in range(width // period):
            cols = slice(s * period, (s + 1) * period)
            v = block.values[:, cols]
            keep = ~np.all(np.isnan(v), axis=1)
            label = above[s * period] if len(above) > s * period and above[s * period] else f"specimen {s + 1}"
            out.append(Block(label, v[keep], block.lines[keep], names[cols],
                             block.units[cols] if block.units else None, block.header, block.empty[keep][:, cols]))
        return out
    return None


def read_export(path: str | Path) -> Export:
    """The blocks of numbers of a tester's export (see the module doc)."""
    path = Path(path)
    name = path.name
    try:
        raw = path.read_bytes()
    except FileNotFoundError:
        raise CurveError(f"{path}: no such file") from None
    except IsADirectoryError:
        raise CurveError(f"{path}: a folder, not a tester's export") from None
    refuse_unsupported(name, raw)
    text, encoding = decode(raw)
    start = text.lstrip()[:200]
    if start.startswith("<"):
        raise CurveError(f"{name}: an XML or HTML document, not a text table; export the test as CSV or TXT")
    if start.startswith(("{", "[")) and not _STARTS_LIKE_A_NUMBER.match(start[1:]):
        raise CurveError(f"{name}: a JSON document, not a text table; export the test as CSV or TXT")
    lines = text.splitlines()
    sep, decimal = find_layout(name, lines)
    runs = _runs(name, lines, sep, decimal)
    long = [r for r in runs if len(r["rows"]) >= MIN_ROWS]
    if not long:
        refuse_transposed(name, lines)
        n = max(len(r["rows"]) for r in runs)
        raise CurveError(f"{name}: {n} rows of numbers; a curve needs at least {MIN_ROWS}")
    blocks, side = [], False
    previous_end = 0
    for k, r in enumerate(long, start=1):
        header_lines = [i for i in range(previous_end, r["lines"][0] - 1) if lines[i].strip()]
        header = [split_fields(lines[i], sep) for i in header_lines if numbers(split_fields(lines[i], sep),
                                                                                decimal) is None]
        names, units, used = header_rows(header, r["width"], decimal)
        block = Block(_label(header, used, k, "block"), np.array(r["rows"], float), np.array(r["lines"]),
                      names, units, [lines[i] for i in header_lines], np.array(r["empty"], bool))
        split = _side_by_side(block, header, used)
        side = side or split is not None
        blocks += split or [block]
        previous_end = r["lines"][-1]
    found = SOFTWARE.search("\n".join(lines[:blocks[0].lines[0]]))
    software = found.group(1).strip(" :") if found else None
    layout = (f"{SEPARATOR_NAMES[sep]}-separated, decimal "
              f"{'comma' if decimal == ',' else 'point'}, {len(blocks)} "
              + ("specimens side by side" if side else "blocks one below another" if len(blocks) > 1 else "block"))
    return Export(path, encoding, software, layout, blocks, side)
