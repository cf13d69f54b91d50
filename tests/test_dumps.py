"""Dumps are gzipped by default (numerics.compress_dumps), plain on request, and read the same."""

import gzip

import pytest

from yarnmd.analysis import Analysis
from yarnmd.build import build
from yarnmd.config import load_config
from yarnmd.lammps_input import partial_dump_file
from yarnmd.simulation import run

TINY = ["yarn.n_fibres=4", "yarn.length_over_radius=20", "yarn.bead_spacing=2.5e-4", "numerics.dump_interval=2",
        "numerics.calibrate_friction=false", "protocol.twist_turns=1"]
DUMPS = ["stretch.lammpstrj", "twist.lammpstrj", "separate.lammpstrj", "stretch_end.lammpstrj",
         "twist_end.lammpstrj", "separate_end.lammpstrj", "stretch_end_bonds.dump", "twist_end_bonds.dump",
         "separate_end_bonds.dump"]


def test_the_partial_name_keeps_gz_last_so_lammps_still_compresses():
    assert partial_dump_file("twist_end.lammpstrj.gz") == ".twist_end.lammpstrj.partial.gz"
    assert partial_dump_file("twist_end.lammpstrj") == ".twist_end.lammpstrj.partial"


def test_compressed_dumps_are_the_default_and_leave_the_config_hash_alone():
    from yarnmd.build import config_hash

    assert load_config().numerics.compress_dumps is True
    # campaigns run before the key existed keep their hashes (and folder names)
    assert config_hash(load_config(overrides=["numerics.compress_dumps=true"])) == config_hash(load_config())
    assert config_hash(load_config(overrides=["numerics.compress_dumps=false"])) != config_hash(load_config())


@pytest.mark.lammps
def test_a_run_writes_gzipped_dumps_that_analyze_reads_as_the_plain_ones(tmp_path):
    gz = build(load_config(overrides=TINY), tmp_path / "gz").directory
    plain = build(load_config(overrides=TINY + ["numerics.compress_dumps=false"]), tmp_path / "plain").directory
    run(gz, quiet=True)
    run(plain, quiet=True)
    for name in DUMPS:
        assert not (gz / name).exists() and not (plain / (name + ".gz")).exists(), name
        # the same frames, byte for byte, once gunzipped: the engine is deterministic on one rank
        assert gzip.decompress((gz / (name + ".gz")).read_bytes()) == (plain / name).read_bytes(), name
    assert not [p.name for p in gz.iterdir() if ".partial" in p.name]
    # the end frames are what analyze reads: the same numbers from either
    (row,) = Analysis([gz]).compute().json_records()
    (ref,) = Analysis([plain]).compute().json_records()
    for key in ("theta", "R", "H", "T_M_over_T0", "ln_T_M_over_T0", "mu_eq5", "theta_at_t_M"):
        assert row[key] == ref[key], key
    assert row["mu_eq5"] > 0  # the bond dump was read: the tension profiles gave an eq. 5 exponent
