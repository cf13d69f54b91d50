"""Versions recorded with every build and run, read without loading the LAMMPS library."""

from __future__ import annotations

from importlib import metadata


def _version(dist: str) -> str:
    try:
        return metadata.version(dist)
    except metadata.PackageNotFoundError:
        return "not installed"


def versions() -> dict:
    """yarnmd and the versions of the engine and libraries it stands on."""
    from . import __version__

    return {"yarnmd": __version__, "lammps": _version("lammps"), "mpich": _version("mpich"),
            "numpy": _version("numpy"), "MDAnalysis": _version("MDAnalysis")}
