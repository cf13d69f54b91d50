"""benchmarks/holds_tolerance.py: the replay of a committed holds run at a wider bracket.

The holds of validation/convergence's N = 20, d/2, prestrain 1e-4, 2.14-turn point (ln t, and
the ln t each was loaded from; the run ended at [1.6875, 1.7375] at tolerance 0.05): at 0.1 the
replay stops three holds earlier; at 0.2 the bracket is first narrow enough on a slide loaded
from further below, where a wider run would have made a hold the committed one did not.
"""

import importlib.util
from pathlib import Path

import pytest

SCRIPT = Path(__file__).resolve().parents[1] / "benchmarks" / "holds_tolerance.py"

HOLDS = [(0.25, 0.0, "rests"), (0.75, 0.25, "rests"), (1.75, 0.75, "slides"), (1.25, 0.75, "rests"),
         (1.5, 1.25, "rests"), (1.625, 1.5, "rests"), (1.6875, 1.625, "slides"), (1.65625, 1.625, "rests"),
         (1.6875, 1.65625, "rests"), (1.7375, 1.6875, "slides")]


@pytest.fixture(scope="module")
def replay():
    spec = importlib.util.spec_from_file_location("holds_tolerance", SCRIPT)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module.replay


def _holds():
    return [{"ln_t": t, "from_ln_t": f, "outcome": o, "transits": 40.0} for t, f, o in HOLDS]


def test_a_wider_bracket_stops_at_the_first_narrow_enough_slide_loaded_from_the_largest_rest(replay):
    got = replay(_holds(), 0.1)
    assert (got["lo"], got["hi"], got["ln"]) == (1.625, 1.6875, pytest.approx(1.65625)) and got["transits"] == 280.0


def test_a_slide_loaded_from_further_below_gives_no_replay(replay):
    assert replay(_holds(), 0.2) is None
