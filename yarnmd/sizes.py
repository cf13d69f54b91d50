"""How big a yarn is before it is built: beads, memory and the expected run time.

The numbers are deliberately simple and stated here, so that a user can check them:

- beads: N fibres of floor(L / l) + 1 beads (3 N fibres for a staple yarn);
- memory: :data:`BYTES_PER_BEAD` per bead plus :data:`PACKING_BYTES_PER_PAIR` per N^2 for the
  packing of the cross-section (its pairwise pushes hold all N (N - 1) / 2 pairs at once);
- run time: the steps of every stage (the protocol's times in L/c, over the timestep) times
  the beads, at :data:`BEAD_STEPS_PER_SECOND` on one rank.

:func:`check_sane` refuses a config whose values are each in range but whose run is absurd
on any machine: more beads than LAMMPS can number (:data:`MAX_BEADS`), or more than
:data:`MAX_RUN_SECONDS` of LAMMPS on one rank. :func:`check_fits` does that too, and refuses
a yarn whose estimate exceeds this machine's memory (MemTotal in /proc/meminfo; without it,
that is not checked), before anything is allocated or written.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from . import model
from .beads import BeadModel
from .config import Config
from .errors import YarnmdError

#: Memory per bead: LAMMPS allocated 22.9 MB for the 17,000 beads of a validation/collapse run
#: (log.lammps, "Per MPI rank memory allocation": 1.35 kB per bead), and the build's own arrays
#: peak at 0.35 kB per bead (tracemalloc, 178,888 beads); rounded up to 2.5 kB.
BYTES_PER_BEAD = 2500
#: Memory of the packing per N^2: tracemalloc peak of yarnmd.geometry.pack_fibres, 106 B at
#: N = 200 and 89 B at N = 400; taken as 110 B.
PACKING_BYTES_PER_PAIR = 110
#: LAMMPS throughput on one rank: 1.9e6 (6,020 beads) to 4.9e6 (17,000 beads) bead-steps per
#: second in the validation/collapse runs (result.json's steps and wall times); the lower one.
BEAD_STEPS_PER_SECOND = 2.0e6
#: The most beads a run may have: the atom IDs of the wheel's LAMMPS are 32-bit integers
#: (extract_setting("tagint") is 4 bytes).
MAX_BEADS = 2 ** 31 - 1
#: The longest run yarnmd starts, in s of LAMMPS on one rank: a year. The longest committed run
#: (N = 100 at 0.01 per L/c, validation/fig2c) was estimated at 3.4 h; a year on one rank is
#: weeks on a cluster node, and beyond that a config is a mistake (twist_time = 1e308 was
#: accepted with an estimate of "inf years").
YEAR = 365.25 * 86400
MAX_RUN_SECONDS = 1 * YEAR
#: Print the estimate up front when the run is expected to take longer than this (s), or
#: when the packing of this many fibres or more is expected to take minutes by itself.
SAY_TIME_ABOVE = 600.0
SAY_FIBRES_FROM = 300


class SizeError(YarnmdError):
    """The yarn asked for cannot fit in this machine's memory."""

    exit_status = 2


@dataclass(frozen=True)
class SizeEstimate:
    """What a run will need: beads, memory (bytes), timesteps, and s of LAMMPS on one rank."""

    beads: int
    memory_bytes: float
    steps: float
    run_seconds: float

    def line(self) -> str:
        return (f"estimate: {self.beads:,} beads, about {human_bytes(self.memory_bytes)} of memory, "
                f"{self.steps:.3g} steps, about {human_time(self.run_seconds)} of LAMMPS on one rank "
                f"(at {BEAD_STEPS_PER_SECOND:.2g} bead-steps/s; more ranks divide it, up to a few)")


def up_front(cfg: Config, e: SizeEstimate) -> str | None:
    """The line to print before a large build or run, or None for a small one."""
    if e.run_seconds <= SAY_TIME_ABOVE and cfg.yarn.n_fibres < SAY_FIBRES_FROM:
        return None
    line = e.line()
    if cfg.yarn.n_fibres >= SAY_FIBRES_FROM:
        line += f"; packing {cfg.yarn.n_fibres} fibres alone can take minutes"
    return line


def count_beads(cfg: Config) -> int:
    """The beads of the yarn ``build`` makes: N fibres (3 N for staple) of floor(L / l) + 1."""
    y = cfg.yarn
    per_fibre = int(math.floor(y.yarn_length / y.bead_spacing + 1e-9)) + 1
    return (3 if y.staple else 1) * y.n_fibres * per_fibre


def expected_transits(cfg: Config) -> float:
    """The protocol's length in L/c: stretch, twist and settle, and the separation (as the progress bar expects it)."""
    p = cfg.protocol
    total = p.stretch_time + p.twist_time + p.settle_time
    if p.separation == "force":
        h = model.hercules_number(model.MU_OVER_MU_M_SIMULATION * cfg.material.friction, 2 * math.pi * p.twist_turns,
                                  cfg.yarn.radius, cfg.yarn.yarn_length)
        # ln(T_M/T_0) of eq. 2, and no more than where the loading gives up (exp would overflow)
        ln = min(model.EQ2_SLOPE * float(h), math.log(p.max_tension_ratio))
        if p.loading_schedule == "probe":
            return total + max(ln / p.probe_loading_rate + min(ln, p.probe_margin) / p.loading_rate, 1.0)
        return total + max(ln / p.loading_rate, 1.0)
    return total + max(p.separation_slip / p.grip_speed, 1.0)


def estimate(cfg: Config) -> SizeEstimate:
    """The beads, memory, steps and run time of ``cfg`` (module docstring)."""
    beads = count_beads(cfg)
    memory = beads * BYTES_PER_BEAD + PACKING_BYTES_PER_PAIR * float(cfg.yarn.n_fibres) ** 2
    b = BeadModel.from_config(cfg)
    steps = expected_transits(cfg) * b.transit_time / b.timestep
    return SizeEstimate(beads=beads, memory_bytes=memory, steps=steps, run_seconds=steps * beads / BEAD_STEPS_PER_SECOND)


def memory_total(meminfo: str = "/proc/meminfo") -> int | None:
    """This machine's memory in bytes (MemTotal), or None where /proc/meminfo does not say."""
    try:
        with open(meminfo) as fh:
            for line in fh:
                if line.startswith("MemTotal:"):
                    return int(line.split()[1]) * 1024
    except (OSError, ValueError, IndexError):
        return None
    return None


def check_sane(cfg: Config) -> SizeEstimate:
    """The estimate for ``cfg``; SizeError in one line, naming the fields and the estimate, if
    it has more than MAX_BEADS beads or more than MAX_RUN_SECONDS of LAMMPS on one rank."""
    e = estimate(cfg)
    y, p, n = cfg.yarn, cfg.protocol, cfg.numerics
    size = (f"yarn.n_fibres = {y.n_fibres}, L/R = {y.yarn_length / y.radius:.4g}, "
            f"yarn.bead_spacing = {y.bead_spacing:g}: {e.beads:,} beads")
    if e.beads > MAX_BEADS:
        raise SizeError(f"config: {size}, more than the {MAX_BEADS:,} LAMMPS can number (32-bit atom IDs); "
                        "choose fewer fibres, a shorter yarn or a longer bead spacing")
    if not e.run_seconds <= MAX_RUN_SECONDS:
        step = f"numerics.timestep = {n.timestep:g} s" if n.timestep else \
            f"numerics.timestep_fraction = {n.timestep_fraction:g}"
        pace = (f"protocol.loading_rate = {p.loading_rate:g}" if p.separation == "force" else
                f"protocol.grip_speed = {p.grip_speed:g}")
        raise SizeError(f"config: {size} for {expected_transits(cfg):.3g} L/c (protocol.stretch_time, twist_time "
                        f"and settle_time, and the separation at {pace}) at {step}: {e.steps:.3g} steps, about "
                        f"{human_time(e.run_seconds)} of LAMMPS on one rank, more than the "
                        f"{MAX_RUN_SECONDS / YEAR:g} year yarnmd starts; choose a smaller yarn or a shorter protocol")
    return e


def check_fits(cfg: Config, meminfo: str = "/proc/meminfo") -> SizeEstimate:
    """The estimate for ``cfg`` (:func:`check_sane`); SizeError in one line if it needs more
    memory than the machine has."""
    e = check_sane(cfg)
    have = memory_total(meminfo)
    if have is not None and e.memory_bytes > have:
        y = cfg.yarn
        raise SizeError(f"config: yarn.n_fibres = {y.n_fibres}, L/R = {y.yarn_length / y.radius:.4g}, "
                        f"yarn.bead_spacing = {y.bead_spacing:g}: {e.beads:,} beads need about "
                        f"{human_bytes(e.memory_bytes)} of memory, this machine has {human_bytes(have)} (MemTotal); "
                        "choose fewer fibres, a shorter yarn or a longer bead spacing")
    return e


def human_bytes(n: float) -> str:
    """Bytes as 1.5 KiB, 3 GiB."""
    for unit in ("B", "KiB", "MiB", "GiB", "TiB", "PiB"):
        if n < 1024 or unit == "PiB":
            return f"{n:.3g} {unit}"
        n /= 1024
    return f"{n:.3g} PiB"


def human_time(s: float) -> str:
    """Seconds as 40 s, 12 min, 3.4 h, 2.5 days or 1 years."""
    if s < 120:
        return f"{s:.0f} s"
    if s < 7200:
        return f"{s / 60:.0f} min"
    if s < 172800:
        return f"{s / 3600:.1f} h"
    if s < 2 * 365.25 * 86400:
        return f"{s / 86400:.1f} days"
    return f"{s / (365.25 * 86400):.3g} years"
