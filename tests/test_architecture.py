"""The shape of the package: imports go downward only, every module is in a layer, the README shows the tree."""

from __future__ import annotations

import pkgutil
import re
import tomllib
from pathlib import Path

import grimp
import pytest

import tethersim

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = Path(tethersim.__file__).resolve().parent


@pytest.fixture(scope="module")
def graph() -> grimp.ImportGraph:
    """The import graph of tethersim, imports inside functions included."""
    return grimp.build_graph("tethersim", include_external_packages=False)


def _layers() -> list[str]:
    config = tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))
    contracts = [c for c in config["tool"]["importlinter"]["contracts"] if c["type"] == "layers"]
    assert len(contracts) == 1, "expected exactly one import-linter layers contract"
    return [name.strip() for layer in contracts[0]["layers"] for name in layer.split("|")]


def _cycles(graph: grimp.ImportGraph) -> list[list[str]]:
    """Strongly connected components of more than one module (Tarjan, iterative)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    on_stack: set[str] = set()
    stack: list[str] = []
    components: list[list[str]] = []
    counter = 0
    for start in sorted(graph.modules):
        if start in index:
            continue
        work = [(start, iter(sorted(graph.find_modules_directly_imported_by(start))))]
        index[start] = low[start] = counter
        counter += 1
        stack.append(start)
        on_stack.add(start)
        while work:
            node, children = work[-1]
            advanced = False
            for child in children:
                if child not in index:
                    index[child] = low[child] = counter
                    counter += 1
                    stack.append(child)
                    on_stack.add(child)
                    work.append((child, iter(sorted(graph.find_modules_directly_imported_by(child)))))
                    advanced = True
                    break
                if child in on_stack:
                    low[node] = min(low[node], index[child])
            if advanced:
                continue
            work.pop()
            if work:
                parent = work[-1][0]
                low[parent] = min(low[parent], low[node])
            if low[node] == index[node]:
                component = []
                while True:
                    member = stack.pop()
                    on_stack.discard(member)
                    component.append(member)
                    if member == node:
                        break
                if len(component) > 1:
                    components.append(sorted(component))
    return components


def test_no_module_of_tethersim_is_in_an_import_circle(graph) -> None:
    assert _cycles(graph) == []


def test_the_circle_finder_finds_a_circle() -> None:
    circular = grimp.ImportGraph()
    for name in ("a", "a.b", "a.c", "a.d"):
        circular.add_module(name)
    circular.add_import(importer="a.b", imported="a.c")
    circular.add_import(importer="a.c", imported="a.d")
    circular.add_import(importer="a.d", imported="a.b")
    assert _cycles(circular) == [["a.b", "a.c", "a.d"]]


def test_every_top_level_module_of_tethersim_is_in_the_layers_contract() -> None:
    top_level = {info.name for info in pkgutil.iter_modules([str(PACKAGE)])}
    assert top_level - set(_layers()) == set()


def test_every_layer_of_the_contract_exists() -> None:
    top_level = {info.name for info in pkgutil.iter_modules([str(PACKAGE)])}
    assert set(_layers()) - top_level == set()


def test_the_readme_layout_names_every_package() -> None:
    readme = (ROOT / "README.md").read_text(encoding="utf-8")
    layout = readme[readme.index("## Layout"):]
    packages = {info.name for info in pkgutil.iter_modules([str(PACKAGE)]) if info.ispkg}
    shown = set(re.findall(r"src/tethersim/(\w+)/", layout))
    assert packages - shown == set()


def test_the_numeric_core_imports_nothing_above_it(graph) -> None:
    core = ("tethersim.model", "tethersim.control", "tethersim.integrate", "tethersim.mission")
    above = ("tethersim.io", "tethersim.report", "tethersim.plot", "tethersim.simulation", "tethersim.cli",
             "tethersim.symbolic")
    offending = sorted(
        (importer, imported)
        for importer in graph.modules if importer.startswith(core)
        for imported in graph.find_modules_directly_imported_by(importer) if imported.startswith(above)
    )
    assert offending == []
