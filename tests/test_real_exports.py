"""The peak rules on two real tester exports (issue 26, point 7): the bias of T_M against
the largest sample, measured on a sharp, noisy peak (a Deben Microtest stage) and on a
smooth one (an Instron 8852 frame). The files, where they come from, their licences and
what was kept of them: tests/fixtures/real_exports/README.md. The numbers are quoted in
docs/experiments.md, *The peak rules and their bias*."""

from pathlib import Path

import pytest

from yarnmd.curves import read_curve
from yarnmd.peaks import find_peak

FIXTURES = Path(__file__).resolve().parent / "fixtures" / "real_exports"

#: file: (read_curve arguments, the columns and units read, rows, failure mode,
#: {rule: bias of T_M against the largest sample, in %, to the digits measured})
REAL = {
    "deben_microtest_FRTEST_007.MTR": (
        {"displacement": "Elongation", "force": "Force", "displacement_unit": "mm", "force_unit": "N"},
        ("Elongation", "Force"), ("mm", "N"), 1593, "breaking",
        {"parabola": -2.90, "running_mean": -2.34, "max": 0.00}),
    "instron_8852_AWA_3_03_Rz.csv": (
        {"displacement": "Maschine", "force": "Kraft"},
        ("Maschine [mm]", "Kraft [kN]"), ("mm", "kN"), 712, "sliding",
        {"parabola": -0.04, "running_mean": -0.05, "max": 0.00}),
}


@pytest.mark.parametrize("name", list(REAL))
def test_the_bias_of_each_peak_rule_on_a_real_export(name):
    kwargs, columns, units, rows, mode, bias = REAL[name]
    curve = read_curve(FIXTURES / name, **kwargs)
    assert curve.columns == columns and curve.units == units and len(curve.force) == rows
    largest = float(curve.force.max())
    for rule, expected in bias.items():
        peak = find_peak(curve.displacement, curve.force, peak=rule)
        assert peak.method == rule and peak.failure_mode == mode and not peak.capped_by_rupture
        assert 100 * (peak.T_M / largest - 1) == pytest.approx(expected, abs=0.005), (name, rule)


def test_the_deben_peak_is_noisy_and_the_instron_peak_is_not():
    noise = {}
    for name, (kwargs, *_rest) in REAL.items():
        curve = read_curve(FIXTURES / name, **kwargs)
        noise[name] = find_peak(curve.displacement, curve.force).noise / float(curve.force.max())
    assert 100 * noise["deben_microtest_FRTEST_007.MTR"] == pytest.approx(0.91, abs=0.005)
    assert 100 * noise["instron_8852_AWA_3_03_Rz.csv"] == pytest.approx(0.08, abs=0.005)
