"""How the tension on the pulled ends grows in a force separation (``protocol.loading_schedule``).

The separation stage (:class:`yarnmd.separation.ForceSeparation`) applies the tension t that
its schedule gives to brush A's bottom ends and brush B's top ends, measures every fibre's
slip each chunk, and hands that to the schedule, which says when t_M is found. One small
object per way of loading, as HOOMD hands its ``variant`` objects to its operations:

- :class:`ConstantRate` (``constant``): ln(t / t_0) grows at ``loading_rate`` per L/c from
  t_0; t_M is t when the brushes separate.
- :class:`LinearRamp` (``linear``): t = t_0 (1 + loading_rate time / (L/c)), a ramp linear in
  time as in the paper's code; its creep speed is (c / 2) prestrain loading_rate.
- :class:`Probe` (``probe``, the default): a fast probe, then a quasi-static loading from a
  yarn at rest a little below where the probe separated.
- :class:`Holds` (``holds``): no rate at all. t_M is the largest tension under which the
  yarn comes to rest, bracketed by holds and bisected in ln t.

The three ramps measure a t_M that moves with the rate (each halving of loading_rate lowers
ln(t_M / t_0) by 0.12 to 0.26: the sliding threshold scales with the rate); the holds do not.
On the default yarn (N = 20, L/R = 40, 2 turns) the holds bracket ln(t_M / t_0) in [2.094,
2.125] where the probe at 0.02 per L/c gives 2.428, for 3.5 times its separation steps
(validation/run_checks/readme_runs/default_yarn_holds).

A schedule talks to its stage through: ``stage.separated(sim, row, speed[, factor])``,
``stage.check_cap(sim, row)``, ``stage.snapshot(sim, name)``, ``stage.restart_from(sim, snap)``,
``stage.save_checkpoint(sim, replaces)`` (every schedule resumes from its last snapshot:
:meth:`LoadingSchedule.checkpoint`; the checkpoint written, the snapshots it replaces are
removed; the stage's end removes the rest), ``stage.checkpoint.due(since)``,
``stage.last_slips`` (m, per fibre) and the results
``stage.t_M`` and ``stage.t_half_sliding`` (N). It defines the LAMMPS variable
``extra_tension`` (t - t_0, N) and gives the same tension in Python, :meth:`ln_tension`.
"""

from __future__ import annotations

import math

import numpy as np

from .stages import StageError

#: 'probe' schedule: a restart snapshot of the probe every this much in ln t.
PROBE_SNAPSHOT_SPACING = 0.1
#: 'probe' schedule: the yarn restarted from a probe snapshot is at rest when every fibre's
#: slip speed stays below the quasi-static creep speed for this many chunks ...
SETTLE_CHUNKS = 2
#: ... within this many transit times L/c, or the run goes back further.
SETTLE_MAX_TRANSITS = 10.0


class LoadingSchedule:
    """How t grows on the pulled ends, and what the stage's measurements mean for t_M.

    ``phase``: what the loading is doing now ("quasi-static": the loading that measures
    t_M); ``rate``: its growth rate of ln(t / t_0) per L/c (``linear``: of t / t_0).
    """

    name = ""

    def __init__(self):
        self.phase = "quasi-static"
        self.rate = 0.0
        self.ramp_time = 0.0  # s: when the present ramp started ...
        self.ramp_ln = 0.0    # ... from this ln(t / t_0)

    def begin(self, sim) -> None:
        """Set the schedule up at the start of the stage (no LAMMPS command)."""
        self.rate = sim.config.protocol.loading_rate
        self.ramp_time, self.ramp_ln = sim.engine.time, 0.0

    def started(self, stage, sim) -> None:
        """Called once the stage's fixes are in place."""

    def ln_tension(self, sim, time: float) -> float:
        """ln(t / t_0) the schedule gives at ``time`` (s), as its LAMMPS variable does."""
        raise NotImplementedError

    def set_tension(self, sim) -> None:
        """(Re)define the LAMMPS variable extra_tension, t - t_0 (N)."""
        raise NotImplementedError

    def creep_speed(self, sim, t_over_t0: float) -> float:
        """The elastic creep speed v_el (m/s): how fast a fibre's centre moves by the stretch
        of the loading alone, (c / 2) prestrain d(t / t_0) / d(time / (L/c))."""
        return 0.5 * sim.beads.sound_speed * sim.config.protocol.prestrain * self.rate * t_over_t0

    def advance(self, stage, sim, row: dict, speed: np.ndarray) -> bool:
        """After one chunk (``row``: the stage's history row; ``speed``: each fibre's slip
        speed, m/s): True once t_M is found (then ``stage.t_M`` is set)."""
        raise NotImplementedError

    def results(self) -> dict:
        """What the schedule adds to the stage's results in result.json."""
        return {}

    def checkpoint(self) -> dict | None:
        """What :meth:`resume` needs to go on from here in a new process, as JSON; None (the
        default) if a stopped separation under this schedule starts over from the twist."""
        return None

    def resume(self, stage, sim, data: dict) -> None:
        """Go on from ``data``, a :meth:`checkpoint` of this schedule (after :meth:`begin` and
        the stage's fixes, in place of :meth:`started`)."""
        raise NotImplementedError

    def progress(self, row: dict) -> dict:
        """What the progress line shows of the loading, from the last history row."""
        return {"sliding": row["sliding_fraction"]}

    @staticmethod
    def resume_at(data: dict) -> dict:
        """The snapshot (as JSON) the checkpoint ``data`` resumes from: ``data["resume_at"]``."""
        return data["resume_at"]

    @classmethod
    def checkpoint_files(cls, data: dict) -> list[str]:
        """The snapshot files the checkpoint ``data`` needs: the one it resumes from
        (:meth:`resume_at`) first, then any it may go back to."""
        return [cls.resume_at(data)["file"]]

    @staticmethod
    def upgrade(data: dict) -> dict:
        """Checkpoints written by yarnmd 0.7.0 and earlier named the snapshot they resume from
        ``rested`` (a misnomer for the ramps and the probe): read that as ``resume_at``."""
        if "rested" in data and "resume_at" not in data:
            data["resume_at"] = data.pop("rested")
        return data

    @staticmethod
    def resume_note(data: dict) -> str:
        """Where a separation resumed from the checkpoint ``data`` goes on, for its user."""
        return ""


def snapshot_json(snap: dict) -> dict:
    """A stage snapshot (``stage.snapshot``) as JSON: its file's name, time, step and slips."""
    return {"file": snap["path"].name, "time": snap["time"], "step": snap["step"],
            "last_slips": snap["last_slips"].tolist(), "last_time": snap["last_time"],
            **{k: v for k, v in snap.items() if k not in ("path", "time", "step", "last_slips", "last_time")}}


def snapshot_from_json(sim, data: dict) -> dict:
    """The snapshot :func:`snapshot_json` wrote, its file in the run folder."""
    return {**{k: v for k, v in data.items() if k != "file"}, "path": sim.directory / data["file"],
            "last_slips": np.array(data["last_slips"], dtype=float)}


class ConstantRate(LoadingSchedule):
    """ln(t / t_0) grows at ``loading_rate`` per L/c from t_0 until the brushes separate:
    t = t_0 exp(rate time / (L/c)), the same resolution in ln t at every amplification.
    Every ``numerics.checkpoint_time`` it writes a snapshot and a checkpoint naming it, so a
    stopped separation resumes from there."""

    name = "constant"

    def ln_tension(self, sim, time):
        rate = 0.0 if self.phase == "settle" else self.rate / sim.beads.transit_time
        return self.ramp_ln + rate * (time - self.ramp_time)

    def set_tension(self, sim):
        """ln t = ramp_ln + rate (time - ramp_time), held at ramp_ln while the yarn settles."""
        t0 = sim.beads.stretching_tension
        rate = 0.0 if self.phase == "settle" else self.rate / sim.beads.transit_time  # d ln t / dt, 1/s
        sim.engine.command(f"variable extra_tension equal "
                           f"{t0:.10g}*(exp({self.ramp_ln:.17g}+{rate:.10g}*(time-{self.ramp_time:.17g}))-1)")

    def note_half_sliding(self, stage, row):
        if row["sliding_fraction"] >= 0.5 and stage.t_half_sliding is None and self.phase == "quasi-static":
            stage.t_half_sliding = row["t"]

    def started(self, stage, sim):
        self.at = None  # the snapshot of the last checkpoint

    def advance(self, stage, sim, row, speed):
        self.note_half_sliding(stage, row)
        if stage.separated(sim, row, speed):
            stage.t_M = row["t"]
            return True
        stage.check_cap(sim, row)
        if stage.checkpoint.due(self.ramp_time if self.at is None else self.at["time"]):
            # a checkpoint every numerics.checkpoint_time: a snapshot, then the checkpoint naming it
            earlier = self.at
            self.at = {**stage.snapshot(sim, f"ramp_{sim.engine.step}"),
                       "ln_t": self.ln_tension(sim, sim.engine.time)}
            stage.save_checkpoint(sim, replaces=[earlier])
        return False

    def checkpoint(self):
        if self.at is None:
            return None
        return {"phase": self.phase, "rate": self.rate, "ramp_ln": self.ramp_ln, "ramp_time": self.ramp_time,
                "resume_at": snapshot_json(self.at)}

    @classmethod
    def resume_note(cls, data):
        return f"from the snapshot at ln t/t0 = {cls.resume_at(data)['ln_t']:.4g} ({data['phase']})"

    def resume(self, stage, sim, data):
        self.phase, self.rate, self.ramp_ln, self.ramp_time = data["phase"], data["rate"], data["ramp_ln"], \
            data["ramp_time"]
        self.at = snapshot_from_json(sim, self.resume_at(data))
        stage.restart_from(sim, self.at, "keep")  # the uninterrupted ramp went on from it

    def results(self):
        return {"probes": [], "quasi_static_start_ln_t": self.ramp_ln, "settles": []}


class LinearRamp(ConstantRate):
    """t = t_0 (1 + loading_rate time / (L/c)), a ramp linear in time (the paper's code);
    rate is then d(t / t_0) / d(time / (L/c)) and the creep speed (c / 2) prestrain rate."""

    name = "linear"

    def ln_tension(self, sim, time):
        return math.log1p(self.rate / sim.beads.transit_time * (time - self.ramp_time))

    def set_tension(self, sim):
        t0 = sim.beads.stretching_tension
        rate = self.rate / sim.beads.transit_time
        sim.engine.command(f"variable extra_tension equal {t0:.10g}*{rate:.10g}*(time-{self.ramp_time:.17g})")

    def creep_speed(self, sim, t_over_t0):
        return super().creep_speed(sim, 1.0)


class Probe(ConstantRate):
    """A fast probe, then a quasi-static loading from a yarn at rest below its separation.

    The probe loads at ``probe_loading_rate`` (10x faster) and writes a restart snapshot
    every PROBE_SNAPSHOT_SPACING in ln t. When the probe's brushes separate, at ln t_probe,
    the run goes back to the last snapshot at or below ln t_probe - ``probe_margin`` and
    loads from there at ``loading_rate``; t_M is where that quasi-static loading separates
    them, so the quasi-static part spans at least probe_margin in ln t (0.6 = 30 L/c at
    0.02). The fast probe loosens the yarn as it nears its separation: restarted from there,
    the quasi-static loading separates at once. So when it separates within 0.1 of its start,
    the run goes back another probe_margin. (N = 20, L/R = 60, mu_m = 1: the probe separated
    at 4.1, the loading from 3.5 and 2.9 separated at once, from 2.3 at 3.06; a constant rate
    gives 3.08. validation/speedups has the comparisons.)

    A snapshot of the fast probe holds a moving yarn (slip speeds up to 8x the creep speed, a
    kinetic energy 1e3 times that of a yarn at rest). So after going back, the tension is
    first *held* at the snapshot's value (phase ``settle``) until every fibre's slip speed is
    below the creep speed of the quasi-static loading on SETTLE_CHUNKS successive chunks;
    only then does the quasi-static loading start and count. A yarn that does not come to
    rest within SETTLE_MAX_TRANSITS, or whose brushes separate under the held tension, goes
    back another probe_margin. Going back to the first snapshot (t_0) needs no settling: it
    is the yarn the twist stage left (and a frictionless yarn, which nothing brings to rest,
    could not settle).

    Each snapshot, and each return to one, writes a checkpoint: a separation stopped under the
    probe resumes from the last of them, not from the twist.

    ``probe_max_strain`` (unset by default) sends the probe back, as at a separation, once
    the pulled fibres' strain prestrain t / t_0 passes it: the probe's last chunks, far past
    t_M, cost the most (benchmarks/RESULTS.md). ``probe_sliding_factor`` (unset:
    ``sliding_factor``) is the probe's own sliding threshold, in its creep speed: at 10 the
    probe sees its brushes separate 1.4 to 3 above t_M at N = 20 to 100, or not below the
    cap; at 1, 0.1 to 1.6 above it. Where the probe goes back never decides t_M, which the
    quasi-static loading from a yarn at rest finds; it sets the cost.
    """

    name = "probe"

    def begin(self, sim):
        super().begin(sim)
        self.phase, self.rate = "probe", sim.config.protocol.probe_loading_rate
        self.snapshots: list[dict] = []
        self.probe_results: list[dict] = []  # each probe (or loading) that went back
        self.settles: list[dict] = []  # each hold after going back: ln t, how long, at rest or not

    def started(self, stage, sim):
        self.snapshot(stage, sim, 0.0)

    def snapshot(self, stage, sim, ln_t):
        self.snapshots.append({"ln_t": ln_t, **stage.snapshot(sim, f"probe_{len(self.snapshots)}")})
        stage.save_checkpoint(sim)

    def checkpoint(self):
        """The probe's state at its last snapshot (the one written last, or the one it went back
        to): the snapshots, the loading's phase and ramp, the probes and settles so far."""
        return {"phase": self.phase, "rate": self.rate, "ramp_ln": self.ramp_ln, "ramp_time": self.ramp_time,
                "snapshots": [snapshot_json(s) for s in self.snapshots], "probes": self.probe_results,
                "settles": self.settles}

    @staticmethod
    def resume_at(data):
        """The probe resumes from its last snapshot."""
        return data["snapshots"][-1]

    @staticmethod
    def checkpoint_files(data):
        snapshots = [s["file"] for s in data["snapshots"]]
        return snapshots[-1:] + snapshots[:-1]

    def resume(self, stage, sim, data):
        self.phase, self.rate, self.ramp_ln, self.ramp_time = data["phase"], data["rate"], data["ramp_ln"], \
            data["ramp_time"]
        self.snapshots = [snapshot_from_json(sim, s) for s in data["snapshots"]]
        self.probe_results, self.settles = data["probes"], data["settles"]
        # the uninterrupted probe went on from a snapshot it wrote, with the contacts' history
        # it had; it read the one it went back to
        stage.restart_from(sim, self.snapshots[-1], "keep" if self.phase == "probe" else None)
        self.settle_start, self.rest_chunks = sim.engine.time, 0

    def advance(self, stage, sim, row, speed):
        p = sim.config.protocol
        t0 = sim.beads.stretching_tension
        t = row["t"]
        ln_t = math.log(t / t0)
        if self.phase == "settle":
            return self.settle(stage, sim, speed, row)
        self.note_half_sliding(stage, row)
        factor = p.probe_sliding_factor if self.phase == "probe" else None
        if stage.separated(sim, row, speed, factor):
            if self.phase == "probe":
                self.go_back(stage, sim, ln_t)
                return False
            start = self.ramp_ln
            if ln_t - start < PROBE_SNAPSHOT_SPACING and start > 0:
                # separated as soon as the quasi-static loading began: start lower
                self.go_back(stage, sim, start)
                return False
            stage.t_M = t
            return True
        if self.phase == "probe" and ln_t - self.snapshots[-1]["ln_t"] >= PROBE_SNAPSHOT_SPACING:
            self.snapshot(stage, sim, ln_t)
        strained = p.probe_max_strain is not None and p.prestrain * t / t0 > p.probe_max_strain
        if self.phase == "probe" and (t / t0 > p.max_tension_ratio or strained):
            # The fast probe detects a separation late (at N = 20 it separated at ln t = 7.0
            # where the slow loading gave 4.95): reaching the cap, it goes back as if the
            # brushes had separated there, and the slow loading decides.
            self.go_back(stage, sim, ln_t)
            return False
        stage.check_cap(sim, row)
        return False

    def settle(self, stage, sim, speed, row) -> bool:
        """One chunk at the held tension after going back: start the quasi-static loading
        once the yarn is at rest, or go back further if it does not come to rest."""
        at_rest = bool(np.all(np.abs(speed) < row["creep_speed"]))
        self.rest_chunks = self.rest_chunks + 1 if at_rest else 0
        waited = (sim.engine.time - self.settle_start) / sim.beads.transit_time
        if self.rest_chunks >= SETTLE_CHUNKS:
            self.settles.append({"ln_t": self.ramp_ln, "transits": waited, "at_rest": True})
            self.phase, self.ramp_time = "quasi-static", sim.engine.time
            self.set_tension(sim)
        elif row["sliding_fraction"] >= 0.5 or waited >= SETTLE_MAX_TRANSITS:
            self.settles.append({"ln_t": self.ramp_ln, "transits": waited, "at_rest": False})
            self.go_back(stage, sim, self.ramp_ln)
        return False

    def go_back(self, stage, sim, ln_separated):
        """Go back to a snapshot probe_margin below ln_separated; load quasi-statically from there."""
        p = sim.config.protocol
        below = [s for s in self.snapshots if s["ln_t"] <= ln_separated - p.probe_margin] or self.snapshots[:1]
        snap = below[-1]
        self.probe_results.append({"ln_t_separated": ln_separated, "restart_ln_t": snap["ln_t"], "rate": self.rate})
        # The first snapshot is the yarn as the twist stage left it, the state a constant
        # schedule starts from: it needs no settling.
        self.phase, self.rate = ("settle" if snap is not self.snapshots[0] else "quasi-static"), p.loading_rate
        self.ramp_time, self.ramp_ln = snap["time"], snap["ln_t"]
        later = [s for s in self.snapshots if s["ln_t"] > snap["ln_t"]]
        self.snapshots = [s for s in self.snapshots if s["ln_t"] <= snap["ln_t"]]
        stage.restart_from(sim, snap)
        self.settle_start, self.rest_chunks = sim.engine.time, 0
        stage.save_checkpoint(sim, replaces=later)

    def results(self):
        return {"probes": self.probe_results, "quasi_static_start_ln_t": self.ramp_ln, "settles": self.settles}


#: The ramps' sliding threshold, ``sliding_factor`` times the elastic creep speed, scales with
#: the prestrain; the holds' (a slip of HOLD_SLIP d) does not. At prestrain 1e-3 the probe lies
#: above the holds at every twist, by the rate, and its zero-rate line meets them
#: (validation/convergence/rates.md). At 1e-4 it lies below them at the smallest twist and above
#: at the next: on N = 20, L/R = 60, mu_m = 0.5, l = d/2, seed 1, the probe at 0.02 per L/c and
#: holds of 40 L/c give, by twist (turns), these ln(T_M / T_0)
#: (validation/convergence/prestrain.md; tests/test_presets.py reads them from the committed runs).
PROBE_AGAINST_HOLDS_AT_1E4 = {2.14: (1.480, 1.712), 3.02: (2.930, 2.734)}
#: ... so ``yarnmd run`` notes a ramp below this prestrain.
RAMP_CHECKED_PRESTRAIN = 1e-3

#: 'holds' schedule: the first hold is this far above t_0 in ln t; until a hold slides, each
#: next one is twice as far above the last tension that rested.
HOLD_FIRST_STEP = 0.25
#: 'holds' schedule: the held tension is reached over this fraction of the hold (ln t linear
#: in time), so the step sends no shock down the fibres.
HOLD_RAMP_FRACTION = 0.25
#: 'holds' schedule: at the end of a hold, a fibre still moves when its slip advanced by more
#: than this many fibre diameters over the last quarter of the hold, and by more than
#: HOLD_SLOWING times its advance over the quarter before (it is not coming to rest) ...
HOLD_SLIP = 0.01
HOLD_SLOWING = 0.5
#: ... and, at any time in the second half, a fibre that advanced this many fibre diameters
#: since the half slides (the hold ends there).
HOLD_RUN = 1.0


class Holds(LoadingSchedule):
    """A rate-free t_M: the largest tension under which the yarn comes to rest.

    Each *hold* raises ln(t / t_0) from the last tension that rested to a target, linearly in
    time over HOLD_RAMP_FRACTION of ``hold_time`` (L/c), and keeps it there until hold_time.
    The yarn *slides* under the held tension when half the fibres still move at the end of
    the hold: a fibre moves when its slip advanced by more than HOLD_SLIP d over the hold's
    last quarter and by more than HOLD_SLOWING times its advance over the third quarter
    (sliding fibres speed up or keep their speed; a yarn coming to rest slows down, and one
    at rest does not move: advances of 1e-5 to 2e-4 d were measured on the 4-fibre yarn).
    A hold ends early, sliding, when half the fibres advanced HOLD_RUN d since its half, or
    when the median fibre has slipped ``separation_slip`` L since the ramp (a brush running
    away, which a long hold would let go far). It ends at once when a fibre breaks
    (``material.rupture_strain``): it *breaks*, and counts as a hold that slid; the run's
    failure mode is breaking when a hold at the final hi broke. It *rests* otherwise. Inertia sets the
    resolution: two free brushes under an excess tension x t_0, at rest when the ramp ends,
    slip past each other by (5 / 16) prestrain x (c T)^2 / L over the last quarter of a hold
    of T, so the holds see an excess above about 3.2 HOLD_SLIP d L / (prestrain (c T)^2):
    0.016 on the 4-fibre yarn (L = 20 d) at T = 10 L/c, 5e-4 on the default yarn (L = 150 d)
    at 20 L/c. Doubling T divides it by 4, where halving a ramp's rate halves its lag.

    The targets: HOLD_FIRST_STEP above t_0 (or ``hold_first_ln``, a guess of t_M: then
    HOLD_FIRST_STEP above it after it rests), then steps doubling above the last rest until a
    hold slides; then bisection in ln t between the largest tension that rested (lo) and the
    smallest that slid (hi), until hi - lo <= ``hold_ln_tolerance`` and the slide at hi came on
    a hold loaded from lo. A slide on a longer step (from further below) is loaded again from
    lo to hi once they are close: a large step can make a yarn slip where a small one does not
    (at N = 20, 3.7 and 4.27 turns, a step from ln t = 1.75 to 3.75 slid, and every later hold
    rested up to 3.72); if it rests, the holds step up from there again, by the tolerance,
    doubling. A hold that rests goes on
    from where it rested (the yarn has seen only tensions under which it rests); after one
    that slid, the run restarts from the restart file of the last rested state. Each hold
    starts by writing a checkpoint (:meth:`checkpoint`: the holds so far and that restart
    file), and every ``numerics.checkpoint_time`` within it one of its own (a snapshot, its
    marks, and the rest a slide goes back to), so a separation stopped during a hold resumes
    from the last of them, not from the twist: from the hold's own snapshot with the
    contacts' history kept; from its start with the history kept if the hold went on from a
    rest, as the uninterrupted holds did, and as after a slide otherwise. Then
    t_M = t_0 exp((lo + hi) / 2), within [t_0 e^lo, t_0 e^hi]: result.json gives the bracket
    (``holds_bracket_ln_t``) and every hold. The history's sliding_fraction is, with no
    loading (creep speed 0), the fraction of fibres slipping forward at all; the holds decide
    on the slips (``moved_fraction``: the fraction of fibres that ran, or at the end of the
    hold that still move). No hold goes above max_tension_ratio.
    """

    name = "holds"

    def begin(self, sim):
        super().begin(sim)
        p = sim.config.protocol
        self.hold_time, self.tolerance = p.hold_time, p.hold_ln_tolerance
        self.phase, self.rate = "hold", 0.0
        if p.hold_first_ln is None:
            first, self.step_ln = HOLD_FIRST_STEP, HOLD_FIRST_STEP
        else:  # after a first guess that rests, the next hold is HOLD_FIRST_STEP above it (a rest doubles the step)
            first, self.step_ln = p.hold_first_ln, HOLD_FIRST_STEP / 2
        self.lo, self.hi = 0.0, None
        self.hi_from = None  # the ln t that the hold which slid at hi was loaded from
        self.holds: list[dict] = []  # each hold: its ln t, rests or slides, how long, moved fraction
        self.start_hold(first, sim.engine.time)

    def start_hold(self, target: float, time: float) -> None:
        """The next hold: from ln t = lo at ``time`` (s) to ``target``."""
        self.ramp_ln, self.target, self.ramp_time = self.lo, target, time
        self.marks: dict[float, np.ndarray] = {}  # the slips at 1/4 (ramp end), 1/2 and 3/4 of the hold
        self.within = None  # the snapshot of the hold's own last checkpoint

    def started(self, stage, sim):
        self.rest_here(stage, sim)  # the last state that rested: t_0, as the twist left it

    def rest_here(self, stage, sim):
        """The yarn rests now: keep its state (a restart file, one per rest, so the checkpoint
        always names a whole one) and its broken bonds."""
        self.rested, self.rested_broken = stage.snapshot(sim, f"hold_{len(self.holds)}"), sim.broken_bonds()

    def checkpoint(self):
        """The holds so far, the bracket, the hold now and the state it resumes from
        (``resume_at``): the rest the hold started from, or, once the hold has written a checkpoint
        of its own, that snapshot, with the rest a slide goes back to (``back_to``) and the slips
        at the hold's marks so far."""
        data = {"holds": self.holds, "lo": self.lo, "hi": self.hi, "hi_from": self.hi_from, "step_ln": self.step_ln,
                "target": self.target, "ramp_time": self.ramp_time,
                "rested_broken": self.rested_broken, "resume_at": snapshot_json(self.rested)}
        if self.within is not None:
            data.update(resume_at=snapshot_json(self.within), back_to=snapshot_json(self.rested),
                        marks={repr(m): slips.tolist() for m, slips in self.marks.items()})
        return data

    @staticmethod
    def checkpoint_files(data):
        return [data["resume_at"]["file"]] + ([data["back_to"]["file"]] if "back_to" in data else [])

    def progress(self, row):
        """The row's hold and the fraction of fibres that moved in it (the history's
        sliding_fraction, any slip forward, is near 1 in a yarn at rest), the holds done, and
        the bracket so far."""
        out = {"hold at ln t/t0": row["hold_ln_t"], "moving": row["moved_fraction"], "holds done": len(self.holds),
               "rested up to ln t/t0": self.lo}
        return out if self.hi is None else {**out, "slid at ln t/t0": self.hi}

    @staticmethod
    def resume_note(data):
        where = (f"within the hold at ln t/t0 = {data['target']:.4g}" if "back_to" in data
                 else f"from the rest at ln t/t0 = {data['lo']:.4g}")
        return f"after {len(data['holds'])} holds, {where}"

    def resume(self, stage, sim, data):
        self.holds, self.lo, self.hi, self.hi_from = data["holds"], data["lo"], data["hi"], data["hi_from"]
        self.step_ln, self.rested_broken = data["step_ln"], data["rested_broken"]
        if "back_to" in data:  # stopped within a hold, after its own checkpoint: the hold goes on from that
            self.rested = snapshot_from_json(sim, data["back_to"])
            self.start_hold(data["target"], data["ramp_time"])
            self.within = snapshot_from_json(sim, data["resume_at"])
            self.marks = {float(m): np.array(slips, dtype=float) for m, slips in data["marks"].items()}
            stage.restart_from(sim, self.within, "keep")  # the uninterrupted hold went on from it
            return
        self.rested = snapshot_from_json(sim, data["resume_at"])
        self.start_hold(data["target"], data["ramp_time"])
        # after a rest the uninterrupted holds went on from it with the contacts' history they had
        went_on = bool(self.holds) and self.holds[-1]["outcome"] == "rests"
        stage.restart_from(sim, self.rested, "keep" if went_on else None)

    def ramp_time_s(self, sim) -> float:
        return HOLD_RAMP_FRACTION * self.hold_time * sim.beads.transit_time

    def ln_tension(self, sim, time):
        f = min(max((time - self.ramp_time) / self.ramp_time_s(sim), 0.0), 1.0)
        return self.ramp_ln + (self.target - self.ramp_ln) * f

    def set_tension(self, sim):
        t0, tr = sim.beads.stretching_tension, self.ramp_time_s(sim)
        s, e = self.ramp_time, self.ramp_time + tr
        f = f"((time-{s:.17g})/{tr:.10g}*(time<{e:.17g})+(time>={e:.17g}))"
        sim.engine.command(f"variable extra_tension equal "
                           f"{t0:.10g}*(exp({self.ramp_ln:.17g}+{self.target - self.ramp_ln:.17g}*{f})-1)")

    def creep_speed(self, sim, t_over_t0):
        return 0.0  # a held tension stretches nothing

    def advance(self, stage, sim, row, speed):
        p = sim.config.protocol
        # time held, L/c, plus half a chunk: a chunk of whole steps is a little off chunk_time
        # (0.1 % short on the default yarn, where 40 chunks are 19.98 L/c), so a mark is met at
        # the chunk end nearest to it, not one chunk later
        held = (sim.engine.time - self.ramp_time) / sim.beads.transit_time + 0.5 * sim.config.numerics.chunk_time
        slips, d = stage.last_slips, sim.geometry.fibre_diameter
        for mark in (HOLD_RAMP_FRACTION, 0.5, 0.75):
            if mark not in self.marks and held >= mark * self.hold_time:
                self.marks[mark] = slips.copy()
        ramp_end, half, third = (self.marks.get(m, slips) for m in (HOLD_RAMP_FRACTION, 0.5, 0.75))
        run = float(np.mean(slips - half > HOLD_RUN * d))
        pulled_out = float(np.median(slips - ramp_end)) >= p.separation_slip * sim.geometry.length
        last, before = slips - third, third - half
        moving = float(np.mean((last > HOLD_SLIP * d) & (last > HOLD_SLOWING * before)))
        row.update({"hold_ln_t": self.target, "moved_fraction": moving if held >= self.hold_time else run})
        broke = row["broken_bonds"] > self.rested_broken  # fibres broke: the yarn failed, at once
        slid = run >= 0.5 or pulled_out or broke
        if not slid and held < self.hold_time:
            if stage.checkpoint.due(self.ramp_time if self.within is None else self.within["time"]):
                # the hold's own checkpoint: a hold stopped now loses at most checkpoint_time
                earlier, self.within = self.within, stage.snapshot(sim, f"hold_{len(self.holds)}_at_{sim.engine.step}")
                stage.save_checkpoint(sim, replaces=[earlier])
            return False
        slid = slid or moving >= 0.5
        self.holds.append({"ln_t": self.target, "from_ln_t": self.ramp_ln,
                           "outcome": "breaks" if broke else ("slides" if slid else "rests"),
                           "transits": (sim.engine.time - self.ramp_time) / sim.beads.transit_time,
                           "moving_fraction": moving, "run_fraction": run,
                           "broken_bonds": row["broken_bonds"] - self.rested_broken,
                           "median_last_quarter_over_d": float(np.median(last)) / d,
                           "median_third_quarter_over_d": float(np.median(before)) / d})
        if slid:
            self.hi, self.hi_from = self.target, self.ramp_ln
        else:
            self.lo = self.target
            if self.hi is not None and self.lo >= self.hi - 1e-12:
                # loaded from just below, the yarn rests where a longer step slid: that slide
                # was the step's, so the holds step up again from here, by the tolerance
                self.hi, self.step_ln = None, self.tolerance
            elif self.hi is None:
                self.step_ln *= 2
        close = self.hi is not None and self.hi - self.lo <= self.tolerance + 1e-12
        if close and self.hi_from >= self.lo - 1e-12:  # it slid when loaded from the largest rest
            stage.t_M = sim.beads.stretching_tension * math.exp(0.5 * (self.lo + self.hi))
            return True
        cap = math.log(p.max_tension_ratio)
        if self.hi is None and self.lo >= cap:
            raise StageError(f"stage separate: the yarn rests under t/t0 = {math.exp(self.lo):.4g} "
                             f"(protocol.max_tension_ratio = {p.max_tension_ratio:g}); no hold slid")
        if self.hi is None:
            target = min(self.lo + self.step_ln, cap)
        else:  # bisect; once close, load hi again from the largest rest, to confirm its slide
            target = self.hi if close else 0.5 * (self.lo + self.hi)
        earlier, within = self.rested, self.within
        if slid:  # back to the last state that rested
            self.start_hold(target, self.rested["time"])
            stage.restart_from(sim, self.rested)
        else:
            self.rest_here(stage, sim)
            self.start_hold(target, sim.engine.time)
            self.set_tension(sim)
        stage.save_checkpoint(sim, replaces=[earlier, within])  # the checkpoint names the new rest
        return False

    def results(self):
        lo, hi = self.lo, self.hi
        # the yarn failed as the holds at hi did: by breaking if any of them broke fibres
        at_hi = [h["outcome"] for h in self.holds if hi is not None and abs(h["ln_t"] - hi) < 1e-12]
        return {"holds": self.holds, "holds_bracket_ln_t": [lo, hi], "hold_time": self.hold_time,
                "failure_mode": "breaking" if "breaks" in at_hi else "sliding",
                "hold_ln_tolerance": self.tolerance,
                "t_rested_over_t0": math.exp(lo), "t_slid_over_t0": None if hi is None else math.exp(hi)}


SCHEDULES: dict[str, type[LoadingSchedule]] = {s.name: s for s in (ConstantRate, LinearRamp, Probe, Holds)}


def loading_schedule(name: str) -> LoadingSchedule:
    """A new schedule of the kind ``protocol.loading_schedule`` names (config.py checks the name)."""
    return SCHEDULES[name]()
