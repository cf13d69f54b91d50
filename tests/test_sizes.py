"""Sizes before building: beads, memory, run time; what cannot fit is refused in one line (issue 13, item 5)."""

import pytest

from yarnmd import sizes
from yarnmd.build import build
from yarnmd.cli import main
from yarnmd.config import load_config
from yarnmd.sizes import BYTES_PER_BEAD, check_fits, check_sane, count_beads, estimate


@pytest.mark.parametrize("overrides", [["yarn.n_fibres=1000", "yarn.length_over_radius=60"],
                                       ["yarn.length_over_radius=1e4"]])
def test_a_yarn_too_big_for_this_machine_is_refused_in_one_line_before_anything_is_written(in_tmp, capsys,
                                                                                          monkeypatch, overrides):
    # a machine of 1 GiB: both yarns are in range and take days, not years (check_sane passes)
    monkeypatch.setattr(sizes, "memory_total", lambda meminfo="/proc/meminfo": 2 ** 30)
    need = check_sane(load_config(overrides=overrides))
    assert need.memory_bytes > 2 ** 30
    sets = [a for o in overrides for a in ("--set", o)]
    assert main(["build", "-o", "big", *sets]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("yarnmd: config: yarn.n_fibres = ") and "Traceback" not in err
    assert f"{need.beads:,} beads need about " in err and "this machine has 1 GiB (MemTotal)" in err
    assert list(in_tmp.iterdir()) == []
    assert main(["run", "-o", "big", *sets]) == 2  # run builds first: the same refusal
    assert "beads need about" in capsys.readouterr().err


def test_the_check_reads_memtotal_and_without_it_checks_nothing(tmp_path):
    cfg = load_config(overrides=["yarn.n_fibres=4", "yarn.length=0.02"])
    small = tmp_path / "meminfo"
    small.write_text("MemTotal:        1 kB\nMemFree:        1 kB\n")
    with pytest.raises(Exception, match=r"need about .* this machine has 1 KiB \(MemTotal\)"):
        check_fits(cfg, meminfo=str(small))
    assert check_fits(cfg, meminfo=str(tmp_path / "none")).beads == count_beads(cfg)


def test_the_bead_count_is_the_built_one_and_memory_scales_with_it(tmp_path):
    for overrides in (["yarn.n_fibres=4", "yarn.length=0.02"], ["yarn.n_fibres=6", "yarn.length_over_radius=33"],
                      ["yarn.n_fibres=4", "yarn.length=0.02", "yarn.fibres=staple",
                                                                                           "protocol.separation=displacement"]):
        cfg = load_config(overrides=overrides)
        b = build(cfg, tmp_path / str(len(list(tmp_path.iterdir()))))
        assert count_beads(cfg) == b.geometry.n_beads
        assert estimate(cfg).memory_bytes >= BYTES_PER_BEAD * b.geometry.n_beads


def test_a_large_run_says_up_front_how_long_it_will_take(in_tmp, capsys):
    # L/R = 4000: days of LAMMPS; only the estimate is wanted here, so the build is into a folder
    # that is taken (refused after the estimate is printed)
    (in_tmp / "taken").mkdir()
    (in_tmp / "taken" / "x").write_text("x")
    assert main(["build", "-o", "taken", "--set", "yarn.length_over_radius=4000"]) == 1
    err = capsys.readouterr().err.splitlines()
    assert err[0].startswith("estimate: ") and " beads, about " in err[0] and "of LAMMPS on one rank" in err[0]
    assert err[1].startswith("yarnmd: build: 'taken' already exists")
    # a small yarn is built without it
    assert main(["build", "-o", "small", "--set", "yarn.n_fibres=4", "--set", "yarn.length=0.02"]) == 0
    assert "estimate:" not in capsys.readouterr().err
