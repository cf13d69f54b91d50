"""The config: defaults, TOML round trip, overrides, and every kind of bad input refused in one line."""

import math
import subprocess
import sys

import pytest

from yarnmd.cli import main
from yarnmd.config import Config, load_config
from yarnmd.errors import ConfigError, ConfigFileError


def test_defaults_describe_a_small_yarn_inside_the_papers_range():
    cfg = Config()
    beads_per_fibre = cfg.yarn.yarn_length / cfg.yarn.bead_spacing + 1
    n_beads = cfg.yarn.n_fibres * beads_per_fibre
    assert 1000 < n_beads < 5000
    assert cfg.yarn.n_fibres >= 20  # inside the paper's range (N = 20, 40, 100)
    assert cfg.yarn.radius == pytest.approx(cfg.yarn.fibre_radius * math.sqrt(20 / 0.8))


def test_printed_config_reads_back_to_the_same_config(tmp_path):
    cfg = load_config(overrides=["yarn.length=0.05", "protocol.separation=displacement"])
    path = tmp_path / "c.toml"
    path.write_text(cfg.to_toml())
    assert load_config(path) == cfg


def test_config_command_prints_every_field_with_a_comment(capsys):
    assert main(["config"]) == 0
    out = capsys.readouterr().out
    for section in ("[yarn]", "[material]", "[protocol]", "[numerics]"):
        assert section in out
    assert "n_fibres = 20" in out and "# number of fibres" in out
    assert "SI" in out


def test_override_sets_a_field_and_keeps_the_rest():
    cfg = load_config(overrides=["yarn.n_fibres=20", "material.friction=1"])
    assert cfg.yarn.n_fibres == 20
    assert cfg.material.friction == 1.0 and isinstance(cfg.material.friction, float)
    assert cfg.protocol == Config().protocol


def test_integer_and_float_spellings_normalise_to_one_config():
    assert load_config(overrides=["material.friction=1"]) == load_config(overrides=["material.friction=1.0"])


BAD = [
    # (override, field named in the message, a word of what is allowed)
    ("yarn.n_fibres=7", "yarn.n_fibres", "even"),
    ("yarn.n_fibres=0", "yarn.n_fibres", "must be in [2, 1e4]; run time"),
    ("yarn.n_fibres=1", "yarn.n_fibres", "must be in [2, 1e4]"),
    ("yarn.n_fibres=10.5", "yarn.n_fibres", "must be an integer in [2, 1e4]"),
    ("yarn.n_fibres=true", "yarn.n_fibres", "integer"),
    ('yarn.fibre_diameter="thick"', "yarn.fibre_diameter", "number"),
    ("yarn.fibre_diameter=nan", "yarn.fibre_diameter", "must be a finite number in [1e-9, 0.1] m"),
    ("yarn.fibre_diameter=inf", "yarn.fibre_diameter", "finite"),
    ("yarn.fibre_diameter=-1e-3", "yarn.fibre_diameter", "must be in [1e-9, 0.1] m; physical"),
    ("yarn.length=0", "yarn.length", "must be in [1e-9, 1e4] m"),
    ("yarn.length_over_radius=-5", "yarn.length_over_radius", "must be in [1, 1e5]"),
    ("yarn.packing_fraction=0", "yarn.packing_fraction", "must be in [0.05, 0.9069]"),
    ("yarn.packing_fraction=0.95", "yarn.packing_fraction", "must be in [0.05, 0.9069]"),
    ("yarn.bead_spacing=1e-3", "yarn.bead_spacing", "smaller than the bead diameter"),
    ("yarn.bead_spacing=2e-3", "yarn.bead_spacing", "smaller than the bead diameter"),
    ("yarn.seed=-1", "yarn.seed", "must be in [0, 1e18]"),
    ("material.friction=-0.1", "material.friction", "must be in [0, 5]"),
    ("numerics.contact_model=hooke", "numerics.contact_model", "'hertz/history', 'granular'"),
    ("protocol.loading_schedule=fast", "protocol.loading_schedule", "'constant', 'probe'"),
    ("protocol.probe_margin=0", "protocol.probe_margin", "must be in (0, 10]"),
    ("material.young_modulus=0", "material.young_modulus", "must be in [1e5, 1e12] Pa"),
    ("material.contact_modulus=-1e9", "material.contact_modulus", "must be in [1e5, 1e12] Pa"),
    ("material.poisson_ratio=0.7", "material.poisson_ratio", "must be in [-0.5, 0.5)"),
    ("material.density=0", "material.density", "must be in [10, 3e4] kg/m^3"),
    ("material.contact_restitution=0", "material.contact_restitution", "must be in (0, 1]"),
    ("protocol.twist_turns=-1", "protocol.twist_turns", "must be in [0, 2e4] turns"),
    ("protocol.twist_turns=10", "protocol.twist_turns", "gamma"),
    ("protocol.separation=pull", "protocol.separation", "'force', 'displacement'"),
    ("protocol.prestrain=0.5", "protocol.prestrain", "must be in [1e-5, 0.1)"),
    ("numerics.mpi_ranks=0", "numerics.mpi_ranks", "must be in [1, 1024]"),
    ("numerics.timestep=-1e-8", "numerics.timestep", "must be 0 or in [1e-16, 1] s"),
    ("numerics.timestep=1e-4", "numerics.timestep", "stability limit"),
    ("protocol.max_tension_ratio=0.5", "protocol.max_tension_ratio", "must be in (1, 1e5]"),
    ("protocol.max_tension_ratio=1", "protocol.max_tension_ratio", "must be in (1, 1e5]"),
    ("numerics.calibrate_friction=1", "numerics.calibrate_friction", "true or false"),
    ("yarn.length=1e-4", "yarn.length", "at least three beads"),
    ("yarn.length=1e-3", "yarn.length", "shorter than the yarn's diameter 2R = 0.005 m: its 2 turns"),
    ("yarn.length_over_radius=1", "yarn.length_over_radius", "shorter than the yarn's diameter"),
    ("yarn.length=0.01", "protocol.twist_turns", "at most 0.637 turns"),  # a yarn longer than wide: the twist
    (".n_fibres=20", "--set", "must look like section.key=value, here yarn.n_fibres=20"),
    ("yarn.=3", "--set", "e.g. yarn.n_fibres=20"),
    ("yarn.n_fibers=10", "yarn.n_fibers", "unknown key"),
    ("yarns.n_fibres=10", "yarns", "unknown section"),
]


@pytest.mark.parametrize("override, field, allowed", BAD, ids=[b[0] for b in BAD])
def test_bad_value_is_refused_naming_field_value_and_what_is_allowed(override, field, allowed):
    with pytest.raises(ConfigError) as err:
        load_config(overrides=[override])
    message = str(err.value)
    assert "\n" not in message
    assert message.startswith(f"config: {field} = ")
    assert allowed in message
    assert err.value.field == field


def test_twist_limit_message_names_gamma_and_the_largest_allowed_twist():
    with pytest.raises(ConfigError, match=r"gamma = R theta / L = [0-9.]+; must be < 1 \(at most [0-9.]+ turns"):
        load_config(overrides=["protocol.twist_turns=7"])


def test_a_timestep_at_the_verlet_limit_of_the_bead_chain_is_refused_and_one_below_it_accepted():
    from yarnmd.beads import BeadModel

    for extra in ([], ["material.bending_stiffness=1e-3"]):  # the bending mode is the stiffer one here
        cfg = load_config(overrides=extra)
        limit = BeadModel.from_config(cfg).timestep / cfg.numerics.timestep_fraction  # sqrt(m / k)
        assert cfg.chain_period == pytest.approx(limit, rel=1e-12)
        assert load_config(overrides=extra + [f"numerics.timestep={0.99 * limit!r}"]).numerics.timestep > 0
        with pytest.raises(ConfigError, match=r"must be < sqrt\(m / k\) = .* s for this yarn, the velocity-Verlet"):
            load_config(overrides=extra + [f"numerics.timestep={limit!r}"])


@pytest.mark.parametrize("ranks", ["0", "-1", "1025", "100000"])
def test_run_with_np_out_of_range_is_refused_before_anything_is_built(in_tmp, capsys, ranks):
    assert main(["run", "-o", "A", "--np", ranks, "--set", "yarn.n_fibres=4"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1
    assert err.startswith(f"yarnmd: run: --np = {ranks}: must be in [1, 1024] MPI ranks; run time: ")
    assert list(in_tmp.iterdir()) == []


def test_unknown_key_in_a_file_is_refused(tmp_path):
    path = tmp_path / "typo.toml"
    path.write_text("[yarn]\nn_fibres = 10\nfibre_diamter = 1e-3\n")
    with pytest.raises(ConfigError, match=r"yarn.fibre_diamter = 0.001: unknown key; allowed keys: .*fibre_diameter"):
        load_config(path)


@pytest.mark.parametrize("text, words", [
    ("[yarn\nn_fibres = 10\n", "not valid TOML"),
    ("yarn = 3\n", "must be a table"),
    ("\xff\xfe", "not UTF-8"),
])
def test_a_file_that_is_not_a_config_is_refused(tmp_path, text, words):
    path = tmp_path / "bad.toml"
    path.write_bytes(text.encode("latin-1"))
    with pytest.raises((ConfigError, ConfigFileError), match=words):
        load_config(path)


def test_a_file_with_a_utf8_byte_order_mark_reads_as_without_it(tmp_path):
    path = tmp_path / "bom.toml"
    path.write_bytes(b"\xef\xbb\xbf[yarn]\nn_fibres = 4\n")
    assert load_config(path) == load_config(overrides=["yarn.n_fibres=4"])


def test_missing_file_is_refused(tmp_path):
    with pytest.raises(ConfigFileError, match="does not exist"):
        load_config(tmp_path / "nope.toml")


def test_unreadable_file_is_refused(tmp_path):
    path = tmp_path / "secret.toml"
    path.write_text("[yarn]\n")
    path.chmod(0)
    if path.stat().st_uid == 0 and sys.platform != "win32":
        # root reads anything; a directory stands in for a file that cannot be read
        path = tmp_path
    with pytest.raises(ConfigFileError, match="cannot be read|is a directory"):
        load_config(path)


@pytest.mark.parametrize("content, field", [
    ("[yarn]\nn_fibre = 10\n", "yarn.n_fibre"),
    ("[yarn\n", "not valid TOML"),
    ("[material]\nfriction = -1\n", "material.friction"),
])
def test_build_with_a_bad_config_exits_2_with_one_line_and_writes_nothing(tmp_path, content, field):
    cfg = tmp_path / "my.toml"
    cfg.write_text(content)
    out = tmp_path / "DIR"
    proc = subprocess.run([sys.executable, "-m", "yarnmd.cli", "build", str(cfg), "-o", str(out)],
                          capture_output=True, text=True)
    assert proc.returncode == 2
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("yarnmd: ") and field in lines[0]
    assert not out.exists()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["my.toml"]


def test_bad_override_syntax_is_refused():
    with pytest.raises(ConfigError, match="section.key=value"):
        load_config(overrides=["n_fibres"])
