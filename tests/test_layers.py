"""The import layers, as a fitness test (issue 21 item 7): every module is parsed with ``ast`` and every
``import`` counts, also those inside functions (the lazy imports the service uses to keep the API process
free of numpy and numba).

    engine  <-  service  <-  service.api          syncpin (the SDK, clients/python/syncpin) stands alone

- ``engine`` imports only itself: pure computation, no service, no SDK.
- ``service`` (outside ``service.api``) may import the engine and the SDK's wire models, never the API.
- ``service.api`` (and ``service.app``, ``service.__main__`` and ``service.openapi``, which assemble it) may
  import the service and the SDK, not the engine: it reaches the engine through the service.
- ``syncpin`` imports neither the engine nor the service.
- No module reaches itself through imports: no cycles, lazy or not.

Imports under ``if TYPE_CHECKING:`` do not run and are not counted. ``from pkg import name`` is an edge to
``pkg.name`` when that is a module, else to ``pkg``; importing a submodule is not counted as importing its
package's ``__init__`` (which would make every package one cycle).
"""
from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = {"engine": ROOT / "engine", "service": ROOT / "service", "syncpin": ROOT / "clients" / "python" / "syncpin"}


def modules() -> dict[str, Path]:
    """Every module of the project's packages: dotted name -> file."""
    out = {}
    for name, root in PACKAGES.items():
        for path in sorted(root.rglob("*.py")):
            parts = (name,) + path.relative_to(root).with_suffix("").parts
            if parts[-1] == "__init__":
                parts = parts[:-1]
            out[".".join(parts)] = path
    return out


def _resolve(module: str, is_package: bool, node: ast.ImportFrom) -> str:
    if not node.level:
        return node.module or ""
    base = module.split(".") if is_package else module.split(".")[:-1]
    base = base[: len(base) - (node.level - 1)]
    return ".".join(base + ([node.module] if node.module else []))


def _type_checking(node: ast.AST) -> bool:
    test = getattr(node, "test", None)
    return isinstance(node, ast.If) and (
        (isinstance(test, ast.Name) and test.id == "TYPE_CHECKING")
        or (isinstance(test, ast.Attribute) and test.attr == "TYPE_CHECKING"))


def _runtime_nodes(node: ast.AST):
    """Every node that runs: all of them but the bodies of ``if TYPE_CHECKING:`` (annotations only)."""
    yield node
    for child in ast.iter_child_nodes(node):
        if _type_checking(child):
            yield child.test
            for n in child.orelse:
                yield from _runtime_nodes(n)
        else:
            yield from _runtime_nodes(child)


def imports_of(module: str, path: Path, known: set[str]) -> set[str]:
    """The project modules that ``module`` imports anywhere in its body (functions included)."""
    tree = ast.parse(path.read_text(), filename=str(path))
    is_package = path.name == "__init__.py"
    out = set()
    for node in _runtime_nodes(tree):
        if isinstance(node, ast.Import):
            targets = [alias.name for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = _resolve(module, is_package, node)
            targets = [f"{base}.{alias.name}" if f"{base}.{alias.name}" in known else base for alias in node.names]
        else:
            continue
        out.update(t for t in targets if t in known and t != module)
    return out


def import_graph() -> dict[str, set[str]]:
    mods = modules()
    known = set(mods)
    return {name: imports_of(name, path, known) for name, path in mods.items()}


#: the API and the entry points that assemble it (the app, ``python -m service``, the OpenAPI dump)
API = ("service.api", "service.app", "service.__main__", "service.openapi")


def layer(module: str) -> str:
    if module in API or module.startswith("service.api."):
        return "api"
    return module.split(".")[0]


#: which layers each layer may import (its own included)
ALLOWED = {"engine": {"engine"}, "service": {"engine", "service", "syncpin"},
           "api": {"service", "api", "syncpin"}, "syncpin": {"syncpin"}}


def layer_violations(graph: dict[str, set[str]]) -> list[str]:
    return sorted(f"{a} ({layer(a)}) imports {b} ({layer(b)})" for a, targets in graph.items() for b in targets
                  if layer(b) not in ALLOWED[layer(a)])


def cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected components with more than one module (Tarjan), each sorted."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    out = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        for w in sorted(graph.get(v, ())):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on_stack.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                out.append(sorted(comp))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return sorted(out)


def test_the_graph_sees_lazy_imports():
    # service.bridge imports the engine only inside functions: the graph must still see it
    graph = import_graph()
    assert "engine.msf" in graph["service.bridge"] and "syncpin.wire" in graph["service.bridge"]
    assert "syncpin._protocol" in graph["syncpin._transport"]  # a relative import


def test_each_layer_imports_only_the_layers_below_it():
    assert layer_violations(import_graph()) == []


def test_no_import_cycles_even_through_function_level_imports():
    assert cycles(import_graph()) == []


@pytest.mark.parametrize("edge", [
    ("engine.models", "engine.msf"),  # the cost <-> msf loop of issue 21, through models
    ("engine.patterns", "engine.control"),  # control <-> patterns (control imports patterns)
    ("service.inputs", "service.bridge"),  # limits <-> bridge, through inputs
    ("syncpin._transport", "syncpin"),  # _transport -> syncpin (the package imports _transport)
])
def test_a_reintroduced_cycle_is_found(edge):
    """The checker itself: an edge that closes a loop is reported (so a green run means no loop)."""
    graph = import_graph()
    assert cycles(graph) == []
    graph[edge[0]] = graph[edge[0]] | {edge[1]}
    assert any(set(edge) <= set(component) for component in cycles(graph)), edge


def test_a_layer_violation_is_found():
    graph = import_graph()
    graph["engine.network"] = graph["engine.network"] | {"service.store"}
    graph["syncpin.client"] = graph["syncpin.client"] | {"engine.errors"}
    assert layer_violations(graph) == ["engine.network (engine) imports service.store (service)",
                                       "syncpin.client (syncpin) imports engine.errors (engine)"]
