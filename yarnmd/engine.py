"""The one module that imports ``lammps``; everything else in yarnmd works without it.

The PyPI wheel's ``liblammps.so`` needs ``libmpi.so.12`` from the ``mpich`` wheel, which
lives in the environment's ``lib/`` and is not on the loader's path. :func:`lammps_module`
loads it by absolute path first (lazily, at the first use, never at ``import yarnmd``), so
the user sets no ``LD_LIBRARY_PATH``.
"""

from __future__ import annotations

import ctypes
import os
import shutil
import sys
from functools import cache
from importlib import metadata
from pathlib import Path

from .errors import YarnmdError


class EngineError(YarnmdError):
    """LAMMPS could not be loaded or failed; the message names the stage and the cause."""


def _libmpi_candidates() -> list[Path]:
    found = []
    try:
        for f in metadata.files("mpich") or []:
            if f.name.startswith("libmpi.so.12"):
                found.append(Path(f.locate()).resolve())
    except metadata.PackageNotFoundError:
        pass
    found.append(Path(sys.prefix) / "lib" / "libmpi.so.12")
    return found


@cache
def lammps_module():
    """The ``lammps`` Python module, with the MPI library it links already loaded."""
    for path in _libmpi_candidates():
        if path.exists():
            ctypes.CDLL(str(path), mode=ctypes.RTLD_GLOBAL)
            break
    try:
        import lammps
    except ImportError as exc:  # pragma: no cover - depends on the installation
        raise EngineError(f"cannot import the lammps module ({exc}); pip install 'lammps[mpi]'") from None
    return lammps


def new_lammps(cmdargs: list[str] | None = None):
    """A new in-process LAMMPS instance (screen output off unless asked for)."""
    args = cmdargs if cmdargs is not None else ["-screen", "none", "-log", "none"]
    try:
        return lammps_module().lammps(cmdargs=args)
    except OSError as exc:
        raise EngineError(f"cannot load the LAMMPS library: {exc}") from None


def lmp_executable() -> str:
    """Path of the wheel's ``lmp`` executable, next to this Python."""
    here = Path(sys.executable).parent / "lmp"
    if here.exists():
        return str(here)
    found = shutil.which("lmp")
    if found is None:
        raise EngineError("the LAMMPS executable 'lmp' was not found; pip install 'lammps[mpi]'")
    return found


def mpiexec_executable() -> str:
    """Path of the mpich wheel's ``mpiexec``, next to this Python."""
    here = Path(sys.executable).parent / "mpiexec"
    return str(here) if here.exists() else (shutil.which("mpiexec") or "mpiexec")


def child_environment() -> dict:
    """Environment for a child ``lmp``/``mpiexec``: the env's lib/ on LD_LIBRARY_PATH."""
    env = dict(os.environ)
    lib = str(Path(sys.prefix) / "lib")
    env["LD_LIBRARY_PATH"] = lib + (os.pathsep + env["LD_LIBRARY_PATH"] if env.get("LD_LIBRARY_PATH") else "")
    return env
