"""The ``yarnmd`` command. Each verb is a small function pair: ``add_<verb>`` and ``run_<verb>``.

Errors yarnmd raises on purpose print as one line ``yarnmd: ...`` and exit with status 2
for bad input, 1 otherwise; ``--traceback`` shows the full trace instead.
"""

from __future__ import annotations

import argparse
import math
import sys

from . import __version__, model
from .errors import YarnmdError


def _add_config_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("config", nargs="?", help="TOML config file (default: the embedded small yarn)")
    p.add_argument("--set", dest="overrides", action="append", default=[], metavar="SECTION.KEY=VALUE",
                   help="override one config field, e.g. --set yarn.n_fibres=20 (repeatable)")


def add_config(sub) -> None:
    p = sub.add_parser("config", help="print the complete, commented default config as TOML")
    _add_config_args(p)
    p.set_defaults(func=run_config)


def run_config(args) -> int:
    from .config import load_config

    print(load_config(args.config, args.overrides).to_toml(), end="")
    return 0


def add_build(sub) -> None:
    p = sub.add_parser("build", help="write the LAMMPS data file, input script and resolved config")
    _add_config_args(p)
    p.add_argument("-o", "--output", metavar="DIR", help="build folder (default: yarn-<config hash>)")
    p.add_argument("--force", action="store_true", help="replace DIR if it exists")
    p.add_argument("--templates", metavar="DIR", help="search this folder for templates before the packaged ones")
    p.set_defaults(func=run_build)


def run_build(args) -> int:
    from .build import build
    from .config import load_config

    cfg = load_config(args.config, args.overrides)
    b = build(cfg, args.output, template_dir=args.templates, force=args.force)
    g = b.geometry.summary()
    theta = 2 * math.pi * cfg.protocol.twist_turns
    mu = model.MU_OVER_MU_M_SIMULATION * cfg.material.friction
    h = model.hercules_number(mu, theta, cfg.yarn.radius, cfg.yarn.yarn_length)
    print(f"built {b.directory}/: {g['n_fibres']} fibres, {g['n_beads']} beads")
    print(f"  R = {g['radius_m'] * 1e3:.4g} mm realised ({g['nominal_radius_m'] * 1e3:.4g} mm nominal), "
          f"phi = {g['packing_fraction']:.3f} realised, L = {g['length_m'] * 1e3:.4g} mm, L/R = "
          f"{g['length_over_radius']:.3g}")
    print(f"  t_0 = {b.beads.stretching_tension:.4g} N, timestep = {b.beads.timestep:.4g} s, "
          f"L/c = {b.beads.transit_time:.4g} s")
    print(f"  nominal twist {cfg.protocol.twist_turns:g} turns: gamma = "
          f"{model.twist_rate(theta, cfg.yarn.radius, cfg.yarn.yarn_length):.3g}, H = {h:.3g} "
          f"(mu = 1.13 mu_m), eq. 2 predicts T_M/T_0 = {model.amplification_eq2(h):.3g}")
    return 0


def make_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="yarnmd", description=__doc__.splitlines()[0])
    parser.add_argument("--version", action="version", version=f"yarnmd {__version__}")
    parser.add_argument("--traceback", action="store_true", help="show the full traceback on errors")
    sub = parser.add_subparsers(dest="verb", required=True, metavar="{config,build}")
    for add in (add_config, add_build):
        add(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = make_parser()
    args = parser.parse_args(argv)
    try:
        return args.func(args)
    except YarnmdError as exc:
        if args.traceback:
            raise
        print(f"yarnmd: {exc}", file=sys.stderr)
        return exc.exit_status
    except KeyboardInterrupt:
        print("yarnmd: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
