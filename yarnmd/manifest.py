"""The manifest of ``yarnmd experiment``: a TOML file listing measured traction tests.

A manifest has ``[defaults]`` and ``[[series]]``, each series with its ``tests``; every key
of :data:`FIELDS` may be set at any level but ``file`` (a test's own), and a test's value
wins over its series', a series' over the defaults'. Numbers must be finite: a ``nan`` or
``inf`` is refused in one line naming the test and the field, like every other bad value.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

from .errors import YarnmdError

#: Every field a manifest may set: (type, default, what). Series and defaults may set any
#: but ``file``; a test's own value wins over its series', a series' over the defaults'.
FIELDS = {
    "file": (str, None, "the tester's export, relative to the manifest"),
    "name": (str, None, "a name (a test's default: its file name without folder and suffix)"),
    "fibre": (str, "", "the fibre, for the labels (cotton, flax, ...)"),
    "n_fibres": (int, None, "N, the number of fibres (strings) in the yarn, both brushes"),
    "fibre_diameter_mm": (float, None, "d, the fibre diameter in mm (for the packing fraction of a simulation)"),
    "radius_mm": (float, None, "R, the yarn radius in mm"),
    "length_mm": (float, None, "L, the overlap length of the two brushes in mm"),
    "twist_turns": (float, None, "theta / 2 pi, the twist in turns"),
    "friction": (float, None, "mu_m, the fibre-fibre friction coefficient, if known"),
    "speed_mm_per_min": (float, None, "the test speed in mm/min (the paper: 50)"),
    "T0_N": (float, None, "T_0 in N, when it is known from elsewhere (else: the zero-twist tests, or the fit)"),
    "displacement_column": ((str, int), None, "the displacement column: its name, or its position from 1 (else "
                                              "found by its name: Extension, Crosshead, Traversenweg, ...)"),
    "force_column": ((str, int), None, "the force column: its name, or its position from 1 (else found by its "
                                       "name: Load, Force, Standardkraft, ...)"),
    "specimen": ((str, int), None, "in a file holding several specimens or blocks: the one to read, by its name "
                                   "or its position from 1"),
    "displacement_unit": (str, None, "its unit (m, cm, mm, um, in), if the file does not say"),
    "force_unit": (str, None, "its unit (N, kN, mN, cN, gf, kgf, lbf), if the file does not say"),
    "smoothing": (int, 11, "samples in the running mean that finds the peak and the rupture"),
    "rupture_drop": (float, 0.15, "a rupture is a fall of the force by this fraction of T_M within `smoothing` "
                                  "samples"),
    "peak": (str, "parabola", "'parabola' (the vertex of a fit to the cap), 'running_mean' (its largest value) "
                              "or 'max' (the largest sample)"),
}
REQUIRED = ["file", "n_fibres", "radius_mm", "length_mm", "twist_turns"]
#: The values ``peak`` may take.
PEAK_RULES = ("parabola", "running_mean", "max")


class ManifestError(YarnmdError, ValueError):
    """A manifest that cannot be used; the message names the file, the test and the field."""

    exit_status = 2


# ---------------------------------------------------------------------------------------
# the manifest

@dataclass(frozen=True)
class TractionTest:
    """One traction test as the manifest describes it: ``values``, every field of FIELDS, in
    the manifest's units (mm, mm/min, N); ``radius``, ``length`` and ``twist_angle`` in m and rad."""

    series: str
    name: str
    path: Path
    values: dict  # every field of FIELDS, resolved

    @property
    def radius(self) -> float:
        return self.values["radius_mm"] * 1e-3

    @property
    def length(self) -> float:
        return self.values["length_mm"] * 1e-3

    @property
    def twist_angle(self) -> float:
        return 2 * math.pi * self.values["twist_turns"]


def _check(where: str, key: str, value, manifest: str):
    if key not in FIELDS:
        raise ManifestError(f"{manifest}: {where}: unknown field {key!r}; known: {', '.join(FIELDS)}")
    kind, _, what = FIELDS[key]
    kinds = kind if isinstance(kind, tuple) else (kind,)
    ok = (isinstance(value, kinds) and not isinstance(value, bool)) or (float in kinds and isinstance(value, int)
                                                                         and not isinstance(value, bool))
    if not ok:
        names = " or ".join({str: "a string", int: "an integer", float: "a number"}[k] for k in kinds)
        raise ManifestError(f"{manifest}: {where}: {key} = {value!r}: must be {names} ({what})")
    if isinstance(value, float) and not math.isfinite(value):
        raise ManifestError(f"{manifest}: {where}: {key} = {value!r}: must be a finite number ({what})")
    if key in ("n_fibres", "smoothing") and value < 1 or key in ("fibre_diameter_mm", "radius_mm", "length_mm",
                                                                  "speed_mm_per_min", "T0_N") and value <= 0:
        raise ManifestError(f"{manifest}: {where}: {key} = {value!r}: must be > 0 ({what})")
    if key in ("twist_turns", "friction") and value < 0:
        raise ManifestError(f"{manifest}: {where}: {key} = {value!r}: must be >= 0 ({what})")
    if key == "rupture_drop" and not 0 < value < 1:
        raise ManifestError(f"{manifest}: {where}: {key} = {value!r}: must be between 0 and 1 ({what})")
    if key == "peak" and value not in PEAK_RULES:
        raise ManifestError(f"{manifest}: {where}: peak = {value!r}: must be one of "
                            + ", ".join(repr(r) for r in PEAK_RULES))
    if key in ("displacement_column", "force_column", "specimen") and isinstance(value, int) and value < 1:
        raise ManifestError(f"{manifest}: {where}: {key} = {value!r}: a position counts from 1 ({what})")
    return float(value) if kinds == (float,) else value


def _table(where: str, raw, manifest: str, file_allowed: bool) -> dict:
    if not isinstance(raw, dict):
        raise ManifestError(f"{manifest}: {where}: must be a table of fields, not {raw!r}")
    out = {}
    for key, value in raw.items():
        if key in ("tests", "series"):
            continue
        if key == "file" and not file_allowed:
            raise ManifestError(f"{manifest}: {where}: 'file' belongs to a test ([[series.tests]]), not here")
        out[key] = _check(where, key, value, manifest)
    return out


def read_manifest(path: str | Path) -> list[TractionTest]:
    """The tests of a manifest, every field resolved (defaults < series < test)."""
    from .config import read_toml

    path = Path(path)
    data = read_toml(path, what="manifest")
    manifest = path.name
    unknown = set(data) - {"defaults", "series"}
    if unknown:
        raise ManifestError(f"{manifest}: unknown top-level entry {sorted(unknown)[0]!r}; a manifest has "
                            "[defaults] and [[series]] (each with its tests)")
    defaults = {k: d for k, (_, d, _) in FIELDS.items()}
    defaults.update(_table("[defaults]", data.get("defaults", {}), manifest, file_allowed=False))
    series_list = data.get("series")
    if not isinstance(series_list, list) or not series_list:
        raise ManifestError(f"{manifest}: no [[series]]; each series lists its tests, e.g. "
                            "tests = [{file = \"a.csv\", twist_turns = 0}]")
    tests, names = [], set()
    for k, raw in enumerate(series_list, start=1):
        if not isinstance(raw, dict):
            raise ManifestError(f"{manifest}: series {k}: must be a table, not {raw!r}")
        sname = raw.get("name", f"series {k}")
        if sname in names:
            raise ManifestError(f"{manifest}: series {k}: the name {sname!r} is already used by another series")
        names.add(sname)
        shared = {**defaults, **_table(f"series {sname!r}", raw, manifest, file_allowed=False)}
        raw_tests = raw.get("tests")
        if not isinstance(raw_tests, list) or not raw_tests:
            raise ManifestError(f"{manifest}: series {sname!r}: no tests; give tests = [{{file = ..., "
                                "twist_turns = ...}, ...]")
        for j, rt in enumerate(raw_tests, start=1):
            where = f"series {sname!r}, test {j}" + (f" ({rt['file']})" if isinstance(rt, dict) and
                                                      isinstance(rt.get("file"), str) else "")
            values = {**shared, **_table(where, rt, manifest, file_allowed=True)}
            missing = [key for key in REQUIRED if values.get(key) is None]
            if missing:
                raise ManifestError(f"{manifest}: {where}: {missing[0]} is missing ({FIELDS[missing[0]][2]})")
            values["name"] = rt.get("name", Path(values["file"]).stem)
            tests.append(TractionTest(series=sname, name=values["name"], path=path.parent / values["file"],
                                      values=values))
    return tests
