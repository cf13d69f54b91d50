"""The paper's protocol as named stages, each with its own LAMMPS fixes and stopping rule.

1. :class:`Stretch`: tension t_0 on both ends of every fibre (+z on top ends, -z on
   bottom ends), with a temporary viscous damping to settle the fibres (this is
   preparation; no damping acts during separation).
2. :class:`Twist`: friction lowered to ``protocol.twist_friction``; orthoradial forces
   on both ends, opposite at top and bottom, of size s_i = t_0 r_i theta / L for an end
   at radius r_i. In equilibrium each fibre is then a helix with tan(alpha) = s / t_0 =
   r theta / L, the same twist theta for every fibre. Runs until the measured twist has
   settled. Then friction is raised to mu_m, the damping removed, and the yarn settles.
   With ``protocol.twist_control = "clamps"`` the ends are instead held at their height
   and turned by +-theta/2 (the yarn keeps its length, so its fibres stretch).
3. Separation, either
   - :class:`ForceSeparation` (the paper's simulations): the free ends keep t_0 and s, the
     tension on the bottom ends of brush A and the top ends of brush B grows exponentially,
     t = t_0 exp(rate * time / (L/c)), until the brushes separate; how those pulled ends
     hold the twist meanwhile is a :class:`yarnmd.twist_hold.TwistHold`
     (``protocol.twist_hold``: grips, or an orthoradial force s fixed or growing with t); or
   - :class:`DisplacementSeparation` (the paper's experiments): those ends become grips
     moving apart at constant speed; the grip force is recorded and T_M is its peak
     (averaged over 2 L/c). A staple yarn (``yarn.fibres = "staple"``) separates this
     way across the plane z = 0: the grips are the bottom ends of its lower half and the
     top ends of its upper half, and T is the tension across the plane.

**Separation, defined on the fibres.** The slip of a fibre is the displacement of its
centre of mass along its pulling direction, relative to the centre of mass of the other
brush, since the separation started. In force mode a fibre *slides* when its slip speed
exceeds ``sliding_factor`` times the elastic creep speed, and the brushes have separated
when half of all fibres slide; t_M is the tension then (see :class:`ForceSeparation`).
In displacement mode the run ends when half of all fibres have slipped out by more than
``separation_slip`` * L (5 % of L), long after the force peak, or, when fibres break,
2 L/c after the first bond broke in the separation. Waiting for every fibre
could wait forever (a few caught fibres); the runs stop before slipped fibres run away.

Each stage exposes ``setup(sim)`` (issue fixes), ``advance(sim)`` (one chunk, one
history row, returns True when finished) and ``teardown(sim)`` (remove its fixes,
return its results).
"""

from __future__ import annotations

import math

import numpy as np

from . import model
from .errors import YarnmdError
from .geometry import chain_lengths
from .lammps_input import friction_command
from .measure import PEAK_WINDOW_CHUNKS, measure_twist, peak_tension, slips_from_displacements
from .twist_hold import orthoradial_fixes, shear_coefficient, twist_hold


#: Displacement mode: the grips reach their speed over this many transit times L/c.
GRIP_START_TRANSITS = 2.0


class StageError(YarnmdError):
    """A stage could not finish: it names the stage and the reason."""


class Stage:
    name = "stage"

    def __init__(self):
        self.history: list[dict] = []
        self.start_time = 0.0
        self.start_step = 0

    # helpers -------------------------------------------------------------------------
    def transits(self, sim) -> float:
        """Time since the stage started, in transit times L / c."""
        return (sim.engine.time - self.start_time) / sim.beads.transit_time

    def progress(self, sim) -> dict:
        return {}

    def setup(self, sim) -> None:
        self.start_time = sim.engine.time
        self.start_step = sim.engine.step

    def advance(self, sim) -> bool:
        raise NotImplementedError

    def teardown(self, sim) -> dict:
        return {}


def _set_friction(sim, mu: float) -> None:
    """The contact law at Coulomb coefficient mu (contact history is kept)."""
    sim.engine.command(friction_command(sim.config, sim.beads, mu))
    sim.current_friction = mu


def _tension_fixes(sim) -> None:
    """t_0 on every end: +z on the top ends, -z on the bottom ends."""
    t0 = sim.beads.stretching_tension
    sim.engine.command(f"""
        fix stretch_top top_ends addforce 0 0 {t0:.10g}
        fix stretch_bottom bottom_ends addforce 0 0 {-t0:.10g}
    """)


def _set_axis(sim) -> None:
    """The yarn's axis (x, y of its centre of mass), for the twist forces; set once a chunk.

    (An ``xcm(all,x)`` in the force variables would cost a reduction over all beads at
    every step: 17 % of the run time of a 6,000-bead yarn. The axis drifts by far less
    than a bead diameter in a chunk.)
    """
    xc, yc = sim.positions()[:, :2].mean(axis=0)
    sim.engine.command(f"variable yarn_xc equal {xc:.17g}\nvariable yarn_yc equal {yc:.17g}")


def _twist_fixes(sim, top: str = "top_ends", bottom: str = "bottom_ends", ramp: float = 0.0) -> None:
    """Orthoradial end forces s = t_0 r theta / L, +e_phi on the ``top`` ends, -e_phi on
    the ``bottom`` ends (L: the fibre length); fix IDs twist_top, twist_bottom. With
    ``ramp`` > 0 (s), s rises linearly from 0 to that over the time ``ramp`` from now."""
    _set_axis(sim)
    k = f"{shear_coefficient(sim):.10g}"
    if ramp > 0:
        start, end = sim.engine.time, sim.engine.time + ramp
        k += f"*((time-{start:.17g})/{ramp:.10g}*(time<{end:.17g})+(time>={end:.17g}))"
    orthoradial_fixes(sim, "twist", top, bottom, k)


def _measure(sim):
    """The twist of the yarn now (for a staple yarn, over one fibre length)."""
    g = sim.geometry
    return measure_twist(sim.positions(), g.fibre, g.fibre_diameter, fibre_length=g.kind == "staple")


def _chain_strain(sim) -> float:
    """Mean fibre strain along the chains, against their contour as built (helical fibres)."""
    g = sim.geometry
    return float(np.mean(chain_lengths(sim.positions(), g.fibre) / g.rest_contour - 1.0))


def _twisted_staple(sim) -> bool:
    """A staple yarn built twisted: end forces s hold its twist in every stage."""
    return sim.geometry.kind == "staple" and sim.config.protocol.twist_turns > 0


class Stretch(Stage):
    """t_0 on both ends of every fibre, damped, until the fibres' strain has settled."""

    name = "stretch"

    def setup(self, sim):
        super().setup(sim)
        _tension_fixes(sim)
        if _twisted_staple(sim):
            # A staple yarn is built twisted: the end forces s hold it from the start, and it
            # is stretched without friction, since twisted fibres hold tension by friction
            # (even at 0.05, the mean fibre strain stayed at 0.85 prestrain, creeping).
            _twist_fixes(sim)
            _set_friction(sim, 0.0)
        sim.engine.command(f"fix calm all viscous {sim.beads.stretch_drag:.10g}")

    def _strain(self, sim):
        g = sim.geometry
        if g.kind == "staple":
            return _chain_strain(sim)
        z = sim.positions()[:, 2]
        span = z[g.top_ends] - z[g.bottom_ends]
        rest = (sim.beads_per_fibre - 1) * g.bead_spacing
        return float(np.mean(span / rest - 1.0))

    def progress(self, sim):
        return {"strain/prestrain": self.history[-1]["strain"] / sim.config.protocol.prestrain
                if self.history else 0.0}

    def advance(self, sim):
        sim.engine.run(sim.chunk_steps, setup=not self.history)
        strain = self._strain(sim)
        self.history.append({"step": sim.engine.step, "time": sim.engine.time, "strain": strain,
                             "kinetic_energy": sim.engine.thermo("ke")})
        p = sim.config.protocol
        last = [h["strain"] / p.prestrain for h in self.history[-3:]]
        if _twisted_staple(sim):
            # A twisted staple yarn creeps towards the prestrain as it compacts, slowly under
            # the stretch drag (0.66 to 0.86 prestrain in 50 L/c, N = 10, Lf/R = 20, 1 turn):
            # it stretches for stretch_time and settles in the twist stage, at 30x less drag.
            settled = True
        else:
            settled = len(last) == 3 and all(abs(x - 1.0) < 0.02 for x in last)
        if self.transits(sim) >= p.stretch_time and settled:
            return True
        if self.transits(sim) >= 10 * p.stretch_time:
            raise StageError(f"stage stretch: fibre strain {strain:.3g} did not settle at the prestrain "
                             f"{p.prestrain:g} within {10 * p.stretch_time:g} L/c")
        return False

    def teardown(self, sim):
        sim.engine.command("unfix calm\nunfix stretch_top\nunfix stretch_bottom")
        if _twisted_staple(sim):
            sim.engine.command("unfix twist_top\nunfix twist_bottom")
        return {"strain": self.history[-1]["strain"], "steps": sim.engine.step - self.start_step}


class Twist(Stage):
    """Orthoradial end forces at low friction until the measured twist has settled."""

    name = "twist"

    def setup(self, sim):
        super().setup(sim)
        _set_friction(sim, sim.config.protocol.twist_friction)
        self.clamped = sim.config.protocol.twist_control == "clamps"
        if self.clamped:
            self._clamps(sim)
        else:
            _tension_fixes(sim)
            _twist_fixes(sim, ramp=sim.config.protocol.twist_ramp_time * sim.beads.transit_time)
        sim.engine.command(f"fix calm all viscous {sim.beads.twist_drag:.10g}")
        self.locked = False

    def _clamps(self, sim):
        """Twist by clamps: every fibre end keeps its height; the top ends turn by +theta/2
        and the bottom ends by -theta/2 about the axis, at a constant rate over twist_time
        (then they are held). A fibre at radius r then stretches by about gamma_r^2 / 2."""
        p = sim.config.protocol
        half_turn = math.pi * p.twist_turns  # theta / 2, rad
        steps = max(1, round(p.twist_time * sim.beads.transit_time / sim.beads.timestep))
        self.turn_end_step = sim.engine.step + steps
        xc, yc = sim.positions()[:, :2].mean(axis=0)
        sim.engine.command(f"""
            group clamped union top_ends bottom_ends
            group unclamped subtract all clamped
            unfix integrate
            fix integrate unclamped {sim.integrator}
        """)
        if half_turn > 0:
            period = 2 * math.pi * steps * sim.beads.timestep / half_turn
            sim.engine.command(f"fix clamp_top top_ends move rotate {xc:.17g} {yc:.17g} 0 0 0 1 {period:.17g}\n"
                               f"fix clamp_bottom bottom_ends move rotate {xc:.17g} {yc:.17g} 0 0 0 -1 {period:.17g}")
        else:
            self._hold(sim)

    @staticmethod
    def _hold(sim):
        sim.engine.command("fix clamp_top top_ends move linear 0 0 0\nfix clamp_bottom bottom_ends move linear 0 0 0")

    def progress(self, sim):
        if not self.history:
            return {}
        return {"theta/2pi": self.history[-1]["theta"] / (2 * math.pi)}

    def advance(self, sim):
        steps = sim.chunk_steps
        turning = self.clamped and sim.engine.step < self.turn_end_step
        if turning:  # stop the clamps exactly at theta / 2
            steps = min(steps, self.turn_end_step - sim.engine.step)
        sim.engine.run(steps, setup=not self.history or self.history[-1].get("relock", False))
        if turning and sim.engine.step >= self.turn_end_step:
            sim.engine.command("unfix clamp_top\nunfix clamp_bottom")
            self._hold(sim)
        _set_axis(sim)
        tw = _measure(sim)
        row = {"step": sim.engine.step, "time": sim.engine.time, "theta": tw.twist_angle,
               "theta_spread": tw.twist_spread, "R": tw.radius, "friction": sim.current_friction,
               "kinetic_energy": sim.engine.thermo("ke")}
        self.history.append(row)
        p = sim.config.protocol
        window = [h for h in self.history if h["friction"] == sim.current_friction][-4:]
        settled = (len(window) >= 4 and self.transits(sim) >= p.twist_time and
                   np.ptp([h["theta"] for h in window]) <= 0.01 * max(abs(window[-1]["theta"]), 1e-3))
        if not self.locked and settled:
            # Twist settled at low friction: raise friction to mu_m, remove the damping,
            # and let the yarn settle once more under the full friction.
            _set_friction(sim, sim.config.material.friction)
            sim.engine.command("unfix calm")
            self.locked = True
            self.lock_time = sim.engine.time
            row["relock"] = True
            return False
        broken = sim.broken_bonds() if sim.config.material.rupture_strain is not None else 0
        row["broken_bonds"] = broken
        if broken and not self.clamped:  # twisting by clamps stretches the fibres: they may break
            raise StageError(f"stage twist: {broken} backbone bonds broke before the separation; "
                             f"material.rupture_strain = {sim.config.material.rupture_strain:g} is too low for "
                             f"this twist")
        if self.locked and (sim.engine.time - self.lock_time) / sim.beads.transit_time >= p.settle_time:
            return True
        if self.transits(sim) >= 20 * p.twist_time:
            raise StageError(f"stage twist: the twist did not settle within {20 * p.twist_time:g} L/c "
                             f"(theta = {tw.twist_angle:.4g} rad, still changing)")
        return False

    def teardown(self, sim):
        tw = _measure(sim)
        if self.clamped:
            sim.engine.command("unfix clamp_top\nunfix clamp_bottom")
        else:
            sim.engine.command("unfix stretch_top\nunfix stretch_bottom\nunfix twist_top\nunfix twist_bottom")
        out = {"twist": tw.as_dict(), "broken_bonds": sim.broken_bonds(), "steps": sim.engine.step - self.start_step}
        if sim.geometry.kind == "staple":
            out["strain"] = _chain_strain(sim)
        return out


def fibre_slips(sim, z0: np.ndarray, z: np.ndarray) -> np.ndarray:
    """Slip of each fibre (m): centre-of-mass displacement along its pulling direction,
    relative to the other brush (brush A is pulled down, brush B up)."""
    g = sim.geometry
    per_fibre = np.bincount(g.fibre, weights=z - z0, minlength=g.n_fibres) / sim.beads_per_fibre
    return slips_from_displacements(per_fibre, g.brush)


#: 'probe' schedule: a restart snapshot of the probe every this much in ln t.
PROBE_SNAPSHOT_SPACING = 0.1
#: 'probe' schedule: the yarn restarted from a probe snapshot is at rest when every fibre's
#: slip speed stays below the quasi-static creep speed for this many chunks ...
SETTLE_CHUNKS = 2
#: ... within this many transit times L/c, or the run goes back further.
SETTLE_MAX_TRANSITS = 10.0


class ForceSeparation(Stage):
    """Tension on brush A's bottom ends and brush B's top ends rises until they separate.

    The tension grows exponentially, t = t_0 exp(rate * time / (L/c)), so that the
    resolution in ln t is the same at every amplification. A fibre is sliding when its
    slip speed, averaged over a chunk, exceeds ``sliding_factor`` times the elastic creep
    speed v_el = (c / 2) prestrain rate t / t_0 (the speed at which the elastic stretch
    alone moves a fibre's centre); the brushes separate when half the fibres slide, and
    t_M is the tension then. For an unconfined brush the detection lags by about
    sqrt(sliding_factor) transit times, an overshoot of ln t of sqrt(sliding_factor) * rate:
    halving the loading rate halves it (the quasi-static check). With
    ``protocol.separation_criterion = "pull_out"`` the loading goes on past that, until
    the median fibre has slipped ``separation_slip`` L; result.json then also gives the
    t at which half the fibres first slid. ``protocol.separation_damping`` adds a drag on
    the absolute bead velocities (the paper's code has one; none by default).

    **Loading schedules** (``protocol.loading_schedule``):

    - ``constant``: the rate is ``loading_rate`` from t_0 to t_M;
    - ``linear``: t = t_0 (1 + loading_rate time / (L/c)), a ramp linear in time, as in
      the paper's code; its creep speed is (c / 2) prestrain loading_rate;
    - ``probe`` (default): a probe loads at ``probe_loading_rate`` (10x faster) and
      writes a restart snapshot every 0.1 in ln t. When the probe's brushes separate, at
      ln t_probe, the run goes back to the last snapshot at or below
      ln t_probe - ``probe_margin`` and loads from there at ``loading_rate``; t_M is where
      that quasi-static loading separates them, so the quasi-static part spans at least
      probe_margin in ln t (0.6 = 30 L/c at 0.02). The fast probe loosens the yarn as it
      nears its separation: restarted from there, the quasi-static loading separates at
      once. So when it separates within 0.1 of its start, the run goes back another
      probe_margin. (N = 20, L/R = 60, mu_m = 1: the probe separated at 4.1, the loading
      from 3.5 and 2.9 separated at once, from 2.3 at 3.06; a constant rate gives 3.08.
      validation/speedups has the comparisons.)

      A snapshot of the fast probe holds a moving yarn (slip speeds up to 8x the creep
      speed, a kinetic energy 1e3 times that of a yarn at rest). So after going back, the
      tension is first *held* at the snapshot's value (phase ``settle``) until every
      fibre's slip speed is below the creep speed of the quasi-static loading on
      SETTLE_CHUNKS successive chunks; only then does the quasi-static loading start and
      count. A yarn that does not come to rest within SETTLE_MAX_TRANSITS, or whose brushes
      separate under the held tension, goes back another probe_margin. Going back to the
      first snapshot (t_0) needs no settling: it is the yarn the twist stage left.
      ``probe_max_strain`` (unset by default) sends the probe back, as at a separation,
      once the pulled fibres' strain prestrain t / t_0 passes it: the probe's last chunks,
      far past t_M, cost the most (benchmarks/RESULTS.md). ``probe_sliding_factor`` (unset:
      ``sliding_factor``) is the probe's own sliding threshold, in its creep speed: at 10
      the probe sees its brushes separate 1.4 to 3 above t_M at N = 20 to 100, or not below
      the cap; at 1, 0.1 to 1.6 above it (at N = 10 up to 0.35 below it, which costs a
      longer quasi-static loading, not a wrong t_M). Where the probe goes back never decides
      t_M, which the quasi-static loading from a yarn at rest finds; it sets the cost.
    """

    name = "separate"

    def setup(self, sim):
        super().setup(sim)
        p = sim.config.protocol
        self.z0 = sim.positions()[:, 2].copy()
        self.last_slips = np.zeros(sim.geometry.n_fibres)
        self.last_time = sim.engine.time
        self.phase = "probe" if p.loading_schedule == "probe" else "quasi-static"
        self.rate = p.probe_loading_rate if self.phase == "probe" else p.loading_rate
        self.ramp_time, self.ramp_ln = sim.engine.time, 0.0  # ln t = ramp_ln + rate (time - ramp_time)
        self.snapshots: list[dict] = []
        self.earlier_transits = 0.0  # probe time already spent before a rollback
        self.earlier_steps = 0
        self.probe_results: list[dict] = []
        self.settles: list[dict] = []  # each hold after going back: ln t, how long, at rest or not
        self.fresh = True  # the next run chunk needs LAMMPS's setup
        self.t_half_sliding = None  # t when half the fibres first slid in the quasi-static loading
        self.hold = twist_hold(p.twist_hold)
        self._fixes(sim)
        if self.phase == "probe":
            self._snapshot(sim, 0.0)

    def _fixes(self, sim):
        _set_friction(sim, sim.config.material.friction)
        _tension_fixes(sim)
        self._ramp(sim)
        sim.engine.command(f"""
            variable minus_extra_tension equal -v_extra_tension
            fix pull_A bottom_A addforce 0 0 v_minus_extra_tension
            fix pull_B top_B addforce 0 0 v_extra_tension
        """)
        _set_axis(sim)
        self.hold.apply(sim)
        if sim.config.protocol.separation_damping > 0:
            sim.engine.command(f"fix separation_drag all viscous {sim.beads.separation_drag:.10g}")

    def _ramp(self, sim):
        """(Re)define t - t_0 on the pulled ends: ln t = ramp_ln + rate (time - ramp_time),
        held at ramp_ln while the yarn settles."""
        t0 = sim.beads.stretching_tension
        rate = 0.0 if self.phase == "settle" else self.rate / sim.beads.transit_time  # d ln t / dt, 1/s
        if sim.config.protocol.loading_schedule == "linear":  # then rate is d(t / t_0) / dt
            sim.engine.command(f"variable extra_tension equal {t0:.10g}*{rate:.10g}*(time-{self.ramp_time:.17g})")
            return
        sim.engine.command(f"variable extra_tension equal "
                           f"{t0:.10g}*(exp({self.ramp_ln:.17g}+{rate:.10g}*(time-{self.ramp_time:.17g}))-1)")

    def _snapshot(self, sim, ln_t):
        path = sim.directory / f".separate_probe_{len(self.snapshots)}.restart"
        sim.engine.command(f"write_restart {sim.engine.quoted(path)}")
        self.snapshots.append({"ln_t": ln_t, "time": sim.engine.time, "step": sim.engine.step, "path": path,
                               "last_slips": self.last_slips.copy(), "last_time": self.last_time})

    def _rollback(self, sim, ln_separated):
        """Go back to a snapshot probe_margin below ln_separated; load quasi-statically from there."""
        p = sim.config.protocol
        below = [s for s in self.snapshots if s["ln_t"] <= ln_separated - p.probe_margin] or self.snapshots[:1]
        snap = below[-1]
        self.probe_results.append({"ln_t_separated": ln_separated, "restart_ln_t": snap["ln_t"],
                                   "rate": self.rate})
        self.earlier_transits += self.transits(sim)
        self.earlier_steps += sim.engine.step - self.start_step
        sim.restart_engine(snap["path"], self)
        self.start_time, self.start_step = sim.engine.time, sim.engine.step
        # The first snapshot is the yarn as the twist stage left it, the state a constant
        # schedule starts from: it needs no settling (and a frictionless yarn, which nothing
        # brings to rest, could not settle).
        self.phase, self.rate = ("settle" if snap is not self.snapshots[0] else "quasi-static"), p.loading_rate
        self.settle_start, self.rest_chunks = sim.engine.time, 0
        self.ramp_time, self.ramp_ln = snap["time"], snap["ln_t"]
        self.last_slips, self.last_time = snap["last_slips"].copy(), snap["last_time"]
        self.restart_snapshot = snap
        self.t_half_sliding = None
        for later in [s for s in self.snapshots if s["ln_t"] > snap["ln_t"]]:
            if sim.engine.is_root:
                later["path"].unlink(missing_ok=True)
        self.snapshots = [s for s in self.snapshots if s["ln_t"] <= snap["ln_t"]]
        self._fixes(sim)
        sim.engine.run(0, setup=True)  # LAMMPS's set-up, so the stage loop can measure at once
        self.fresh = False

    def transits(self, sim) -> float:
        return self.earlier_transits + super().transits(sim)

    def tension(self, sim) -> float:
        """The applied tension t (N) on the pulled ends."""
        return sim.beads.stretching_tension + sim.engine.variable("extra_tension")

    def progress(self, sim):
        if not self.history:
            return {}
        return {"t/t0": self.history[-1]["t_over_t0"], "sliding": self.history[-1]["sliding_fraction"]}

    def advance(self, sim):
        sim.engine.run(sim.chunk_steps, setup=self.fresh)
        self.fresh = False
        p = sim.config.protocol
        _set_axis(sim)
        slips = fibre_slips(sim, self.z0, sim.positions()[:, 2])
        now = sim.engine.time
        speed = (slips - self.last_slips) / (now - self.last_time)
        self.last_slips, self.last_time = slips, now
        t0 = sim.beads.stretching_tension
        t = self.tension(sim)
        # the elastic creep speed (c / 2) prestrain d(t / t_0) / d(time / (L/c))
        creep = 0.5 * sim.beads.sound_speed * p.prestrain * self.rate * (1.0 if p.loading_schedule == "linear"
                                                                          else t / t0)
        row = {"step": sim.engine.step, "time": now, "phase": self.phase, "t": t, "t_over_t0": t / t0,
               "median_slip": float(np.median(slips)), "max_slip": float(slips.max()),
               "median_slip_speed": float(np.median(speed)), "creep_speed": creep,
               "sliding_fraction": float(np.mean(speed > p.sliding_factor * creep)),
               "broken_bonds": sim.broken_bonds(), "kinetic_energy": sim.engine.thermo("ke"),
               "neighbor_builds": sim.engine.chunk_neighbor_builds, "longest_bond": sim.longest_bond()}
        self.history.append(row)
        ln_t = math.log(t / t0)
        if self.phase == "settle":
            return self._settle(sim, speed, creep, row)
        if row["sliding_fraction"] >= 0.5 and self.t_half_sliding is None and self.phase == "quasi-static":
            self.t_half_sliding = t
        if self.phase == "probe" and p.probe_sliding_factor is not None:
            separated = float(np.mean(speed > p.probe_sliding_factor * creep)) >= 0.5
        elif p.separation_criterion == "pull_out":
            separated = row["median_slip"] >= p.separation_slip * sim.geometry.length
        else:
            separated = row["sliding_fraction"] >= 0.5
        if separated:
            if self.phase == "probe":
                self._rollback(sim, ln_t)
                return False
            start = self.ramp_ln
            if ln_t - start < PROBE_SNAPSHOT_SPACING and start > 0 and p.loading_schedule == "probe":
                # separated as soon as the quasi-static loading began: start lower
                self._rollback(sim, start)
                return False
            self.t_M = t
            return True
        if self.phase == "probe" and ln_t - self.snapshots[-1]["ln_t"] >= PROBE_SNAPSHOT_SPACING:
            self._snapshot(sim, ln_t)
        strained = p.probe_max_strain is not None and p.prestrain * t / t0 > p.probe_max_strain
        if self.phase == "probe" and (t / t0 > p.max_tension_ratio or strained):
            # The fast probe detects a separation late (at N = 20 it separated at ln t = 7.0
            # where the slow loading gave 4.95): reaching the cap, it goes back as if the
            # brushes had separated there, and the slow loading decides.
            self._rollback(sim, ln_t)
            return False
        if t / t0 > p.max_tension_ratio:
            raise StageError(f"stage separate: no separation up to t/t0 = {t / t0:.4g} "
                             f"(protocol.max_tension_ratio = {p.max_tension_ratio:g}); "
                             f"{row['sliding_fraction']:.0%} of fibres sliding")
        return False

    def _settle(self, sim, speed, creep, row) -> bool:
        """One chunk at the held tension after going back: start the quasi-static loading
        once the yarn is at rest, or go back further if it does not come to rest."""
        at_rest = bool(np.all(np.abs(speed) < creep))
        self.rest_chunks = self.rest_chunks + 1 if at_rest else 0
        waited = (sim.engine.time - self.settle_start) / sim.beads.transit_time
        if self.rest_chunks >= SETTLE_CHUNKS:
            self.settles.append({"ln_t": self.ramp_ln, "transits": waited, "at_rest": True})
            self.phase, self.ramp_time = "quasi-static", sim.engine.time
            self._ramp(sim)
        elif row["sliding_fraction"] >= 0.5 or waited >= SETTLE_MAX_TRANSITS:
            self.settles.append({"ln_t": self.ramp_ln, "transits": waited, "at_rest": False})
            self._rollback(sim, self.ramp_ln)
        return False

    def teardown(self, sim):
        t0 = sim.beads.stretching_tension
        tw = _measure(sim)
        for snap in self.snapshots:
            if sim.engine.is_root:
                snap["path"].unlink(missing_ok=True)
        return {"t0": t0, "t_M": self.t_M, "t_M_over_t0": self.t_M / t0, "T_0": sim.geometry.n_fibres * t0 / 2,
                "T_M": sim.geometry.n_fibres * self.t_M / 2, "twist_at_t_M": tw.as_dict(),
                "loading_schedule": sim.config.protocol.loading_schedule, "probes": self.probe_results,
                "quasi_static_start_ln_t": self.ramp_ln, "settles": self.settles,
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
        _set_friction(sim, sim.config.material.friction)
        t0 = sim.beads.stretching_tension
        v = p.grip_speed * sim.beads.sound_speed
        tr = GRIP_START_TRANSITS * sim.beads.transit_time
        # The grips hold their x, y (and so the twist) and start smoothly: their speed
        # rises as v (1 - exp(-time / tr)), so the start sends no shock down the yarn.
        if _twisted_staple(sim):
            # a staple fibre's inner ends keep the orthoradial force s, as in the force protocol
            _twist_fixes(sim, top="top_A", bottom="bottom_B")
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
        if _twisted_staple(sim):
            _set_axis(sim)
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
