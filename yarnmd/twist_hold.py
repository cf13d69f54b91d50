"""How the twist is held while the force separation loads the yarn (``protocol.twist_hold``).

The twist stage leaves a yarn in equilibrium under the tension t_0 and the orthoradial
force s = t_0 r theta / L on every fibre end: each end force points along its fibre's
helix, tan(alpha) = s / t_0. The separation then raises the tension on the *pulled* ends
(brush A's bottom ends, brush B's top ends) to t >> t_0. A fibre with no bending
stiffness can only carry a force along itself, so what happens to the orthoradial part
of the pulled ends' force decides whether the yarn keeps its twist:

- ``"shear"``: s stays at t_0 r theta / L on every end (the paper's words, "keeping forces
  t_0 and s applied", read literally). The pulled end's force tilts towards the axis,
  tan(alpha) = s / t, and the torque on the yarn no longer grows with its tension:
  the yarn untwists under load (at N = 20, mu_m = 1, 3.02 turns, theta fell from 18.8 to
  13.5 rad by t_M) and the amplification levels off (validation/twist_hold).
- ``"tension"``: the pulled ends' s grows with their tension, s = (t / t_0) t_0 r_0 theta / L,
  so their end force keeps the direction it had after the twist (tan(alpha) = s / t
  unchanged); the free ends keep t_0 and s. The torque grows with the load as a static
  helix needs, but the pulled ends spread out once fibres slide (see TensionShear).
- ``"grips"``: the pulled ends are held in x and y and are free along z, where the
  tension t pulls them, as the jaws of the paper's experiments hold the fibres; the free
  ends keep t_0 and s. The grips give whatever orthoradial (and radial) force holds them.
- ``"grips_all"``: every end is held in x and y, the free ends too, and free along z; the
  free ends keep t_0 and lose s (their grips give whatever orthoradial force holds them). A
  fibre sliding along its helix turns about the axis, so with both its ends held it cannot:
  at N = 20, 2.14 turns, ln 2.91 against the grips' 1.90, and at N = 20 and 40, 3.02 turns,
  no fibre slid up to 1000 t_0 (validation/convergence/sweep_free_ends.toml).
- ``"grips_no_s"``: the pulled ends gripped as by ``"grips"``; the free ends keep t_0 along z,
  lose s, and stay free in x and y. Against the grips it removes the free ends' s and
  nothing else: on fig. 2(c)'s N = 20 and 40 yarns ln falls by 0.94 to 1.35 at every H, the
  free fits' intercepts go from 0.78 and 1.50 to 0.00 and 0.18, and N = 40 stays 1.20 to 1.32
  times above N = 20 at equal H (validation/convergence/sweep_free_ends.toml, docs/physics.md).
- ``"azimuth"``: the pulled ends are held on their half-plane through the axis (their
  azimuth) by a stiff spring, and are free radially and along z; the free ends keep t_0
  and s. It tells whether holding the ends' radius, as the grips do, matters.

Each hold is one small object handed to :class:`yarnmd.separation.ForceSeparation`; its
``apply`` issues its fixes after the tension fixes, and the probe schedule calls it again
on the engine it restarts from a snapshot.
"""

from __future__ import annotations

import math

import numpy as np


def orthoradial_fixes(sim, prefix: str, top: str, bottom: str, coefficient: str) -> None:
    """Fixes adding s = coefficient * r on the ``top`` ends (+e_phi) and the ``bottom`` ends
    (-e_phi), r measured from the yarn axis (v_yarn_xc, v_yarn_yc). ``coefficient`` is a
    number or an equal-style LAMMPS expression, in N per m of radius."""
    k = coefficient
    sim.engine.command(f"""
        variable {prefix}_top_fx atom -({k})*(y-v_yarn_yc)
        variable {prefix}_top_fy atom ({k})*(x-v_yarn_xc)
        variable {prefix}_bottom_fx atom ({k})*(y-v_yarn_yc)
        variable {prefix}_bottom_fy atom -({k})*(x-v_yarn_xc)
        fix {prefix}_top {top} addforce v_{prefix}_top_fx v_{prefix}_top_fy 0
        fix {prefix}_bottom {bottom} addforce v_{prefix}_bottom_fx v_{prefix}_bottom_fy 0
    """)


def pulled_ends_from_axis(sim) -> tuple[list[int], np.ndarray]:
    """The atom IDs of the pulled ends (brush A's bottom ends, brush B's top ends) and their
    (x, y) from the yarn axis (the mean bead position), now."""
    g = sim.geometry
    ends = np.concatenate([g.bottom_ends[g.brush[g.fibre[g.bottom_ends]] == 0],
                           g.top_ends[g.brush[g.fibre[g.top_ends]] == 1]])
    x = sim.positions()
    return [int(i) + 1 for i in ends], x[ends, :2] - x[:, :2].mean(axis=0)


def twisted(sim) -> bool:
    """False for an untwisted yarn: it gets no orthoradial forces (and pays for no variables)."""
    return sim.config.protocol.twist_turns > 0


def free_end_shear(sim) -> None:
    """s = t_0 r theta / L on the free ends (brush A's top ends, brush B's bottom ends), as
    after the twist: every hold but ``shear`` and ``grips_no_s`` keeps it there, times
    ``protocol.free_end_tension`` (their tension's share of t_0)."""
    if twisted(sim):
        k = shear_coefficient(sim) * sim.config.protocol.free_end_tension
        orthoradial_fixes(sim, "twist", "top_A", "bottom_B", f"{k:.10g}")


def shear_coefficient(sim) -> float:
    """s / r at the tension t_0: t_0 theta / L (N per m), with the nominal twist theta and the
    fibre length L, as the twist stage applies it."""
    theta = 2 * math.pi * sim.config.protocol.twist_turns
    return sim.beads.stretching_tension * theta / sim.geometry.length


class TwistHold:
    """The orthoradial forces, or constraints, on the fibre ends during a force separation.

    ``apply(sim)`` issues them; it runs after the tension fixes, and after the variable
    ``extra_tension`` (t - t_0 on the pulled ends, N) is defined.
    """

    name = ""

    def apply(self, sim) -> None:
        raise NotImplementedError


class EndShear(TwistHold):
    """s = t_0 r theta / L on every end, whatever the tension (the paper's words)."""

    name = "shear"

    def apply(self, sim):
        if twisted(sim):
            orthoradial_fixes(sim, "twist", "top_ends", "bottom_ends", f"{shear_coefficient(sim):.10g}")


class TensionShear(TwistHold):
    """The pulled ends' s grows with their tension, s = (t / t_0) t_0 r_0 theta / L; the free
    ends keep s_0 = t_0 r theta / L.

    The lever arm r_0 of each pulled end is its distance from the axis when the separation
    started, kept fixed (with the current r instead, an end that moved out was pushed
    harder). Even so this hold is unstable once fibres slide: an end sliding with its
    fibre moves along the tangent of its circle, its radius grows, and the tangential
    force, growing with t, drives it on (R +52 % by t_M at N = 20, mu_m = 1, 3.02 turns;
    beads flew off in 4 of 8 probe-schedule runs at large H). Grips are the default.
    """

    name = "tension"

    def __init__(self):
        self.lever = None  # {end bead id: r_0 (m)}, set at the first apply

    def apply(self, sim):
        if not twisted(sim):
            return
        k0 = shear_coefficient(sim)
        t0 = sim.beads.stretching_tension
        free_end_shear(sim)
        if self.lever is None:
            ids, xy = pulled_ends_from_axis(sim)
            self.lever = {i: float(r) for i, r in zip(ids, np.hypot(xy[:, 0], xy[:, 1]))}
        sim.engine.command("fix pulled_lever all property/atom d_pulled_lever")
        sim.engine.command("\n".join(f"set atom {i} d_pulled_lever {r:.17g}" for i, r in self.lever.items()))
        orthoradial_fixes(sim, "pulled_twist", "top_B", "bottom_A",
                          f"{k0:.10g}*(1+v_extra_tension/{t0:.10g})*d_pulled_lever"
                          f"/(sqrt((x-v_yarn_xc)^2+(y-v_yarn_yc)^2)+1e-12)")


def grip_ends(sim, name: str = "pulled_ends", groups: str = "bottom_A top_B") -> None:
    """Hold the ends of ``groups`` (by default the pulled ends: brush A's bottom ends, brush B's
    top ends) in x and y, free along z, as the group ``name``."""
    sim.engine.command(f"""
        group {name} union {groups}
        velocity {name} set 0 0 NULL units box
        fix grip_xy {name} setforce 0 0 NULL
    """)


class Grips(TwistHold):
    """The pulled ends are held in x and y, free along z; the free ends keep t_0 and s."""

    name = "grips"

    def apply(self, sim):
        free_end_shear(sim)
        grip_ends(sim)


class GripsNoShear(TwistHold):
    """The pulled ends are held in x and y, free along z, as by ``grips``; the free ends keep t_0
    along z and stay free in x and y, but carry no s. One change from ``grips``: the free ends' s."""

    name = "grips_no_s"

    def apply(self, sim):
        grip_ends(sim)


class GripsAll(TwistHold):
    """Every end is held in x and y, free along z: the pulled ends as by ``grips``, and the free
    ends too, which keep t_0 along z but carry no s (their grips hold them where the twist left
    them)."""

    name = "grips_all"

    def apply(self, sim):
        grip_ends(sim, "every_end", "bottom_ends top_ends")


class Azimuth(TwistHold):
    """The pulled ends are held on their half-plane through the axis: a spring of the bond
    stiffness pulls each back along e_phi of its azimuth phi_0 at the separation's start,
    F = -k (r sin(phi - phi_0)) e_phi(phi_0); they stay free radially and along z. The free
    ends keep t_0 and s. Against the grips, this lets the pulled ends move in and out."""

    name = "azimuth"

    def __init__(self):
        self.phi0 = None  # {end bead id: (cos phi_0, sin phi_0)}, set at the first apply

    def apply(self, sim):
        if not twisted(sim):
            Grips().apply(sim)  # an untwisted yarn: nothing to hold but the ends' place
            return
        free_end_shear(sim)
        if self.phi0 is None:
            ids, xy = pulled_ends_from_axis(sim)
            phi = np.arctan2(xy[:, 1], xy[:, 0])
            self.phi0 = {i: (math.cos(f), math.sin(f)) for i, f in zip(ids, phi)}
        k = sim.beads.bond_stiffness
        sim.engine.command("fix pulled_phi all property/atom d_phi_cos d_phi_sin")
        sim.engine.command("\n".join(f"set atom {i} d_phi_cos {c:.17g} d_phi_sin {s:.17g}"
                                      for i, (c, s) in self.phi0.items()))
        # u = r sin(phi - phi_0), the end's offset along e_phi(phi_0) = (-sin phi_0, cos phi_0)
        sim.engine.command(f"""
            group pulled_ends union bottom_A top_B
            variable azimuth_u atom (y-v_yarn_yc)*d_phi_cos-(x-v_yarn_xc)*d_phi_sin
            variable azimuth_fx atom {k:.10g}*v_azimuth_u*d_phi_sin
            variable azimuth_fy atom -{k:.10g}*v_azimuth_u*d_phi_cos
            fix azimuth pulled_ends addforce v_azimuth_fx v_azimuth_fy 0
        """)


HOLDS: dict[str, type[TwistHold]] = {h.name: h for h in (EndShear, TensionShear, Grips, GripsNoShear, GripsAll, Azimuth)}


def twist_hold(name: str) -> TwistHold:
    """The hold named by ``protocol.twist_hold``."""
    return HOLDS[name]()
