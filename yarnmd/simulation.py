"""``yarnmd run``: drive the stages of one run folder through the LAMMPS Python module.

The run loop, as :meth:`Simulation.run` does it::

    lock the folder (a second yarnmd run on it refuses)
    for stage in (stretch, twist, separate):
        if state.json says the stage is done: skip it        # never redo a stage
        start LAMMPS: read_data (first stage) or read_restart <previous stage>.restart
        stage.setup()                                       # its fixes
        until stage.advance() says finished:                # one chunk of chunk_time L/c
            append a history row, rewrite history_<stage>.csv, update the progress bar
        stage.teardown()                                    # its results
        write_restart <stage>.restart, mark the stage done in state.json
    write result.json with every measured quantity, the config and the versions

Every stage, also in an uninterrupted run, starts from the restart file of the one before,
so a resumed run takes exactly the path an uninterrupted one takes. All files are written
atomically by rank 0; a failure ends in one message naming the stage and the cause, and
``result.json`` records it.
"""

from __future__ import annotations

import fcntl
import math
import os
import sys
import time
from pathlib import Path

import numpy as np

from . import model
from .beads import BeadModel
from .build import BUILD_FILES, CONFIG_FILE, INPUT_FILE, RUN_LOCK, SETTINGS_FILE, config_hash
from .config import Config, load_config
from .engine import Engine, EngineError
from .errors import YarnmdError, os_error_text
from .files import atomic_write_json, atomic_write_text
from .geometry import build_geometry
from .lammps_input import INTEGRATORS, dump_file, dump_style, partial_dump_file
from .stages import DisplacementSeparation, ForceSeparation, Stage, StageError, Stretch, Twist
from .versions import versions

STATE_FILE = "state.json"
RESULT_FILE = "result.json"
LOCK_FILE = RUN_LOCK


def is_root() -> bool:
    """True on MPI rank 0 (or without MPI): only rank 0 writes files."""
    for name in ("PMI_RANK", "OMPI_COMM_WORLD_RANK"):
        if name in os.environ:
            return os.environ[name] == "0"
    return True


class RunFolderError(YarnmdError):
    """The folder is not a build, or is in use by another yarnmd run."""


class FolderLock:
    """An exclusive lock on a run folder, held for the life of the run (fcntl.flock)."""

    def __init__(self, directory: Path):
        self.path = directory / LOCK_FILE
        self.fh = None

    def __enter__(self):
        try:
            self.fh = open(self.path, "a+")
        except OSError as exc:
            raise RunFolderError(f"run: cannot lock the run folder: {os_error_text(exc)} (a run writes into its "
                                 "folder: it must be writable)") from None
        try:
            fcntl.flock(self.fh, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            self.fh.seek(0)
            holder = self.fh.read().strip() or "another process"
            self.fh.close()
            raise RunFolderError(f"run: {str(self.path.parent)!r} is in use by {holder}; "
                                 "wait for it to finish or stop it first") from None
        self.fh.seek(0)
        self.fh.truncate()
        self.fh.write(f"yarnmd run, pid {os.getpid()}\n")
        self.fh.flush()
        return self

    def __exit__(self, *exc):
        self.fh.close()


def read_json_object(path: Path) -> dict:
    """The JSON object in ``path`` (state.json, result.json); RunFolderError naming it otherwise."""
    import json

    try:
        data = json.loads(path.read_text())
    except (ValueError, UnicodeDecodeError) as exc:
        raise RunFolderError(f"run: {str(path)!r} is not valid JSON ({exc})") from None
    if not isinstance(data, dict):
        raise RunFolderError(f"run: {str(path)!r} is JSON but not an object ({type(data).__name__})")
    return data


class RunState:
    """Which stages are done and what they measured; kept in state.json."""

    def __init__(self, directory: Path, write: bool):
        self.path = directory / STATE_FILE
        self.write = write
        if self.path.exists():
            self.data = read_json_object(self.path)
            if not isinstance(self.data.get("stages"), dict) or not isinstance(self.data.get("order"), list):
                raise RunFolderError(f"run: {str(self.path)!r} has no stages and order as yarnmd writes them; "
                                     "remove it to run every stage again")
        else:
            self.data = {"stages": {}, "order": []}

    def done(self, stage: str) -> bool:
        return stage in self.data["stages"]

    def mark_done(self, stage: str, results: dict) -> None:
        self.data["stages"][stage] = results
        self.data["order"].append(stage)
        self.save()

    def last_done(self) -> str | None:
        return self.data["order"][-1] if self.data["order"] else None

    def save(self):
        if self.write:
            atomic_write_json(self.path, self.data)


def stage_files(stage: str) -> tuple[str, ...]:
    """The files a finished ``stage`` leaves in its run folder (its trajectory aside)."""
    ends = (f"{stage}_end.lammpstrj", f"{stage}_end_bonds.dump")  # plain, or gzipped (numerics.compress_dumps)
    return (f"{stage}.restart", f"history_{stage}.csv", *ends, *(name + ".gz" for name in ends))


def copy_stages(source: Path, folder: Path, stages: tuple[str, ...]) -> None:
    """Seed run folder ``folder`` with the first finished ``stages`` of run folder ``source``.

    Copies those stages' files and their part of state.json, so ``yarnmd run`` in ``folder``
    resumes after them; a later stage (one whose config differs, a loading rate) then starts
    from exactly the yarn ``source`` had. ``folder`` must have no state.json yet; RunFolderError
    if it has one, or if ``source`` has not finished ``stages``, in that order, first.
    """
    import shutil

    source, folder = Path(source), Path(folder)
    if (folder / STATE_FILE).exists():
        raise RunFolderError(f"copy: {str(folder)!r} has a state.json already; nothing copied")
    state = RunState(source, write=False).data
    if state["order"][:len(stages)] != list(stages):
        raise RunFolderError(f"copy: {str(source)!r} has not finished {', '.join(stages)} first "
                             f"(its stages: {', '.join(state['order']) or 'none'}); nothing copied")
    for stage in stages:
        for name in stage_files(stage):
            if (source / name).exists():
                shutil.copy2(source / name, folder / name)
    copied = {**state, "stages": {s: state["stages"][s] for s in stages}, "order": list(stages)}
    atomic_write_json(folder / STATE_FILE, copied)


class Progress:
    """A progress bar (tqdm) on a terminal, silent otherwise; rank 0 only."""

    def __init__(self, enabled: bool):
        self.enabled = enabled
        self.bar = None

    def start(self, stage: str, expected: float):
        if not self.enabled:
            return
        from tqdm import tqdm

        self.bar = tqdm(total=round(expected, 1), desc=f"{stage:>8}", unit="L/c", file=sys.stderr,
                        bar_format="{desc} |{bar}| {n:.1f}/{total:.1f} L/c [{elapsed}<{remaining}]{postfix}",
                        leave=True)
        self.last = 0.0

    def update(self, transits: float, steps_per_second: float, info: dict):
        if self.bar is None:
            return
        if transits > self.bar.total:
            self.bar.total = round(transits * 1.2, 1)
        self.bar.update(transits - self.last)
        self.last = transits
        self.bar.set_postfix_str(", ".join([f"{k} {v:.3g}" for k, v in info.items()] +
                                           [f"{steps_per_second:,.0f} steps/s"]))

    def close(self):
        if self.bar is not None:
            self.bar.close()
            self.bar = None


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

    def broken_bonds(self) -> int:
        """Backbone bonds broken so far (none unless material.rupture_strain is set)."""
        intact_x2 = self.engine.lmp.extract_compute("intact_bonds_x2", 0, 0)
        return int(round(self.geometry.n_fibres * (self.beads_per_fibre - 1) - intact_x2 / 2))

    def stages(self) -> list[Stage]:
        separation = ForceSeparation if self.config.protocol.separation == "force" else DisplacementSeparation
        return [Stretch(), Twist(), separation()]

    # the loop -----------------------------------------------------------------------
    def run(self) -> dict:
        """Run every stage not yet done, then write and return result.json's content."""
        self.state = RunState(self.directory, write=is_root())
        if self.config.numerics.calibrate_friction and "calibration" not in self.state.data:
            if self._show_progress():
                print("calibrating the bead-chain friction ...", file=sys.stderr)
            self.state.data["calibration"] = self.calibrate()
            self.state.save()
        for stage in self.stages():
            if not self.state.done(stage.name):
                self._run_stage(stage, self.state)
        return self.finish(self.state)

    def _show_progress(self) -> bool:
        """Progress on rank 0, on a terminal (or the terminal of an MPI launch), unless quiet."""
        return is_root() and not self.quiet and (sys.stderr.isatty() or os.environ.get(PROGRESS) == "1")

    def calibrate(self) -> dict:
        """The bead-chain friction at mu_m and at the twisting friction (see yarnmd.calibration)."""
        from .calibration import calibrate_friction

        mus = {"mu_m": self.config.material.friction, "twist_friction": self.config.protocol.twist_friction}
        return {name: calibrate_friction(self.config, mu).as_dict() for name, mu in mus.items()}

    def _start(self, previous: str | None, stage: str, restart: Path | None = None) -> Engine:
        """Start LAMMPS for ``stage``: from the data file, the previous stage's restart, or ``restart``."""
        engine = Engine(self.directory, log_append=(self.directory / "log.lammps").exists(),
                        threads=self.config.numerics.omp_threads)
        self.engine = engine
        engine.stage = stage
        if previous is None and restart is None:
            engine.file(self.directory / INPUT_FILE)
        else:
            engine.command("processors 1 1 *")
            engine.command(f"read_restart {engine.quoted(restart or previous + '.restart')}")
            engine.file(self.directory / SETTINGS_FILE)
        engine.command("thermo_style custom step time ke pe\nthermo_modify norm no lost error")
        # bond tensions for the stage-end bond dump; computed only when dumped
        engine.command("compute bond_force all bond/local dist force\n"
                       "compute bond_atoms all property/local batom1 batom2")
        self._positions_step = None
        return engine

    def restart_engine(self, restart: Path, stage: Stage) -> None:
        """Replace the running LAMMPS by one read from ``restart``, a snapshot inside ``stage``
        (the stage issues its fixes again); its trajectory dump starts over from there."""
        self.engine.close()
        self._start(None, stage.name, restart=restart)
        self._dump(stage)

    def _run_stage(self, stage: Stage, state: RunState) -> None:
        progress = Progress(enabled=self._show_progress())
        self.engine = None
        try:
            self._run_stage_body(stage, state, progress)
        except (EngineError, StageError, OSError) as exc:
            progress.close()
            message = str(exc) if isinstance(exc, YarnmdError) else f"stage {stage.name}: {os_error_text(exc)}"
            if is_root():
                try:
                    self._write_history(stage)
                except OSError:
                    pass
                self._record_failure(stage.name, message)
            if self.engine is not None:
                self.engine.close()
            if isinstance(exc, YarnmdError):
                raise
            raise RunFolderError(message) from exc

    def _run_stage_body(self, stage: Stage, state: RunState, progress: Progress) -> None:
        wall = time.perf_counter()
        self._start(state.last_done(), stage.name)
        self._dump(stage)
        stage.setup(self)
        progress.start(stage.name, self._expected_transits(stage))
        last_wall, last_step = time.perf_counter(), self.engine.step
        while True:
            finished = stage.advance(self)
            self._check_sane(stage)
            now = time.perf_counter()
            rate = abs(self.engine.step - last_step) / max(now - last_wall, 1e-9)
            last_wall, last_step = now, self.engine.step
            if self.engine.is_root:
                self._write_history(stage)
            progress.update(stage.transits(self), rate, stage.progress(self))
            if finished:
                break
        results = stage.teardown(self)
        progress.close()
        results["wall_time_s"] = time.perf_counter() - wall
        engine = self.engine
        if self._dumping:
            engine.command(f"undump traj_{stage.name}")
        cfg = self.config
        end_dump = self.directory / dump_file(cfg, f"{stage.name}_end.lammpstrj")
        partial = end_dump.with_name(partial_dump_file(end_dump.name))
        engine.command(f"write_dump all {dump_style(cfg, 'custom')} {engine.quoted(partial)} id mol type xu yu zu "
                       "fx fy fz modify sort id format float %.12g")
        # bond tensions (bond/local force is minus the tension) for the tension profiles
        bonds_dump = self.directory / dump_file(cfg, f"{stage.name}_end_bonds.dump")
        bonds_partial = bonds_dump.with_name(partial_dump_file(bonds_dump.name))
        engine.command(f"""
            write_dump all {dump_style(cfg, 'local')} {engine.quoted(bonds_partial)} index c_bond_atoms[1] c_bond_atoms[2] c_bond_force[1] c_bond_force[2] modify format float %.12g
        """)
        if engine.is_root:
            os.replace(partial, end_dump)  # a kill never leaves a truncated final frame
            os.replace(bonds_partial, bonds_dump)
        engine.command(f"write_restart {engine.quoted(stage.name + '.restart')}")
        state.mark_done(stage.name, results)
        engine.close()

    def _dump(self, stage: Stage) -> None:
        interval = self.config.numerics.dump_interval
        self._dumping = interval > 0
        if self._dumping:
            every = max(1, round(interval * self.beads.transit_time / self.beads.timestep))
            trajectory = dump_file(self.config, stage.name + ".lammpstrj")
            self.engine.command(f"dump traj_{stage.name} all {dump_style(self.config, 'custom')} {every} "
                                f"{self.engine.quoted(trajectory)} id mol type xu yu zu fx fy fz\n"
                                f"dump_modify traj_{stage.name} sort id format float %.12g")

    def _expected_transits(self, stage: Stage) -> float:
        p = self.config.protocol
        if isinstance(stage, Stretch):
            return p.stretch_time
        if isinstance(stage, Twist):
            return p.twist_time + p.settle_time
        theta = 2 * math.pi * p.twist_turns
        h = model.hercules_number(model.MU_OVER_MU_M_SIMULATION * self.config.material.friction, theta,
                                  self.config.yarn.radius, self.config.yarn.yarn_length)
        if isinstance(stage, ForceSeparation):
            ln = math.log(float(model.amplification_eq2(h)))
            if p.loading_schedule == "probe":
                return max(ln / p.probe_loading_rate + min(ln, p.probe_margin) / p.loading_rate, 1.0)
            return max(ln / p.loading_rate, 1.0)
        return max(p.separation_slip / p.grip_speed, 1.0)

    def _check_sane(self, stage: Stage) -> None:
        """LAMMPS keeps running on NaN energies and exploding beads: catch that here."""
        ke = self.engine.thermo("ke")
        if not math.isfinite(ke):
            raise StageError(f"stage {stage.name}: the dynamics blew up (kinetic energy {ke}); "
                             "lower numerics.timestep_fraction")
        x = self.positions()
        if not np.all(np.isfinite(x)):
            raise StageError(f"stage {stage.name}: bead positions are not finite; lower numerics.timestep_fraction")
        extent = np.ptp(x[:, :2], axis=0).max()
        if extent > 20 * self.geometry.radius + 10 * self.geometry.fibre_diameter:
            raise StageError(f"stage {stage.name}: beads flew {extent:.3g} m apart across a yarn of radius "
                             f"{self.geometry.radius:.3g} m; the dynamics is unstable")

    def _write_history(self, stage: Stage) -> None:
        if not stage.history:
            return
        import pandas as pd

        text = pd.DataFrame(stage.history).to_csv(index=False, float_format="%.10g")
        atomic_write_text(self.directory / f"history_{stage.name}.csv", text)

    def _record_failure(self, stage: str, message: str) -> None:
        result = self._result_base(self.state)
        result.update({"status": "failed", "failed_stage": stage, "error": message})
        try:
            atomic_write_json(self.directory / RESULT_FILE, result)
        except OSError:  # a folder made read-only, a full disk: the error still reaches the user
            pass

    def _result_base(self, state: RunState) -> dict:
        # config_hash: analyze refuses a result whose folder's config.toml was replaced since
        return {"status": "running", "config": self.config.to_dict(), "config_hash": config_hash(self.config),
                "versions": versions(),
                "geometry": self.geometry.summary(), "beads": self.beads.as_dict(),
                "stages": state.data["stages"], "friction_calibration": state.data.get("calibration")}

    def finish(self, state: RunState) -> dict:
        """Assemble result.json from the stages' results and the model's predictions."""
        result = self._result_base(state)
        stages = state.data["stages"]
        sep, tw = stages["separate"], stages["twist"]["twist"]
        mu_m = self.config.material.friction
        theta, R, L = tw["theta"], tw["R"], tw["L"]
        H_mu_m = float(model.hercules_number(mu_m, theta, R, L))
        H = float(model.hercules_number(model.MU_OVER_MU_M_SIMULATION * mu_m, theta, R, L))
        result.update({
            "status": "done",
            "fibres": self.geometry.kind, "N": self.geometry.n_crossing, "L": L, "R": R, "mu_m": mu_m,
            "theta": theta, "theta_spread": tw["theta_spread"], "theta_turns": theta / (2 * math.pi),
            "theta_nominal": 2 * math.pi * self.config.protocol.twist_turns,
            "gamma": tw["gamma"], "H_mu_m": H_mu_m, "H": H,
            "theta_at_t_M": sep.get("twist_at_t_M", {}).get("theta"),
            "R_at_t_M": sep.get("twist_at_t_M", {}).get("R"),
            "t0": sep["t0"], "t_M": sep["t_M"], "T_0": sep["T_0"], "T_M": sep["T_M"],
            "T_M_over_T0": sep["t_M_over_t0"],
            # the strain of a fibre where it carries t_M (its pulled end): the paper's model
            # takes the fibres as inextensible
            "fibre_strain_at_t_M": self.config.protocol.prestrain * sep["t_M"] / sep["t0"],
            "rupture_strain": self.config.material.rupture_strain,
            "broken_bonds": sep.get("broken_bonds", 0),
            "broken_bonds_in_twist": stages["twist"].get("broken_bonds", 0),
            # breaking: bonds broke during the separation (t_M is about the rupture tension);
            # sliding: none did (with twisting clamps, bonds may already have broken in the twist)
            "failure_mode": ("breaking" if sep.get("broken_bonds", 0) > stages["twist"].get("broken_bonds", 0)
                             else "sliding"),
            "ln_T_M_over_T0": math.log(sep["t_M_over_t0"]) if sep["t_M_over_t0"] > 0 else float("nan"),
            **self._model_predictions(H),
            "steps": {name: s["steps"] for name, s in stages.items()},
            "wall_time_s": {name: s.get("wall_time_s") for name, s in stages.items()},
        })
        if is_root():
            atomic_write_json(self.directory / RESULT_FILE, result)
        return result

    def _model_predictions(self, H: float) -> dict:
        """The paper's T_M / T_0 at this H: eqs. 2 and 6b for two brushes, eq. 7b (A(H)) for staple fibres."""
        if self.geometry.kind == "staple":
            return {"eq7b_T_M_over_T0": float(model.amplification_staple(H))}
        return {"eq2_T_M_over_T0": float(model.amplification_eq2(H)),
                "eq6b_T_M_over_T0": float(model.amplification_continuous(H))}


LOCK_HELD = "YARNMD_LOCK_HELD"
PROGRESS = "YARNMD_PROGRESS"


def run(directory: str | Path, quiet: bool = False, ranks: int = 1) -> dict:
    """Run (or resume) the build folder ``directory``; returns the content of result.json.

    With ``ranks`` > 1 the run goes to ``mpiexec -np ranks`` (the mpich wheel's), each rank
    running this same driver; this process holds the folder lock meanwhile.
    """
    directory = Path(directory)
    sim = Simulation(directory, quiet=quiet)
    if os.environ.get(LOCK_HELD) == str(sim.directory):
        # an MPI rank: the launching yarnmd run holds the folder lock (and so does this rank,
        # which inherited its descriptor); die with that run
        _die_with_launcher(os.environ.get(LAUNCHER, ""))
        return sim.run()
    with FolderLock(sim.directory) as lock:
        if ranks <= 1:
            return sim.run()
        return _run_mpi(sim.directory, quiet, ranks, lock)


#: "pid start-time" of the yarnmd run that launched mpiexec, for the ranks to watch.
LAUNCHER = "YARNMD_LAUNCHER"
#: How often (s) a rank looks whether its launching yarnmd run still lives.
WATCH_INTERVAL = 0.5


def _process_start(pid: int) -> str | None:
    """The start time of process ``pid`` (field 22 of /proc/PID/stat), None if it is gone."""
    try:
        with open(f"/proc/{pid}/stat") as fh:
            return fh.read().rsplit(")", 1)[1].split()[19]
    except (OSError, IndexError):
        return None


def _die_with_launcher(launcher: str) -> None:
    """Kill this process (SIGKILL) as soon as the process ``launcher`` names has ended, also
    when it was killed with SIGKILL and could not stop its ranks: a daemon thread looks every
    WATCH_INTERVAL s (LAMMPS calls release the GIL). Does nothing without /proc or a launcher."""
    import signal
    import threading

    try:
        pid, start = launcher.split()
        pid = int(pid)
    except ValueError:
        return
    if start == "None":  # the launcher found no /proc: nothing to watch with
        return
    if _process_start(pid) != start:
        os.kill(os.getpid(), signal.SIGKILL)

    def watch():
        while _process_start(pid) == start:
            time.sleep(WATCH_INTERVAL)
        os.kill(os.getpid(), signal.SIGKILL)  # the launcher is gone: so is this rank

    threading.Thread(target=watch, name="yarnmd-launcher-watch", daemon=True).start()


def _run_mpi(directory: Path, quiet: bool, ranks: int, lock: FolderLock) -> dict:
    """Run on ``ranks`` MPI ranks: mpiexec in a session of its own, the folder lock's descriptor
    handed down to it and the ranks (so the lock is held while any of them lives), the ranks
    watching this process and dying with it (see _die_with_launcher); SIGTERM and SIGINT here
    stop them first."""
    import signal
    import subprocess

    from .engine import child_environment, mpiexec_executable

    env = child_environment()
    env[LOCK_HELD] = str(directory)
    env[LAUNCHER] = f"{os.getpid()} {_process_start(os.getpid())}"
    progress = not quiet and sys.stderr.isatty()
    if progress:
        env[PROGRESS] = "1"
    cmd = [mpiexec_executable(), "-np", str(ranks), sys.executable, "-m", "yarnmd.cli", "run", str(directory),
           "--np", "1"] + (["--quiet"] if quiet else [])
    # the ranks' own error lines are folded into one message below
    proc = subprocess.Popen(cmd, env=env, stdout=subprocess.DEVNULL, stderr=None if progress else subprocess.PIPE,
                            text=True, start_new_session=True, pass_fds=(lock.fh.fileno(),))

    class Stopped(Exception):
        pass

    def stop(signum, frame):
        raise Stopped(signal.Signals(signum).name)

    import threading

    main_thread = threading.current_thread() is threading.main_thread()  # signal handlers live there only
    previous = {sig: signal.signal(sig, stop) for sig in (signal.SIGTERM, signal.SIGINT)} if main_thread else {}
    try:
        _, stderr = proc.communicate()
    except Stopped as exc:
        _stop_group(proc)
        raise RunFolderError(f"run on {ranks} MPI ranks: stopped by {exc}; its ranks were stopped too; resume it "
                             f"with yarnmd run {str(directory)!r}") from None
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)
    result_file = directory / RESULT_FILE
    result = read_json_object(result_file) if result_file.exists() else {}
    if proc.returncode != 0 or result.get("status") != "done":
        said = [line for line in (stderr or "").splitlines() if line.startswith("yarnmd: ")]
        cause = result.get("error") or (said[-1].removeprefix("yarnmd: ") if said else f"exit status {proc.returncode}")
        raise RunFolderError(f"run on {ranks} MPI ranks failed: {cause}")
    return result


def _stop_group(proc) -> None:
    """Stop mpiexec's session: SIGTERM, then SIGKILL after 10 s (the ranks also die with their launcher)."""
    import signal
    import subprocess

    for sig, wait in ((signal.SIGTERM, 10.0), (signal.SIGKILL, 10.0)):
        try:
            os.killpg(proc.pid, sig)
        except ProcessLookupError:
            return
        try:
            proc.wait(timeout=wait)
            return
        except subprocess.TimeoutExpired:
            continue
