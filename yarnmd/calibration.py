"""Bead-chain friction calibration: how rough is a chain of spheres at this bead spacing?

A chain of beads is not a cylinder: sliding one chain along another climbs and descends
bumps, which adds to (and subtracts from) the Coulomb friction mu_m. The worst case is
tan(atan(mu_m) + asin(l / 4a)). This calibration measures the effective friction of the
bead model itself, with the same pair style and coefficients as a run:

- a lower chain of beads held fixed, and an upper chain laid along it at contact
  distance, pressed onto it by a line load q (per bead q l, towards the lower chain);
- the upper chain slides along z at a constant, slow speed, with y held, free to ride
  over the bumps in the normal direction x;
- the contact force on the upper chain is read from ``fix setforce`` (defined first, so it
  sees the forces before any fix acts; the chain's own bonds sum to zero); the
  effective friction is mu_eff = -<F_z> / <F_x> averaged over a slide of
  ``slide_spacings`` bead spacings after one spacing of run-in, and its peak is the
  largest instantaneous ratio (what static friction has to beat at the worst phase).

Both chains are built with the yarn's diameter, spacing, density and contact law.

A free upper chain can ride up over the bumps of the lower one, so it meets about the mean
friction; a fibre held down by the layers outside it cannot. Two more beds of fixed chains
measure that (``bed``):

- ``"groove"``: the slider is pressed into the groove of two touching fixed chains, at
  (-d sqrt(3)/2, +-d/2) from it, their bead phases offset by half a spacing;
- ``"cage"``: the slider sits in a hexagonal cage of six fixed chains at distance d, at
  30 + 60 k degrees, phases offset by l/6 from one to the next; the load presses it into
  the groove of the two chains on the -x side, and the two on the +x side stop it from
  riding up over their bumps, as outer layers would.

In every bed mu_eff = -<F_z> / (q l), the resisting force per bead over the applied load per
bead: the friction that holds a fibre pressed by a line load q, wedge and cage included.
"""

from __future__ import annotations

import math
import tempfile
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from .beads import BeadModel
from .config import Config
from .engine import Engine
from .geometry import YarnGeometry
from .lammps_data import write_data
from .lammps_input import render_inputs


@dataclass(frozen=True)
class FrictionCalibration:
    """Effective friction of two bead chains sliding past each other."""

    friction: float        # mu_m, the Coulomb coefficient of the contacts
    bead_spacing: float    # l, m
    fibre_diameter: float  # d, m
    effective: float       # mean -F_z / F_x over the slide
    peak: float            # largest -F_z / F_x over the slide
    worst_case: float      # tan(atan(mu_m) + asin(l / 4a)), the geometric bound
    slide_speed: float     # m/s
    bed: str = "chain"     # what the slider slides on: "chain", "groove" or "cage"
    line_load: float = float("nan")  # q, N/m

    @property
    def relative_error(self) -> float:
        """(mu_eff - mu_m) / mu_m, NaN for mu_m = 0."""
        return (self.effective - self.friction) / self.friction if self.friction > 0 else float("nan")

    def as_dict(self) -> dict:
        return asdict(self)


def worst_case_friction(friction: float, bead_spacing: float, fibre_diameter: float) -> float:
    """tan(atan(mu) + asin(l / 4a)): the friction needed to push a bead over a bump."""
    return math.tan(math.atan(friction) + math.asin(bead_spacing / (2.0 * fibre_diameter)))


BEDS = ("chain", "groove", "cage")


def bed_chains(bed: str, fibre_diameter: float) -> list[tuple[float, float, float]]:
    """(x, y, phase) of the fixed chains of ``bed`` around a slider on the z axis; phase in
    units of the bead spacing. The load presses the slider towards -x."""
    d = fibre_diameter
    if bed == "chain":
        return [(-d, 0.0, 0.0)]
    if bed == "groove":
        return [(-d * math.sqrt(3) / 2, -d / 2, 0.0), (-d * math.sqrt(3) / 2, d / 2, 0.5)]
    if bed == "cage":
        angles = [math.radians(30 + 60 * k) for k in range(6)]
        return [(d * math.cos(a), d * math.sin(a), k / 6) for k, a in enumerate(angles)]
    raise ValueError(f"bed = {bed!r}: expected one of {', '.join(BEDS)}")


def _chains(cfg: Config, bed: str, beads_lower: int, beads_upper: int) -> YarnGeometry:
    """The fixed chains of ``bed`` (molecules 1..k) and the slider (the last molecule), all
    shifted by d along x (so the "chain" bed has its fixed chain on the z axis)."""
    y = cfg.yarn
    d, l = y.fibre_diameter, y.bead_spacing
    fixed = [(x + d, yy, phase) for x, yy, phase in bed_chains(bed, d)]
    blocks, centres = [], []
    for x, yy, phase in fixed:
        z = l * (np.arange(beads_lower) + phase)
        blocks.append(np.column_stack([np.full(beads_lower, x), np.full(beads_lower, yy), z]))
        centres.append((x, yy))
    # the slider starts at mid-phase of the first fixed chain, a little above its first bead
    z_upper = 0.5 * l + l * np.arange(beads_upper) + 2 * l
    blocks.append(np.column_stack([np.full(beads_upper, d), np.zeros(beads_upper), z_upper]))
    centres.append((d, 0.0))
    counts = [beads_lower] * len(fixed) + [beads_upper]
    starts = np.concatenate([[0], np.cumsum(counts)[:-1]])
    fibre = np.concatenate([np.full(n, k, int) for k, n in enumerate(counts)])
    return YarnGeometry(centres=np.array(centres), brush=np.array([0] * len(fixed) + [1]),
                        positions=np.vstack(blocks), fibre=fibre, bottom_ends=starts,
                        top_ends=starts + np.array(counts) - 1, fibre_diameter=d, bead_spacing=l,
                        length=(beads_lower - 1) * l, nominal_radius=2 * d)


def calibrate_friction(cfg: Config, friction: float | None = None, slide_spacings: int = 8,
                       beads_upper: int = 20, line_load: float | None = None,
                       slide_speed: float | None = None, bed: str = "chain") -> FrictionCalibration:
    """Measure the effective friction of the bead model of ``cfg`` at Coulomb coefficient ``friction``.

    ``friction`` defaults to cfg.material.friction. ``line_load`` (N/m) defaults to the
    confining load of a twisted yarn's outer fibre, t_0 / R, of the order of the loads in
    a run; ``slide_speed`` (m/s) to 1e-4 c; ``bed`` is what the slider slides on (see the
    module docstring).
    """
    if bed not in BEDS:
        raise ValueError(f"bed = {bed!r}: expected one of {', '.join(BEDS)}")
    mu = cfg.material.friction if friction is None else friction
    beads_model = BeadModel.from_config(cfg)
    l, d = cfg.yarn.bead_spacing, cfg.yarn.fibre_diameter
    q = beads_model.stretching_tension / cfg.yarn.radius if line_load is None else line_load
    v = 1e-4 * beads_model.sound_speed if slide_speed is None else slide_speed
    beads_lower = beads_upper + slide_spacings + 6
    geometry = _chains(cfg, bed, beads_lower, beads_upper)
    slider = len(bed_chains(bed, d)) + 1
    with tempfile.TemporaryDirectory(prefix="yarnmd-calibration-") as tmp:
        folder = Path(tmp)
        write_data(folder / "chains.data", geometry, beads_model)
        system, settings = render_inputs(cfg.replace(material={"friction": mu}), geometry, beads_model,
                                         "chains.data", "settings.lmp")
        (folder / "in.chains").write_text(system)
        (folder / "settings.lmp").write_text(settings)
        engine = Engine(folder)
        engine.stage = "calibration"
        try:
            engine.file(folder / "in.chains")
            engine.command(f"""
                group lower molecule 1:{slider - 1}
                group upper molecule {slider}
                unfix integrate
                fix integrate upper nve
                fix hold upper setforce NULL 0 0
                fix load upper addforce {-q * l:.10g} 0 0
                velocity lower set 0 0 0
                velocity upper set 0 0 0
            """)
            # press the chains together, then slide
            settle = max(1, round(0.2 * beads_model.transit_time / beads_model.timestep))
            engine.run(settle, setup=True)
            engine.command(f"velocity upper set NULL 0 {v:.10g}")
            steps_per_spacing = max(1, round(l / v / beads_model.timestep))
            samples_per_spacing = 20
            chunk = max(1, steps_per_spacing // samples_per_spacing)
            engine.run(steps_per_spacing, setup=True)  # run-in over one spacing
            ratios, fx, fz = [], [], []
            for _ in range(slide_spacings * samples_per_spacing):
                engine.run(chunk)
                # fix hold comes first, so its vector is the force on the upper chain before
                # any fix acts: contacts with the lower chain (its bonds sum to zero)
                f = [engine.lmp.extract_fix("hold", 0, 1, i) for i in range(3)]
                fx.append(f[0])
                fz.append(f[2])
                ratios.append(-f[2] / f[0] if f[0] > 0 else float("nan"))
        finally:
            engine.close()
    load = q * l * beads_upper  # the applied load on the slider, towards -x
    if bed == "chain":  # as before: over the mean normal contact force, which balances the load
        effective = -float(np.mean(fz)) / float(np.mean(fx))
        peak = float(np.nanmax(ratios))
    else:
        effective = -float(np.mean(fz)) / load
        peak = -float(np.min(fz)) / load
    return FrictionCalibration(friction=mu, bead_spacing=l, fibre_diameter=d, effective=effective,
                               peak=peak, worst_case=worst_case_friction(mu, l, d),
                               slide_speed=v, bed=bed, line_load=q)
