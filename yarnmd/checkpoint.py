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

from collections.abc import Callable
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

    def snapshot_path(self, name: str) -> Path:
        return self.sim.directory / f".{self.stage}_{name}.restart"

    def checks(self, snapshot: str) -> dict:
        """What a checkpoint must match: the config hash and the two restart files' sha256."""
        if self.previous_sha256 is None:
            self.previous_sha256 = sha256(self.previous)
        return {"config_hash": self.sim.state.data.get("config_hash"), self.previous.name: self.previous_sha256,
                snapshot: sha256(self.sim.directory / snapshot)}

    def save(self, data: dict, snapshot: str) -> None:
        """Write ``data`` (JSON), the stage's state at the snapshot file ``snapshot`` (a name in
        the run folder), with its checks; rank 0, atomically."""
        if self.sim.engine.is_root:
            atomic_write_json(self.path, {"yarnmd_checkpoint": VERSION, **data, "checks": self.checks(snapshot)})

    def read(self, snapshot_of: Callable[[dict], str]) -> tuple[dict | None, str | None]:
        """The checkpoint a stopped run of the stage left, if it is whole and matches, and a line
        saying what happened (None when there was none). ``snapshot_of(data)`` names the
        checkpoint's snapshot, or raises ValueError/KeyError if ``data`` is not the stage's."""
        if not self.path.is_file():
            return None, None
        try:
            data = read_json_object(self.path)
            snapshot = snapshot_of(data)
            if not (self.sim.directory / snapshot).is_file():
                raise ValueError(f"its snapshot {snapshot} is missing")
            differ = [name for name, value in self.checks(snapshot).items() if data["checks"].get(name) != value]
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
