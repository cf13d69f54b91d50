#!/usr/bin/env bash
# Run the convergence sweeps of issue 23 in the order of queue.txt (one sweep name a line,
# read afresh before each sweep, so the queue can change while this runs); each sweep resumes
# where it stopped.   nice -n 10 bash validation/convergence/run_all.sh
cd "$(dirname "$0")/../.."
i=1
while s=$(sed -n "${i}p" validation/convergence/queue.txt); [ -n "$s" ]; do
  snakemake -s workflows/Snakefile --config sweep=validation/convergence/sweep_$s.toml \
    --cores 2 --keep-going --quiet > validation/convergence/runs_$s.log 2>&1
  i=$((i + 1))
done
