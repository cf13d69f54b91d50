"""The ``yarnmd`` command. Each verb is a small function pair: ``add_<verb>`` and ``run_<verb>``.

Errors yarnmd raises on purpose print as one line ``yarnmd: ...`` and exit with status 2
for bad input, 1 otherwise; ``--traceback`` shows the full trace instead.
"""

from __future__ import annotations

import argparse
import math
import os
import sys
from pathlib import Path

from . import __version__, model
from .errors import UsageError, YarnmdError, os_error_text


def _add_config_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("config", nargs="?", help="TOML config file (default: the embedded small yarn)")
    p.add_argument("--set", dest="overrides", action="append", default=[], metavar="SECTION.KEY=VALUE",
                   help="override one config field, e.g. --set yarn.n_fibres=20 (repeatable)")
    _add_preset_arg(p)


def _add_preset_arg(p: argparse.ArgumentParser) -> None:
    from .presets import PRESETS

    p.add_argument("--preset", choices=sorted(PRESETS), default=None,
                   help="start from a named set of values instead of the defaults; the config file and each "
                        "--set override it (" + "; ".join(f"{n}: {p.summary}" for n, p in sorted(PRESETS.items()))
                        + "; yarnmd config --preset NAME writes it out)")


def add_config(sub) -> None:
    from .config import range_lines

    p = sub.add_parser("config", help="print the complete, commented default config as TOML",
                       formatter_class=argparse.RawDescriptionHelpFormatter,
                       epilog="the range of every numeric key, in its unit (\"0 or\": 0, off or automatic, is allowed "
                              "too; a refusal gives the reason, and so does yarnmd/ranges.py); a config of "
                              "in-range values is refused too when its run would have over 2^31 - 1 beads or "
                              "take over a year of LAMMPS on one rank:\n  " + "\n  ".join(range_lines()))
    _add_config_args(p)
    p.set_defaults(func=run_config)


def run_config(args) -> int:
    from .config import load_config
    from .sizes import check_sane

    cfg = load_config(args.config, args.overrides, preset=args.preset)
    check_sane(cfg)  # a config of in-range values whose run would be absurd is refused here too
    if args.preset:
        from .presets import PRESETS

        preset = PRESETS[args.preset]
        print(f"# preset {preset.name}: {preset.summary}; it sets (yarnmd/presets.py):")
        for value, reason in preset.values:
            print(f"#   {value}: {reason}")
    print(cfg.to_toml(), end="")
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

    cfg = load_config(args.config, args.overrides, preset=args.preset)
    _say_size(cfg)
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
    if cfg.yarn.staple:
        print(f"  staple yarn: {g['fibres_per_section']} fibres per section, fibre length Lf = L, "
              f"extent {g['extent_m'] * 1e3:.4g} mm")
        predicted = f"eq. 7b predicts T_M/(N t_0) = A(H) = {model.amplification_staple(h):.3g}"
    else:
        predicted = f"eq. 2 predicts T_M/T_0 = {model.amplification_eq2(h):.3g}"
    print(f"  nominal twist {cfg.protocol.twist_turns:g} turns: gamma = "
          f"{model.twist_rate(theta, cfg.yarn.radius, cfg.yarn.yarn_length):.3g}, H = {h:.3g} "
          f"(mu = 1.13 mu_m), {predicted}")
    return 0


def add_run(sub) -> None:
    p = sub.add_parser("run", help="stretch, twist and separate a yarn; builds it first from a config")
    p.add_argument("target", nargs="?", metavar="CONFIG|DIR",
                   help="a build folder to run or resume, or a TOML config to build first (default: the "
                        "embedded small yarn)")
    p.add_argument("--set", dest="overrides", action="append", default=[], metavar="SECTION.KEY=VALUE",
                   help="override one config field when building (repeatable)")
    _add_preset_arg(p)
    p.add_argument("-o", "--output", metavar="DIR", help="build folder when building (default: yarn-<config hash>)")
    p.add_argument("--np", type=int, default=None, metavar="N",
                   help="MPI ranks, through the mpich wheel's mpiexec (default: numerics.mpi_ranks)")
    p.add_argument("--quiet", action="store_true",
                   help="no progress: a bar on a terminal, else a line per stage and about one a minute")
    p.set_defaults(func=run_run)


def run_run(args) -> int:
    from .build import CONFIG_FILE, build
    from .config import load_config
    from .ranges import RANGES
    from .simulation import is_root, run

    ranks_range = RANGES["numerics.mpi_ranks"]
    if args.np is not None and args.np not in ranks_range:  # before anything is built
        print(f"yarnmd: run: --np = {args.np}: must be {ranks_range.phrase('MPI ranks')}; {ranks_range.reason}",
              file=sys.stderr)
        return 2
    target = Path(args.target) if args.target else None
    if target is not None and target.is_dir():
        if args.overrides or args.preset:
            option = "--set" if args.overrides else "--preset"
            print(f"yarnmd: run: {option} applies when building from a config, not to an existing folder",
                  file=sys.stderr)
            return 2
        if not (target / CONFIG_FILE).exists():
            print(f"yarnmd: run: {str(target)!r} is not a build folder (no {CONFIG_FILE})", file=sys.stderr)
            return 2
        directory = target
        cfg = load_config(directory / CONFIG_FILE)
        if "YARNMD_LOCK_HELD" not in os.environ:  # said once by the launching process, not by every MPI rank
            _say_size(cfg)
    else:
        cfg = load_config(target, args.overrides, preset=args.preset)
        existing = _existing_run_folder(cfg, args.output)
        if existing:
            print(f"yarnmd: run: {existing}", file=sys.stderr)
            return 2
        _say_size(cfg)
        directory = build(cfg, args.output).directory
        print(f"built {directory}/")
    ranks = args.np if args.np is not None else cfg.numerics.mpi_ranks
    r = run(directory, quiet=args.quiet, ranks=ranks)
    if not is_root():
        return 0
    from .analysis import shown_twist

    r = shown_twist(r)  # an untwisted yarn's theta, gamma and H are shown as 0, not as roundoff
    print(f"{directory}/result.json: T_M/T_0 = {r['T_M_over_T0']:.4g} (ln = {r['ln_T_M_over_T0']:.3f})")
    print(f"  measured theta = {r['theta']:.4g} rad = {r['theta_turns']:.3g} turns "
          f"(nominal {r['theta_nominal'] / (2 * math.pi):.3g}, spread {r['theta_spread']:.2g} rad), "
          f"R = {r['R'] * 1e3:.4g} mm, gamma = {r['gamma']:.3g}")
    if r.get("fibres") == "staple":
        predicted = f"eq. 7b predicts T_M/(N t_0) = A(H) = {r['eq7b_T_M_over_T0']:.4g}"
    else:
        predicted = f"eq. 2 predicts T_M/T_0 = {r['eq2_T_M_over_T0']:.4g}, eq. 6b {r['eq6b_T_M_over_T0']:.4g}"
    print(f"  H = {r['H']:.3g} (mu = 1.13 mu_m; {r['H_mu_m']:.3g} with mu_m): {predicted}")
    staple = r.get("fibres") == "staple"
    law = r.get("eq7b_T_M_over_T0" if staple else "eq2_T_M_over_T0")
    if law and law > 1 and r["T_M_over_T0"] > 0:
        line = f"  ln(T_M/T_0) is {r['ln_T_M_over_T0'] / math.log(law):.0%} of {'eq. 7b' if staple else 'eq. 2'}'s"
        if r.get("theta_at_t_M") and r["theta"] > 0:
            line += f"; the twist at t_M is {r['theta_at_t_M'] / r['theta']:.0%} of the twist after the twist stage"
        print(line)
        if not staple and r["ln_T_M_over_T0"] > 1.15 * math.log(law):
            print("  (with the twist held, yarnmd's bead yarns amplify more than eq. 2; why is not settled: "
                  "docs/results.md, \"Where it disagrees with the paper\")")
    strain = r.get("fibre_strain_at_t_M")
    if strain is not None and strain > STRETCHED_FIBRES:
        print(f"  note: at t_M the pulled fibre ends are strained by {strain:.0%} (protocol.prestrain = "
              f"{r['config']['protocol']['prestrain']:g} times t_M/t_0): the paper's fibres are "
              f"inextensible, and a stretching yarn loses twist per length; protocol.prestrain=1e-4 (the paper's) "
              f"strains them ten times less at the same t_M/t_0, measured with the holds (--preset paper)")
    cal = r.get("friction_calibration")
    if cal:
        print("  bead-chain friction: " + ", ".join(
            f"mu = {c['friction']:g} acts as {c['effective']:.3g} (peak {c['peak']:.3g})" for c in cal.values()))
    from .config import Config

    cfg = Config.from_dict(r["config"])
    for note in (ramp_prestrain_note(cfg), quick_numerics_note(cfg) if r.get("fibres") != "staple" else None):
        if note:
            print(note)
    return 0


def ramp_prestrain_note(cfg) -> str | None:
    """What ``yarnmd run`` prints after a force run that loaded on a ramp (not the holds) below
    the prestrain its sliding threshold was checked at: the measured comparison with the holds."""
    from .loading import PROBE_AGAINST_HOLDS_AT_1E4, RAMP_CHECKED_PRESTRAIN

    p = cfg.protocol
    if p.separation != "force" or p.loading_schedule == "holds" or p.prestrain >= RAMP_CHECKED_PRESTRAIN:
        return None
    measured = "; ".join(f"{turns:g} turns: ln {probe:.3f} against {holds:.3f}"
                         for turns, (probe, holds) in sorted(PROBE_AGAINST_HOLDS_AT_1E4.items()))
    return (f"  note: protocol.prestrain = {p.prestrain:g} on the '{p.loading_schedule}' schedule, whose sliding "
            f"threshold (sliding_factor x the elastic creep speed) scales with the prestrain: at 1e-4 its t_M is not "
            f"the rate-free one, below it at one twist and above it at the next (N = 20, L/R = 60, mu_m = 0.5, the "
            f"probe at 0.02 per L/c against holds of 40 L/c, {measured}; validation/convergence/prestrain.md). "
            f"Below prestrain {RAMP_CHECKED_PRESTRAIN:g} measure t_M with protocol.loading_schedule = \"holds\" "
            f"(as --preset paper does)")


#: ``yarnmd run`` notes a fibre strain at t_M above this (5 %).
STRETCHED_FIBRES = 0.05


def quick_numerics_note(cfg) -> str | None:
    """What ``yarnmd run`` prints after a run whose numerical choices are not ``paper``'s: the
    one measured comparison of the two; None for a run with the preset's numerics."""
    from .config import parse_override
    from .presets import NUMERICS, PAPER, QUICK_AGAINST_PAPER

    def same(mine, theirs) -> bool:  # 3.333e-4 is the preset's d/3 (1e-3 / 3) as a user writes it
        if isinstance(mine, float) and isinstance(theirs, float):
            return math.isclose(mine, theirs, rel_tol=1e-3)
        return mine == theirs

    differs = []
    for text in PAPER.overrides:
        section, key, value = parse_override(text)
        if f"{section}.{key}" in NUMERICS and not same(getattr(getattr(cfg, section), key), value):
            differs.append(key)
    if not differs:
        return None
    (ln_q, h_q, min_q), (ln_p, h_p, min_p) = QUICK_AGAINST_PAPER["quick"], QUICK_AGAINST_PAPER["paper"]
    return (f"  (numerics other than --preset paper's: {', '.join(differs)}. Measured once, on N = 20, L/R = 60, "
            f"mu_m = 0.5, 2.14 turns: ln {ln_q:.3f} at H = {h_q:.2f} with the quick ones, ln {ln_p:.3f} at "
            f"H = {h_p:.2f} with the preset's, in {min_q:.0f} and {min_p:.0f} min on one rank; validation/convergence)")


def _say_size(cfg) -> None:
    """Refuse (SizeError) a yarn that cannot fit in memory; print the estimate of a large one up front."""
    from .sizes import check_fits, up_front

    line = up_front(cfg, check_fits(cfg))
    if line:
        print(line, file=sys.stderr, flush=True)


def _existing_run_folder(cfg, output) -> str | None:
    """What to say when the folder ``run`` would build into already exists, else None."""
    import shlex

    from .build import CONFIG_FILE, default_build_dir
    from .config import load_config

    directory = Path(output) if output else default_build_dir(cfg)
    if not directory.exists():
        return None
    if directory.is_dir() and not any(directory.iterdir()):
        return None
    resume = f"yarnmd run {shlex.quote(str(directory))}"
    if not (directory / CONFIG_FILE).is_file():
        return f"{str(directory)!r} already exists and is not a build folder; choose another -o DIR"
    try:
        same = load_config(directory / CONFIG_FILE) == cfg
    except YarnmdError:
        same = False
    if same:
        return f"{str(directory)!r} already holds this yarn; to run or resume it: {resume}"
    return (f"{str(directory)!r} already holds another yarn (its own config.toml); to run or resume that one: "
            f"{resume}; for this config choose another -o DIR")


def add_calibrate(sub) -> None:
    p = sub.add_parser("calibrate", help="measure the effective friction of two bead chains sliding past each other")
    _add_config_args(p)
    p.add_argument("--friction", type=float, action="append", metavar="MU",
                   help="Coulomb coefficient to calibrate (repeatable; default: mu_m and twist_friction)")
    p.set_defaults(func=run_calibrate)


def run_calibrate(args) -> int:
    from .calibration import calibrate_friction
    from .config import load_config

    cfg = load_config(args.config, args.overrides, preset=args.preset)
    mus = args.friction or [cfg.material.friction, cfg.protocol.twist_friction]
    print(f"bead spacing l = {cfg.yarn.bead_spacing:g} m, d = {cfg.yarn.fibre_diameter:g} m (l/d = "
          f"{cfg.yarn.bead_spacing / cfg.yarn.fibre_diameter:.3g})")
    print(f"{'mu_m':>8} {'mu_eff':>8} {'error':>8} {'peak':>8} {'bound':>8}")
    for mu in mus:
        c = calibrate_friction(cfg, mu)
        print(f"{mu:8.4g} {c.effective:8.4g} {c.relative_error:8.1%} {c.peak:8.4g} {c.worst_case:8.4g}")
    print("mu_eff: mean friction over a slide; peak: largest instantaneous ratio; "
          "bound: tan(atan mu + asin(l/4a))")
    return 0


def _add_output_args(p, default: str, fits: str, row: str, rest: str) -> None:
    """-o OUT, --json and --no-figures of the verbs that write a table, fits, figures and a report."""
    p.add_argument("-o", "--output", metavar="OUT", default=default,
                   help=f"folder for results.csv, {fits}, figures and report.md (default: {default})")
    p.add_argument("--json", action="store_true",
                   help=f"print one JSON object per {row} instead of the table, one per line (JSON Lines), null for "
                        f"a missing value; stdout carries nothing else ({rest} go to stderr)")
    p.add_argument("--no-figures", action="store_true", help="skip the figures")


def add_analyze(sub) -> None:
    p = sub.add_parser("analyze", help="T_M against H over run folders, the fit to eq. 2, figures and a report")
    p.add_argument("runs", nargs="+", metavar="DIR", help="run folders or glob patterns ('runs/*')")
    _add_output_args(p, "analysis", "fit.json", "run", "the verdict and skipped runs")
    p.set_defaults(func=run_analyze)


def run_analyze(args) -> int:
    from .analysis import Analysis, shown_twist
    from .files import json_line
    from .report import summary_lines, write_analysis

    out = Path(args.output)
    if out.exists() and not out.is_dir():  # before the runs are read, not after
        raise UsageError(f"analyze: -o {str(out)!r} is a file; -o names a folder for results.csv, fit.json, "
                         "figures and report.md")
    a = Analysis(args.runs).compute()
    if not a.rows:  # a mistyped pattern must not overwrite a good analysis
        for line in summary_lines(a):
            print(line, file=sys.stderr)
        print(f"yarnmd: analyze: no run analysed ({len(a.skipped)} skipped); nothing written in {args.output}/",
              file=sys.stderr)
        return 1
    report = write_analysis(a, args.output, figures=not args.no_figures)
    if args.json:
        for record in a.json_records():
            print(json_line(record))
    else:
        cols = ["N", "mu_m", "L_over_R", "theta_turns", "gamma", "H", "T_M_over_T0", "ln_T_M_over_T0", "eq2_ln",
                "eq6b_ln"]
        table = shown_twist(a.table).set_index("run")[cols]
        table.index = [Path(r).name for r in table.index]
        print(table.to_string(float_format=lambda v: f"{v:.4g}"))
    for line in summary_lines(a):
        print(line, file=sys.stderr if args.json else sys.stdout)
    if not args.json:
        print(f"wrote {report} and results.csv in {args.output}/")
    return 0


def add_experiment(sub) -> None:
    p = sub.add_parser("experiment", help="measured traction tests: T_M, T_r, T_0 and the fits of figs. 1d-2c from "
                                          "tester exports listed in a manifest")
    p.add_argument("manifest", metavar="TESTS.toml", help="the manifest: [defaults] and [[series]] with their tests")
    _add_output_args(p, "experiments", "fits.json", "test", "the summary lines")
    p.add_argument("--simulations", action="append", default=[], metavar="DIR",
                   help="a folder written by yarnmd analyze, whose runs join fig. 2(c) as filled symbols "
                        "(repeatable)")
    p.add_argument("--simulate", metavar="TEST",
                   help="also write OUT/simulate_<TEST>.toml: a yarnmd config of the same test (twisted by the "
                        "clamps, pulled at constant grip speed), for yarnmd run")
    p.add_argument("--match", choices=["friction", "hercules"], default="friction",
                   help="with --simulate: keep mu_m (default) or keep H, scaling mu_m by (mu/mu_m) / 1.13")
    p.set_defaults(func=run_experiment)


def run_experiment(args) -> int:
    from .experiments import Experiments
    from .files import json_line
    from .report import experiment_summary_lines, write_experiments

    out = Path(args.output)
    if out.exists() and not out.is_dir():
        raise UsageError(f"experiment: -o {str(out)!r} is a file; -o names a folder for results.csv, fits.json, "
                         "figures and report.md")
    e = Experiments(args.manifest).compute()
    for note in e.notes:  # per file: the columns read, the encoding, a flipped sign
        print(note, file=sys.stderr if args.json else sys.stdout)
    report = write_experiments(e, out, figures=not args.no_figures, simulations=args.simulations)
    if args.json:
        for record in e.json_records():
            print(json_line(record))
    else:
        cols = ["twist_turns", "L_over_R", "T_M", "T_M_error", "T_r", "failure_mode", "T0", "ln_T_M_over_T0",
                "H_paper"]
        print(e.table.set_index(["series", "test"])[cols].to_string(float_format=lambda v: f"{v:.4g}"))
    for line in experiment_summary_lines(e):
        print(line, file=sys.stderr if args.json else sys.stdout)
    if args.simulate:
        from .config import load_config
        from .files import atomic_write_text

        overrides = e.simulation_overrides(args.simulate, match=args.match)
        name = args.simulate.replace("/", "_")
        path = out / f"simulate_{name}.toml"
        atomic_write_text(path, f"# The test {args.simulate!r} of {args.manifest} in yarnmd (match = "
                                f"{args.match}): {' '.join(overrides)}\n" + load_config(overrides=overrides).to_toml())
        print(f"wrote {path}: run it with yarnmd run {path}", file=sys.stderr if args.json else sys.stdout)
    if not args.json:
        print(f"wrote {report} and results.csv in {out}/")
    return 0


def add_curve(sub) -> None:
    p = sub.add_parser("curve", help="write a displacement-mode run's force-displacement curve as a tensile tester "
                                     "exports it, with a manifest for yarnmd experiment")
    p.add_argument("run", metavar="DIR", help="a finished run folder (protocol.separation = 'displacement')")
    p.add_argument("-o", "--output", metavar="FILE", help="the CSV to write (default: DIR/traction_curve.csv)")
    p.set_defaults(func=run_curve)


def run_curve(args) -> int:
    from .experiments import export_run_curve

    curve, manifest = export_run_curve(args.run, args.output)
    print(f"wrote {curve} and {manifest}: yarnmd experiment {manifest}")
    return 0


def make_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="yarnmd", description=__doc__.splitlines()[0])
    parser.add_argument("--version", action="version", version=f"yarnmd {__version__}")
    parser.add_argument("--traceback", action="store_true", help="show the full traceback on errors")
    sub = parser.add_subparsers(dest="verb", required=True,
                                metavar="{config,build,run,analyze,experiment,curve,calibrate}")
    for add in (add_config, add_build, add_run, add_analyze, add_experiment, add_curve, add_calibrate):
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
        for line in str(exc).splitlines() or [""]:  # several bad files: one line each
            print(f"yarnmd: {line}", file=sys.stderr)
        return exc.exit_status
    except OSError as exc:  # a folder that cannot be written, a disk that is full: one line, not a trace
        if args.traceback:
            raise
        print(f"yarnmd: {args.verb}: {os_error_text(exc)}", file=sys.stderr)
        return 1
    except MemoryError:
        if args.traceback:
            raise
        print(f"yarnmd: {args.verb}: out of memory (yarnmd's size estimate was exceeded); choose a smaller yarn",
              file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print("yarnmd: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
