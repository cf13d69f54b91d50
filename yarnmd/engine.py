"""The one module that imports ``lammps``; everything else in yarnmd works without it.

The PyPI wheel's ``liblammps.so`` needs ``libmpi.so.12`` from the ``mpich`` wheel, which
lives in the environment's ``lib/`` and is not on the loader's path. :func:`lammps_module`
loads it by absolute path first (lazily, at the first use, never at ``import yarnmd``), so
the user sets no ``LD_LIBRARY_PATH``.
"""

from __future__ import annotations

import ctypes
import hashlib
import os
import re
import shutil
import sys
import tempfile
from functools import cache
from importlib import metadata
from pathlib import Path

from .errors import YarnmdError


class EngineError(YarnmdError):
    """LAMMPS could not be loaded or failed; the message names the stage and the cause."""


_PLAIN_WORD = re.compile(r"[A-Za-z0-9_./+,=@-]+")


def lammps_path(path) -> str:
    """``path`` as one word of a LAMMPS command: bare if plain, else in double quotes (triple
    quotes if it holds one), in which LAMMPS splits no words at spaces and reads no ``#`` as
    a comment nor ``$`` as a variable.

    What no quoting makes safe is refused: LAMMPS's input reader drops bytes of non-ASCII
    letters, and reads ``*`` and ``%`` in restart and dump file names as the step and the
    processor. :class:`Engine` therefore names files relative to the run folder it runs in
    (:meth:`Engine.quoted`), so the folder's own path never reaches LAMMPS.
    """
    text = str(path)
    if _PLAIN_WORD.fullmatch(text):
        return text
    bad = [c for c in text if c in "*%\n\r\0" or not c.isascii()]
    if '"""' in text or text.endswith('"'):
        bad.append('"')
    if bad:
        raise EngineError(f"LAMMPS cannot take the file name {text!r}: it holds {bad[0]!r}")
    return f'"""{text}"""' if '"' in text else f'"{text}"'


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


class Engine:
    """One LAMMPS instance driving a run folder, with errors that name the stage.

    Every LAMMPS command goes through :meth:`command`, which runs it in the run folder (so
    that files are named relative to it, see :func:`lammps_path`) and turns LAMMPS's bare
    ``Exception("ERROR: ...")`` into an :class:`EngineError` naming the stage, the cause
    and the command. Per-atom arrays come from :meth:`gather`, which collects all atoms
    on every rank in atom-ID order, so each rank takes the same decisions.
    """

    def __init__(self, directory, log_append: bool = False, threads: int = 1):
        self.directory = Path(directory).absolute()
        args = ["-screen", "none", "-nocite", "-log", "none"]
        if threads > 1:  # the OPENMP package: the styles that have an /omp variant use it
            args += ["-sf", "omp", "-pk", "omp", str(threads)]
        self.lmp = new_lammps(args)
        self.stage = "setup"
        self.chunk_neighbor_builds = 0  # neighbour-list builds of the last run chunk
        self.rank = self.lmp.extract_setting("world_rank")
        self.nprocs = self.lmp.extract_setting("world_size")
        self.command("log log.lammps" + (" append" if log_append else ""))

    def quoted(self, path) -> str:
        """``path`` as one word of a command: relative to the run folder when inside it."""
        path = Path(path)
        if path.is_absolute() and path.is_relative_to(self.directory):
            path = path.relative_to(self.directory)
        return lammps_path(path)

    @property
    def is_root(self) -> bool:
        return self.rank == 0

    def command(self, text: str) -> None:
        """Issue one or more LAMMPS commands (newline separated), in the run folder."""
        cwd = os.getcwd()
        os.chdir(self.directory)
        try:
            self._commands(text)
        finally:
            os.chdir(cwd)

    def _commands(self, text: str) -> None:
        for line in text.strip().splitlines():
            line = line.strip()
            if not line or line.startswith("#"):
                continue
            try:
                self.lmp.command(line)
            except Exception as exc:  # LAMMPS raises a bare Exception (or MPIAbortException)
                message = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
                if self.nprocs > 1 and type(exc).__name__ == "MPIAbortException":
                    # the other ranks hang in a collective: end the whole job
                    sys.stderr.write(f"yarnmd: stage {self.stage}: LAMMPS: {message} (in: {line})\n")
                    sys.stderr.flush()
                    os._exit(1)
                raise EngineError(f"stage {self.stage}: LAMMPS: {message} (in: {line})") from None

    def file(self, path) -> None:
        """Issue the commands of an input file, line by line, from the run folder."""
        text = Path(path).read_text()
        self.command(text.replace("&\n", " "))

    def run(self, steps: int, setup: bool = False) -> None:
        """Run ``steps`` steps as a chunk of a longer run.

        ``setup`` must be true for the first chunk after fixes or coefficients changed;
        later chunks skip LAMMPS's set-up and summary.
        """
        # LAMMPS counts neighbour-list builds from its last set-up (a run with pre yes, or a
        # write_restart, starts the count again), so the chunk's own builds are read around it
        before = 0.0 if setup else self.thermo("nbuild")
        self.command(f"run {int(steps)} pre {'yes' if setup else 'no'} post no")
        self.chunk_neighbor_builds = int(self.thermo("nbuild") - before)

    def gather(self, name: str, count: int = 1, integer: bool = False):
        """All atoms' values of per-atom property ``name`` on every rank, in atom-ID order."""
        import numpy as np

        data = self.lmp.gather_atoms(name, 0 if integer else 1, count)
        arr = np.ctypeslib.as_array(data).copy()
        return arr.reshape(-1, count) if count > 1 else arr

    @property
    def step(self) -> int:
        return int(self.lmp.get_thermo("step"))

    @property
    def time(self) -> float:
        return float(self.lmp.get_thermo("time"))

    def thermo(self, keyword: str) -> float:
        return float(self.lmp.get_thermo(keyword))

    def variable(self, name: str) -> float:
        return float(self.lmp.extract_variable(name))

    def read_restart(self, path: Path, contact_history: str = "reset") -> None:
        """``read_restart`` of ``path`` (in the run folder), its contacts' tangential history
        kept (``contact_history`` "keep") or set to zero ("reset").

        A granular pair style keeps that history in a fix named after the pair's instance
        number in this process (NEIGH_HISTORY_HH<k>; LAMMPS's Pair::instance_total, which every
        LAMMPS instance of a process shares), and read_restart gives the stored history only to
        a fix of the same name. So a restart read by another LAMMPS instance than the one that
        wrote it lost its history ("Unused restart file ... fix info" in log.lammps) unless the
        numbers happened to agree. Here rank 0 reads a copy of the file (in the temporary
        folder) in which that name is the one the next pair style will take ("keep"), or one no
        fix takes ("reset").
        """
        path = self.directory / path
        instance = next_pair_instance() if contact_history == "keep" else None
        # a copy outside the run folder (which may be read-only), named alike on every rank
        copy = Path(tempfile.gettempdir()) / f"yarnmd-{hashlib.sha256(bytes(path)).hexdigest()[:16]}-{path.name}"
        if self.is_root:
            copy.write_bytes(history_fix_renamed(path.read_bytes(), "_RESET" if instance is None else str(instance)))
        try:
            self.command(f"read_restart {self.quoted(copy)}")
        finally:
            if self.is_root:
                copy.unlink(missing_ok=True)
        ids = self.lmp.available_ids("fix")
        if instance is not None and not any(f"NEIGH_HISTORY_{kind}_DUMMY{instance}" in ids for kind in ("HH", "GRANULAR")):
            raise EngineError(f"stage {self.stage}: the contact history of {path.name} would be lost: its pair style "
                              f"is not LAMMPS's pair instance {instance} (fixes: {', '.join(ids)})")

    def close(self) -> None:
        try:
            self.lmp.close()
        except Exception:
            pass


#: The contact-history fix ID in a restart file (of gran/* pair styles, or of granular), as
#: read_restart reads it: an int32 length (with the NUL) before it, a NUL after.
_HISTORY_FIX_ID = re.compile(rb"NEIGH_HISTORY_(HH|GRANULAR)(?:\d+|_RESET)\x00")


def history_fix_renamed(data: bytes, suffix: str) -> bytes:
    """The restart file ``data`` with its contact-history fix IDs (the global and the per-atom
    one) ending in ``suffix`` instead of their instance number; read_restart reads the file in
    turn, with no offsets, so a longer or shorter ID moves nothing it needs."""
    out, last = [], 0
    for m in _HISTORY_FIX_ID.finditer(data):
        start = m.start() - 4
        if start < 0 or int.from_bytes(data[start:m.start()], sys.byteorder) != len(m.group()):
            continue  # not a length-prefixed string
        name = b"NEIGH_HISTORY_" + m.group(1) + suffix.encode() + b"\x00"
        out += [data[last:start], len(name).to_bytes(4, sys.byteorder), name]
        last = m.end()
    out.append(data[last:])
    return b"".join(out)


def next_pair_instance() -> int:
    """The instance number LAMMPS gives the next pair style made in this process: one more than
    that of a throwaway granular pair style (every rank makes it, as every rank reads)."""
    probe = new_lammps(["-screen", "none", "-nocite", "-log", "none"])
    try:
        probe.commands_string("atom_style sphere\nregion box block 0 1 0 1 0 1\ncreate_box 1 box\n"
                              "pair_style gran/hertz/history 1 NULL 0 0 0.5 0")
        dummy = [i for i in probe.available_ids("fix") if i.startswith("NEIGH_HISTORY_HH_DUMMY")]
    finally:
        probe.close()
    return int(dummy[0][len("NEIGH_HISTORY_HH_DUMMY"):]) + 1
