"""Parameter sweeps: a sweep file names config values, each combination is one run folder.

A sweep file is TOML::

    [sweep]
    root = "sweep-runs"              # folders go under <root>/points/, relative to the file
    base = "base.toml"               # optional config file the points start from
    set = ["numerics.dump_interval=0"]   # fixed overrides, as yarnmd --set

    [vary]                           # every combination of these values is a point
    "material.friction" = [0.2, 0.5, 1.0]
    "protocol.twist_turns" = [0, 1, 2]

Instead of one ``[vary]`` table a file may hold several ``[[series]]``, each with its own
``vary`` table (and optional ``set`` list added to the sweep's): the points are the union
of the series' combinations, so each friction can have its own twists::

    [[series]]
    set = ["material.friction=1.0"]
    vary = {"protocol.twist_turns" = [0, 1.5, 3]}

Every point's config is validated when the sweep is read, so a bad value stops the sweep
before anything runs. A point's folder is named from its varied values and the hash of
its complete, normalised config (``friction=0.5_twist_turns=2_<hash>``): the same point
always lands in the same folder, and a changed base config makes new folders rather
than silently reusing old ones.

``workflows/Snakefile`` drives the points with Snakemake; this module is what it calls:
``python -m yarnmd.sweep run-point SWEEP POINT`` builds the point's folder if needed and
runs (or resumes) it.
"""

from __future__ import annotations

import argparse
import itertools
import json
import sys
from dataclasses import dataclass
from pathlib import Path

from .build import build, config_hash
from .config import Config, load_config, parse_override, read_toml
from .errors import ConfigError, YarnmdError
from .presets import PRESETS


@dataclass(frozen=True)
class Point:
    """One combination of the varied values."""

    name: str
    overrides: tuple[str, ...]
    config: Config


@dataclass(frozen=True)
class Sweep:
    path: Path
    root: Path
    base: Path | None
    fixed: tuple[str, ...]
    series: tuple  # ((extra fixed overrides, vary table), ...)
    preset: str | None = None  # yarnmd.presets: the values the base and the overrides start from

    @property
    def points_dir(self) -> Path:
        return self.root / "points"

    def points(self) -> list[Point]:
        out = {}
        for extra, vary in self.series:
            keys = list(vary)
            for values in itertools.product(*(vary[k] for k in keys)):
                varied = tuple(extra) + tuple(f"{k}={_toml(v)}" for k, v in zip(keys, values))
                cfg = load_config(self.base, self.fixed + varied, preset=self.preset)
                label = "_".join(f"{o.split('=')[0].split('.')[-1]}={_label(o.split('=', 1)[1])}" for o in varied)
                name = f"{label}_{config_hash(cfg)[:8]}" if label else config_hash(cfg)[:8]
                # a point named in two series is one point (same config, same folder)
                out.setdefault(config_hash(cfg), Point(name=name, overrides=self.fixed + varied, config=cfg))
        return list(out.values())

    def point(self, name: str) -> Point:
        for p in self.points():
            if p.name == name:
                return p
        raise YarnmdError(f"sweep: no point {name!r} in {self.path}")


def point_results(root: str | Path) -> list[dict]:
    """The result.json of every finished point under ``root``/points/, each with its folder
    name as ``"point"``; a line on stdout for each point that is not done."""
    out = []
    for path in sorted((Path(root) / "points").glob("*/result.json")):
        result = json.loads(path.read_text())
        if result.get("status") != "done":
            print(f"not done {path.parent.name}: {result.get('status')}: {result.get('error')}")
            continue
        out.append({"point": path.parent.name, **result})
    return out


def _toml(value) -> str:
    if isinstance(value, str):
        return '"' + value.replace('"', '\\"') + '"'
    if isinstance(value, bool):
        return "true" if value else "false"
    return repr(value)


def _label(text: str) -> str:
    """A value as it goes into a folder name: numbers in %g, strings without quotes, and
    no path separators ('hertz/history' becomes 'hertz-history')."""
    try:
        return f"{float(text):g}"
    except ValueError:
        return text.strip('"').replace("/", "-").replace("\\", "-")


def load_sweep(path: str | Path) -> Sweep:
    """Read and validate a sweep file (every point's config is validated too)."""
    path = Path(path).absolute()
    data = read_toml(path, what="sweep file")
    for key in data:
        if key not in ("sweep", "vary", "series"):
            raise ConfigError(key, data[key], "unknown section of a sweep file; allowed: sweep, vary, series")
    head = data.get("sweep", {})
    for key in head:
        if key not in ("root", "base", "preset", "set"):
            raise ConfigError(f"sweep.{key}", head[key], "unknown key; allowed keys: base, preset, root, set")
    preset = head.get("preset")
    if preset is not None and preset not in PRESETS:
        raise ConfigError("sweep.preset", preset, f"must be one of {', '.join(sorted(PRESETS))}")
    if "series" in data and "vary" in data:
        raise ConfigError("vary", data["vary"], "cannot stand beside [[series]]; put it in a series")
    series = []
    for i, entry in enumerate(data.get("series", [{"vary": data.get("vary", {})}])):
        where = f"series[{i}]" if "series" in data else "vary"
        for key in entry:
            if key not in ("set", "vary"):
                raise ConfigError(f"{where}.{key}", entry[key], "unknown key; allowed keys: set, vary")
        vary = entry.get("vary", {})
        for key, values in vary.items():
            if not isinstance(values, list) or not values:
                raise ConfigError(f"{where}.{key}", values, "must be a non-empty list of values")
            parse_override(f"{key}=0")  # the key must look like section.key
        series.append((tuple(_string_list(entry.get("set", []), f"{where}.set")), vary))
    base = (path.parent / head["base"]) if "base" in head else None
    sweep = Sweep(path=path, root=path.parent / head.get("root", "sweep-runs"), base=base,
                  fixed=tuple(_string_list(head.get("set", []), "sweep.set")), series=tuple(series),
                  preset=preset)
    sweep.points()  # validate every point now
    return sweep


def _string_list(value, field: str) -> list[str]:
    if not isinstance(value, list) or not all(isinstance(s, str) for s in value):
        raise ConfigError(field, value, "must be a list of 'section.key=value' strings")
    return value


def run_point(sweep: Sweep, name: str, ranks: int | None = None, quiet: bool = True) -> dict:
    """Build the point's folder if it is not there yet, then run or resume it."""
    from .simulation import run

    point = sweep.point(name)
    folder = sweep.points_dir / name
    if not (folder / "config.toml").exists():
        build(point.config, folder, force=folder.exists())
    return run(folder, quiet=quiet, ranks=ranks or point.config.numerics.mpi_ranks)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="python -m yarnmd.sweep")
    sub = parser.add_subparsers(dest="verb", required=True)
    p = sub.add_parser("points", help="list the points of a sweep")
    p.add_argument("sweep")
    p = sub.add_parser("run-point", help="build (if needed) and run one point")
    p.add_argument("sweep")
    p.add_argument("point")
    p.add_argument("--np", type=int, default=None)
    args = parser.parse_args(argv)
    try:
        sweep = load_sweep(args.sweep)
        if args.verb == "points":
            for point in sweep.points():
                print(point.name)
            return 0
        r = run_point(sweep, args.point, ranks=args.np)
        print(f"{args.point}: T_M/T_0 = {r['T_M_over_T0']:.4g}, H = {r['H']:.3g}")
        return 0
    except YarnmdError as exc:
        print(f"yarnmd: {exc}", file=sys.stderr)
        return exc.exit_status


if __name__ == "__main__":
    sys.exit(main())
