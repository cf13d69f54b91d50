"""Files that survive a kill: every result is written to a temporary file and renamed."""

from __future__ import annotations

import gzip
import json
import math
import os
import tempfile
from pathlib import Path


def atomic_write_text(path: str | Path, text: str) -> None:
    """Write ``text`` to ``path`` so that a reader sees the old file or the new one, never half.

    Writes a temporary file in the same folder, flushes and fsyncs it, then os.replace()s it
    over the target.
    """
    path = Path(path)
    try:
        fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    except OSError as exc:  # name the file meant, not the temporary one
        raise type(exc)(exc.errno, exc.strerror, str(path)) from None
    try:
        with os.fdopen(fd, "w") as fh:
            fh.write(text)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def atomic_write_json(path: str | Path, data) -> None:
    """JSON version of :func:`atomic_write_text`, indented, NaN and infinities written as null."""
    atomic_write_text(path, json.dumps(_finite(data), indent=2, sort_keys=False, allow_nan=False) + "\n")


def json_line(data) -> str:
    """``data`` as strict JSON on one line: NaN and infinities (a missing value) as null."""
    return json.dumps(_finite(data), allow_nan=False)


def _finite(obj):
    if isinstance(obj, float) and not math.isfinite(obj):
        return None
    if isinstance(obj, dict):
        return {k: _finite(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_finite(v) for v in obj]
    return obj


def read_text(path: str | Path) -> str:
    """The text of ``path``, gunzipped if its name ends in .gz (committed run files are)."""
    path = Path(path)
    if path.suffix == ".gz":
        with gzip.open(path, "rt", encoding="utf-8") as fh:
            return fh.read()
    return path.read_text()


def run_file(folder: str | Path, name: str) -> Path:
    """``folder / name``, or its gzipped copy ``name.gz`` when only that exists."""
    plain = Path(folder) / name
    packed = plain.with_name(name + ".gz")
    return packed if not plain.exists() and packed.exists() else plain

