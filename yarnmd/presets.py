"""Named sets of config values, taken with ``--preset NAME`` by ``yarnmd config``, ``build`` and
``run`` (and ``load_config(preset=NAME)``).

A preset replaces some defaults; a config file and then each ``--set`` override it, key by key.
``yarnmd config --preset NAME`` writes the whole config it gives. The preset's name is not kept:
a build folder's config.toml holds every value, so its hash and folder name are those of the
values themselves.

``paper`` is issue 23's numerical yarn: the settings of the paper's fig. 2(c) (L/R = 60,
prestrain 1e-4) with the numerical choices that the convergence study (validation/convergence)
supports so far. The study is not finished: d/8 at N = 40 is still to be measured, and under
the holds at prestrain 1e-4 d/2 and d/3 ran at four twists but d/4 at two. The contact modulus
(x0.25 and x4 moved ln by -3.6 % and +6.6 % at N = 20, and by -2.6 % and +3.8 % at N = 40,
3.02 turns, about a seed's scatter) stays at 1e9 Pa. Each value below says what it rests on. One
point at N = 20, mu_m = 0.5, 2.14 turns gives ln 1.825 at H = 1.42 in 21 min on one rank
(validation/convergence, ``QUICK_AGAINST_PAPER``, which ``yarnmd run`` prints after a run off the
preset's numerics: yarnmd.cli.quick_numerics_note); fig. 2(c) under the preset, N = 20 and
40 at mu_m = 0.5, is validation/convergence/preset.md.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Preset:
    """``values``: ``section.key=value`` overrides (TOML values), in order, each with its reason."""

    name: str
    summary: str
    values: tuple[tuple[str, str], ...]

    @property
    def overrides(self) -> list[str]:
        return [value for value, _ in self.values]


PAPER = Preset(
    name="paper",
    summary="the paper's fig. 2(c) yarn with the numerical choices issue 23's study supports so far",
    values=(
        ("yarn.length_over_radius=60", "the paper's fig. 2(c) (every fig2c series)"),
        ("protocol.prestrain=1e-4", "the paper's t_0 (fig2c used 1e-3; there the pulled fibres strain "
                                    "16 to 29 % at t_M at N >= 40; under the holds at N = 20 ln(H) bends "
                                    "and keeps its intercept at either prestrain: "
                                    "validation/convergence/prestrain.md)"),
        ("yarn.bead_spacing=3.3333333333333335e-4",
         "l = d/3, as close to d/4 as a seed's scatter resolves, at half its cost: under the holds at "
         "prestrain 1e-4 (N = 20, 2.14 turns) d/2 gives ln 1.712, d/3 and d/4 the same ten holds and "
         "bracket [1.80, 1.85] in 21 and 43 min, against a seed scatter of 0.11; at 3.02 turns d/3 "
         "2.925 and d/4 2.953, overlapping brackets "
         "(validation/convergence/prestrain.md), and at 2.14 to 4.27 turns d/3 lies 0.09 to 0.19 above "
         "d/2 (validation/convergence/prestrain.md); on the probe at 1e-3, d/4 lies 0.03 and 0.04 below d/3 "
         "at N = 20 (2.14 and 3.02 turns) and 0.8 % below it at N = 40, d/8 0.07 below d/4 at N = 20 "
         "(validation/convergence/changes.md). Until stop 31 the preset took d/4"),
        ("protocol.twist_hold=\"grips\"", "the twist held under load, as in the experiments' jaws"),
        ("protocol.loading_schedule=\"holds\"", "a t_M free of the loading rate: the largest tension under "
                                                "which the yarn comes to rest (the probe's t_M falls by "
                                                "0.12 to 0.26 in ln per halving of its rate; at prestrain 1e-4, "
                                                "N = 20, d/2 it lies 0.23 below the holds at 2.14 turns and 0.20 "
                                                "above them at 3.02: validation/convergence/prestrain.md)"),
        ("protocol.hold_time=40", "at N = 20, H = 5.06 holds of 40 L/c give ln 4.616, the probe's rates "
                                  "extrapolated to zero 4.615, holds of 20 L/c 4.475 "
                                  "(validation/convergence/rates.md)"),
    ),
)

PRESETS: dict[str, Preset] = {p.name: p for p in (PAPER,)}

#: The keys of ``paper`` that are numerical choices rather than the yarn's own (yarn.length_over_radius
#: and the grips are the paper's yarn and protocol).
NUMERICS = ("yarn.bead_spacing", "protocol.prestrain", "protocol.loading_schedule", "protocol.hold_time")

#: The quick defaults' numerics against ``paper``'s, measured on one yarn (validation/convergence:
#: N = 20, L/R = 60, mu_m = 0.5, seed 1, 2.14 turns; tests/test_presets.py reads each number from
#: the committed result.json files): (ln(T_M/T_0), H = mu_m theta^2 R / L, minutes on one rank)
#: with l = d/2, prestrain 1e-3 and the probe at 0.02 per L/c (fig2c's point), and with the preset.
QUICK_AGAINST_PAPER = {"quick": (1.900, 1.53, 1.7), "paper": (1.825, 1.42, 21)}

