"""What a mid-stage checkpoint costs, against the run chunks between two of them.

    python benchmarks/bench_checkpoint.py RUN_DIR [--chunks 3] [--repeats 3] [-o FILE.json]

RUN_DIR is a run folder whose twist is done (its ``twist.restart``), for instance a point of
a campaign that is still separating. Its build files, state and twist restart are copied to a
temporary folder (the run folder is only read; on the development machine /tmp is on the same
disk), and there, on one rank, the separation stage is set up under its config's schedule and
timed two ways, alternately, medians reported side by side:

- a chunk: one ``stage.advance`` (``numerics.chunk_time`` of LAMMPS steps and the stage's
  measurements), as ``yarnmd run`` makes them;
- a checkpoint: a snapshot (``write_restart`` of the yarn) and the checkpoint naming it, with
  the sha256 of the snapshot, as a hold, a ramp or the twist writes one every
  ``numerics.checkpoint_time``.

The overhead is one checkpoint over the chunks of one checkpoint_time. Benchmarks are not
tests: nothing here asserts a speed.
"""

from __future__ import annotations

import argparse
import json
import statistics
import tempfile
import time
from pathlib import Path


def measure(run_dir: Path, chunks: int, repeats: int) -> dict:
    from folders import twisted_copy
    from yarnmd.separation import ForceSeparation
    from yarnmd.simulation import Simulation

    with tempfile.TemporaryDirectory() as tmp:
        copy = twisted_copy(run_dir, Path(tmp))
        sim = Simulation(copy, quiet=True)
        sim.state = sim.check_folder()
        sim.start("twist", "separate")
        stage = ForceSeparation()
        stage.setup(sim)  # the schedule's first snapshot (the holds' rest at t_0, the probe's at t_0)
        stage.advance(sim)  # LAMMPS's set-up, outside the timing
        chunk_s, checkpoint_s, sha_s = [], [], []
        for k in range(repeats):
            start = time.perf_counter()
            for _ in range(chunks):
                stage.advance(sim)
            chunk_s.append((time.perf_counter() - start) / chunks)
            start = time.perf_counter()
            snap = stage.snapshot(sim, f"bench_{k}")
            stage.checkpoint.save(stage.checkpoint_data(sim), [snap["path"].name])
            checkpoint_s.append(time.perf_counter() - start)
            start = time.perf_counter()
            stage.checkpoint.checks([snap["path"].name])  # hashed once: a second check reads the cache
            sha_s.append(time.perf_counter() - start)
            size = snap["path"].stat().st_size
            snap["path"].unlink()
        per_checkpoint = sim.config.numerics.checkpoint_time / sim.config.numerics.chunk_time
        out = {"run": run_dir.name, "beads": sim.geometry.n_beads, "schedule": sim.config.protocol.loading_schedule,
               "snapshot_bytes": size, "chunk_steps": sim.chunk_steps, "repeats": repeats, "chunks_per_repeat": chunks,
               "chunk_s": chunk_s, "checkpoint_s": checkpoint_s, "cached_check_s": sha_s,
               "chunk_s_median": statistics.median(chunk_s), "checkpoint_s_median": statistics.median(checkpoint_s),
               "chunks_per_checkpoint": per_checkpoint}
        out["overhead"] = out["checkpoint_s_median"] / (per_checkpoint * out["chunk_s_median"])
        sim.engine.close()
    return out


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("run_dir")
    parser.add_argument("--chunks", type=int, default=3)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("-o", "--output")
    args = parser.parse_args()
    r = measure(Path(args.run_dir).absolute(), args.chunks, args.repeats)
    print(f"{r['run']}: {r['beads']:,} beads, snapshot {r['snapshot_bytes'] / 1e6:.1f} MB; "
          f"a chunk {r['chunk_s_median']:.2f} s, a checkpoint {r['checkpoint_s_median']:.3f} s (medians of "
          f"{r['repeats']}); one checkpoint per {r['chunks_per_checkpoint']:g} chunks: {100 * r['overhead']:.2f} % "
          f"of the run's time")
    if args.output:
        Path(args.output).write_text(json.dumps(r, indent=1) + "\n")


if __name__ == "__main__":
    main()
