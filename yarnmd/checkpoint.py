"""Mid-stage checkpoints: what a stopped stage needs to go on from where it was, not from its start.

A stage that checkpoints (the twist, and a separation by holds) writes from time to time a
restart file of the yarn, a *snapshot* (``.<stage>_<name>.restart`` in the run folder), and
then ``.<stage>_checkpoint.json``: the stage's state at that snapshot, and the config hash and
the sha256 of the previous stage's restart file and of the snapshot. A later run of the stage
that finds a whole checkpoint matching them goes on from it ("<stage>: resumed ..."); one
that does not match is named in one line, and the stage starts over from the previous
stage's restart file, as it would without one. The stage's end removes the checkpoint and
its snapshots.

A snapshot is read back with the contacts' tangential history kept wherever the
uninterrupted run went on from that state without reading a restart (see
:meth:`yarnmd.engine.Engine.read_restart`), so a resumed stage takes the uninterrupted
stage's path.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable
from pathlib import Path

from .files import atomic_write_json
from .run_folder import RunFolderError, read_json_object, sha256

#: The checkpoint format's version, in every checkpoint file.
VERSION = 1


class Checkpoint:
    """The checkpoint of the stage ``stage`` (its name) of the run ``sim``."""

    def __init__(self, sim, stage: str):
        self.sim, self.stage = sim, stage
        self.path = sim.directory / f".{stage}_checkpoint.json"
        self.previous = sim.directory / f"{sim.state.last_done()}.restart"
        self.previous_sha256 = None  # computed once, at the first use
        self._hashes: dict[tuple, str] = {}  # (snapshot, size, mtime) -> sha256

    def snapshot_path(self, name: str) -> Path:
        return self.sim.directory / f".{self.stage}_{name}.restart"

    def due(self, since: float) -> bool:
        """Has numerics.checkpoint_time (L/c) run since the time ``since`` (s)?"""
        sim = self.sim
        return (sim.engine.time - since) / sim.beads.transit_time >= sim.config.numerics.checkpoint_time - 1e-9

    def checks(self, snapshots: list[str]) -> dict:
        """What a checkpoint must match: the config hash and the sha256 of the previous stage's
        restart file and of each snapshot (a snapshot is hashed once: it does not change)."""
        if self.previous_sha256 is None:
            self.previous_sha256 = sha256(self.previous)
        return {"config_hash": self.sim.state.data.get("config_hash"), self.previous.name: self.previous_sha256,
                **{name: self._sha256(name) for name in snapshots}}

    def _sha256(self, name: str) -> str:
        path = self.sim.directory / name
        stat = path.stat()
        key = (name, stat.st_size, stat.st_mtime_ns)
        if key not in self._hashes:
            self._hashes[key] = sha256(path)
        return self._hashes[key]

    def save(self, data: dict, snapshots: list[str], replaces: Iterable[Path | None] = ()) -> None:
        """Write ``data`` (JSON), the stage's state at the snapshot files ``snapshots`` (names in
        the run folder: the one it resumes from first, then any it may go back to), with their
        checks; rank 0, atomically. Then remove the snapshots in ``replaces`` that it does not
        name: only once a checkpoint names the new ones, so a stop never finds none."""
        if not self.sim.engine.is_root:
            return
        atomic_write_json(self.path, {"yarnmd_checkpoint": VERSION, **data, "checks": self.checks(snapshots)})
        for old in replaces:
            if old is not None and old.name not in snapshots:
                old.unlink(missing_ok=True)

    def read(self, snapshots_of: Callable[[dict], list[str]]) -> tuple[dict | None, str | None]:
        """The checkpoint a stopped run of the stage left, if it is whole and matches, and a line
        saying what happened (None when there was none). ``snapshots_of(data)`` names the
        checkpoint's snapshots, or raises ValueError/KeyError if ``data`` is not the stage's."""
        if not self.path.is_file():
            return None, None
        try:
            data = read_json_object(self.path)
            snapshots = snapshots_of(data)
            missing = [name for name in snapshots if not (self.sim.directory / name).is_file()]
            if missing:
                raise ValueError(f"its snapshot{'s' if len(missing) > 1 else ''} {', '.join(missing)} "
                                 f"{'are' if len(missing) > 1 else 'is'} missing")
            differ = [name for name, value in self.checks(snapshots).items() if data["checks"].get(name) != value]
            if differ:
                raise ValueError(f"{', '.join(differ)} differ from what it recorded")
        except (RunFolderError, ValueError, KeyError, TypeError, AttributeError, OSError) as exc:
            start = self.previous.name.removesuffix(".restart")
            return None, f"{self.stage}: not resumed from {self.path.name} ({exc}); starting over from the {start}"
        return data, None

    def remove(self) -> None:
        """Remove the checkpoint and every snapshot of the stage left in the folder."""
        if self.sim.engine.is_root:
            self.path.unlink(missing_ok=True)
            for left in self.sim.directory.glob(f".{self.stage}_*.restart"):
                left.unlink(missing_ok=True)
