"""The speed-ups of issue 6 do not change the answer (tiny yarns, 360 beads, 1 turn).

Each lever is set against its reference on the same twisted yarn: the gran/hertz/history
contact law against pair granular, the probe loading schedule against a constant rate.
The bound is the issue's: ln(T_M/T_0) within 5 %.
"""

import numpy as np
import pytest

from yarnmd.build import build
from yarnmd.config import load_config
from yarnmd.simulation import run

pytestmark = pytest.mark.lammps

TINY = ["yarn.n_fibres=4", "yarn.length_over_radius=20", "yarn.bead_spacing=2.5e-4", "numerics.dump_interval=0",
        "numerics.calibrate_friction=false", "protocol.twist_turns=1"]


def _run(tmp_path, name, *overrides):
    b = build(load_config(overrides=TINY + list(overrides)), tmp_path / name)
    return run(b.directory, quiet=True), b.directory


@pytest.fixture(scope="module")
def pairs(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("speedups")
    reference = ["numerics.contact_model=granular", "protocol.loading_schedule=constant"]
    return {
        "reference": _run(tmp, "reference", *reference)[0],
        **dict(zip(("hertz_history", "hertz_history_dir"), _run(tmp, "hertz_history",
                                                                 "protocol.loading_schedule=constant"))),
        "probe": _run(tmp, "probe", "numerics.contact_model=granular")[0],
    }


def test_the_fast_contact_law_gives_the_same_amplification(pairs):
    ref, fast = pairs["reference"]["ln_T_M_over_T0"], pairs["hertz_history"]["ln_T_M_over_T0"]
    assert ref > 0.3  # a twisted case, not 1 against 1
    assert fast == pytest.approx(ref, rel=0.05)


def test_the_probe_schedule_gives_the_same_amplification_from_a_yarn_at_rest(pairs):
    ref, probe = pairs["reference"], pairs["probe"]
    assert probe["ln_T_M_over_T0"] == pytest.approx(ref["ln_T_M_over_T0"], rel=0.05)
    sep = probe["stages"]["separate"]
    # the probe separated above where the quasi-static loading started, and t_M was found
    # by the quasi-static loading, above its start
    first, last = sep["probes"][0], sep["probes"][-1]
    assert first["rate"] == 0.2 and all(p["rate"] == 0.02 for p in sep["probes"][1:])
    assert sep["quasi_static_start_ln_t"] == last["restart_ln_t"] <= first["ln_t_separated"] - 0.6 + 1e-9
    # the quasi-static loading started only once the yarn restarted from the probe's snapshot
    # was at rest (every fibre slower than the creep speed), never from a moving yarn
    # (going back to t_0 restarts from the twisted yarn itself, which needs no settling)
    final_hold = [s for s in sep["settles"] if s["ln_t"] == sep["quasi_static_start_ln_t"]]
    assert sep["quasi_static_start_ln_t"] == 0 or (final_hold and final_hold[-1]["at_rest"])
    assert all(not s["at_rest"] for s in sep["settles"][:-1])
    assert sep["settles"], "the test yarn should go back to a snapshot above t_0 and hold there"
    # t_M came from the slow loading, more than 0.1 above its start (else it went back again)
    assert probe["ln_T_M_over_T0"] >= sep["quasi_static_start_ln_t"] + 0.1 - 1e-9


def test_the_probe_schedule_invents_no_amplification_without_twist(tmp_path):
    r, _ = _run(tmp_path, "untwisted", "protocol.twist_turns=0")
    assert r["T_M_over_T0"] == pytest.approx(1.0, abs=0.10)


def test_a_probe_that_reaches_max_tension_ratio_goes_back_and_the_slow_loading_decides(pairs, tmp_path):
    # the fast probe detects the separation late (here at ln t = 1.70, where the slow loading
    # gives 0.72): capped at t / t_0 = 3.3 (ln 1.2) it goes back instead of giving up
    ref = pairs["probe"]
    capped, _ = _run(tmp_path, "capped", "numerics.contact_model=granular", "protocol.max_tension_ratio=3.3")
    assert ref["stages"]["separate"]["probes"][0]["ln_t_separated"] > 1.2  # the cap is reached
    assert capped["ln_T_M_over_T0"] == pytest.approx(ref["ln_T_M_over_T0"], rel=0.05)


def test_openmp_threads_give_the_same_amplification(pairs):
    """numerics.omp_threads = 2 (LAMMPS's OPENMP styles) changes only the summation order:
    against the same yarn on one thread, the same ln(T_M/T_0) to all 16 digits (measured)."""
    ref, ref_dir = pairs["hertz_history"], pairs["hertz_history_dir"]
    threaded, folder = _run(ref_dir.parent, "two_threads", "protocol.loading_schedule=constant",
                            "numerics.omp_threads=2")
    assert ref["ln_T_M_over_T0"] > 0.3
    assert threaded["ln_T_M_over_T0"] == pytest.approx(ref["ln_T_M_over_T0"], rel=1e-6)
    assert "pair gran/hertz/history/omp" in (folder / "log.lammps").read_text()


def test_a_probe_capped_by_fibre_strain_goes_back_there_and_the_slow_loading_decides(pairs, tmp_path):
    """protocol.probe_max_strain: the probe goes back once prestrain t / t_0 passes the cap
    (here 2.5e-3, t / t_0 = 2.5, below the uncapped probe's separation at ln t = 1.70)."""
    ref = pairs["probe"]
    capped, _ = _run(tmp_path, "strain_capped", "numerics.contact_model=granular",
                     "protocol.probe_max_strain=2.5e-3")
    first = capped["stages"]["separate"]["probes"][0]
    assert ref["stages"]["separate"]["probes"][0]["ln_t_separated"] > 1.2
    assert np.log(2.5) < first["ln_t_separated"] <= np.log(2.5) + 0.1 + 1e-9
    assert capped["ln_T_M_over_T0"] == pytest.approx(ref["ln_T_M_over_T0"], rel=0.05)


def test_the_neighbour_skin_changes_the_rebuilds_not_the_amplification(pairs):
    """numerics.neighbor_skin moves no force. The tiny yarn's beads move less than half the
    default skin (0.1 d) before it separates, so the default never rebuilds its lists; at
    0.005 d they are rebuilt (counted per chunk in the separation's history), at 0.3 d never.
    ln(T_M/T_0) is the default's to all 16 digits (measured; the bound leaves room for the
    summation order, which a rebuild may change)."""
    import pandas as pd

    ref, ref_dir = pairs["hertz_history"], pairs["hertz_history_dir"]
    builds, ln = {}, {}
    for skin in (0.005, 0.3):
        r, folder = _run(ref_dir.parent, f"skin_{skin:g}", "protocol.loading_schedule=constant",
                         f"numerics.neighbor_skin={skin}")
        assert f"neighbor        {skin * 1e-3:.10g} bin" in (folder / "settings.lmp").read_text()
        builds[skin] = pd.read_csv(folder / "history_separate.csv")["neighbor_builds"].sum()
        ln[skin] = r["ln_T_M_over_T0"]
    assert pd.read_csv(ref_dir / "history_separate.csv")["neighbor_builds"].sum() == 0
    assert builds[0.005] > 10 and builds[0.3] == 0
    assert ln[0.005] == pytest.approx(ref["ln_T_M_over_T0"], rel=1e-6)
    assert ln[0.3] == pytest.approx(ref["ln_T_M_over_T0"], rel=1e-6)


def test_a_chunk_counts_its_own_neighbour_builds_across_a_restart_snapshot(tmp_path):
    """Engine.run's chunk_neighbor_builds: LAMMPS starts its count of builds again at a
    write_restart (the probe writes one every 0.1 in ln t) and at a set-up, so a chunk's
    builds are read around it. Before, they were differences of the running count, and a
    probe chunk after a snapshot got minus the one before (-707, +707, ... at N = 40). A
    hot Lennard-Jones fluid rebuilds every few steps; every chunk, after a snapshot or not,
    counts its own, the same as a chunk without one within a few builds."""
    from yarnmd.engine import Engine

    engine = Engine(tmp_path)
    engine.command("""
        units lj
        atom_style atomic
        lattice fcc 0.8442
        region box block 0 5 0 5 0 5
        create_box 1 box
        create_atoms 1 box
        mass 1 1.0
        velocity all create 3.0 87287
        pair_style lj/cut 2.5
        pair_coeff 1 1 1.0 1.0 2.5
        neighbor 0.3 bin
        neigh_modify every 1 delay 0 check yes
        fix 1 all nve
    """)
    counts = []
    engine.run(200, setup=True)
    counts.append(engine.chunk_neighbor_builds)
    for k in range(4):
        if k % 2 == 0:
            engine.command("write_restart snapshot.restart")
        engine.run(200)
        counts.append(engine.chunk_neighbor_builds)
    engine.close()
    assert min(counts) > 10, counts
    assert max(counts) - min(counts) <= 0.2 * max(counts), counts


def test_a_probe_with_a_lower_sliding_threshold_goes_back_sooner_and_the_slow_loading_decides(pairs, tmp_path):
    """protocol.probe_sliding_factor = 1: the probe's brushes count as separated once half the
    fibres slip faster than the probe's own creep speed, below where the default threshold
    (10x) sees them separate; t_M is still the quasi-static loading's."""
    ref = pairs["probe"]
    early, _ = _run(tmp_path, "probe_factor_1", "numerics.contact_model=granular", "protocol.probe_sliding_factor=1")
    first, ref_first = early["stages"]["separate"]["probes"][0], ref["stages"]["separate"]["probes"][0]
    assert first["rate"] == 0.2
    assert first["ln_t_separated"] < ref_first["ln_t_separated"] - 0.2
    assert first["ln_t_separated"] > ref["ln_T_M_over_T0"]  # still above t_M: it is an upper bound
    # measured: the same ln to 1e-11; the bound is one chunk of the quasi-static loading (0.01 in ln t)
    assert early["ln_T_M_over_T0"] == pytest.approx(ref["ln_T_M_over_T0"], abs=0.01)
    assert early["stages"]["separate"]["steps"] < ref["stages"]["separate"]["steps"]
