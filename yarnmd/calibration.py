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

    @property
    def relative_error(self) -> float:
        """(mu_eff - mu_m) / mu_m, NaN for mu_m = 0."""
        return (self.effective - self.friction) / self.friction if self.friction > 0 else float("nan")

    def as_dict(self) -> dict:
        return asdict(self)


def worst_case_friction(friction: float, bead_spacing: float, fibre_diameter: float) -> float:
    """tan(atan(mu) + asin(l / 4a)): the friction needed to push a bead over a bump."""
    return math.tan(math.atan(friction) + math.asin(bead_spacing / (2.0 * fibre_diameter)))


def _two_chains(cfg: Config, beads_lower: int, beads_upper: int) -> YarnGeometry:
    y = cfg.yarn
    d, l = y.fibre_diameter, y.bead_spacing
    lower = np.column_stack([np.zeros(beads_lower), np.zeros(beads_lower), l * np.arange(beads_lower)])
    # the upper chain starts at mid-phase, a little above the lower chain's first bead
    z_upper = 0.5 * l + l * np.arange(beads_upper) + 2 * l
    upper = np.column_stack([np.full(beads_upper, d), np.zeros(beads_upper), z_upper])
    positions = np.vstack([lower, upper])
    fibre = np.concatenate([np.zeros(beads_lower, int), np.ones(beads_upper, int)])
    return YarnGeometry(centres=np.array([[0.0, 0.0], [d, 0.0]]), brush=np.array([0, 1]), positions=positions,
                        fibre=fibre, bottom_ends=np.array([0, beads_lower]),
                        top_ends=np.array([beads_lower - 1, beads_lower + beads_upper - 1]),
                        fibre_diameter=d, bead_spacing=l, length=(beads_lower - 1) * l, nominal_radius=d)


def calibrate_friction(cfg: Config, friction: float | None = None, slide_spacings: int = 8,
                       beads_upper: int = 20, line_load: float | None = None,
                       slide_speed: float | None = None) -> FrictionCalibration:
    """Measure the effective friction of the bead model of ``cfg`` at Coulomb coefficient ``friction``.

    ``friction`` defaults to cfg.material.friction. ``line_load`` (N/m) defaults to the
    confining load of a twisted yarn's outer fibre, t_0 / R, of the order of the loads in
    a run; ``slide_speed`` (m/s) to 1e-4 c.
    """
    mu = cfg.material.friction if friction is None else friction
    beads_model = BeadModel.from_config(cfg)
    l, d = cfg.yarn.bead_spacing, cfg.yarn.fibre_diameter
    q = beads_model.stretching_tension / cfg.yarn.radius if line_load is None else line_load
    v = 1e-4 * beads_model.sound_speed if slide_speed is None else slide_speed
    beads_lower = beads_upper + slide_spacings + 6
    geometry = _two_chains(cfg, beads_lower, beads_upper)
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
                group lower molecule 1
                group upper molecule 2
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
    effective = -float(np.mean(fz)) / float(np.mean(fx))
    return FrictionCalibration(friction=mu, bead_spacing=l, fibre_diameter=d, effective=effective,
                               peak=float(np.nanmax(ratios)), worst_case=worst_case_friction(mu, l, d),
                               slide_speed=v)
