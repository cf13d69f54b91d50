"""How a run shows its progress on rank 0: a bar on a terminal, plain lines otherwise.

On a terminal, a tqdm bar per stage in L/c (transit times). With stderr piped or
redirected (a batch job, ``yarnmd run ... 2>&1 | tee``), a line when a stage starts, about
one a minute while it runs, and one when it ends::

    yarnmd run: stretch: started, about 5 L/c
    yarnmd run: separate: 12.3 of about 40 L/c, step 52,000, 3,100 steps/s, t/t0 31.2, ETA 2 min
    yarnmd run: separate: 95 of about 300 L/c, ..., t/t0 38.5, hold at ln t/t0 3.65, moving 0, holds done 2, ...
    yarnmd run: stretch: done, 5.2 L/c in 4 s (5,500 steps)

On several MPI ranks only rank 0 reports; the launcher passes its lines on at once.
"""

from __future__ import annotations

import sys
import time

#: Seconds between two progress lines of a stage when stderr is not a terminal.
LINE_INTERVAL = 60.0
#: What a progress line starts with.
PREFIX = "yarnmd run: "


def _duration(seconds: float) -> str:
    if seconds < 120:
        return f"{seconds:.0f} s"
    if seconds < 7200:
        return f"{seconds / 60:.0f} min"
    return f"{seconds / 3600:.1f} h"


class Progress:
    """The progress of one stage at a time: ``mode`` is "bar" (a terminal), "lines" or None
    (quiet, or not rank 0). ``interval``: seconds between lines in "lines" mode
    (default LINE_INTERVAL)."""

    def __init__(self, mode: str | None, interval: float | None = None, stream=None):
        self.mode = mode
        self.interval = LINE_INTERVAL if interval is None else interval
        self.stream = stream or sys.stderr
        self.bar = None
        self.stage = None

    def say(self, text: str) -> None:
        """One line (not in quiet mode)."""
        if self.mode is not None:
            print(PREFIX + text if self.mode == "lines" else text, file=self.stream, flush=True)

    def start(self, stage: str, expected: float) -> None:
        """Stage ``stage`` starts; it is expected to last ``expected`` L/c."""
        self.stage, self.expected, self.last = stage, expected, 0.0
        self.wall = self.last_line = time.perf_counter()
        if self.mode == "lines":
            self.say(f"{stage}: started, about {expected:.3g} L/c")
        elif self.mode == "bar":
            from tqdm import tqdm

            self.bar = tqdm(total=round(expected, 1), desc=f"{stage:>8}", unit="L/c", file=self.stream,
                            bar_format="{desc} |{bar}| {n:.1f}/{total:.1f} L/c [{elapsed}<{remaining}]{postfix}",
                            leave=True)

    def update(self, transits: float, steps_per_second: float, info: dict, step: int = 0) -> None:
        """The stage has run ``transits`` L/c, up to ``step``; ``info``: what it measures now."""
        if self.mode is None:
            return
        if transits > self.expected:
            self.expected = transits * 1.2
        now = time.perf_counter()
        measured = [f"{k} {v:.3g}" for k, v in info.items()]
        if self.mode == "bar":
            self.bar.total = round(self.expected, 1)
            self.bar.update(transits - self.last)
            self.bar.set_postfix_str(", ".join(measured + [f"{steps_per_second:,.0f} steps/s"]))
        elif now - self.last_line >= self.interval:
            self.last_line = now
            elapsed = now - self.wall
            eta = elapsed * (self.expected - transits) / transits if transits > 0 else float("inf")
            self.say(", ".join([f"{self.stage}: {transits:.3g} of about {self.expected:.3g} L/c", f"step {step:,}",
                                f"{steps_per_second:,.0f} steps/s"] + measured
                               + ([f"ETA {_duration(eta)}"] if eta < float("inf") else [])))
        self.last = transits

    def close(self, steps: int | None = None) -> None:
        """The stage ended; ``steps``: its steps, None if it failed."""
        if self.bar is not None:
            self.bar.close()
            self.bar = None
        if self.mode == "lines" and self.stage is not None and steps is not None:
            self.say(f"{self.stage}: done, {self.last:.3g} L/c in {_duration(time.perf_counter() - self.wall)} "
                     f"({steps:,} steps)")
        self.stage = None
