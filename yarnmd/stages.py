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
   and turned by +-theta/2 (the yarn keeps its length, so its fibres stretch). A twist by
   forces writes a checkpoint every ``numerics.checkpoint_time`` and, stopped, resumes from
   the last one (:mod:`yarnmd.checkpoint`).
3. Separation (:mod:`yarnmd.separation`), either
   - :class:`~yarnmd.separation.ForceSeparation` (the paper's simulations): the free ends
     keep t_0 and s while the tension t on the bottom ends of brush A and the top ends of
     brush B grows, as a :class:`yarnmd.loading.LoadingSchedule` gives it
     (``protocol.loading_schedule``), until the brushes separate; how those pulled ends
     hold the twist meanwhile is a :class:`yarnmd.twist_hold.TwistHold`
     (``protocol.twist_hold``: grips, or an orthoradial force s fixed or growing with t); or
   - :class:`~yarnmd.separation.DisplacementSeparation` (the paper's experiments): those
     ends become grips moving apart at constant speed; the grip force is recorded and T_M
     is its peak (averaged over 2 L/c). A staple yarn (``yarn.fibres = "staple"``)
     separates this way across the plane z = 0: the grips are the bottom ends of its lower
     half and the top ends of its upper half, and T is the tension across the plane.

**Separation, defined on the fibres.** The slip of a fibre is the displacement of its
centre of mass along its pulling direction, relative to the centre of mass of the other
brush, since the separation started. In force mode a fibre *slides* when its slip speed
exceeds ``sliding_factor`` times the elastic creep speed, and the brushes have separated
when half of all fibres slide; t_M is the tension then (see
:class:`~yarnmd.separation.ForceSeparation`; the ``holds`` schedule decides by holds instead).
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

from .checkpoint import Checkpoint
from .errors import YarnmdError
from .geometry import chain_lengths
from .lammps_input import friction_command
from .measure import measure_twist
from .twist_hold import orthoradial_fixes, shear_coefficient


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


def set_friction(sim, mu: float) -> None:
    """The contact law at Coulomb coefficient mu (contact history is kept)."""
    sim.engine.command(friction_command(sim.config, sim.beads, mu))
    sim.current_friction = mu


def tension_fixes(sim, free_ends: float = 1.0) -> None:
    """t_0 on every end: +z on the top ends, -z on the bottom ends; with ``free_ends`` = f, the
    free ends of a separation (brush A's top ends, brush B's bottom ends) carry f t_0 instead
    (``protocol.free_end_tension``; their s is the twist hold's, :func:`yarnmd.twist_hold.free_end_shear`)."""
    t0 = sim.beads.stretching_tension
    sim.engine.command(f"""
        fix stretch_top top_ends addforce 0 0 {t0:.10g}
        fix stretch_bottom bottom_ends addforce 0 0 {-t0:.10g}
    """)
    if free_ends != 1.0:
        extra = (free_ends - 1.0) * t0
        sim.engine.command(f"fix free_tension_top top_A addforce 0 0 {extra:.10g}\n"
                           f"fix free_tension_bottom bottom_B addforce 0 0 {-extra:.10g}")


def set_axis(sim) -> None:
    """The yarn's axis (x, y of its centre of mass), for the twist forces; set once a chunk.

    (An ``xcm(all,x)`` in the force variables would cost a reduction over all beads at
    every step: 17 % of the run time of a 6,000-bead yarn. The axis drifts by far less
    than a bead diameter in a chunk.)
    """
    xc, yc = sim.positions()[:, :2].mean(axis=0)
    sim.engine.command(f"variable yarn_xc equal {xc:.17g}\nvariable yarn_yc equal {yc:.17g}")


def twist_fixes(sim, top: str = "top_ends", bottom: str = "bottom_ends", ramp: float = 0.0,
                start: float | None = None) -> None:
    """Orthoradial end forces s = t_0 r theta / L, +e_phi on the ``top`` ends, -e_phi on
    the ``bottom`` ends (L: the fibre length); fix IDs twist_top, twist_bottom. With
    ``ramp`` > 0 (s), s rises linearly from 0 to that over the time ``ramp`` from ``start``
    (s; by default now)."""
    set_axis(sim)
    k = f"{shear_coefficient(sim):.10g}"
    if ramp > 0:
        start = sim.engine.time if start is None else start
        end = start + ramp
        k += f"*((time-{start:.17g})/{ramp:.10g}*(time<{end:.17g})+(time>={end:.17g}))"
    orthoradial_fixes(sim, "twist", top, bottom, k)


def measure_yarn(sim):
    """The twist of the yarn now (for a staple yarn, over one fibre length)."""
    g = sim.geometry
    return measure_twist(sim.positions(), g.fibre, g.fibre_diameter, fibre_length=g.kind == "staple")


def chain_strain(sim) -> float:
    """Mean fibre strain along the chains, against their contour as built (helical fibres)."""
    g = sim.geometry
    return float(np.mean(chain_lengths(sim.positions(), g.fibre) / g.rest_contour - 1.0))


def twisted_staple(sim) -> bool:
    """A staple yarn built twisted: end forces s hold its twist in every stage."""
    return sim.geometry.kind == "staple" and sim.config.protocol.twist_turns > 0


class Stretch(Stage):
    """t_0 on both ends of every fibre, damped, until the fibres' strain has settled."""

    name = "stretch"

    def setup(self, sim):
        super().setup(sim)
        tension_fixes(sim)
        if twisted_staple(sim):
            # A staple yarn is built twisted: the end forces s hold it from the start, and it
            # is stretched without friction, since twisted fibres hold tension by friction
            # (even at 0.05, the mean fibre strain stayed at 0.85 prestrain, creeping).
            twist_fixes(sim)
            set_friction(sim, 0.0)
        sim.engine.command(f"fix calm all viscous {sim.beads.stretch_drag:.10g}")

    def _strain(self, sim):
        g = sim.geometry
        if g.kind == "staple":
            return chain_strain(sim)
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
        if twisted_staple(sim):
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
        if twisted_staple(sim):
            sim.engine.command("unfix twist_top\nunfix twist_bottom")
        return {"strain": self.history[-1]["strain"], "steps": sim.engine.step - self.start_step}


class Twist(Stage):
    """Orthoradial end forces at low friction until the measured twist has settled."""

    name = "twist"

    def setup(self, sim):
        super().setup(sim)
        self.clamped = sim.config.protocol.twist_control == "clamps"
        self.locked, self.lock_time, self.fresh = False, None, True
        self.checkpoint = Checkpoint(sim, self.name)
        self.checkpoint_at, self.snapshot = sim.engine.time, None  # the last checkpoint's time and file
        checkpoint = self.resumed = None
        if not self.clamped:  # turning clamps (fix move) do not resume: that twist starts over
            checkpoint, self.resumed = self.checkpoint.read(lambda data: [data["snapshot"]])
        if checkpoint is None:
            self.apply_fixes(sim)
        else:
            self.resume_from(sim, checkpoint)

    def apply_fixes(self, sim):
        """The twist's friction, t_0 and s on the ends (s ramped from the stage's start over
        twist_ramp_time) and the damping, or mu_m and no damping once the twist is locked."""
        p = sim.config.protocol
        set_friction(sim, sim.config.material.friction if self.locked else p.twist_friction)
        if self.clamped:
            self._clamps(sim)
        else:
            tension_fixes(sim)
            twist_fixes(sim, ramp=p.twist_ramp_time * sim.beads.transit_time, start=self.start_time)
        if not self.locked:
            sim.engine.command(f"fix calm all viscous {sim.beads.twist_drag:.10g}")

    # resuming: the checkpoint (yarnmd.checkpoint) -------------------------------------------
    def save_checkpoint(self, sim) -> None:
        """A snapshot of the yarn now and the stage's state, to resume from (twist by forces)."""
        snapshot = self.checkpoint.snapshot_path(f"at_{sim.engine.step}")
        sim.engine.command(f"write_restart {sim.engine.quoted(snapshot)}")
        self.checkpoint.save({"snapshot": snapshot.name, "start_time": self.start_time, "start_step": self.start_step,
                              "locked": self.locked, "lock_time": self.lock_time, "history": self.history},
                             [snapshot.name], replaces=[self.snapshot])
        self.snapshot, self.checkpoint_at = snapshot, sim.engine.time

    def resume_from(self, sim, data: dict) -> None:
        """Go on from the checkpoint ``data``: LAMMPS restarts from its snapshot with the
        contacts' history kept (the uninterrupted twist went on with it), and the stage's
        fixes are issued again as they were then."""
        sim.restart_engine(sim.directory / data["snapshot"], self, contact_history="keep")
        self.start_time, self.start_step = data["start_time"], data["start_step"]
        self.locked, self.lock_time, self.history = data["locked"], data["lock_time"], data["history"]
        self.snapshot, self.checkpoint_at = sim.directory / data["snapshot"], sim.engine.time
        self.apply_fixes(sim)
        self.resumed = (f"twist: resumed after {self.transits(sim):.4g} L/c, theta = "
                        f"{self.history[-1]['theta']:.4g} rad{', locked' if self.locked else ''}")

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
        sim.engine.run(steps, setup=self.fresh or self.history[-1].get("relock", False))
        self.fresh = False
        if turning and sim.engine.step >= self.turn_end_step:
            sim.engine.command("unfix clamp_top\nunfix clamp_bottom")
            self._hold(sim)
        set_axis(sim)
        tw = measure_yarn(sim)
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
            set_friction(sim, sim.config.material.friction)
            sim.engine.command("unfix calm")
            self.locked = True
            self.lock_time = sim.engine.time
            row["relock"] = True
            self.checkpoint_now(sim)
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
        self.checkpoint_now(sim)
        return False

    def checkpoint_now(self, sim) -> None:
        """Save a checkpoint once numerics.checkpoint_time L/c have run since the last one (or
        since the stage's start): a stopped twist then loses at most that much."""
        if not self.clamped and self.checkpoint.due(self.checkpoint_at):
            self.save_checkpoint(sim)

    def teardown(self, sim):
        tw = measure_yarn(sim)
        self.checkpoint.remove()
        if self.clamped:
            sim.engine.command("unfix clamp_top\nunfix clamp_bottom")
        else:
            sim.engine.command("unfix stretch_top\nunfix stretch_bottom\nunfix twist_top\nunfix twist_bottom")
        out = {"twist": tw.as_dict(), "broken_bonds": sim.broken_bonds(), "steps": sim.engine.step - self.start_step}
        if sim.geometry.kind == "staple":
            out["strain"] = chain_strain(sim)
        return out
