"""``yarnmd build``: config -> geometry -> LAMMPS data file and input script, in one folder.

A build folder holds:

- ``config.toml``: the resolved config (every field), headed by the versions;
- ``yarn.data``: the beads and bonds (see :mod:`yarnmd.lammps_data`);
- ``in.yarn``: the system input script, which includes ``settings.lmp``, the settings a
  restart file does not keep (see :mod:`yarnmd.lammps_input`);
- ``build.json``: versions, the realised geometry and the derived bead-model constants.

The folder is assembled under a temporary name (``.NAME.<random>.building``, locked
while its build lives) and renamed into place, so a killed build never leaves a
half-written folder, the next build into the same parent removes what a killed one left,
and a config that fails validation creates nothing at all.
"""

from __future__ import annotations

import fcntl
import hashlib
import json
import os
import shutil
import time
from dataclasses import dataclass
from pathlib import Path

from .beads import BeadModel
from .config import Config
from .errors import UsageError, YarnmdError
from .files import atomic_write_json, atomic_write_text, mkdtemp_shared
from .geometry import YarnGeometry, build_geometry
from .lammps_data import write_data
from .lammps_input import render_inputs
from .versions import versions

DATA_FILE = "yarn.data"
INPUT_FILE = "in.yarn"
SETTINGS_FILE = "settings.lmp"
CONFIG_FILE = "config.toml"
BUILD_FILE = "build.json"
BUILD_FILES = (CONFIG_FILE, DATA_FILE, INPUT_FILE, SETTINGS_FILE, BUILD_FILE)  # what yarnmd build writes

STAGING_SUFFIX = ".building"
STAGING_LOCK = ".building.lock"
#: A staging folder counts as stale when untouched for this long (s) and its lock is held
#: by no build, or, without a lock file (made by an older yarnmd), for an hour.
STALE_AGE = {"unlocked": 10.0, "no lock file": 3600.0}


def config_hash(cfg: Config) -> str:
    """A short hash of the validated, normalised config: the same yarn gives the same name."""
    text = json.dumps(cfg.identity(), sort_keys=True)
    return hashlib.sha256(text.encode()).hexdigest()[:10]


def default_build_dir(cfg: Config) -> Path:
    return Path(f"yarn-{config_hash(cfg)}")


@dataclass(frozen=True)
class Build:
    """What a build produced: where it is and what it contains."""

    directory: Path
    config: Config
    geometry: YarnGeometry
    beads: BeadModel

    @property
    def input_file(self) -> Path:
        return self.directory / INPUT_FILE

    @property
    def data_file(self) -> Path:
        return self.directory / DATA_FILE


def build(cfg: Config, directory: str | Path | None = None, template_dir: str | Path | None = None,
          force: bool = False) -> Build:
    """Write the build folder for ``cfg`` and return what was built.

    ``directory`` defaults to ``yarn-<config hash>`` in the working directory. An existing,
    non-empty folder is refused unless ``force`` (then it is replaced as a whole).
    """
    from .sizes import check_fits

    directory = Path(directory) if directory is not None else default_build_dir(cfg)
    check_fits(cfg)  # before anything is allocated or written
    _check_target(directory, force)
    geometry = build_geometry(cfg.yarn, cfg.protocol.twist_turns)
    beads = BeadModel.from_config(cfg)
    parent = directory.absolute().parent
    try:
        parent.mkdir(parents=True, exist_ok=True)
        remove_stale_staging(parent)
        staging = mkdtemp_shared(dir=parent, prefix=f".{directory.name}.", suffix=STAGING_SUFFIX)
    except OSError as exc:
        raise YarnmdError(f"build: cannot create {str(directory)!r} in {str(parent)!r}: "
                          f"{exc.strerror or exc}") from None
    lock = None
    try:
        lock = open(staging / STAGING_LOCK, "w")
        fcntl.flock(lock, fcntl.LOCK_EX)  # held while this build lives; the kernel drops it if the build is killed
        write_build_files(staging, cfg, geometry, beads, template_dir)
        (staging / STAGING_LOCK).unlink()
        lock.close()
        _put_in_place(staging, directory, force)
    except BaseException:
        if lock is not None:
            lock.close()
        shutil.rmtree(staging, ignore_errors=True)
        raise
    return Build(directory=directory, config=cfg, geometry=geometry, beads=beads)


#: The lock file of a run folder; a live ``yarnmd run`` holds it (see yarnmd.run_folder.FolderLock).
RUN_LOCK = ".yarnmd.lock"


def _check_target(directory: Path, force: bool) -> None:
    if directory.exists() and not directory.is_dir():
        raise YarnmdError(f"build: {str(directory)!r} exists and is not a folder")
    for above in directory.parents:  # build -o afile/x: mkdir would only say "File exists"
        if above.exists() or above.is_symlink():
            if not above.is_dir():
                raise UsageError(f"build: cannot make {str(directory)!r}: {str(above)!r} is a file, not a folder; "
                                 "choose another -o DIR")
            break
    if directory.is_dir() and any(p.name != RUN_LOCK for p in directory.iterdir()):
        if not force:
            raise YarnmdError(f"build: {str(directory)!r} already exists and is not empty; "
                              "choose another -o DIR or pass --force to replace it")
        _refuse_if_running(directory)


def _refuse_if_running(directory: Path):
    """Raise unless no yarnmd run holds ``directory``'s run lock; else return the lock, held, or None."""
    path = directory / RUN_LOCK
    try:
        fh = open(path, "r")
    except FileNotFoundError:
        return None
    try:
        fcntl.flock(fh, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        holder = fh.read().strip() or "another process"
        fh.close()
        raise YarnmdError(f"build: {str(directory)!r} is in use by {holder}; --force does not replace a folder "
                          "that is running: wait for the run to finish or stop it first") from None
    return fh


def _put_in_place(staging: Path, directory: Path, force: bool) -> None:
    """Rename ``staging`` to ``directory``, one build at a time per parent, checking again
    (under that lock) that the target is still free: of two builds into one folder, one wins."""
    fd = os.open(directory.absolute().parent, os.O_RDONLY | os.O_DIRECTORY)  # the parent folder's own lock
    try:
        fcntl.flock(fd, fcntl.LOCK_EX)
        if directory.exists() and not force and any(p.name != RUN_LOCK for p in directory.iterdir()):
            raise YarnmdError(f"build: {str(directory)!r} was built by another yarnmd build meanwhile; "
                              "choose another -o DIR or pass --force to replace it")
        run_lock = _refuse_if_running(directory) if directory.is_dir() else None
        try:
            if directory.exists():
                old = staging.with_name(staging.name.removesuffix(STAGING_SUFFIX) + ".old" + STAGING_SUFFIX)
                os.replace(directory, old)
                os.replace(staging, directory)
                shutil.rmtree(old, ignore_errors=True)
            else:
                os.replace(staging, directory)
        finally:
            if run_lock is not None:
                run_lock.close()
    finally:
        os.close(fd)


def remove_stale_staging(parent: Path) -> list[Path]:
    """Remove the ``.NAME.<random>.building`` folders in ``parent`` that killed builds left."""
    removed = []
    for folder in parent.glob(f".*{STAGING_SUFFIX}"):
        try:
            if not folder.is_dir() or folder.is_symlink():
                continue
            age = time.time() - folder.stat().st_mtime
            try:
                with open(folder / STAGING_LOCK) as fh:
                    fcntl.flock(fh, fcntl.LOCK_EX | fcntl.LOCK_NB)  # fails while its build lives
                kind = "unlocked"
            except FileNotFoundError:
                kind = "no lock file"
        except OSError:  # a live build's lock, or the folder was renamed into place meanwhile
            continue
        if age > STALE_AGE[kind]:
            shutil.rmtree(folder, ignore_errors=True)
            removed.append(folder)
    return removed


def write_build_files(folder: Path, cfg: Config, geometry: YarnGeometry, beads: BeadModel,
                      template_dir=None) -> None:
    """The files of a build, written into an existing ``folder``."""
    v = versions()
    header = "".join(f"# {name} {version}\n" for name, version in v.items())
    atomic_write_text(folder / CONFIG_FILE, f"# resolved by yarnmd build; versions:\n{header}\n" + cfg.to_toml())
    write_data(folder / DATA_FILE, geometry, beads)
    system, settings = render_inputs(cfg, geometry, beads, DATA_FILE, SETTINGS_FILE, template_dir)
    atomic_write_text(folder / INPUT_FILE, system)
    atomic_write_text(folder / SETTINGS_FILE, settings)
    atomic_write_json(folder / BUILD_FILE, {"versions": v, "config_hash": config_hash(cfg),
                                            "geometry": geometry.summary(), "beads": beads.as_dict(),
                                            "config": cfg.to_dict()})
