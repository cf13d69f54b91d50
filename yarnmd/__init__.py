"""yarnmd: twisted-yarn simulations in LAMMPS (Seguin & Crassous, PRL 128, 078002, 2022).

The way from a config to results, one module per step::

    config.py        the configuration (TOML, validated, SI units)
    geometry.py      fibre packing, brushes, bead chains (numpy only)
    beads.py         bead mass, bond stiffness, t_0, timestep
    lammps_data.py   the LAMMPS data file
    lammps_input.py  the LAMMPS input script, from templates/
    build.py         yarnmd build: all of the above into one folder
    model.py         the paper's analytic model (eq. 2, 5, 6b, 7b, H_c, R_opt)
    measure.py       twist, radius, gamma, H from bead positions
    calibration.py   effective friction of the bead chains
    stages.py        stretch, twist, separate (force or displacement)
    simulation.py    yarnmd run: the stage loop; engine.py: the only lammps import
    run_folder.py    a run folder: its lock, state.json, stage files and their checksums
    mpi.py, progress.py  yarnmd run --np N; the progress bar or lines
    analysis.py      yarnmd analyze: run folders to T_M against H
    curves.py        tensile testers' force-displacement files
    experiments.py   yarnmd experiment: measured tests, T_M, T_r, T_0, the fits

Notebook use::

    import yarnmd
    cfg = yarnmd.load_config(overrides=["yarn.n_fibres=20"])
    b = yarnmd.build(cfg, "my-yarn")
    result = yarnmd.run("my-yarn")
"""

__version__ = "0.7.0"

from .build import Build, build  # noqa: E402
from .config import Config, load_config  # noqa: E402
from .errors import ConfigError, YarnmdError  # noqa: E402
from .geometry import YarnGeometry, build_geometry  # noqa: E402
from .simulation import run  # noqa: E402

__all__ = ["Analysis", "Build", "Experiments", "Config", "ConfigError", "YarnGeometry", "YarnmdError", "build", "build_geometry",
           "load_config", "run", "__version__"]


def __getattr__(name):
    # yarnmd.Analysis and yarnmd.Experiments are imported on first use: they pull in pandas (and MDAnalysis)
    if name == "Analysis":
        from .analysis import Analysis

        return Analysis
    if name == "Experiments":
        from .experiments import Experiments

        return Experiments
    raise AttributeError(f"module 'yarnmd' has no attribute {name!r}")
