"""The package's layers hold: a stage imports only the floor and the stages below it.

Order (docs/contracts.md, "Layers of the code"): the floor (the top-level modules
and `coralplan.world`) < data < planner < scoring < sim < hardware < report.
Report sits on top and may read every stage; the floor imports no stage. Imports
of the package sit at module top: one inside a function (there only to dodge a
cycle) fails. Lazy imports of heavy third-party libraries (torch, mujoco,
sklearn, ...) are not checked.
"""

from __future__ import annotations

import ast
from dataclasses import dataclass
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[1] / "coralplan"
STAGES = ("data", "planner", "scoring", "sim", "hardware", "report")
FLOOR = 0  # the top-level modules and coralplan.world
# Function-level coralplan imports allowed anyway: {(importer, imported): why}. Keep it empty.
LAZY_ALLOWED: dict[tuple[str, str], str] = {}


@dataclass(frozen=True)
class Import:
    importer: str  # dotted module name
    imported: str  # dotted module name (the submodule where `from pkg import sub` names one)
    line: int
    in_function: bool


def module_name(path: Path) -> str:
    parts = path.relative_to(PACKAGE.parent).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def modules() -> dict[str, Path]:
    return {module_name(p): p for p in sorted(PACKAGE.rglob("*.py"))}


def layer(module: str) -> int:
    """FLOOR for the floor, else 1 + the stage's index in STAGES."""
    parts = module.split(".")
    if len(parts) > 1 and parts[1] in STAGES:
        return 1 + STAGES.index(parts[1])
    return FLOOR


def imports_in(source: str, importer: str, is_package: bool, known: set[str]) -> list[Import]:
    """Every import of a coralplan module in one module's source, and where it sits."""
    found: list[Import] = []

    def resolve(node: ast.ImportFrom) -> str:
        if not node.level:
            return node.module or ""
        base = importer.split(".") if is_package else importer.split(".")[:-1]
        base = base[: len(base) - (node.level - 1)]
        return ".".join([*base, node.module] if node.module else base)

    def visit(node: ast.AST, in_function: bool) -> None:
        for child in ast.iter_child_nodes(node):
            names: list[str] = []
            if isinstance(child, ast.Import):
                names = [alias.name for alias in child.names]
            elif isinstance(child, ast.ImportFrom):
                source_module = resolve(child)
                for alias in child.names:
                    sub = f"{source_module}.{alias.name}"  # `from coralplan.sim import targets`
                    names.append(sub if sub in known else source_module)
            for name in dict.fromkeys(names):
                if name == "coralplan" or name.startswith("coralplan."):
                    found.append(Import(importer, name, child.lineno, in_function))
            function = isinstance(child, ast.FunctionDef | ast.AsyncFunctionDef | ast.Lambda)
            visit(child, in_function or function)

    visit(ast.parse(source), False)
    return found


def all_imports() -> list[Import]:
    mods = modules()
    return [
        imp
        for name, path in mods.items()
        for imp in imports_in(
            path.read_text(encoding="utf-8"), name, path.name == "__init__.py", set(mods)
        )
    ]


def _where(imp: Import) -> str:
    return f"{imp.importer} (line {imp.line}) imports {imp.imported}"


def test_the_scan_sees_every_module_and_its_imports():
    mods = modules()
    assert {"coralplan.tables", "coralplan.world.corals", "coralplan.report.compare"} <= set(mods)
    assert {layer(m) for m in mods} == set(range(len(STAGES) + 1))
    edges = {(i.importer, i.imported) for i in all_imports()}
    assert ("coralplan.report.__main__", "coralplan.report.compare") in edges
    assert ("coralplan.data.generator", "coralplan.world.corals") in edges


def test_no_module_imports_a_higher_stage():
    upward = [
        f"{_where(imp)} (layer {layer(imp.imported)} above {layer(imp.importer)})"
        for imp in all_imports()
        if layer(imp.imported) > layer(imp.importer)
    ]
    assert upward == [], "\n".join(upward)


def test_the_floor_imports_no_stage():
    staged = [
        _where(imp)
        for imp in all_imports()
        if layer(imp.importer) == FLOOR and layer(imp.imported) != FLOOR
    ]
    assert staged == [], "\n".join(staged)


def test_no_coralplan_import_inside_a_function():
    lazy = [
        _where(imp)
        for imp in all_imports()
        if imp.in_function and (imp.importer, imp.imported) not in LAZY_ALLOWED
    ]
    assert lazy == [], "\n".join(lazy)


@pytest.mark.parametrize(
    "source, imported, in_function",
    [
        ("from coralplan.report import compare\n", "coralplan.report.compare", False),
        ("import coralplan.hardware.twin as tw\n", "coralplan.hardware.twin", False),
        ("from ..report.figures import plot\n", "coralplan.report.figures", False),
        ("def f():\n    from coralplan.sim import episode\n", "coralplan.sim.episode", True),
        ("class A:\n    def f(self):\n        from . import rescore\n", "coralplan.scoring.rescore",
         True),
    ],
)  # fmt: skip
def test_the_scan_catches_upward_and_lazy_imports(source, imported, in_function):
    found = imports_in(source, "coralplan.scoring.metrics", False, set(modules()))
    assert [(i.imported, i.in_function) for i in found] == [(imported, in_function)]
