"""Files that survive a kill: every result is written to a temporary file and renamed."""

from __future__ import annotations

import errno
import gzip
import json
import math
import os
import secrets
import tempfile
from pathlib import Path


def atomic_write_text(path: str | Path, text: str) -> None:
    """Write ``text`` to ``path`` so that a reader sees the old file or the new one, never half.

    Writes a temporary file ``.<name>.<random>.tmp`` in the same folder, flushes and fsyncs
    it, then renames it over the target. The file gets the mode a plain ``open`` would give
    (0666 less the umask). Every step goes through a descriptor of the folder, so a folder
    renamed meanwhile still gets the whole file and keeps no temporary one; any OSError
    (a full disk, a folder made read-only) names ``path`` and leaves no temporary file.
    """
    path = Path(path)
    try:
        folder = os.open(path.parent, os.O_RDONLY | os.O_DIRECTORY)
    except OSError as exc:
        raise type(exc)(exc.errno, exc.strerror, str(path)) from None
    tmp = None
    try:
        for _ in range(100):
            name = f".{path.name}.{secrets.token_hex(4)}.tmp"
            try:
                fd = os.open(name, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o666, dir_fd=folder)
                break
            except FileExistsError:
                continue
        else:  # pragma: no cover - 100 clashes of 32 random bits
            raise FileExistsError(errno.EEXIST, "no free temporary name", str(path))
        tmp = name
        with os.fdopen(fd, "w") as fh:
            fh.write(text)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path.name, src_dir_fd=folder, dst_dir_fd=folder)
        tmp = None
    except OSError as exc:  # name the file meant, not the temporary one
        raise type(exc)(exc.errno, exc.strerror, str(path)) from None
    finally:
        if tmp is not None:
            try:
                os.unlink(tmp, dir_fd=folder)
            except OSError:
                pass
        os.close(folder)


def umask() -> int:
    """The process's umask (read without changing it where /proc says it)."""
    try:
        with open("/proc/self/status") as fh:
            for line in fh:
                if line.startswith("Umask:"):
                    return int(line.split()[1], 8)
    except (OSError, ValueError):
        pass
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


def mkdtemp_shared(**kwargs) -> Path:
    """tempfile.mkdtemp, but with the mode a plain ``mkdir`` would give (0777 less the umask)
    instead of 0700: the folder it makes becomes a run folder others may read."""
    folder = Path(tempfile.mkdtemp(**kwargs))
    os.chmod(folder, 0o777 & ~umask())
    return folder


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

