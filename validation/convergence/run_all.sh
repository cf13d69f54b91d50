#!/usr/bin/env bash
# Run the convergence sweeps of issue 23 in order of priority; each resumes where it stopped.
#   nice -n 15 bash validation/convergence/run_all.sh
cd "$(dirname "$0")/../.."
for s in seeds_n20 modulus holds rate spacing seeds_n40 prestrain; do
  snakemake -s workflows/Snakefile --config sweep=validation/convergence/sweep_$s.toml \
    --cores 2 --keep-going --quiet > validation/convergence/runs_$s.log 2>&1
done
