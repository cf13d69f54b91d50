# Snakemake profile for a Slurm cluster (snakemake-executor-plugin-slurm):
#
#   snakemake -s workflows/Snakefile --config sweep=my-sweep.toml --profile workflows/profiles/slurm
#
# Each point is one Slurm job on one node. A point runs with numerics.mpi_ranks MPI ranks:
# the job asks for that many CPUs (cpus_per_task = threads) and yarnmd starts the ranks
# itself with the mpich wheel's mpiexec inside the allocation. Set the partition and
# account for your cluster, and the runtime (minutes) for your largest point.
executor: slurm
jobs: 100
keep-going: true
latency-wait: 60
retries: 0
default-resources:
  slurm_partition: "compute"
  slurm_account: ""
  runtime: 240
  mem_mb: 4000
set-resources:
  analyze:
    runtime: 30
set-threads:
  analyze: 1
