"""A campaign: many run folders analysed once into a small table, and the tables made from it.

A campaign is a folder whose run folders (``runs/points/*`` for a sweep) each yield one row
of ``yarnmd analyze`` (:func:`yarnmd.analysis.analyze_run`). Reading the end frames of a
hundred runs is slow and the frames are large, so :func:`write_cache` analyses them once
and keeps each run's row, its eq. 5 exponents per fibre and a fingerprint of its
``config.toml`` and ``result.json`` in ``analysed_runs.jsonl.gz`` (a few kB per run).
:func:`load_campaign` gives the same :class:`~yarnmd.analysis.Analysis` back from that
file alone, with the histories read from the run folders (``history_separate.csv``, or its
``.gz``) and one end frame, that of the most twisted run, for the yarn figure. It refuses
a cache that no longer matches its runs: a run changed, added or removed since.

Then the tables every campaign makes, the same way:

- :func:`series`: the runs grouped by (twist hold, N, mu_m, loading rate), or any columns;
- :func:`fit_through_origin` and :func:`fit_line`: least squares through the origin, and
  with a free intercept, both with standard errors (thin wrappers, to move to one fits
  module); :func:`series_fits`: ln(T_M/T_0) = alpha mu_m theta^2 R / L per series;
- :func:`quasi_static_pairs`: each run beside the same point run at twice its loading
  rate; a quasi-static run changes little when its rate is halved.

Example, for a campaign of your own::

    from yarnmd import campaign

    campaign.write_cache("my_campaign")               # once the runs are done (reads the frames)
    a = campaign.load_campaign("my_campaign")        # seconds: the cache, the histories
    a.write("my_campaign/analysis")                  # results.csv, fit.json, figures, report.md
    for (hold, n, mu, rate), fit in campaign.series_fits(a.table).items():
        print(hold, n, mu, rate, fit.verdict)
    pairs = campaign.quasi_static_pairs(a.table, ["twist_hold", "N", "mu_m", "theta_nominal"])
    print(pairs[["N", "ln_T_M_over_T0_fast", "ln_T_M_over_T0_slow"]])
"""

from __future__ import annotations

import gzip
import hashlib
import io
import json
from pathlib import Path

import numpy as np
import pandas as pd

from .analysis import Analysis, TwistLawFit, analyze_run, find_runs, fit_twist_law
from .fits import line_fit, slope_through_origin
from .run_output import read_positions
from .errors import YarnmdError
from .files import run_file

#: The cache's file name, in the campaign folder.
CACHE = "analysed_runs.jsonl.gz"
#: The run folders of a sweep, relative to its campaign folder.
POINTS = ("runs/points/*",)
#: The columns a campaign's series are formed by: twist hold, N, mu_m, loading rate (per L/c).
SERIES = ("twist_hold", "N", "mu_m", "loading_rate")
#: The end frames a run's analysis reads (a run without them is not analysed again).
FRAMES = ("twist_end.lammpstrj", "separate_end.lammpstrj")
#: The files a run's fingerprint covers (those that exist): what a run was asked to do and
#: what it gave, both committed (state.json and the restarts are not).
FINGERPRINTED = ("config.toml", "result.json")


class CacheError(YarnmdError):
    """A campaign cache that is missing or does not match the runs it came from."""


def fingerprint(folder: str | Path) -> str:
    """sha256 (hex, 16 digits) of the run folder's config.toml and result.json."""
    h = hashlib.sha256()
    for name in FINGERPRINTED:
        path = Path(folder) / name
        h.update(name.encode() + b"\0" + (path.read_bytes() if path.exists() else b"-") + b"\0")
    return h.hexdigest()[:16]


def _plain(value):
    """A row value as JSON writes it back the same: numpy scalars as Python numbers."""
    return value.item() if isinstance(value, np.generic) else value


def _entry(folder: Path, root: Path, row: dict | None = None, reason: str | None = None) -> dict:
    entry = {"run": folder.relative_to(root).as_posix(), "fingerprint": fingerprint(folder)}
    if row is None:
        return {**entry, "skipped": reason}
    # the run's path is kept relative to the campaign (above), so the cache does not depend on where it sits
    entry["row"] = {k: _plain(v) for k, v in row.items() if not k.startswith("_") and k != "run"}
    exps = row.get("_exponents")
    entry["exponents"] = None if exps is None else {c: [_plain(v) for v in exps[c]] for c in exps.columns}
    return entry


def _runs(root: Path, patterns) -> list[Path]:
    """The run folders of ``patterns`` as ``yarnmd analyze`` finds them (skipped ones too)."""
    return find_runs([root / p for p in patterns])


def write_cache(campaign: str | Path, patterns=POINTS, profiles: bool = True) -> Path:
    """Analyse every run folder of ``campaign`` (``patterns`` relative to it) and write its
    cache, ``campaign/analysed_runs.jsonl.gz``: one JSON line per run (analysed or skipped
    with the reason), gzipped without a time stamp, so the same runs give the same bytes. A
    run already in the cache, unchanged and without its end frames keeps its cached row.
    Returns the cache's path."""
    root = Path(campaign).resolve()
    folders = _runs(root, patterns)
    # a run analysed before, unchanged since and whose frames are gone (not committed) keeps its row
    kept = {e["run"]: e for e in read_cache(root)[1] if "row" in e} if (root / CACHE).exists() else {}
    lines = [json.dumps({"yarnmd_campaign_cache": 1, "patterns": list(patterns), "profiles": profiles})]
    for folder in folders:
        old = kept.get(folder.relative_to(root).as_posix())
        if old and old["fingerprint"] == fingerprint(folder) and not all(run_file(folder, f).exists() for f in FRAMES):
            lines.append(json.dumps(old))
            continue
        a = Analysis([folder], profiles=profiles).compute()
        lines.append(json.dumps(_entry(folder, root, a.rows[0]) if a.rows else
                                _entry(folder, root, reason=a.skipped[0][1])))
    path = root / CACHE
    buf = io.BytesIO()
    with gzip.GzipFile(filename="", mode="wb", compresslevel=9, fileobj=buf, mtime=0) as gz:
        gz.write(("\n".join(lines) + "\n").encode())
    path.write_bytes(buf.getvalue())
    return path


def read_cache(campaign: str | Path) -> tuple[dict, list[dict]]:
    """(header, entries) of a campaign's cache, as written; CacheError if there is none."""
    path = Path(campaign).resolve() / CACHE
    if not path.exists():
        raise CacheError(f"{path}: no campaign cache; write it with yarnmd.campaign.write_cache({str(campaign)!r})")
    lines = gzip.decompress(path.read_bytes()).decode().splitlines()
    return json.loads(lines[0]), [json.loads(line) for line in lines[1:]]


def check_cache(campaign: str | Path) -> list[str]:
    """What no longer matches between the cache and the run folders: each run changed,
    added or removed since the cache was written (empty if none). Cheap: fingerprints only."""
    root = Path(campaign).resolve()
    head, entries = read_cache(root)
    cached = {e["run"]: e["fingerprint"] for e in entries}
    found = {p.relative_to(root).as_posix(): p for p in _runs(root, head["patterns"])}
    problems = [f"{run}: in the cache, not on disk" for run in cached if run not in found]
    problems += [f"{run}: on disk, not in the cache" for run in found if run not in cached]
    problems += [f"{run}: changed since the cache was written" for run, p in found.items()
                 if run in cached and fingerprint(p) != cached[run]]
    return problems


def reanalyse(campaign: str | Path, runs=None) -> list[str]:
    """Analyse again (from their frames) the cached runs named in ``runs`` (all by default)
    and list every value that differs from the cache; runs whose frames are gone are named."""
    root = Path(campaign).resolve()
    head, entries = read_cache(root)
    out = []
    for e in entries:
        if runs is not None and e["run"] not in runs:
            continue
        if "row" in e and not all(run_file(root / e["run"], name).exists() for name in FRAMES):
            out.append(f"{e['run']}: frames not here, not checked")
            continue
        fresh = json.loads(json.dumps(_entry(root / e["run"], root, *_analysed(root / e["run"], head["profiles"]))))
        if json.dumps(fresh, sort_keys=True) != json.dumps(e, sort_keys=True):
            keys = [k for k in (fresh.get("row") or {}) if json.dumps(fresh["row"][k]) != json.dumps(e.get("row", {}).get(k))]
            out.append(f"{e['run']}: differs from the cache ({', '.join(keys) or 'exponents or status'})")
    return out


def _analysed(folder: Path, profiles: bool) -> tuple[dict | None, str | None]:
    a = Analysis([folder], profiles=profiles).compute()
    return (a.rows[0], None) if a.rows else (None, a.skipped[0][1])


def load_campaign(campaign: str | Path, positions: bool = True) -> Analysis:
    """The :class:`~yarnmd.analysis.Analysis` of a campaign's runs, from its cache: each row
    as ``yarnmd analyze`` made it (run paths under ``campaign`` as it is now), with its
    eq. 5 exponents, its separation history read from the run folder, and (``positions``)
    the end-of-twist frame of the most twisted run. CacheError, naming the runs, if the
    cache does not match the run folders."""
    root = Path(campaign).resolve()
    problems = check_cache(root)
    if problems:
        raise CacheError(f"{root / CACHE} does not match its runs ({'; '.join(problems[:3])}"
                         f"{'; ...' if len(problems) > 3 else ''}); write it again with yarnmd.campaign.write_cache")
    _, entries = read_cache(root)
    rows, skipped = [], []
    for e in entries:
        folder = root / e["run"]
        if "skipped" in e:
            skipped.append((str(folder), e["skipped"]))
            continue
        row = {"run": str(folder), **e["row"]}  # the column order of analyze_run
        if e["exponents"] is not None:
            row["_exponents"] = pd.DataFrame(e["exponents"])
        row["_history"] = pd.read_csv(run_file(folder, "history_separate.csv"))
        rows.append(row)
    if positions and rows:
        most = max(rows, key=lambda r: abs(r["theta"]))
        x, _, brush = read_positions(run_file(most["run"], "twist_end.lammpstrj"))
        most["_positions"] = (x, brush)
    return Analysis.from_rows(rows, skipped)


def frame_needed(campaign: str | Path) -> Path | None:
    """The one end frame :func:`load_campaign` reads: the most twisted run's twist_end."""
    _, entries = read_cache(campaign)
    done = [e for e in entries if "row" in e]
    if not done:
        return None
    most = max(done, key=lambda e: abs(e["row"]["theta"]))
    return run_file(Path(campaign).resolve() / most["run"], "twist_end.lammpstrj")


def series(table: pd.DataFrame, by=SERIES) -> dict[tuple, pd.DataFrame]:
    """The runs of ``table`` per value of the columns ``by`` (sorted keys, each a tuple)."""
    return {key if isinstance(key, tuple) else (key,): rows for key, rows in table.groupby(list(by))}


def fit_through_origin(x, y) -> tuple[float, float, int]:
    """(slope, its standard error, n) of y = slope x by least squares through the origin."""
    return slope_through_origin(x, y)


def fit_line(x, y) -> dict:
    """y = slope x + intercept by least squares (yarnmd.fits.line_fit): slope, intercept, their
    standard errors (n - 2 degrees of freedom; NaN below three points) and n."""
    line = line_fit(x, y)
    return {"slope": line.slope, "intercept": line.intercept, "slope_stderr": line.slope_stderr,
            "intercept_stderr": line.intercept_stderr, "n": line.n}


def series_fits(table: pd.DataFrame, by=SERIES) -> dict[tuple, TwistLawFit]:
    """ln(T_M/T_0) = alpha mu_m theta^2 R / L fitted through the origin per series."""
    return {key: fit_twist_law(rows) for key, rows in series(table, by).items()}


def quasi_static_pairs(table: pd.DataFrame, same_point, rate: str = "loading_rate") -> pd.DataFrame:
    """Each run (columns ``*_slow``) beside the run of the same point (equal in every column
    of ``same_point``) at twice its ``rate`` (``*_fast``); one row per such pair."""
    runs = table.assign(doubled=2 * table[rate])
    same_point = list(same_point)
    return runs.merge(runs, left_on=same_point + ["doubled"], right_on=same_point + [rate],
                      suffixes=("_slow", "_fast"))
