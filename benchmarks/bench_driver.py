"""Driver overhead and MPI speed-up: yarnmd's Python stage loop against the bare lmp.

    python benchmarks/bench_driver.py [RUN_DIR] [--chunks 20] [--repeats 3]

RUN_DIR is a finished (or at least twisted) run folder of the default yarn; without it,
one is built and run first. The benchmark takes the separation stage from the twist
restart and times the same steps three ways, each repeated, medians reported side by
side:

- bare:   the wheel's ``lmp`` runs the very commands the stage issues, then one ``run``;
- driver: yarnmd's ForceSeparation stage advances chunk by chunk (one gather of all
          positions and one history row per chunk), as ``yarnmd run`` does;
- driver on 2 MPI ranks, through ``mpiexec``.

Timed from the first step to the last, start-up excluded (LAMMPS's own "Loop time" for
the bare run, perf_counter around the chunk loop for the driver). Bead-steps per second
= beads x steps / seconds. Benchmarks are not tests: nothing here asserts a speed.
"""

from __future__ import annotations

import argparse
import json
import os
import re
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from folders import twisted_copy


def driver_once(run_dir: Path, chunks: int, record: Path | None = None) -> dict:
    from yarnmd.engine import Engine
    from yarnmd.simulation import Simulation
    from yarnmd.separation import ForceSeparation

    sim = Simulation(run_dir, quiet=True)  # a twisted_copy: its separation not done
    sim.state = sim.check_folder()
    issued = []
    original = Engine.command

    def recording(self, text):
        issued.append(text)
        return original(self, text)

    Engine.command = recording
    try:
        sim.start("twist", "separate")
        stage = ForceSeparation()
        stage.setup(sim)
        sim.engine.run(0, setup=True)
        steps0 = sim.engine.step
        start = time.perf_counter()
        for _ in range(chunks):
            stage.advance(sim)
        seconds = time.perf_counter() - start
        steps = sim.engine.step - steps0
    finally:
        Engine.command = original
    if record is not None and sim.engine.is_root:
        record.write_text("\n".join(issued) + "\n")
    sim.engine.close()
    return {"seconds": seconds, "steps": steps, "beads": sim.geometry.n_beads}


def bare_once(run_dir: Path, commands: Path, steps: int) -> dict:
    from yarnmd.engine import child_environment, lmp_executable

    script = run_dir / ".bench.in"
    text = commands.read_text()
    text = text.replace("log ", "# log ")  # no second log file
    # the driver read a copy of twist.restart with its contact-history fix renamed (Engine.read_restart),
    # removed since; a fresh lmp's first pair style is instance 0, which the twist's is not: reset too
    text = re.sub(r"^read_restart .*$", "read_restart twist.restart", text, flags=re.M)
    script.write_text(text + f"\nrun {steps}\n")
    proc = subprocess.run([lmp_executable(), "-in", str(script), "-log", "none", "-screen", "none"], cwd=run_dir,
                          env=child_environment(), capture_output=True, text=True)
    if proc.returncode:
        raise RuntimeError(proc.stdout[-2000:] + proc.stderr[-2000:])
    # with -screen none the timing goes nowhere: run again with it, read "Loop time"
    proc = subprocess.run([lmp_executable(), "-in", str(script), "-log", "none"], cwd=run_dir,
                          env=child_environment(), capture_output=True, text=True)
    loops = re.findall(r"Loop time of ([0-9.eE+-]+) on \d+ procs for (\d+) steps", proc.stdout)
    seconds, n = max(((float(t), int(s)) for t, s in loops), key=lambda x: x[1])
    # LAMMPS's own profile of that run: where the time goes, in % of the loop time
    sections = dict(re.findall(r"^(Pair|Bond|Neigh|Comm|Output|Modify|Other)\s*\|.*?([0-9.]+)\s*$",
                               proc.stdout[proc.stdout.rfind("MPI task timing breakdown"):], flags=re.M))
    return {"seconds": seconds, "steps": n, "profile_percent": {k: float(v) for k, v in sections.items()}}


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("run_dir", nargs="?")
    parser.add_argument("--chunks", type=int, default=20)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--inner", action="store_true", help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.inner:  # one driver measurement on every MPI rank
        r = driver_once(Path(args.run_dir), args.chunks)
        if os.environ.get("PMI_RANK", "0") == "0":
            print(json.dumps(r))
        return
    if args.run_dir is None:
        import yarnmd

        run_dir = Path("bench-default-yarn")
        if not (run_dir / "twist.restart").exists():
            yarnmd.build(yarnmd.Config(), run_dir, force=True)
            yarnmd.run(run_dir, quiet=True)
    else:
        run_dir = Path(args.run_dir)
    with tempfile.TemporaryDirectory() as tmp:  # the driver writes snapshots: not into the original
        print(json.dumps(measure(twisted_copy(run_dir.absolute(), Path(tmp)), args.chunks, args.repeats), indent=2))


def measure(run_dir: Path, chunks: int, repeats: int) -> dict:
    """The driver, bare LAMMPS on the commands it issued, and the driver on two ranks, each
    ``repeats`` times over ``chunks`` chunks of the separation in ``run_dir``, interleaved:
    their median rates in bead-steps per second, the ratios and the bare run's profile."""
    from yarnmd.engine import child_environment, mpiexec_executable

    commands = run_dir / ".bench_commands.lmp"
    results = {"driver": [], "bare": [], "driver_2_ranks": []}
    for _ in range(repeats):
        d = driver_once(run_dir, chunks, record=commands)
        results["driver"].append(d)
        results["bare"].append(bare_once(run_dir, commands, d["steps"]))
        out = subprocess.run([mpiexec_executable(), "-np", "2", sys.executable, __file__, str(run_dir), "--inner",
                              "--chunks", str(chunks)], env=child_environment(), capture_output=True, text=True)
        if out.returncode != 0:
            raise SystemExit(f"bench_driver: the two-rank run failed (exit {out.returncode}): {out.stderr.strip()[-500:]}")
        results["driver_2_ranks"].append(json.loads(out.stdout.strip().splitlines()[-1]))
    beads = results["driver"][0]["beads"]
    rows = {}
    for name, runs in results.items():
        rate = statistics.median(beads * r["steps"] / r["seconds"] for r in runs)
        rows[name] = {"median_bead_steps_per_s": rate, "repeats": [round(r["seconds"], 3) for r in runs],
                      "steps": runs[0]["steps"]}
    rows["overhead_driver_vs_bare"] = rows["bare"]["median_bead_steps_per_s"] / rows["driver"]["median_bead_steps_per_s"] - 1
    rows["speedup_2_ranks"] = rows["driver_2_ranks"]["median_bead_steps_per_s"] / rows["driver"]["median_bead_steps_per_s"]
    rows["beads"] = beads
    rows["bare_profile_percent_median"] = {
        k: statistics.median(r["profile_percent"][k] for r in results["bare"]) for k in results["bare"][0]["profile_percent"]}
    return rows


if __name__ == "__main__":
    main()
