"""The package's layers, read from every module's imports: each imports only from the layers below it."""

import ast
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[1] / "slipplan"
#: The layers, bottom first; a module may import from its own layer and the ones before it.
#: ``app`` (Hydra, files) and ``figures`` (Parquet to plots) are peers: neither imports the other.
LAYERS = {
    "validation": 0,  # the allowed values of every setting
    "registry": 0,  # name -> module registries that import on first use
    "model": 1,
    "simulation": 2,
    "planning": 3,
    "tracking": 4,
    "analysis": 5,
    "app": 6,
    "figures": 6,
}
NUMERICAL_CORE = ("model", "simulation", "planning", "tracking")
FORBIDDEN_IN_CORE = ("hydra", "omegaconf", "pandas", "matplotlib", "pyarrow")
MODULES = sorted(p for p in PACKAGE.rglob("*.py") if p.parent != PACKAGE or p.name != "__init__.py")
ROOT = PACKAGE.parent
#: Small units: the longest module and function there may be, in slipplan/, scripts/ and benchmarks/.
MAX_MODULE_LINES, MAX_FUNCTION_LINES = 300, 60
#: The compiled kernels kept whole; each says why in its docstring.
WHOLE_KERNELS = ("slipplan/model/slip.py::wheel_force", "slipplan/simulation/integrators/bdf.py::_integrate")


def layer_of(module: str) -> str:
    """'slipplan.model.slip' -> 'model'; 'slipplan.validation' -> 'validation'."""
    return module.split(".")[1]


def imported_modules(source: str) -> list[str]:
    """Every module ``source`` imports, anywhere in it (function-level imports included)."""
    names = []
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.Import):
            names += [alias.name for alias in node.names]
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            names.append(node.module)
    return names


def violations(layer: str, source: str) -> list[str]:
    """The imports of a module of ``layer`` that break the layering or, in the core, the library rule."""
    found = []
    for module in imported_modules(source):
        if module.startswith("slipplan.") and layer_of(module) != layer:
            if LAYERS[layer_of(module)] >= LAYERS[layer]:
                found.append(module)
        if layer in NUMERICAL_CORE and module.split(".")[0] in FORBIDDEN_IN_CORE:
            found.append(module)
    return found


def own_layer(path: Path) -> str:
    return path.relative_to(PACKAGE).parts[0].removesuffix(".py")


def test_every_module_is_in_a_layer():
    assert {own_layer(p) for p in MODULES} == set(LAYERS)


@pytest.mark.parametrize("path", MODULES, ids=lambda p: str(p.relative_to(PACKAGE)))
def test_a_module_imports_only_from_its_layer_and_below_and_the_core_knows_no_hydra_pandas_or_plots(path):
    assert violations(own_layer(path), path.read_text()) == []


def test_the_layer_check_finds_an_upward_import_and_a_library_the_core_must_not_use():
    source = "import numpy\nfrom slipplan.model.slip import wheel_force\n"
    source += "def f():\n    from slipplan.planning.planner import plan\n    import pandas as pd\n"
    assert violations("model", source) == ["slipplan.planning.planner", "pandas"]
    assert violations("app", "from slipplan.figures.style import save") == ["slipplan.figures.style"]
    assert violations("analysis", "import pandas\nfrom slipplan.planning import plan") == []


def test_the_public_api_is_importable_from_the_package_and_importing_it_compiles_nothing():
    import subprocess
    import sys

    code = (
        "import sys, slipplan; assert not {'numba', 'scipy', 'pandas'} & set(sys.modules); "
        "from slipplan import plan, PlanningProblem, simulate, SURFACES; "
        "from slipplan.planning.planner import plan as p; assert plan is p and 'ice' in SURFACES"
    )
    assert subprocess.run([sys.executable, "-c", code]).returncode == 0


def long_units(path: Path) -> list[str]:
    """The module (if over MAX_MODULE_LINES) and the functions (over MAX_FUNCTION_LINES) of ``path``."""
    source = path.read_text()
    name = path.relative_to(ROOT).as_posix()
    n_lines = len(source.splitlines())
    found = [f"{name}: {n_lines} lines"] if n_lines > MAX_MODULE_LINES else []
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef):
            length = node.end_lineno - node.lineno + 1
            if length > MAX_FUNCTION_LINES and f"{name}::{node.name}" not in WHOLE_KERNELS:
                found.append(f"{name}::{node.name}: {length} lines")
    return found


def test_no_module_is_longer_than_300_lines_and_no_function_longer_than_60():
    paths = sorted(
        p for folder in ("slipplan", "scripts", "benchmarks") for p in (ROOT / folder).rglob("*.py")
    )
    assert [unit for path in paths for unit in long_units(path)] == []
    for kernel in WHOLE_KERNELS:  # the exceptions still name functions there are
        path, name = kernel.split("::")
        tree = ast.parse((ROOT / path).read_text())
        assert any(isinstance(n, ast.FunctionDef) and n.name == name for n in ast.walk(tree)), kernel
