"""The loading schedules of the force separation (yarnmd.loading), each on its own.

Unit tests drive each schedule with a cheap stand-in for a yarn of known capacity: it stays
at rest while ln(t / t_0) is at or below its capacity and every fibre slides above it, at a
speed growing with the excess tension. That checks the schedules' logic (where they load,
where they go back, what they bracket), not physics: the physics is in the tests marked
``lammps`` at the end, on the 4-fibre yarn.
"""

import json
import math
import re
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

from yarnmd.checkpoint import Checkpoint
from yarnmd.config import load_config
from yarnmd.loading import (HOLD_FIRST_STEP, PROBE_SNAPSHOT_SPACING, SCHEDULES, ConstantRate, Holds, LinearRamp,
                            Probe, loading_schedule)
from yarnmd.separation import ForceSeparation
from yarnmd.stages import Stage, StageError

N_FIBRES = 4
LENGTH = 100.0        # m: L
TRANSIT = 1.0         # s: L / c
CHUNK = 0.5 * TRANSIT


class CapacityYarn:
    """Not a yarn: at rest while ln(t / t_0) <= ``capacity``; above, every fibre slides at
    ``mobility`` (m/s) times the excess tension (t - t_c) / t_0."""

    def __init__(self, capacity: float, mobility: float = 1.0, rupture: float = math.inf):
        self.capacity, self.mobility, self.rupture = capacity, mobility, rupture  # a fibre breaks above ln t = rupture

    def slip_speed(self, ln_t: float, time: float = 0.0) -> float:
        return self.mobility * max(math.exp(ln_t) - math.exp(self.capacity), 0.0)


class FakeEngine:
    def __init__(self):
        self.time, self.step, self.is_root, self.commands = 0.0, 0, True, []

    def command(self, text):
        self.commands.append(text)


def fake_sim(*overrides):
    return SimpleNamespace(config=load_config(overrides=list(overrides)), engine=FakeEngine(), broken_bonds=lambda: 0,
                           directory=Path("."), state=SimpleNamespace(last_done=lambda: "twist"),
                           beads=SimpleNamespace(stretching_tension=1.0, transit_time=TRANSIT,
                                                 sound_speed=LENGTH / TRANSIT),
                           geometry=SimpleNamespace(fibre_diameter=1.0, length=LENGTH, n_fibres=N_FIBRES))


class FakeStage(ForceSeparation):
    """The force separation's bookkeeping around a schedule, with CapacityYarn for LAMMPS;
    each chunk lasts ``chunk`` (s)."""

    chunk = CHUNK

    def __init__(self, schedule, yarn):
        super().__init__(schedule)
        self.yarn, self.restarts, self.written, self.checkpoints = yarn, [], [], []

    def setup(self, sim):
        Stage.setup(self, sim)
        self.checkpoint = Checkpoint(sim, self.name)  # only its clock: save_checkpoint below writes nothing
        self.last_slips, self.last_time = np.zeros(N_FIBRES), sim.engine.time
        self.earlier_transits, self.earlier_steps, self.fresh = 0.0, 0, False
        self.t_half_sliding = self.t_M = None
        self.schedule.begin(sim)
        self.schedule.set_tension(sim)
        self.schedule.started(self, sim)

    def snapshot(self, sim, name):
        snap = {"time": sim.engine.time, "step": sim.engine.step, "path": Path(name),
                "last_slips": self.last_slips.copy(), "last_time": self.last_time,
                "ln_t_now": self.schedule.ln_tension(sim, sim.engine.time)}
        self.written.append(snap)
        return snap

    def save_checkpoint(self, sim, replaces=()):
        self.checkpoints.append(json.loads(json.dumps(self.checkpoint_data(sim))))  # as a new process reads it

    def restart_from(self, sim, snap, contact_history=None):
        self.restarts.append(snap)
        sim.engine.time, sim.engine.step = snap["time"], snap["step"]
        self.last_slips, self.last_time = snap["last_slips"].copy(), snap["last_time"]
        self.t_half_sliding = None
        self.schedule.set_tension(sim)

    def advance(self, sim):
        sim.engine.time += self.chunk
        sim.engine.step += 1
        ln_t = self.schedule.ln_tension(sim, sim.engine.time)
        t = math.exp(ln_t)
        speed = np.full(N_FIBRES, self.yarn.slip_speed(ln_t, sim.engine.time))
        slips = self.last_slips + speed * self.chunk
        self.last_slips, self.last_time = slips, sim.engine.time
        creep = self.schedule.creep_speed(sim, t)
        row = {"t": t, "t_over_t0": t, "median_slip": float(np.median(slips)), "creep_speed": creep,
               "sliding_fraction": float(np.mean(speed > sim.config.protocol.sliding_factor * creep)),
               "broken_bonds": int(ln_t > self.yarn.rupture)}
        self.history.append(row)
        return self.schedule.advance(self, sim, row, speed)


def separate(schedule, yarn, *overrides, max_chunks=100_000):
    sim = fake_sim(*overrides)
    stage = FakeStage(schedule, yarn)
    stage.setup(sim)
    for _ in range(max_chunks):
        if stage.advance(sim):
            return stage, sim
    raise AssertionError("the schedule never found t_M")


def lammps_tension(command: str, time: float) -> float:
    """ln(t / t_0) from a schedule's LAMMPS variable extra_tension (t_0 = 1), evaluated here."""
    expr = re.fullmatch(r"variable extra_tension equal (.*)", command.strip()).group(1)
    return math.log1p(eval(expr, {"exp": math.exp, "time": time}))


# every schedule --------------------------------------------------------------------------
def test_every_schedule_config_names_is_one_yarnmd_has():
    assert set(SCHEDULES) == {"constant", "linear", "probe", "holds"}
    for name in SCHEDULES:
        assert loading_schedule(name).name == name


@pytest.mark.parametrize("name", sorted(SCHEDULES))
def test_the_tension_lammps_applies_is_the_one_the_schedule_gives(name):
    """The unit tests follow ln_tension; LAMMPS gets the variable: they must agree."""
    sim = fake_sim()
    sim.engine.time = 3.0
    schedule = loading_schedule(name)
    schedule.begin(sim)
    schedule.set_tension(sim)
    for time in (3.0, 4.2, 7.5, 30.0):
        assert lammps_tension(sim.engine.commands[-1], time) == pytest.approx(schedule.ln_tension(sim, time),
                                                                               abs=1e-12)


# constant --------------------------------------------------------------------------------
def test_a_constant_rate_separates_just_above_the_capacity():
    stage, _ = separate(ConstantRate(), CapacityYarn(2.0))
    # detection: slip speed above 10 creep speeds, (t - t_c) > 10 (c/2) prestrain rate t: t_c / 0.9
    assert 2.0 < math.log(stage.t_M) < 2.0 - math.log(0.9) + 0.02 * CHUNK
    assert stage.schedule.results() == {"probes": [], "quasi_static_start_ln_t": 0.0, "settles": []}


def test_a_constant_rate_overshoots_less_at_half_the_rate():
    fast, _ = separate(ConstantRate(), CapacityYarn(2.0), "protocol.loading_rate=0.02")
    slow, _ = separate(ConstantRate(), CapacityYarn(2.0), "protocol.loading_rate=0.01")
    assert 2.0 < math.log(slow.t_M) < math.log(fast.t_M)
    # the lag (the overshoot) is about halved
    assert math.log(slow.t_M) - 2.0 == pytest.approx(0.5 * (math.log(fast.t_M) - 2.0), rel=0.15)


def test_a_constant_rate_gives_up_at_max_tension_ratio():
    with pytest.raises(StageError, match=r"no separation up to t/t0 = 10.* .protocol.max_tension_ratio = 10.; 0% of fibres sliding"):
        separate(ConstantRate(), CapacityYarn(5.0), "protocol.max_tension_ratio=10")


# linear ----------------------------------------------------------------------------------
def test_a_linear_ramp_loads_linearly_in_time_and_separates_above_the_capacity():
    stage, sim = separate(LinearRamp(), CapacityYarn(1.0))
    ts = [h["t"] for h in stage.history]
    assert np.allclose(np.diff(ts), 0.02 * CHUNK / TRANSIT)  # d(t / t_0) = loading_rate per L/c
    # its creep speed does not grow with t: (c / 2) prestrain rate
    assert stage.history[-1]["creep_speed"] == pytest.approx(0.5 * LENGTH * 1e-3 * 0.02)
    assert 1.0 < math.log(stage.t_M) < 1.0 + 0.01


# probe -----------------------------------------------------------------------------------
def test_a_probe_goes_back_by_its_margin_and_the_slow_loading_finds_t_M():
    probe, sim = separate(Probe(), CapacityYarn(2.0))
    constant, _ = separate(ConstantRate(), CapacityYarn(2.0))
    r = probe.schedule.results()
    first = r["probes"][0]
    assert first["rate"] == 0.2 and first["ln_t_separated"] > 2.0
    # back to the last snapshot at or below ln t_probe - probe_margin, one snapshot every 0.1
    assert first["ln_t_separated"] - 0.6 - PROBE_SNAPSHOT_SPACING - 0.2 * CHUNK < first["restart_ln_t"]
    assert first["restart_ln_t"] <= first["ln_t_separated"] - 0.6
    assert probe.restarts[-1]["ln_t"] == r["quasi_static_start_ln_t"] == first["restart_ln_t"]
    # the restarted yarn was at rest at once: held for SETTLE_CHUNKS chunks, then loaded
    assert r["settles"] == [{"ln_t": first["restart_ln_t"], "transits": 2 * CHUNK, "at_rest": True}]
    # and the slow loading gives what a constant rate gives from t_0
    assert math.log(probe.t_M) == pytest.approx(math.log(constant.t_M), abs=0.02 * CHUNK)


def test_a_probe_restarted_into_a_moving_yarn_goes_back_further():
    class Restless(CapacityYarn):
        """Keeps sliding after any restart above t_0 (a yarn the fast probe left moving)."""
        def slip_speed(self, ln_t, time=0.0):
            return 1.0 if ln_t > 0 and stage.schedule.phase == "settle" else super().slip_speed(ln_t)

    stage = None
    sim = fake_sim()
    stage = FakeStage(Probe(), Restless(2.0))
    stage.setup(sim)
    while not stage.advance(sim):
        pass
    settles = stage.schedule.results()["settles"]
    assert settles and not settles[0]["at_rest"]
    # it went back to t_0, the yarn the twist stage left, which needs no settling
    assert stage.schedule.results()["quasi_static_start_ln_t"] == 0.0
    assert 2.0 < math.log(stage.t_M) < 2.0 - math.log(0.9) + 0.01


# holds -----------------------------------------------------------------------------------
@pytest.mark.parametrize("capacity", [0.0, 0.6, 3.0])
def test_holds_bracket_the_capacity_to_the_tolerance(capacity):
    stage, _ = separate(Holds(), CapacityYarn(capacity))
    lo, hi = stage.schedule.results()["holds_bracket_ln_t"]
    assert lo <= capacity <= hi and hi - lo <= 0.05
    assert math.log(stage.t_M) == pytest.approx(0.5 * (lo + hi))


def test_holds_without_any_capacity_bracket_t_0():
    # an untwisted yarn rests at t_0 and slides above: T_M / T_0 = 1 is in the bracket
    stage, _ = separate(Holds(), CapacityYarn(0.0))
    r = stage.schedule.results()
    assert r["holds_bracket_ln_t"][0] == 0.0 and r["t_rested_over_t0"] == 1.0
    assert all(h["outcome"] == "slides" for h in r["holds"])


@pytest.mark.parametrize("capacity, rupture, mode", [(3.0, 1.0, "breaking"), (0.6, 1.0, "sliding")])
def test_holds_that_break_fibres_bound_t_M_and_say_the_yarn_failed_by_breaking(capacity, rupture, mode):
    stage, _ = separate(Holds(), CapacityYarn(capacity, rupture=rupture))
    r = stage.schedule.results()
    lo, hi = r["holds_bracket_ln_t"]
    assert lo <= min(capacity, rupture) <= hi and hi - lo <= 0.05
    assert r["failure_mode"] == mode
    broke = [h for h in r["holds"] if h["outcome"] == "breaks"]
    assert all(h["ln_t"] > rupture and h["broken_bonds"] == 1 for h in broke)
    assert bool(broke) == (mode == "breaking")


def test_holds_double_their_step_until_one_slides_then_bisect():
    stage, _ = separate(Holds(), CapacityYarn(3.0))
    holds = stage.schedule.results()["holds"]
    s = HOLD_FIRST_STEP
    assert [h["ln_t"] for h in holds[:4]] == [s, 3 * s, 7 * s, 15 * s]
    assert [h["outcome"] for h in holds[:4]] == ["rests", "rests", "rests", "slides"]
    assert holds[4]["ln_t"] == pytest.approx(11 * s)  # half-way between 7 s and 15 s


@pytest.mark.parametrize("first", [1.5, 2.9, 3.4, 5.0])
def test_holds_from_a_first_guess_bracket_the_same_capacity_in_fewer_holds(first):
    """protocol.hold_first_ln: the first hold at a guess of t_M, below or above it; after a rest
    the holds step up by HOLD_FIRST_STEP, doubling; after a slide they bisect from t_0."""
    default, _ = separate(Holds(), CapacityYarn(3.0))
    guessed, _ = separate(Holds(), CapacityYarn(3.0), f"protocol.hold_first_ln={first}")
    holds = guessed.schedule.results()["holds"]
    lo, hi = guessed.schedule.results()["holds_bracket_ln_t"]
    assert lo <= 3.0 <= hi and hi - lo <= 0.05
    assert holds[0]["ln_t"] == first and holds[0]["from_ln_t"] == 0.0
    if first < 3.0:
        assert holds[0]["outcome"] == "rests" and holds[1]["ln_t"] == pytest.approx(first + HOLD_FIRST_STEP)
    else:
        assert holds[0]["outcome"] == "slides" and holds[1]["ln_t"] == pytest.approx(first / 2)
    if abs(first - 3.0) < 0.5:  # a guess within 0.5 of t_M saves holds
        assert len(holds) < len(default.schedule.results()["holds"])


def test_each_hold_after_one_that_slid_starts_from_the_last_rested_state():
    stage, _ = separate(Holds(), CapacityYarn(3.0))
    holds = stage.schedule.results()["holds"]
    slid = [i for i, h in enumerate(holds[:-1]) if h["outcome"] == "slides"]
    assert len(slid) >= 3 and len(stage.restarts) == len(slid)
    for i, snap in zip(slid, stage.restarts):
        rested = max([0.0] + [h["ln_t"] for h in holds[:i + 1] if h["outcome"] == "rests"])
        assert snap["ln_t_now"] == pytest.approx(rested)
        assert np.all(snap["last_slips"] == 0.0)  # a yarn at rest has not slipped


def _hold_starts(stage):
    """The checkpoints written at the start of a hold (the others are a hold's own)."""
    return [c for c in stage.checkpoints if "back_to" not in c["schedule_state"]]


def test_each_hold_starts_with_a_checkpoint_naming_the_last_rested_state():
    stage, _ = separate(Holds(), CapacityYarn(3.0))
    holds = stage.schedule.results()["holds"]
    starts = _hold_starts(stage)
    assert len(starts) == len(holds) - 1  # one at the start of every hold after the first
    for i, checkpoint in enumerate(starts):
        state = checkpoint["schedule_state"]
        rested = max([0.0] + [h["ln_t"] for h in holds[:i + 1] if h["outcome"] == "rests"])
        assert state["holds"] == holds[:i + 1] and state["lo"] == pytest.approx(rested)
        assert state["target"] == holds[i + 1]["ln_t"]
        assert state["resume_at"]["ln_t_now"] == pytest.approx(rested)
    rows = [len(c["history"]) for c in stage.checkpoints]
    assert rows == sorted(rows) and rows[-1] < len(stage.history)


def test_a_hold_writes_its_own_checkpoint_every_checkpoint_time_naming_the_rest_a_slide_goes_back_to():
    stage, _ = separate(Holds(), CapacityYarn(3.0), "protocol.hold_time=40", "numerics.checkpoint_time=10")
    holds = stage.schedule.results()["holds"]
    within = [c["schedule_state"] for c in stage.checkpoints if "back_to" in c["schedule_state"]]
    # every hold that ran its 40 L/c wrote one 10, 20 and 30 L/c in; one that slid early, fewer
    assert len(within) == sum(min(3, math.ceil(h["transits"] / 10 - 1e-9) - 1) for h in holds)
    for state in within:
        into = (state["resume_at"]["time"] - state["ramp_time"]) / TRANSIT
        assert min(abs(into - k) for k in (10, 20, 30)) < 1e-9
        hold = holds[len(state["holds"])]  # the hold it was written in
        assert state["target"] == hold["ln_t"] and state["back_to"]["ln_t_now"] == pytest.approx(state["lo"])
        assert state["lo"] == pytest.approx(hold["from_ln_t"])
        # the slips at the marks passed: the ramp's end at 10 L/c, the half at 20, 3/4 at 30
        assert sorted(float(m) for m in state["marks"]) == [0.25, 0.5, 0.75][:round(into / 10)]


def _resume(checkpoint, *overrides):
    """A new FakeStage resumed from ``checkpoint`` and run to its end, as a new process would."""
    sim = fake_sim(*overrides)
    stage = FakeStage(Holds(), CapacityYarn(3.0))
    FakeStage.setup(stage, sim)
    stage.resume_from(sim, checkpoint)
    assert len(stage.history) == len(checkpoint["history"])
    while not stage.advance(sim):
        pass
    return stage


@pytest.mark.parametrize("where, k", [("start", 1), ("start", 4), ("start", 9), ("within", 1), ("within", 6),
                                      ("within", 14)])
def test_holds_resumed_from_a_checkpoint_in_a_new_process_end_as_the_uninterrupted_holds(where, k):
    """From the k-th checkpoint at a hold's start, or the k-th of a hold's own."""
    overrides = ["protocol.hold_time=40", "numerics.checkpoint_time=10"]
    whole, _ = separate(Holds(), CapacityYarn(3.0), *overrides)
    checkpoints = [c for c in whole.checkpoints if ("back_to" in c["schedule_state"]) == (where == "within")]
    stage = _resume(checkpoints[k - 1], *overrides)
    assert stage.schedule.results() == whole.schedule.results()
    assert stage.t_M == whole.t_M and stage.history == json.loads(json.dumps(whole.history))


@pytest.mark.parametrize("where", ["start", "within"])
def test_holds_resume_from_a_checkpoint_that_names_its_snapshot_rested_as_yarnmd_0_7_wrote_it(where):
    overrides = ["protocol.hold_time=40", "numerics.checkpoint_time=10"]
    whole, _ = separate(Holds(), CapacityYarn(3.0), *overrides)
    checkpoint = [c for c in whole.checkpoints if ("back_to" in c["schedule_state"]) == (where == "within")][3]
    state = checkpoint["schedule_state"]
    state["rested"] = state.pop("resume_at")
    assert Holds.checkpoint_files(Holds.upgrade(json.loads(json.dumps(state))))[0] == state["rested"]["file"]
    stage = _resume(checkpoint, *overrides)
    assert stage.schedule.results() == whole.schedule.results() and stage.t_M == whole.t_M


def test_holds_decide_on_the_second_half_of_each_hold_so_the_bracket_does_not_move_with_the_hold_time():
    short, _ = separate(Holds(), CapacityYarn(1.3, mobility=1.0), "protocol.hold_time=10")
    long, _ = separate(Holds(), CapacityYarn(1.3, mobility=1.0), "protocol.hold_time=40")
    assert short.schedule.results()["holds_bracket_ln_t"] == long.schedule.results()["holds_bracket_ln_t"]
    assert all(h["transits"] <= 10 + 1e-9 for h in short.schedule.results()["holds"])


def test_a_yarn_that_slows_down_under_a_held_tension_rests_and_one_that_keeps_its_speed_slides():
    class Settling(CapacityYarn):
        """Below its capacity, slips after every rise of t at a speed decaying over ``tau``."""
        def __init__(self, capacity, tau):
            super().__init__(capacity)
            self.tau = tau

        def slip_speed(self, ln_t, time=0.0):
            since = time - stage.schedule.ramp_time
            return super().slip_speed(ln_t) + 0.05 * math.exp(-since / self.tau)

    stage = FakeStage(Holds(), Settling(1.0, tau=2.0))  # hold 20 L/c: slows 12x per quarter
    sim = fake_sim()
    stage.setup(sim)
    while not stage.advance(sim):
        pass
    lo, hi = stage.schedule.results()["holds_bracket_ln_t"]
    assert lo <= 1.0 <= hi and hi - lo <= 0.05
    stage = FakeStage(Holds(), Settling(1.0, tau=1e9))  # a steady creep that never stops
    stage.setup(sim)
    while not stage.advance(sim):
        pass
    assert stage.schedule.results()["holds_bracket_ln_t"] == [0.0, 0.03125]


def test_a_slide_on_a_long_step_is_loaded_again_from_the_largest_rest_before_it_bounds_t_M():
    # measured at N = 20, mu_m = 0.5, 3.7 and 4.27 turns: a step from ln t = 1.75 to 3.75 slid,
    # every later hold rested up to 3.72, and the bracket [3.72, 3.75] rested on that one slide.
    # Here a yarn of capacity 5 that a step of 2 or more in ln t kicks into sliding above 3.5.
    class Kicked(CapacityYarn):
        def slip_speed(self, ln_t, time=0.0):
            h = stage.schedule
            kick = h.target - h.ramp_ln >= 2.0 and ln_t >= 3.5
            return super().slip_speed(ln_t) + (1.0 if kick else 0.0)

    stage = FakeStage(Holds(), Kicked(5.0))
    sim = fake_sim()
    stage.setup(sim)
    while not stage.advance(sim):
        pass
    r = stage.schedule.results()
    lo, hi = r["holds_bracket_ln_t"]
    assert lo <= 5.0 <= hi and hi - lo <= 0.05
    kicked = next(h for h in r["holds"] if h["outcome"] == "slides")
    assert (kicked["from_ln_t"], kicked["ln_t"]) == (1.75, 3.75)
    again = [h for h in r["holds"] if h["ln_t"] == 3.75]
    assert [h["outcome"] for h in again] == ["slides", "rests"] and again[1]["from_ln_t"] == pytest.approx(3.71875)
    last = r["holds"][-1]
    assert last["outcome"] == "slides" and last["from_ln_t"] == lo and last["ln_t"] == hi


def test_a_hold_ends_at_the_chunk_end_nearest_its_hold_time_when_chunks_are_a_little_short():
    # the default yarn (L/R = 40, l = d/2): a chunk is 333 whole steps of (L/c) / 666.67,
    # 0.4995 L/c, so 40 chunks make 19.98 L/c; a 20 L/c hold ends there, not at 41 chunks
    class ShortChunks(FakeStage):
        chunk = 0.999 * CHUNK

    sim = fake_sim()
    stage = ShortChunks(Holds(), CapacityYarn(3.0))
    stage.setup(sim)
    while not stage.advance(sim):
        pass
    rested = [h for h in stage.schedule.results()["holds"] if h["outcome"] == "rests"]
    assert rested and all(h["transits"] == pytest.approx(40 * stage.chunk) for h in rested)


def test_a_hold_ends_as_soon_as_half_the_fibres_move():
    stage, _ = separate(Holds(), CapacityYarn(0.0), "protocol.hold_time=40")
    first = stage.schedule.results()["holds"][0]
    assert first["outcome"] == "slides" and first["transits"] < 40


def test_holds_stop_at_max_tension_ratio():
    with pytest.raises(StageError, match=r"rests under t/t0 = 10 .protocol.max_tension_ratio = 10.; no hold slid"):
        separate(Holds(), CapacityYarn(5.0), "protocol.max_tension_ratio=10")


def test_a_bad_hold_setting_is_refused_in_one_line():
    from yarnmd.errors import ConfigError

    with pytest.raises(ConfigError, match="protocol.hold_time"):
        load_config(overrides=["protocol.hold_time=0"])
    with pytest.raises(ConfigError, match="protocol.loading_schedule"):
        load_config(overrides=["protocol.loading_schedule=hold"])


# on LAMMPS: the 4-fibre yarn (360 beads) ------------------------------------------------
TINY = ["yarn.n_fibres=4", "yarn.length_over_radius=20", "yarn.bead_spacing=2.5e-4", "numerics.dump_interval=0",
        "numerics.calibrate_friction=false", "protocol.twist_hold=grips"]


@pytest.fixture(scope="module")
def tiny(tmp_path_factory):
    """Run one separation of the 4-fibre yarn at ``turns`` turns (its stretch and twist run
    once per twist and are copied), returning result.json's content."""
    from yarnmd.build import build
    from yarnmd.simulation import copy_stages, run

    tmp = tmp_path_factory.mktemp("loading")
    twisted, results = {}, {}

    def separation(turns, *overrides):
        name = "_".join([f"turns={turns:g}", *overrides]).replace("protocol.", "")
        if name in results:
            return results[name]
        folder = build(load_config(overrides=TINY + [f"protocol.twist_turns={turns:g}", *overrides]),
                       tmp / name).directory
        yarn = (turns, tuple(o for o in overrides if o.startswith("material.")))  # what the twist's restart keeps
        if yarn in twisted:
            copy_stages(twisted[yarn], folder, ("stretch", "twist"))
        result = run(folder, quiet=True)
        twisted.setdefault(yarn, folder)
        results[name] = result
        print(name, result["T_M_over_T0"], result["ln_T_M_over_T0"], result["steps"]["separate"])
        return result

    return separation


def _bracket(result):
    return result["stages"]["separate"]["holds_bracket_ln_t"]


@pytest.mark.lammps
def test_an_untwisted_yarn_under_a_constant_rate_holds_only_t_0(tiny):
    r = tiny(0, "protocol.loading_schedule=constant")
    assert 1.0 < r["T_M_over_T0"] < 1.07  # measured: 1.062, the detection's lag


@pytest.mark.lammps
def test_a_constant_rate_at_half_the_rate_finds_t_M_lower_by_its_lag(tiny):
    # measured: ln T_M/T_0 = 0.9995 at 0.02 per L/c, 0.9545 at 0.01: the sliding threshold
    # scales with the rate, so halving it lowers ln by 0.045
    fast = tiny(1, "protocol.loading_schedule=constant")
    slow = tiny(1, "protocol.loading_schedule=constant", "protocol.loading_rate=0.01")
    assert 0.03 < fast["ln_T_M_over_T0"] - slow["ln_T_M_over_T0"] < 0.06
    assert fast["stages"]["separate"]["loading_schedule"] == "constant"


@pytest.mark.lammps
def test_a_linear_ramp_slows_down_in_ln_t_and_finds_less_than_the_exponential_one(tiny):
    # at t / t_0 = 2.6 a ramp of 0.02 t_0 per L/c raises ln t by 0.0077 per L/c, slower than
    # the exponential ramp at half the rate: it finds less than both (measured: 0.9475
    # against 0.9995 and 0.9545)
    exponential = tiny(1, "protocol.loading_schedule=constant")
    half = tiny(1, "protocol.loading_schedule=constant", "protocol.loading_rate=0.01")
    linear = tiny(1, "protocol.loading_schedule=linear")
    assert linear["ln_T_M_over_T0"] < half["ln_T_M_over_T0"] < exponential["ln_T_M_over_T0"]
    assert half["ln_T_M_over_T0"] - linear["ln_T_M_over_T0"] < 0.02


@pytest.mark.lammps
def test_the_probe_goes_back_from_above_t_M_and_finds_what_the_constant_rate_finds(tiny):
    constant = tiny(1, "protocol.loading_schedule=constant")
    probe = tiny(1, "protocol.loading_schedule=probe")
    sep = probe["stages"]["separate"]
    assert sep["probes"][0]["rate"] == 0.2 and sep["probes"][0]["ln_t_separated"] > probe["ln_T_M_over_T0"] + 0.6
    # measured: equal to 1e-12 (both on the same grid of chunks in ln t); one chunk is 0.01
    assert probe["ln_T_M_over_T0"] == pytest.approx(constant["ln_T_M_over_T0"], abs=0.01)


@pytest.mark.lammps
def test_holds_of_an_untwisted_yarn_bracket_t_0(tiny):
    # measured: every hold slides, down to ln t = 0.03125; the bracket is [0, 0.03125]
    r = tiny(0, "protocol.loading_schedule=holds", "protocol.hold_time=10")
    lo, hi = _bracket(r)
    assert lo == 0.0 and hi <= 0.05  # T_M / T_0 = 1 is in the bracket
    assert r["stages"]["separate"]["t_rested_over_t0"] == 1.0


@pytest.mark.lammps
def test_holds_twice_as_long_give_the_same_bracket_and_it_is_where_the_rate_goes_to_zero(tiny):
    # measured: [0.9375, 0.9875] at 10 L/c (a slide at 0.9375 on a step from 0.875, half the
    # fibres moving, did not come again on a step from 0.90625) and [0.90625, 0.9375] at 20 L/c;
    # the midpoints differ by 0.04, within the tolerance of 0.05; constant rates 0.02
    # and 0.01 give 0.9995 and 0.9545, whose straight line in the rate reaches 0.9096 at zero rate
    short = tiny(1, "protocol.loading_schedule=holds", "protocol.hold_time=10")
    long = tiny(1, "protocol.loading_schedule=holds", "protocol.hold_time=20")
    (lo, hi), (lo2, hi2) = _bracket(short), _bracket(long)
    assert hi - lo <= 0.05 + 1e-12 and hi2 - lo2 <= 0.05 + 1e-12  # the schedule's own rounding
    assert abs((lo + hi) / 2 - (lo2 + hi2) / 2) <= max(hi - lo, hi2 - lo2)
    fast = tiny(1, "protocol.loading_schedule=constant")["ln_T_M_over_T0"]
    slow = tiny(1, "protocol.loading_schedule=constant", "protocol.loading_rate=0.01")["ln_T_M_over_T0"]
    assert lo2 <= 2 * slow - fast <= hi2
    # every hold that rested held the whole hold time; the last is the bracket's lower end
    rested = [h for h in long["stages"]["separate"]["holds"] if h["outcome"] == "rests"]
    assert max(h["ln_t"] for h in rested) == lo2 and all(h["transits"] > 19.9 for h in rested)


@pytest.mark.lammps
def test_holds_of_a_yarn_that_breaks_find_t_M_just_below_the_rupture_tension(tiny):
    # measured, 1 turn (the holds' t_M without rupture: 0.96): t_r = 1.8 t_0 (ln 0.588) gives the
    # bracket [0.531, 0.5625], t_r = 2 t_0 (ln 0.693) [0.656, 0.6875]; every hold above broke
    # bonds, every one below rested; the untwisted yarn slides at t_0 whatever t_r
    for ratio in (1.8, 2.0):
        r = tiny(1, "protocol.loading_schedule=holds", "protocol.hold_time=10", f"material.rupture_strain={ratio}e-3")
        lo, hi = _bracket(r)
        assert r["failure_mode"] == "breaking"
        assert math.log(ratio) - 0.1 < lo < hi <= math.log(ratio)
        assert {h["outcome"] for h in r["stages"]["separate"]["holds"]} == {"rests", "breaks"}
    untwisted = tiny(0, "protocol.loading_schedule=holds", "protocol.hold_time=10", "material.rupture_strain=1.8e-3")
    assert untwisted["failure_mode"] == "sliding" and _bracket(untwisted)[0] == 0.0
