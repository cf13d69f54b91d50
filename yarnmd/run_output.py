"""A finished run's files as ``yarnmd analyze`` reads them, checked first.

Each reader takes a path and raises :class:`SkipRun` with one line naming the file, the line
or field, and the value at fault, so that a damaged file is refused and not turned into a
wrong number: whole lines, the columns expected, every number finite, and the types yarnmd
writes in result.json. No LAMMPS here; the positions are read with MDAnalysis.
"""

from __future__ import annotations

import io
import json
import math
import warnings
from pathlib import Path

import numpy as np
import pandas as pd

from .files import read_text


class SkipRun(Exception):
    """A run that cannot be analysed; the message says why."""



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
        _check_numbers(name, body, first_line=i + 10)
        i, frame = i + 9 + count, frame + 1


def _check_numbers(name: str, lines: list[str], first_line: int) -> None:
    """SkipRun naming the file, the line and the value unless every value in ``lines`` (the
    body of a dump frame, lines ``first_line``...) is a finite number."""
    try:
        values = np.array(" ".join(lines).split(), dtype=float)
        if np.isfinite(values).all():
            return
    except ValueError:
        pass
    for k, line in enumerate(lines):  # find the first bad value, to name it
        for value in line.split():
            try:
                finite = math.isfinite(float(value))
            except ValueError:
                finite = False
            if not finite:
                raise SkipRun(f"{name}: line {first_line + k}: {value[:40]!r} is not a finite number")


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


def json_object(path: Path) -> dict:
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


def _short(value) -> str:
    text = repr(value)
    return text if len(text) <= 40 else text[:37] + "..."


def _number(value) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)


def check_result(result: dict) -> None:
    """SkipRun naming the field, its value and what it must be unless the fields of a finished
    run's result.json that analyze reads have the types yarnmd writes."""
    def refuse(key, value, allowed):
        raise SkipRun(f"result.json: {key} = {_short(value)}: {allowed}")

    def count(v):
        return isinstance(v, int) and not isinstance(v, bool) and v >= 0

    beads = result.get("beads")
    if not isinstance(beads, dict):
        refuse("beads", beads, "must be the object of bead parameters yarnmd writes")
    t0 = beads.get("stretching_tension")
    if not _number(t0) or t0 <= 0:
        refuse("beads.stretching_tension", t0, "must be a positive number (t_0, in N)")
    for key, what, ok in (("steps", "step counts", count),
                          ("wall_time_s", "wall times in s (or null)", lambda v: v is None or _number(v) and v >= 0)):
        value = result.get(key)
        if not isinstance(value, dict) or not all(ok(v) for v in value.values()):
            refuse(key, value, f"must be an object of {what} per stage, as yarnmd writes")
    ratio = result.get("T_M_over_T0", 1.0)
    if not _number(ratio) or ratio <= 0:
        refuse("T_M_over_T0", ratio, "must be a positive number")
    if not count(result.get("broken_bonds", 0)):
        refuse("broken_bonds", result["broken_bonds"], "must be a count of bonds")
    for key in ("versions", "friction_calibration"):
        if not isinstance(result.get(key) or {}, dict):
            refuse(key, result[key], "must be an object, as yarnmd writes")
    if not isinstance((result.get("friction_calibration") or {}).get("mu_m") or {}, dict):
        refuse("friction_calibration.mu_m", result["friction_calibration"]["mu_m"], "must be an object")


def read_history(path: Path, columns) -> pd.DataFrame:
    """The table of a history_<stage>.csv yarnmd wrote (or its .gz copy); SkipRun naming the
    file, the line and the value unless its lines are whole, it has ``columns`` and a row, and
    every cell but the text column ``phase`` is a finite number."""
    name = path.name
    try:
        text = read_text(path)
    except UnicodeDecodeError:
        raise SkipRun(f"{name} is not text (not UTF-8)") from None
    except (OSError, EOFError) as exc:
        raise SkipRun(f"{name} cannot be read: {exc}") from None
    if not text.endswith("\n"):
        raise SkipRun(f"{name} is truncated: its last line is cut short" if text else f"{name} is empty")
    lines = text.splitlines()
    header = lines[0].split(",")
    missing = [c for c in columns if c not in header]
    if missing:
        raise SkipRun(f"{name} has no column {missing[0]!r} (line 1 is {lines[0][:60]!r})")
    if len(lines) < 2:
        raise SkipRun(f"{name} has no rows")
    numeric = [k for k, c in enumerate(header) if c != "phase"]
    for n, line in enumerate(lines[1:], start=2):
        cells = line.split(",")
        if len(cells) != len(header):
            raise SkipRun(f"{name}: line {n} has {len(cells)} of {len(header)} cells: {line[:40]!r}")
        for k in numeric:
            try:
                finite = math.isfinite(float(cells[k]))
            except ValueError:
                finite = False
            if not finite:
                raise SkipRun(f"{name}: line {n}: {header[k]} = {cells[k][:40]!r}, not a finite number")
    return pd.read_csv(io.StringIO(text))
