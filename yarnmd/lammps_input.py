"""The LAMMPS input script of a yarn, rendered from a template in ``templates/``.

Templates use ``@{name}`` placeholders (``$`` belongs to LAMMPS variables). They ship
inside the package as ``yarnmd.templates``; a user directory given as ``template_dir``
is searched first, so a lab can keep its own variant without forking yarnmd.
"""

from __future__ import annotations

import string
from importlib import resources
from pathlib import Path

from .beads import BeadModel
from .config import Config
from .geometry import YarnGeometry

SYSTEM_TEMPLATE = "in.yarn.lmp"
SETTINGS_TEMPLATE = "settings.lmp"

INTEGRATORS = {
    "frozen": ("nve", "translations only; bead rotation stays at zero, so beads cannot roll and rolling "
               "cannot bypass friction"),
    "free": ("nve/sphere", "beads rotate under contact torques (rolling allowed)"),
}


class _LammpsTemplate(string.Template):
    delimiter = "@"


def read_template(name: str, template_dir: str | Path | None = None) -> str:
    """Text of template ``name``: from ``template_dir`` if it has it, else the packaged one."""
    if template_dir is not None and (Path(template_dir) / name).is_file():
        return (Path(template_dir) / name).read_text()
    try:
        packaged = resources.files("yarnmd.templates")
    except ModuleNotFoundError:
        # running from a source checkout without installing: templates/ beside yarnmd/
        packaged = Path(__file__).resolve().parent.parent / "templates"
    return packaged.joinpath(name).read_text()


def _id_list(indices) -> str:
    return " ".join(str(int(i) + 1) for i in indices)


def _values(cfg: Config, geometry: YarnGeometry, beads: BeadModel, data_file: str, settings_file: str) -> dict:
    from . import __version__

    integrator, note = INTEGRATORS[cfg.numerics.bead_rotation]
    return {
        "yarnmd_version": __version__, "n_fibres": geometry.n_fibres, "n_beads": geometry.n_beads,
        "data_file": data_file, "settings_file": settings_file,
        "integrator": integrator, "bead_rotation_note": note,
        "contact_modulus": f"{cfg.material.contact_modulus:.10g}",
        "contact_restitution": f"{cfg.material.contact_restitution:.10g}",
        "poisson_ratio": f"{cfg.material.poisson_ratio:.10g}",
        "friction": f"{cfg.material.friction:.10g}",
        "contact_cutoff": f"{cfg.yarn.fibre_diameter:.10g}",
        "bond_stiffness": f"{beads.bond_stiffness:.10g}",
        "bond_damping": f"{beads.bond_damping:.10g}",
        "neighbor_skin": f"{beads.neighbor_skin:.10g}",
        "timestep": f"{beads.timestep:.10g}",
        "bottom_end_ids": _id_list(geometry.bottom_ends),
        "top_end_ids": _id_list(geometry.top_ends),
    }


def render_inputs(cfg: Config, geometry: YarnGeometry, beads: BeadModel, data_file: str, settings_file: str,
                  template_dir: str | Path | None = None) -> tuple[str, str]:
    """The two input scripts of a yarn, as text.

    The system script (``in.yarn``) creates the system: units, atom style, the data file,
    pair and bond styles with their coefficients, then includes the settings script.
    The settings script holds what a restart file does not keep: communication and
    neighbour settings, groups, the integrator and the timestep.
    """
    values = _values(cfg, geometry, beads, data_file, settings_file)
    return tuple(_LammpsTemplate(read_template(name, template_dir)).substitute(values)
                 for name in (SYSTEM_TEMPLATE, SETTINGS_TEMPLATE))
