"""``yarnmd run``: drive the stages of one run folder through the LAMMPS Python module.

The run loop, as :func:`run` and :meth:`Simulation.run` do it::

    lock the folder (a second yarnmd run on it refuses)                 # run_folder.FolderLock
    refuse a config.toml edited since the stages ran, or a damaged stage file
    with --np N > 1: launch N ranks that each run the loop below        # mpi.run_mpi
    for stage in (stretch, twist, separate):
        if state.json says the stage is done: skip it                   # never redo a stage
        start LAMMPS: read_data (first stage) or read_restart <previous stage>.restart
        stage.setup()                 # its fixes; or go on from its checkpoint (yarnmd.checkpoint)
        until stage.advance() says finished:                            # one chunk of chunk_time L/c
            append a history row, rewrite history_<stage>.csv, report progress
        stage.teardown()                                                # its results
        write the end frame, write_restart <stage>.restart,
        mark the stage done in state.json with its files' sha256
    write result.json with every measured quantity, the config and the versions

Every stage, also in an uninterrupted run, starts from the restart file of the one before,
so a resumed run takes exactly the path an uninterrupted one takes. All files are written
atomically by rank 0; a failure ends in one message naming the stage and the cause, and
``result.json`` records it. The folder's files and state are :mod:`yarnmd.run_folder`'s,
the progress lines :mod:`yarnmd.progress`'s.
"""

from __future__ import annotations

import math
import os
import sys
import time
from pathlib import Path

import numpy as np

from . import model
from .beads import BeadModel
from .build import BUILD_FILES, CONFIG_FILE, INPUT_FILE, SETTINGS_FILE, config_hash
from .config import Config, load_config
from .engine import Engine, EngineError
from .errors import YarnmdError, os_error_text
from .files import atomic_write_json, atomic_write_text
from .geometry import build_geometry
from .lammps_input import INTEGRATORS, dump_file, dump_style, partial_dump_file
from .mpi import LAUNCHER, LOCK_HELD, PROGRESS, die_with_launcher, run_mpi
from .progress import Progress
from .run_folder import RESULT_FILE, FolderLock, RunFolderError, RunState, is_root
# what validation scripts and benchmarks import from here, from before run_folder.py was split out
from .run_folder import LOCK_FILE, STATE_FILE, copy_stages, read_json_object, stage_files  # noqa: F401
from .separation import DisplacementSeparation, ForceSeparation
from .stages import Stage, StageError, Stretch, Twist
from .versions import versions


class Simulation:
    """The stages of one run folder (a build folder), run in order; see the module docstring."""

    def __init__(self, directory: str | Path, quiet: bool = False):
        self.directory = Path(directory).absolute()
        for name in BUILD_FILES:
            if not (self.directory / name).exists():
                raise RunFolderError(f"run: {str(directory)!r} is not a build folder (no {name}); "
                                     "make one with yarnmd build, or pass a config file")
        self.config: Config = load_config(self.directory / CONFIG_FILE)
        self.geometry = build_geometry(self.config.yarn, self.config.protocol.twist_turns)
        self.beads = BeadModel.from_config(self.config)
        self.beads_per_fibre = self.geometry.n_beads // self.geometry.n_fibres
        self.integrator = INTEGRATORS[self.config.numerics.bead_rotation][0]
        self.chunk_steps = max(1, round(self.config.numerics.chunk_time * self.beads.transit_time
                                        / self.beads.timestep))
        self.quiet = quiet
        self.engine: Engine | None = None
        self.current_friction = self.config.material.friction
        self._positions_step = None

    # what stages use ----------------------------------------------------------------
    def positions(self) -> np.ndarray:
        """(n_beads, 3) unwrapped bead positions in m, in bead order, cached per step."""
        step = self.engine.step
        if self._positions_step != step:
            self._positions = self.engine.gather("x", 3)
            self._positions_step = step
        return self._positions

    def longest_bond(self) -> float:
        """The largest distance (m) between two beads bonded at the build (a broken bond
        counts too): on several MPI ranks it must stay below the ghost cutoff."""
        x = self.positions()
        bonds = self.geometry.bonds
        return float(np.sqrt(np.max(np.sum((x[bonds[:, 1]] - x[bonds[:, 0]]) ** 2, axis=1))))

    def broken_bonds(self) -> int:
        """Backbone bonds broken so far (none unless material.rupture_strain is set)."""
        intact_x2 = self.engine.lmp.extract_compute("intact_bonds_x2", 0, 0)
        return int(round(self.geometry.n_fibres * (self.beads_per_fibre - 1) - intact_x2 / 2))

    def stages(self) -> list[Stage]:
        separation = ForceSeparation if self.config.protocol.separation == "force" else DisplacementSeparation
        return [Stretch(), Twist(), separation()]

    # the loop -----------------------------------------------------------------------
    def check_folder(self) -> RunState:
        """The run state, once its config hash and stage files are checked (RunFolderError,
        nothing written, if config.toml was edited since the stages ran or a file is damaged)."""
        state = RunState(self.directory, write=is_root())
        state.check_config(config_hash(self.config))
        to_run = [stage.name for stage in self.stages() if not state.done(stage.name)]
        state.check_files(required=(f"{state.last_done()}.restart",) if to_run and state.last_done() else ())
        return state

    def run(self) -> dict:
        """Run every stage not yet done, then write and return result.json's content."""
        self.state = self.check_folder()
        progress = Progress(progress_mode(self.quiet))
        if self.config.numerics.calibrate_friction and "calibration" not in self.state.data:
            progress.say("calibrating the bead-chain friction ...")
            self.state.data["calibration"] = calibrate(self.config)
            self.state.save()
        for stage in self.stages():
            if not self.state.done(stage.name):
                self._run_stage(stage, progress)
        return self.finish()

    def start(self, previous: str | None, stage: str, restart: Path | None = None,
              contact_history: str | None = None) -> Engine:
        """Start LAMMPS for ``stage``: from the data file, the previous stage's restart, or
        ``restart``, the contacts' history as ``contact_history`` says (by default as
        numerics.contact_history does). A run calls it for each stage; a benchmark or a notebook
        that drives a stage by hand calls it too (``sim.start("twist", "separate")``)."""
        engine = Engine(self.directory, log_append=(self.directory / "log.lammps").exists(),
                        threads=self.config.numerics.omp_threads)
        self.engine = engine
        engine.stage = stage
        if previous is None and restart is None:
            engine.file(self.directory / INPUT_FILE)
        else:
            engine.command("processors 1 1 *")
            engine.read_restart(Path(restart or previous + ".restart"),
                                contact_history or self.config.numerics.contact_history)
            engine.file(self.directory / SETTINGS_FILE)
        engine.command("thermo_style custom step time ke pe\nthermo_modify norm no lost error")
        # bond tensions for the stage-end bond dump; computed only when dumped
        engine.command("compute bond_force all bond/local dist force\n"
                       "compute bond_atoms all property/local batom1 batom2")
        self._positions_step = None
        return engine

    def restart_engine(self, restart: Path, stage: Stage, contact_history: str | None = None) -> None:
        """Replace the running LAMMPS by one read from ``restart``, a snapshot inside ``stage``
        (the stage issues its fixes again); its trajectory dump starts over from there."""
        self.engine.close()
        self.start(None, stage.name, restart=restart, contact_history=contact_history)
        start_dump(self, stage)

    def _run_stage(self, stage: Stage, progress: Progress) -> None:
        self.engine = None
        try:
            self._run_stage_body(stage, progress)
        except (EngineError, StageError, OSError) as exc:
            progress.close()
            message = str(exc) if isinstance(exc, YarnmdError) else f"stage {stage.name}: {os_error_text(exc)}"
            if is_root():
                result = {**result_base(self, self.state), "status": "failed", "failed_stage": stage.name,
                          "error": message}
                for write in (lambda: write_history(self.directory, stage),
                              lambda: atomic_write_json(self.directory / RESULT_FILE, result)):
                    try:
                        write()
                    except OSError:  # a folder made read-only, a full disk: the error still reaches the user
                        pass
            if self.engine is not None:
                self.engine.close()
            if isinstance(exc, YarnmdError):
                raise
            raise RunFolderError(message) from exc

    def _run_stage_body(self, stage: Stage, progress: Progress) -> None:
        wall = time.perf_counter()
        self.start(self.state.last_done(), stage.name)
        dumping = start_dump(self, stage)
        stage.setup(self)
        if getattr(stage, "resumed", None):
            progress.say(stage.resumed)
        progress.start(stage.name, expected_transits(self.config, stage))
        last_wall, last_step = time.perf_counter(), self.engine.step
        while True:
            finished = stage.advance(self)
            check_sane(self, stage)
            now = time.perf_counter()
            rate = abs(self.engine.step - last_step) / max(now - last_wall, 1e-9)
            last_wall, last_step = now, self.engine.step
            if self.engine.is_root:
                write_history(self.directory, stage)
            progress.update(stage.transits(self), rate, stage.progress(self), self.engine.step)
            if finished:
                break
        results = stage.teardown(self)
        results["wall_time_s"] = time.perf_counter() - wall
        if dumping:
            self.engine.command(f"undump traj_{stage.name}")
        write_end_frame(self.engine, self.config, stage.name)
        self.engine.command(f"write_restart {self.engine.quoted(stage.name + '.restart')}")
        self.state.mark_done(stage.name, results)
        progress.close(results.get("steps"))
        self.engine.close()

    def finish(self) -> dict:
        """Assemble result.json from the stages' results and the model's predictions."""
        result = result_record(self, self.state)
        if is_root():
            atomic_write_json(self.directory / RESULT_FILE, result)
        return result


def calibrate(cfg: Config) -> dict:
    """The bead-chain friction at mu_m and at the twisting friction (see yarnmd.calibration)."""
    from .calibration import calibrate_friction

    mus = {"mu_m": cfg.material.friction, "twist_friction": cfg.protocol.twist_friction}
    return {name: calibrate_friction(cfg, mu).as_dict() for name, mu in mus.items()}


def start_dump(sim: Simulation, stage: Stage) -> bool:
    """Start the trajectory dump ``<stage>.lammpstrj`` every numerics.dump_interval L/c;
    False if that is 0 (no trajectory)."""
    interval = sim.config.numerics.dump_interval
    if interval <= 0:
        return False
    every = max(1, round(interval * sim.beads.transit_time / sim.beads.timestep))
    trajectory = dump_file(sim.config, stage.name + ".lammpstrj")
    sim.engine.command(f"dump traj_{stage.name} all {dump_style(sim.config, 'custom')} {every} "
                       f"{sim.engine.quoted(trajectory)} id mol type xu yu zu fx fy fz\n"
                       f"dump_modify traj_{stage.name} sort id format float %.12g")
    return True


def write_history(directory: Path, stage: Stage) -> None:
    """Rewrite ``history_<stage>.csv`` in ``directory`` with the stage's rows so far."""
    if not stage.history:
        return
    import pandas as pd

    text = pd.DataFrame(stage.history).to_csv(index=False, float_format="%.10g")
    atomic_write_text(directory / f"history_{stage.name}.csv", text)


def progress_mode(quiet: bool) -> str | None:
    """How rank 0 shows progress: "bar" on a terminal (or the terminal of an MPI launch),
    "lines" otherwise; None when quiet and on the other ranks."""
    if quiet or not is_root():
        return None
    launched = os.environ.get(PROGRESS)
    if launched is not None and os.environ.get(LOCK_HELD):
        return "bar" if launched == "1" else "lines"
    return "bar" if sys.stderr.isatty() else "lines"


def write_end_frame(engine: Engine, cfg: Config, stage: str) -> None:
    """The stage's end frame (``<stage>_end.lammpstrj``: positions and forces) and its bond
    tensions (``<stage>_end_bonds.dump``), gzipped unless numerics.compress_dumps is false,
    each written whole or not at all."""
    end_dump = engine.directory / dump_file(cfg, f"{stage}_end.lammpstrj")
    partial = end_dump.with_name(partial_dump_file(end_dump.name))
    engine.command(f"write_dump all {dump_style(cfg, 'custom')} {engine.quoted(partial)} id mol type xu yu zu "
                   "fx fy fz modify sort id format float %.12g")
    # bond tensions (bond/local force is minus the tension) for the tension profiles
    bonds_dump = engine.directory / dump_file(cfg, f"{stage}_end_bonds.dump")
    bonds_partial = bonds_dump.with_name(partial_dump_file(bonds_dump.name))
    engine.command(f"""
        write_dump all {dump_style(cfg, 'local')} {engine.quoted(bonds_partial)} index c_bond_atoms[1] c_bond_atoms[2] c_bond_force[1] c_bond_force[2] modify format float %.12g
    """)
    if engine.is_root:
        os.replace(partial, end_dump)  # a kill never leaves a truncated final frame
        os.replace(bonds_partial, bonds_dump)


def expected_transits(cfg: Config, stage: Stage) -> float:
    """About how long (L/c) ``stage`` lasts, for the progress report."""
    p = cfg.protocol
    if isinstance(stage, Stretch):
        return p.stretch_time
    if isinstance(stage, Twist):
        return p.twist_time + p.settle_time
    theta = 2 * math.pi * p.twist_turns
    h = model.hercules_number(model.MU_OVER_MU_M_SIMULATION * cfg.material.friction, theta,
                              cfg.yarn.radius, cfg.yarn.yarn_length)
    if isinstance(stage, ForceSeparation):
        ln = math.log(float(model.amplification_eq2(h)))
        if p.loading_schedule == "probe":
            return max(ln / p.probe_loading_rate + min(ln, p.probe_margin) / p.loading_rate, 1.0)
        return max(ln / p.loading_rate, 1.0)
    return max(p.separation_slip / p.grip_speed, 1.0)


def check_sane(sim: Simulation, stage: Stage) -> None:
    """LAMMPS keeps running on NaN energies and exploding beads: catch that here."""
    ke = sim.engine.thermo("ke")
    if not math.isfinite(ke):
        raise StageError(f"stage {stage.name}: the dynamics blew up (kinetic energy {ke}); "
                         "lower numerics.timestep_fraction")
    x = sim.positions()
    if not np.all(np.isfinite(x)):
        raise StageError(f"stage {stage.name}: bead positions are not finite; lower numerics.timestep_fraction")
    extent = np.ptp(x[:, :2], axis=0).max()
    if extent > 20 * sim.geometry.radius + 10 * sim.geometry.fibre_diameter:
        raise StageError(f"stage {stage.name}: beads flew {extent:.3g} m apart across a yarn of radius "
                         f"{sim.geometry.radius:.3g} m; the dynamics is unstable")


def result_base(sim: Simulation, state: RunState) -> dict:
    """What result.json says of any run, also a failed one."""
    # config_hash: analyze refuses a result whose folder's config.toml was replaced since
    return {"status": "running", "config": sim.config.to_dict(), "config_hash": config_hash(sim.config),
            "versions": versions(),
            "geometry": sim.geometry.summary(), "beads": sim.beads.as_dict(),
            "stages": state.data["stages"], "friction_calibration": state.data.get("calibration")}


def result_record(sim: Simulation, state: RunState) -> dict:
    """result.json of a finished run: the stages' results and the model's predictions."""
    result = result_base(sim, state)
    cfg = sim.config
    stages = state.data["stages"]
    sep, tw = stages["separate"], stages["twist"]["twist"]
    mu_m = cfg.material.friction
    theta, R, L = tw["theta"], tw["R"], tw["L"]
    H_mu_m = float(model.hercules_number(mu_m, theta, R, L))
    H = float(model.hercules_number(model.MU_OVER_MU_M_SIMULATION * mu_m, theta, R, L))
    result.update({
        "status": "done",
        "fibres": sim.geometry.kind, "N": sim.geometry.n_crossing, "L": L, "R": R, "mu_m": mu_m,
        "theta": theta, "theta_spread": tw["theta_spread"], "theta_turns": theta / (2 * math.pi),
        "theta_nominal": 2 * math.pi * cfg.protocol.twist_turns,
        "gamma": tw["gamma"], "H_mu_m": H_mu_m, "H": H,
        "theta_at_t_M": sep.get("twist_at_t_M", {}).get("theta"),
        "R_at_t_M": sep.get("twist_at_t_M", {}).get("R"),
        "t0": sep["t0"], "t_M": sep["t_M"], "T_0": sep["T_0"], "T_M": sep["T_M"],
        "T_M_over_T0": sep["t_M_over_t0"],
        # the strain of a fibre where it carries t_M (its pulled end): the paper's model
        # takes the fibres as inextensible
        "fibre_strain_at_t_M": cfg.protocol.prestrain * sep["t_M"] / sep["t0"],
        "rupture_strain": cfg.material.rupture_strain,
        "broken_bonds": sep.get("broken_bonds", 0),
        "broken_bonds_in_twist": stages["twist"].get("broken_bonds", 0),
        # breaking: bonds broke during the separation (t_M is about the rupture tension);
        # sliding: none did (with twisting clamps, bonds may already have broken in the twist)
        # (the holds restart from a rested state after each failed hold, so they say it themselves)
        "failure_mode": sep.get("failure_mode") or (
            "breaking" if sep.get("broken_bonds", 0) > stages["twist"].get("broken_bonds", 0) else "sliding"),
        "ln_T_M_over_T0": math.log(sep["t_M_over_t0"]) if sep["t_M_over_t0"] > 0 else float("nan"),
        **model_predictions(sim.geometry.kind, H),
        "steps": {name: s["steps"] for name, s in stages.items()},
        "wall_time_s": {name: s.get("wall_time_s") for name, s in stages.items()},
    })
    return result


def model_predictions(kind: str, H: float) -> dict:
    """The paper's T_M / T_0 at this H: eqs. 2 and 6b for two brushes, eq. 7b (A(H)) for
    staple fibres (``kind`` "staple")."""
    if kind == "staple":
        return {"eq7b_T_M_over_T0": float(model.amplification_staple(H))}
    return {"eq2_T_M_over_T0": float(model.amplification_eq2(H)),
            "eq6b_T_M_over_T0": float(model.amplification_continuous(H))}


def run(directory: str | Path, quiet: bool = False, ranks: int = 1) -> dict:
    """Run (or resume) the build folder ``directory``; returns the content of result.json.

    With ``ranks`` > 1 the run goes to ``mpiexec -np ranks`` (the mpich wheel's, see
    :mod:`yarnmd.mpi`), each rank running this same driver; this process holds the folder
    lock meanwhile.
    """
    directory = Path(directory)
    sim = Simulation(directory, quiet=quiet)
    if os.environ.get(LOCK_HELD) == str(sim.directory):
        # an MPI rank: the launching yarnmd run holds the folder lock (and so does this rank,
        # which inherited its descriptor); die with that run
        die_with_launcher(os.environ.get(LAUNCHER, ""))
        return sim.run()
    with FolderLock(sim.directory) as lock:
        if ranks <= 1:
            return sim.run()
        sim.check_folder()  # refused here, in one line, before any rank starts
        return run_mpi(sim.directory, quiet, ranks, lock)
