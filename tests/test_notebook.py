"""The worked notebook, docs/notebooks/first_yarn.ipynb, runs from top to bottom.

Its code cells run in order as one script, in a fresh Python process in an empty folder
(what "Run all" does in Jupyter, without a kernel to start), and its run must give the
committed run of the same 4-fibre yarn (validation/run_checks/readme_runs/four_fibre_yarn).
"""

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
NOTEBOOK = ROOT / "docs" / "notebooks" / "first_yarn.ipynb"
COMMITTED = ROOT / "validation" / "run_checks" / "readme_runs" / "four_fibre_yarn" / "result.json"


def cells(kind: str) -> list[str]:
    nb = json.loads(NOTEBOOK.read_text())
    assert nb["nbformat"] == 4
    return ["".join(c["source"]) for c in nb["cells"] if c["cell_type"] == kind]


def test_the_notebook_is_committed_without_outputs():
    # outputs would hold run-dependent numbers and images, and make every rerun a diff
    nb = json.loads(NOTEBOOK.read_text())
    for c in nb["cells"]:
        if c["cell_type"] == "code":
            assert c["outputs"] == [] and c["execution_count"] is None


@pytest.mark.lammps
def test_the_worked_notebook_runs_and_gives_the_committed_yarn(tmp_path):
    script = tmp_path / "first_yarn.py"
    script.write_text("\n\n".join(cells("code")) + "\n")
    env = dict(os.environ, MPLBACKEND="Agg")
    done = subprocess.run([sys.executable, str(script)], cwd=tmp_path, env=env, capture_output=True, text=True,
                          timeout=900)
    assert done.returncode == 0, done.stderr[-3000:]
    assert "T_M/T_0 = " in done.stdout
    result = json.loads((tmp_path / "first-yarn" / "result.json").read_text())
    committed = json.loads(COMMITTED.read_text())
    assert result["status"] == "done"
    # the same config, one rank: LAMMPS takes the same steps, so the numbers agree to all digits
    assert result["config_hash"] == committed["config_hash"]
    for key in ("theta", "R", "t_M", "T_M_over_T0"):
        assert result[key] == committed[key], key
