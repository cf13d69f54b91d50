# Snakemake profile for one machine: as many points at once as there are cores.
#
#   snakemake -s workflows/Snakefile --config sweep=my-sweep.toml --profile workflows/profiles/local
cores: all
keep-going: true
