"""The import graph of yarnmd, read from the source (ast): no circle, no private name taken
from another module, and the layers of the house with each arrow that runs back up named.

Every import counts, at module level or inside a function: a lazy import breaks a circle at
run time but not in the design (the last circle, analysis -> report -> experiments ->
analysis, was made of lazy imports).
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[1] / "yarnmd"

#: The floors, bottom first: a module imports from its own floor or below, except for the
#: arrows in UPWARD. A new module goes on a floor here.
LAYERS = {
    0: ["errors", "files", "versions", "presets"],
    1: ["config", "ranges", "model", "fits"],
    2: ["geometry", "beads", "measure", "tension", "curves", "sizes", "twist_hold", "run_output", "manifest",
        "peaks", "testers"],
    3: ["analysis", "experiments", "lammps_data", "lammps_input", "engine", "plots", "confinement"],
    4: ["report", "build", "calibration", "checkpoint", "stages", "loading", "separation", "run_folder", "mpi", "progress",
        "campaign"],
    5: ["simulation"],
    6: ["sweep"],
    7: ["cli", "__init__"],
}

#: Imports that run up a floor, each with its reason.
UPWARD = {
    # __version__ lives in the package's __init__, the top floor, which imports the API.
    ("lammps_input", "__init__"): "writes yarnmd's version into in.yarn",
    ("versions", "__init__"): "reports yarnmd's own version",
    ("experiments", "__init__"): "writes yarnmd's version into an exported curve's header",
    # config_hash, the hash build writes into a folder, lives with build, above the analyses
    ("analysis", "build"): "checks that result.json is of the folder's config.toml (config_hash)",
}


def floor(module: str) -> int:
    for level, names in LAYERS.items():
        if module in names:
            return level
    raise KeyError(module)


def imports(path: Path) -> list[tuple[str, list[str], int]]:
    """(imported yarnmd module, names taken from it, line) for each import in ``path``."""
    tree = ast.parse(path.read_text(), filename=str(path))
    found = []
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom):
            if node.level == 1:  # from .x import a, b   or   from . import x
                if node.module:
                    found.append((node.module.split(".")[0], [a.name for a in node.names], node.lineno))
                else:
                    for a in node.names:
                        target = a.name if (PACKAGE / f"{a.name}.py").exists() else "__init__"
                        found.append((target, [] if target == a.name else [a.name], node.lineno))
            elif node.level == 0 and node.module and node.module.split(".")[0] == "yarnmd":
                parts = node.module.split(".")
                found.append((parts[1] if len(parts) > 1 else "__init__", [a.name for a in node.names],
                              node.lineno))
        elif isinstance(node, ast.Import):
            for a in node.names:
                parts = a.name.split(".")
                if parts[0] == "yarnmd" and len(parts) > 1:
                    found.append((parts[1], [], node.lineno))
    return found


def graph() -> dict[str, list[tuple[str, list[str], int]]]:
    return {p.stem: imports(p) for p in sorted(PACKAGE.glob("*.py"))}


def test_no_import_circle():
    edges = {m: sorted({t for t, _, _ in imps if t != m}) for m, imps in graph().items()}
    # the package's __init__ imports the API to re-export it; modules importing __version__
    # from it are not a circle in the design (it is set before those imports run)
    for m in edges:
        if m != "__init__":
            edges[m] = [t for t in edges[m] if t != "__init__"]
    state, stack, circles = {}, [], []

    def visit(m):
        state[m] = "open"
        stack.append(m)
        for t in edges.get(m, []):
            if state.get(t) == "open":
                circles.append(" -> ".join(stack[stack.index(t):] + [t]))
            elif t not in state:
                visit(t)
        stack.pop()
        state[m] = "done"

    for m in edges:
        if m not in state:
            visit(m)
    assert not circles, "import circles: " + "; ".join(circles)


def test_no_private_name_crosses_modules():
    crossing = [f"yarnmd/{m}.py:{line} imports {name} from {t}"
                for m, imps in graph().items() for t, names, line in imps if t != m
                for name in names if name.startswith("_") and not name.startswith("__")]
    assert not crossing, "; ".join(crossing)


def test_every_module_has_a_floor():
    missing = [m for m in graph() if not any(m in names for names in LAYERS.values())]
    assert not missing, f"add {missing} to LAYERS in tests/test_imports.py"


def test_arrows_up_a_floor_are_the_named_ones():
    up = {(m, t) for m, imps in graph().items() for t, _, _ in imps
          if t != m and t in sum(LAYERS.values(), []) and m in sum(LAYERS.values(), []) and floor(t) > floor(m)}
    assert up == set(UPWARD), (f"not named in UPWARD: {sorted(up - set(UPWARD))}; "
                               f"named but gone: {sorted(set(UPWARD) - up)}")


@pytest.mark.parametrize("module", ["analysis", "experiments"])
def test_the_analyses_do_not_import_the_report(module):
    """report.py depends on the analyses (it writes them), not the other way round."""
    assert "report" not in {t for t, _, _ in graph()[module]}
