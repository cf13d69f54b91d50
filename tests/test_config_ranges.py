"""Every numeric config key has a range (issue 24, points 2 and 4): absurd values are refused
in one line naming the key, the value, the range and the unit, with nothing written and no
traceback; in-range values that make an absurd run are refused by their estimate; and every
config the project has run still validates."""

import math
import subprocess
from dataclasses import fields
from pathlib import Path

import pytest

from yarnmd.cli import main
from yarnmd.config import SECTIONS, Config, load_config
from yarnmd.errors import ConfigError
from yarnmd.ranges import RANGES, Range
from yarnmd.sizes import MAX_BEADS, MAX_RUN_SECONDS, SizeError, check_sane, estimate
from yarnmd.sweep import load_sweep

REPO = Path(__file__).resolve().parents[1]


def _numeric_fields():
    """(section.key, unit, kind) of every int or float field of the config."""
    out = []
    for name, cls in SECTIONS.items():
        for f in fields(cls):
            kind = f.metadata["kind"] or type(f.default)
            if kind in (int, float):
                out.append((f"{name}.{f.name}", f.metadata["unit"], kind))
    return out


NUMERIC = _numeric_fields()


def test_every_numeric_key_has_a_range_that_holds_its_default_and_passes_its_own_check():
    assert {key for key, _, _ in NUMERIC} == set(RANGES)
    for key, _, _ in NUMERIC:
        section, name = key.split(".")
        f = next(f for f in fields(SECTIONS[section]) if f.name == name)
        r = RANGES[key]
        assert r.reason.split(":")[0] in ("physical", "numerical", "run time", "disk"), key
        assert math.isfinite(r.low) and math.isfinite(r.high) and r.low < r.high, key
        if f.default is not None:
            assert f.default in r, key
        check = f.metadata["check"]
        for bound, is_open in ((r.low, r.low_open), (r.high, r.high_open)):
            if not is_open and check is not None and key != "yarn.n_fibres":  # N is also even
                assert check(bound) is None, (key, bound)


def test_range_text_reads_as_interval_notation():
    assert Range(0.05, 0.9069, "physical: x").text() == "[0.05, 0.9069]"
    assert Range(1, 1e5, "physical: x", low_open=True).text() == "(1, 1e5]"
    assert Range(-0.5, 0.5, "physical: x", high_open=True).phrase("Pa") == "in [-0.5, 0.5) Pa"
    assert Range(0.1, 1e4, "disk: x", zero=True).phrase("L/c") == "0 or in [0.1, 1e4] L/c"
    r = Range(1e-4, 10, "physical: x", low_open=True)
    assert 1e-4 not in r and 2e-4 in r and 10 in r and 10.5 not in r and 0 not in r


# The values issue 24 found running to "done", tracing back or hanging, each with the range
# and unit its refusal must name.
ISSUE_24 = [
    ("material.contact_modulus=1e-300", "must be in [1e5, 1e12] Pa; physical: "),
    ("protocol.twist_ramp_time=1e308", "must be in [0, 1e4] L/c; run time: "),
    ("protocol.sliding_factor=1e-300", "must be in [1, 1000]; numerical: "),
    ("yarn.bead_spacing=1e-300", "must be in [1e-10, 0.1] m; physical: "),
    ("yarn.fibre_diameter=1e308", "must be in [1e-9, 0.1] m; physical: "),
    ("yarn.length_over_radius=1e308", "must be in [1, 1e5]; physical: "),
    ("yarn.length=1e308", "must be in [1e-9, 1e4] m; physical: "),
    ("numerics.chunk_time=1e308", "must be in [0.05, 5] L/c; run time: "),
    ("numerics.chunk_time=1e-300", "must be in [0.05, 5] L/c; run time: "),
    ("numerics.dump_interval=1e308", "must be 0 or in [0.1, 1e4] L/c; disk: "),
    ("protocol.stretch_time=1e308", "must be in [1, 1e4] L/c; physical: "),
    ("protocol.twist_time=1e308", "must be in [1, 1e4] L/c; physical: "),
    ("protocol.settle_time=1e308", "must be in [0, 1e4] L/c; run time: "),
    ("numerics.mpi_ranks=100000", "must be in [1, 1024]; run time: "),
    ("numerics.omp_threads=100000", "must be in [1, 256]; run time: "),
]


@pytest.mark.parametrize("override, allowed", ISSUE_24, ids=[o for o, _ in ISSUE_24])
@pytest.mark.parametrize("verb", ["config", "build", "run"])
def test_the_values_of_issue_24_are_refused_in_one_line_naming_the_range_and_nothing_is_written(
        in_tmp, capsys, override, allowed, verb):
    key, value = override.split("=")
    args = [verb, "--set", override] + ([] if verb == "config" else ["-o", "out"])
    assert main(args) == 2
    out, err = capsys.readouterr()
    assert out == ""
    assert err.count("\n") == 1 and "Traceback" not in err
    assert err.startswith(f"yarnmd: config: {key} = {float(value)!r}: {allowed}") or \
        err.startswith(f"yarnmd: config: {key} = {value}: {allowed}")
    assert list(in_tmp.iterdir()) == []


EXTREMES = ["0", "-1", "1e-300", "-1e-300", "1e308", "-1e308", "nan", "inf", "-inf"]
INT_EXTREMES = ["9223372036854775807", "-9223372036854775808"]


@pytest.mark.parametrize("key, unit, kind", NUMERIC, ids=[k for k, _, _ in NUMERIC])
def test_every_numeric_key_refuses_extreme_values_in_one_line_or_builds(in_tmp, capsys, key, unit, kind):
    """0, -1, +-1e-300, +-1e308, nan and +-inf (and the TOML integer limits for integers): each
    is refused in one line naming the key and its range, with nothing written, or builds."""
    for value in EXTREMES + (INT_EXTREMES if kind is int else []):
        setting = f"{key}={value}"
        code = main(["config", "--set", setting])
        out, err = capsys.readouterr()
        assert code in (0, 2), setting
        if code == 2:
            assert err.count("\n") == 1 and err.startswith("yarnmd: config: ") and f"{key} = " in err, (setting, err)
            assert ": must " in err, (setting, err)  # its range, or a check across keys
            if "must be in" in err or "must be 0 or in" in err or "number in" in err or "integer in" in err:
                assert RANGES[key].phrase(unit) in err, (setting, err)
        folder = in_tmp / "out"
        built = main(["build", "-o", str(folder), "--set", setting])
        capsys.readouterr()
        assert built == code, setting  # build refuses what config refuses, and builds what it accepts
        if code == 2:
            assert not folder.exists(), setting
        else:
            assert float(value) in RANGES[key], setting  # what is accepted lies in the key's range
            e = estimate(load_config(folder / "config.toml"))
            assert e.beads > 0 and math.isfinite(e.run_seconds), setting
            subprocess.run(["rm", "-rf", str(folder)], check=True)


def test_a_nan_in_a_config_file_is_refused_naming_the_range(tmp_path):
    path = tmp_path / "c.toml"
    path.write_text("[protocol]\ntwist_turns = nan\n")
    with pytest.raises(ConfigError, match=r"^config: protocol.twist_turns = nan: must be a finite number in "
                                          r"\[0, 2e4\] turns$"):
        load_config(path)


@pytest.mark.parametrize("overrides, words", [
    # more beads than LAMMPS's 32-bit atom IDs can number, though each value is in range
    (["yarn.n_fibres=10000", "yarn.length_over_radius=1e4"],
     r"^config: yarn.n_fibres = 10000, L/R = 1e\+04, yarn.bead_spacing = 0.0005: 11,180,340,000 beads, more than "
     r"the 2,147,483,647 LAMMPS can number"),
    # ten million beads at a slow rate: years
    (["yarn.length_over_radius=1e5", "protocol.loading_rate=1e-4"],
     r"^config: yarn.n_fibres = 20, L/R = 1e\+05, yarn.bead_spacing = 0.0005: 10,000,020 beads for .* L/c "
     r"\(protocol.stretch_time, twist_time and settle_time, and the separation at protocol.loading_rate = "
     r"0.0001\) at numerics.timestep_fraction = 0.3: .* steps, about [0-9.]+ years of LAMMPS on one rank, more "
     r"than the 1 year yarnmd starts"),
    # a tiny timestep on the default yarn
    (["numerics.timestep=1e-15"], r"at numerics.timestep = 1e-15 s: .* steps, about .* years of LAMMPS"),
])
def test_in_range_values_whose_run_is_absurd_are_refused_by_the_estimate_before_anything_is_written(
        in_tmp, capsys, overrides, words):
    cfg = load_config(overrides=overrides)  # every value is in range
    with pytest.raises(SizeError, match=words):
        check_sane(cfg)
    sets = [a for o in overrides for a in ("--set", o)]
    for verb in (["config"], ["build", "-o", "out"], ["run", "-o", "out"]):
        assert main(verb + sets) == 2
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and err.startswith("yarnmd: config: ")
    assert list(in_tmp.iterdir()) == []


@pytest.mark.parametrize("overrides, field, words", [
    (["yarn.bead_spacing=4e-5"], "yarn.bead_spacing", "must be >= 0.05 yarn.fibre_diameter = 5e-05 m (run time"),
    (["material.contact_modulus=9e6"], "material.contact_modulus",
     "must be >= 10 protocol.prestrain material.young_modulus = 1e+07 Pa: softer beads sink"),
    (["protocol.twist_ramp_time=21"], "protocol.twist_ramp_time", "must be <= protocol.twist_time = 20 L/c"),
    (["protocol.probe_max_strain=1e-3"], "protocol.probe_max_strain", "must exceed protocol.prestrain = 0.001"),
    (["protocol.free_end_tension=2", "protocol.twist_hold=shear"], "protocol.free_end_tension",
     "must be 1 unless protocol.separation = 'force' and protocol.twist_hold is not 'shear'"),
    (["protocol.free_end_tension=2", "protocol.separation=displacement"], "protocol.free_end_tension",
     "must be 1 unless protocol.separation = 'force'"),
])
def test_combinations_of_in_range_values_that_no_run_can_have_are_refused_naming_the_key(overrides, field, words):
    with pytest.raises(ConfigError) as err:
        load_config(overrides=overrides)
    assert err.value.field == field and words in str(err.value) and "\n" not in str(err.value)


def test_the_bounds_of_the_cross_checks_are_allowed():
    load_config(overrides=["yarn.bead_spacing=5e-5", "material.contact_modulus=1e7", "protocol.twist_ramp_time=20",
                           "protocol.probe_max_strain=1.1e-3"])


def test_the_printed_config_and_the_help_give_every_numeric_keys_range(capsys):
    assert main(["config"]) == 0
    out = capsys.readouterr().out
    lines = {line.split("=")[0].strip("# ").strip(): line for line in out.splitlines() if "=" in line}
    for key, _, _ in NUMERIC:
        section, name = key.split(".")
        assert f"; range {RANGES[key].text()}" in lines[name], key
    with pytest.raises(SystemExit):
        main(["config", "--help"])
    help_text = capsys.readouterr().out
    for key, unit, _ in NUMERIC:
        assert f"{key:<32} {RANGES[key].text()}{' ' + unit if unit else ''}\n" in help_text, key


def _committed_configs():
    """Every config.toml committed under validation/ and every point of every committed sweep
    file (validation/, workflows/), by a name that says where it comes from."""
    try:
        listed = subprocess.run(["git", "ls-files", "validation/**/config.toml", "*sweep*.toml"], cwd=REPO,
                                capture_output=True, text=True, check=True).stdout.split()
    except (OSError, subprocess.CalledProcessError):
        pytest.skip("not a git checkout: the committed configs cannot be listed")
    configs = {"default": Config()}
    for path in listed:
        if path.endswith("config.toml"):
            configs[path] = load_config(REPO / path)
        else:
            for point in load_sweep(REPO / path).points():
                configs[f"{path}: {point.name}"] = point.config
    return configs


def test_every_committed_config_and_sweep_point_still_validates_and_is_a_sane_run():
    configs = _committed_configs()
    assert sum(name.endswith("config.toml") for name in configs) >= 300
    assert any(name.startswith("workflows/") for name in configs)
    longest = max(estimate(cfg).run_seconds for cfg in configs.values())
    most = max(estimate(cfg).beads for cfg in configs.values())
    for cfg in configs.values():
        check_sane(cfg)
    # the project's largest runs sit far inside the limits: 100,700 beads and 9.0 h on one rank
    # (estimated), the N = 100 point at 3.4 turns of sweep_fig2c_preset.toml
    assert most == 100700 and most < MAX_BEADS / 1e4
    assert 8.5 * 3600 < longest < 9.5 * 3600 and longest < MAX_RUN_SECONDS / 900  # a year: 977 times it
