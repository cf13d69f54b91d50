import os

import pytest


def pytest_addoption(parser):
    parser.addoption("--run-validation", action="store_true", default=False,
                     help="also run the long physics validation tests (marked 'validation')")


def pytest_collection_modifyitems(config, items):
    if config.getoption("--run-validation"):
        return
    skip = pytest.mark.skip(reason="long validation run; use --run-validation")
    for item in items:
        if "validation" in item.keywords:
            item.add_marker(skip)


@pytest.fixture
def in_tmp(tmp_path, monkeypatch):
    """Run the test inside a fresh temporary folder."""
    monkeypatch.chdir(tmp_path)
    return tmp_path


def write(path, text):
    path.write_text(text)
    return str(path)


os.environ.setdefault("MPLBACKEND", "Agg")
