"""The separation stage: the two brushes pulled apart, by forces or by moving grips.

- :class:`ForceSeparation` (the paper's simulations, fig. 2(f)): keeping t_0 and s on the
  free ends, the tension t on brush A's bottom ends and brush B's top ends is raised, as
  its :class:`yarnmd.loading.LoadingSchedule` gives it, until the brushes separate at
  t = t_M; how those pulled ends hold the twist meanwhile is its
  :class:`yarnmd.twist_hold.TwistHold`.
- :class:`DisplacementSeparation` (the paper's experiments, fig. 1(d)): those ends become
  grips moving apart at constant speed; T_M is the peak of the grip force.

Separation is defined on the fibres (see :mod:`yarnmd.stages`): the slip of a fibre is the
displacement of its centre of mass along its pulling direction, relative to the centre of
mass of the other brush, since the separation started (:func:`fibre_slips`).
"""

from __future__ import annotations

from collections.abc import Iterable

import numpy as np

from . import model
from .checkpoint import Checkpoint
from .loading import LoadingSchedule, loading_schedule
from .measure import PEAK_WINDOW_CHUNKS, peak_tension, slips_from_displacements
from .stages import Stage, StageError, measure_yarn, set_axis, set_friction, tension_fixes, twist_fixes, twisted_staple
from .twist_hold import twist_hold


#: Displacement mode: the grips reach their speed over this many transit times L/c.
GRIP_START_TRANSITS = 2.0
#: Where a force separation keeps what resuming it needs (schedules that checkpoint: holds).
CHECKPOINT_FILE = ".separate_checkpoint.json"  # Checkpoint(sim, "separate").path's name


def fibre_slips(sim, z0: np.ndarray, z: np.ndarray) -> np.ndarray:
    """Slip of each fibre (m): centre-of-mass displacement along its pulling direction,
    relative to the other brush (brush A is pulled down, brush B up)."""
    g = sim.geometry
    per_fibre = np.bincount(g.fibre, weights=z - z0, minlength=g.n_fibres) / sim.beads_per_fibre
    return slips_from_displacements(per_fibre, g.brush)


class ForceSeparation(Stage):
    """Tension on brush A's bottom ends and brush B's top ends rises until they separate.

    Each chunk, the stage applies the tension its schedule gives, measures every fibre's
    slip and slip speed, and hands them to the schedule, which says when t_M is found:

    - a fibre is *sliding* when its slip speed, averaged over a chunk, exceeds
      ``sliding_factor`` times the elastic creep speed v_el of the schedule (the speed at
      which the elastic stretch alone moves a fibre's centre; (c / 2) prestrain rate t / t_0
      for a ramp of ln t at ``rate`` per L/c);
    - the brushes have *separated* (:meth:`separated`) when half the fibres slide, or, with
      ``protocol.separation_criterion = "pull_out"``, when the median fibre has slipped
      ``separation_slip`` L (result.json then also gives the t at which half the fibres
      first slid).

    For an unconfined brush the detection lags by about sqrt(sliding_factor) transit times,
    an overshoot of ln t of sqrt(sliding_factor) * rate: halving the loading rate halves it
    (the quasi-static check). ``protocol.separation_damping`` adds a drag on the absolute
    bead velocities (the paper's code has one; none by default). The schedules, and what
    each one's t_M means, are described in :mod:`yarnmd.loading`.

    ``schedule``: the loading schedule; by default the one ``protocol.loading_schedule`` names.
    """

    name = "separate"

    def __init__(self, schedule: LoadingSchedule | None = None):
        super().__init__()
        self.schedule = schedule

    def setup(self, sim):
        super().setup(sim)
        p = sim.config.protocol
        if self.schedule is None:
            self.schedule = loading_schedule(p.loading_schedule)
        self.z0 = sim.positions()[:, 2].copy()
        self.last_slips = np.zeros(sim.geometry.n_fibres)  # each fibre's slip (m) at last_time (s)
        self.last_time = sim.engine.time
        self.earlier_transits = 0.0  # time spent before going back to a restart, L/c
        self.earlier_steps = 0
        self.fresh = True  # the next run chunk needs LAMMPS's setup
        self.t_half_sliding = None  # t when half the fibres first slid in the quasi-static loading
        self.t_M = None
        self.hold = twist_hold(p.twist_hold)
        self.checkpoint = Checkpoint(sim, self.name)
        self.schedule.begin(sim)
        self.apply_fixes(sim)
        self.resumed = None  # what the stage resumed from, for the progress line
        checkpoint = self.read_checkpoint(sim)
        if checkpoint is None:
            self.schedule.started(self, sim)
        else:
            self.resume_from(sim, checkpoint)

    def apply_fixes(self, sim):
        """Friction mu_m, t_0 on every end (free_end_tension t_0 on the free ends), t - t_0 (the
        schedule's) on the pulled ends, the twist hold and the optional drag; issued again on an
        engine restarted from a snapshot."""
        set_friction(sim, sim.config.material.friction)
        tension_fixes(sim, free_ends=sim.config.protocol.free_end_tension)
        self.schedule.set_tension(sim)
        sim.engine.command("""
            variable minus_extra_tension equal -v_extra_tension
            fix pull_A bottom_A addforce 0 0 v_minus_extra_tension
            fix pull_B top_B addforce 0 0 v_extra_tension
        """)
        set_axis(sim)
        self.hold.apply(sim)
        if sim.config.protocol.separation_damping > 0:
            sim.engine.command(f"fix separation_drag all viscous {sim.beads.separation_drag:.10g}")

    # resuming: the checkpoint (yarnmd.checkpoint) -----------------------------------------
    def checkpoint_data(self, sim) -> dict | None:
        """The stage's part of a checkpoint (its time and steps up to the schedule's snapshot,
        its history so far) and the schedule's; None if the schedule keeps none."""
        state = self.schedule.checkpoint()
        if state is None:
            return None
        at = self.schedule.resume_at(state)  # taken since the last restart (or at it): its time and steps count
        return {"schedule": self.schedule.name,
                "earlier_transits": self.earlier_transits + (at["time"] - self.start_time) / sim.beads.transit_time,
                "earlier_steps": self.earlier_steps + at["step"] - self.start_step,
                "t_half_sliding": self.t_half_sliding, "history": self.history, "schedule_state": state}

    def resume_from(self, sim, checkpoint: dict) -> None:
        """Go on from ``checkpoint`` (:meth:`checkpoint_data`, as JSON): the stage's time, steps
        and history, then the schedule's state, which restarts LAMMPS from its snapshot."""
        self.earlier_transits, self.earlier_steps = checkpoint["earlier_transits"], checkpoint["earlier_steps"]
        self.history = checkpoint["history"]
        self.schedule.resume(self, sim, self.schedule.upgrade(checkpoint["schedule_state"]))
        self.t_half_sliding = checkpoint.get("t_half_sliding")  # restart_from set it to None

    def save_checkpoint(self, sim, replaces: Iterable[dict | None] = ()) -> None:
        """Write the checkpoint, to resume from the snapshots the schedule names; then remove the
        snapshots in ``replaces`` that it no longer names."""
        data = self.checkpoint_data(sim)
        if data is not None:
            self.checkpoint.save(data, self.schedule.checkpoint_files(data["schedule_state"]),
                                 replaces=[snap["path"] for snap in replaces if snap is not None])

    def read_checkpoint(self, sim) -> dict | None:
        """The checkpoint a stopped run of this separation left, if it is whole and matches this
        folder (its config, the twist's restart and its snapshots); else None: the separation
        starts over from the twist, as it would without one. Sets ``self.resumed``."""
        def snapshots_of(data):
            if data.get("schedule") != self.schedule.name:
                raise ValueError(f"it is a checkpoint of the {data.get('schedule')!r} schedule")
            return self.schedule.checkpoint_files(self.schedule.upgrade(data["schedule_state"]))

        data, self.resumed = self.checkpoint.read(snapshots_of)
        if data is not None:
            self.resumed = (f"separate: resumed {self.schedule.resume_note(data['schedule_state'])}, "
                            f"{data['earlier_transits']:.4g} L/c in")
        return data

    def snapshot(self, sim, name: str) -> dict:
        """Write a restart file of the yarn now (``.separate_<name>.restart`` in the run
        folder); returns what :meth:`restart_from` needs to go back to it."""
        path = self.checkpoint.snapshot_path(name)
        sim.engine.command(f"write_restart {sim.engine.quoted(path)}")
        return {"time": sim.engine.time, "step": sim.engine.step, "path": path,
                "last_slips": self.last_slips.copy(), "last_time": self.last_time}

    def restart_from(self, sim, snap: dict, contact_history: str | None = None) -> None:
        """Go back to the snapshot ``snap`` and go on from there: LAMMPS restarts from its
        restart file (the contacts' history as ``contact_history`` says, by default as
        numerics.contact_history does), the stage's fixes are issued again (with the tension
        the schedule gives now), and the slip speeds are measured from the slips the snapshot
        kept."""
        self.earlier_transits += super().transits(sim)
        self.earlier_steps += sim.engine.step - self.start_step
        sim.restart_engine(snap["path"], self, contact_history)
        self.start_time, self.start_step = sim.engine.time, sim.engine.step
        self.last_slips, self.last_time = snap["last_slips"].copy(), snap["last_time"]
        self.t_half_sliding = None
        self.apply_fixes(sim)
        sim.engine.run(0, setup=True)  # LAMMPS's set-up, so the stage loop can measure at once
        self.fresh = False

    def transits(self, sim) -> float:
        return self.earlier_transits + super().transits(sim)

    def tension(self, sim) -> float:
        """The applied tension t (N) on the pulled ends."""
        return sim.beads.stretching_tension + sim.engine.variable("extra_tension")

    def separated(self, sim, row: dict, speed: np.ndarray, sliding_factor: float | None = None) -> bool:
        """Have the brushes separated? Half the fibres slide (slip speed over
        ``sliding_factor``, by default the row's own, times the creep speed), or, with
        separation_criterion "pull_out", the median fibre has slipped separation_slip L."""
        p = sim.config.protocol
        if sliding_factor is not None:
            return float(np.mean(speed > sliding_factor * row["creep_speed"])) >= 0.5
        if p.separation_criterion == "pull_out":
            return row["median_slip"] >= p.separation_slip * sim.geometry.length
        return row["sliding_fraction"] >= 0.5

    def check_cap(self, sim, row: dict) -> None:
        """Refuse to load past protocol.max_tension_ratio."""
        cap = sim.config.protocol.max_tension_ratio
        if row["t_over_t0"] > cap:
            raise StageError(f"stage separate: no separation up to t/t0 = {row['t_over_t0']:.4g} "
                             f"(protocol.max_tension_ratio = {cap:g}); "
                             f"{row['sliding_fraction']:.0%} of fibres sliding")

    def progress(self, sim):
        if not self.history:
            return {}
        return {"t/t0": self.history[-1]["t_over_t0"], **self.schedule.progress(self.history[-1])}

    def advance(self, sim):
        sim.engine.run(sim.chunk_steps, setup=self.fresh)
        self.fresh = False
        p = sim.config.protocol
        set_axis(sim)
        slips = fibre_slips(sim, self.z0, sim.positions()[:, 2])
        now = sim.engine.time
        speed = (slips - self.last_slips) / (now - self.last_time)
        self.last_slips, self.last_time = slips, now
        t0 = sim.beads.stretching_tension
        t = self.tension(sim)
        creep = self.schedule.creep_speed(sim, t / t0)
        row = {"step": sim.engine.step, "time": now, "phase": self.schedule.phase, "t": t, "t_over_t0": t / t0,
               "median_slip": float(np.median(slips)), "max_slip": float(slips.max()),
               "median_slip_speed": float(np.median(speed)), "creep_speed": creep,
               "sliding_fraction": float(np.mean(speed > p.sliding_factor * creep)),
               "broken_bonds": sim.broken_bonds(), "kinetic_energy": sim.engine.thermo("ke"),
               "neighbor_builds": sim.engine.chunk_neighbor_builds, "longest_bond": sim.longest_bond()}
        self.history.append(row)
        return self.schedule.advance(self, sim, row, speed)

    def teardown(self, sim):
        t0 = sim.beads.stretching_tension
        tw = measure_yarn(sim)
        self.checkpoint.remove()  # the checkpoint and every snapshot the schedule left
        return {"t0": t0, "t_M": self.t_M, "t_M_over_t0": self.t_M / t0, "T_0": sim.geometry.n_fibres * t0 / 2,
                "T_M": sim.geometry.n_fibres * self.t_M / 2, "twist_at_t_M": tw.as_dict(),
                "loading_schedule": self.schedule.name, **self.schedule.results(),
                "separation_criterion": sim.config.protocol.separation_criterion,
                "t_half_sliding_over_t0": None if self.t_half_sliding is None else self.t_half_sliding / t0,
                "broken_bonds": sim.broken_bonds(),
                "steps": self.earlier_steps + sim.engine.step - self.start_step}


class DisplacementSeparation(Stage):
    """Grips (brush A's bottom ends, brush B's top ends) move apart at constant speed."""

    name = "separate"

    def setup(self, sim):
        super().setup(sim)
        p = sim.config.protocol
        set_friction(sim, sim.config.material.friction)
        t0 = sim.beads.stretching_tension
        v = p.grip_speed * sim.beads.sound_speed
        tr = GRIP_START_TRANSITS * sim.beads.transit_time
        # The grips hold their x, y (and so the twist) and start smoothly: their speed
        # rises as v (1 - exp(-time / tr)), so the start sends no shock down the yarn.
        if twisted_staple(sim):
            # a staple fibre's inner ends keep the orthoradial force s, as in the force protocol
            twist_fixes(sim, top="top_A", bottom="bottom_B")
        self._free_ends(sim, t0)
        sim.engine.command(f"""
            group grips union bottom_A top_B
            group free subtract all grips
            unfix integrate
            fix integrate free {sim.integrator}
            variable grip_tau equal time-{self.start_time:.17g}
            variable grip_dz equal {v:.10g}*(v_grip_tau-{tr:.10g}*(1-exp(-v_grip_tau/{tr:.10g})))
            variable grip_vz equal {v:.10g}*(1-exp(-v_grip_tau/{tr:.10g}))
            variable grip_minus_dz equal -v_grip_dz
            variable grip_minus_vz equal -v_grip_vz
            variable grip_zero equal 0
            fix grip_A bottom_A move variable v_grip_zero v_grip_zero v_grip_minus_dz v_grip_zero v_grip_zero v_grip_minus_vz
            fix grip_B top_B move variable v_grip_zero v_grip_zero v_grip_dz v_grip_zero v_grip_zero v_grip_vz
            compute grip_force_A bottom_A reduce sum fz
            compute grip_force_B top_B reduce sum fz
            fix grip_force all ave/time 1 {sim.chunk_steps} {sim.chunk_steps} c_grip_force_A c_grip_force_B
        """)
        self.z0 = sim.positions()[:, 2].copy()
        self.broken_before = sim.broken_bonds() if sim.config.material.rupture_strain is not None else 0
        self.chunks_since_break = None

    @staticmethod
    def _free_ends(sim, t0: float) -> None:
        """Forces on the free ends (brush A's top ends, brush B's bottom ends): t_0 along z.
        After twisting by clamps they instead keep the force their clamp exerted, so that
        letting go of a clamp sends no shock down the fibres (whose twist stretched them,
        and of which some may have broken)."""
        if sim.config.protocol.twist_control != "clamps":
            sim.engine.command(f"fix stretch_top top_A addforce 0 0 {t0:.10g}\n"
                               f"fix stretch_bottom bottom_B addforce 0 0 {-t0:.10g}")
            return
        sim.engine.run(0, setup=True)  # the forces of the twisted yarn on every bead
        sim.engine.command("""
            fix clamp_force all store/state 0 fx fy fz
            variable clamp_fx atom -f_clamp_force[1]
            variable clamp_fy atom -f_clamp_force[2]
            variable clamp_fz atom -f_clamp_force[3]
            fix stretch_top top_A addforce v_clamp_fx v_clamp_fy v_clamp_fz
            fix stretch_bottom bottom_B addforce v_clamp_fx v_clamp_fy v_clamp_fz
        """)

    def progress(self, sim):
        if not self.history:
            return {}
        h = self.history[-1]
        return {"disp/d": h["displacement"] / sim.geometry.fibre_diameter, "T/T0": h["T_over_T0"]}

    def advance(self, sim):
        sim.engine.run(sim.chunk_steps, setup=not self.history)
        if twisted_staple(sim):
            set_axis(sim)
        e = sim.engine
        # The yarn pulls the grips back: up on brush A's bottom grip, down on brush B's top
        # grip. T is the mean of the two (they agree in a quasi-static pull), each averaged
        # over the last chunk, since the instantaneous grip force rings with the waves.
        grip = 0.5 * (e.lmp.extract_fix("grip_force", 0, 1, 0) - e.lmp.extract_fix("grip_force", 0, 1, 1))
        force = self.tension(sim, grip)
        T0 = self.reference_tension(sim)
        g = sim.geometry
        slips = fibre_slips(sim, self.z0, sim.positions()[:, 2])[g.crossing]
        threshold = sim.config.protocol.separation_slip * g.length
        row = {"step": e.step, "time": e.time, "displacement": 2 * e.variable("grip_dz"),
               "T": force, "T_over_T0": force / T0, "grip_force": grip, "median_slip": float(np.median(slips)),
               "slipped_fraction": float(np.mean(slips > threshold)), "broken_bonds": sim.broken_bonds(),
               "kinetic_energy": e.thermo("ke")}
        self.history.append(row)
        if row["broken_bonds"] > self.broken_before:
            # Fibres broke: the yarn has failed by breaking. The run ends once the peak's
            # running mean is complete; a loose piece under its end force would fly off.
            self.chunks_since_break = 0 if self.chunks_since_break is None else self.chunks_since_break + 1
            if self.chunks_since_break >= PEAK_WINDOW_CHUNKS:
                return True
        return row["slipped_fraction"] >= 0.5

    @staticmethod
    def tension(sim, grip_force: float) -> float:
        """T, the tension across the yarn from the grip force.

        Two brushes: T is the grip force. A staple yarn: T is the tension across the plane
        z = 0, the sum of the N crossing fibres' tensions there (eq. 7a). Cut the yarn at
        z = 0: the lower part is held by the grip force and by the t_0 on its free ends,
        N lower fillers' tops pulling up and N/2 rising fibres' bottoms pulling down, so
        T = grip force - N t_0 / 2 (N t_0 before the grips move).
        """
        if sim.geometry.kind != "staple":
            return grip_force
        return grip_force - sim.geometry.n_crossing * sim.beads.stretching_tension / 2

    @staticmethod
    def reference_tension(sim) -> float:
        return model.reference_tension(sim.geometry.n_crossing, sim.beads.stretching_tension,
                                       staple=sim.geometry.kind == "staple")

    def teardown(self, sim):
        T0 = self.reference_tension(sim)
        T_M = peak_tension([h["T"] for h in self.history])
        t0 = sim.beads.stretching_tension
        return {"t0": t0, "T_0": T0, "T_M": T_M, "t_M_over_t0": T_M / T0,
                "broken_bonds": sim.broken_bonds(), "t_M": t0 * T_M / T0, "steps": sim.engine.step - self.start_step}
