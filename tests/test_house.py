"""The house rules of docs/design.md, checked on the source itself.

- one concept per module: no module of the product packages passes the size limit;
- no import cycle between the project's modules (module-level imports);
- the rooms: ``pipeline/`` imports none of recorder, replay, sim, annotate, kejia, mcap or
  rerun, and does no file I/O (it takes text, arrays and records; reading its own shipped
  package data through ``importlib.resources`` is the one exception);
- ``recorder/`` reaches the simulator only through the source registry.
"""

from __future__ import annotations

import ast
from collections.abc import Iterator
from pathlib import Path

import pytest

from tests.conftest import REPO

PACKAGES = ("recorder", "sim", "replay", "pipeline", "annotate", "kejia")
MAX_LINES = 600

# Calls that touch the file system: (receiver-less) names and attribute names.
_IO_NAMES = {"open"}
_IO_ATTRS = {"read_text", "write_text", "read_bytes", "write_bytes", "open", "mkdir", "unlink",
             "imread", "imwrite", "load", "save", "savez", "savez_compressed", "loadtxt",
             "savetxt", "fromfile", "tofile", "dump", "rename", "replace", "rmdir", "touch",
             "read_point_cloud", "write_point_cloud", "read_image", "write_image"}
_IO_RECEIVERS = {"json", "np", "numpy", "cv2", "pickle", "os", "shutil", "io", "o3d", "Path",
                 "pathlib", "yaml", "tomllib"}


def _modules() -> Iterator[tuple[str, Path]]:
    for package in PACKAGES:
        for path in sorted((REPO / package).rglob("*.py")):
            if path.name.endswith("_pb2.py"):
                continue
            rel = path.relative_to(REPO).with_suffix("")
            parts = rel.parts[:-1] if rel.name == "__init__" else rel.parts
            yield ".".join(parts), path


MODULES = dict(_modules())


def _top_level_imports(tree: ast.Module, module: str) -> set[str]:
    """Project modules imported at module level (not inside functions)."""
    found: set[str] = set()
    package = module if MODULES[module].name == "__init__.py" else module.rpartition(".")[0]

    def visit(nodes: list[ast.stmt]) -> None:
        for node in nodes:
            if isinstance(node, ast.Import):
                found.update(a.name for a in node.names)
            elif isinstance(node, ast.ImportFrom):
                base = node.module or ""
                if node.level:
                    anchor = package.split(".")
                    anchor = anchor[: len(anchor) - node.level + 1]
                    base = ".".join([*anchor, base] if base else anchor)
                for alias in node.names:
                    sub = f"{base}.{alias.name}"
                    found.add(sub if sub in MODULES else base)
            elif isinstance(node, ast.If | ast.Try):
                if isinstance(node, ast.If) and "TYPE_CHECKING" in ast.unparse(node.test):
                    continue
                visit(node.body)
                visit(getattr(node, "orelse", []))
                for handler in getattr(node, "handlers", []):
                    visit(handler.body)

    visit(tree.body)
    return {m for m in found if m in MODULES and m != module}


def _all_imports(tree: ast.Module) -> set[str]:
    names: set[str] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names.update(a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module and not node.level:
            names.add(node.module)
    return names


TREES = {name: ast.parse(path.read_text(), filename=str(path)) for name, path in MODULES.items()}


@pytest.mark.parametrize("module", sorted(m for m in MODULES if not m.startswith("kejia")))
def test_no_module_passes_the_size_limit(module: str) -> None:
    lines = len(MODULES[module].read_text().splitlines())
    assert lines <= MAX_LINES, f"{MODULES[module]} has {lines} lines (limit {MAX_LINES})"


def test_no_import_cycle() -> None:
    graph = {m: _top_level_imports(tree, m) for m, tree in TREES.items()}
    # Tarjan's strongly connected components, iteratively.
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    on_stack: set[str] = set()
    stack: list[str] = []
    cycles: list[list[str]] = []
    counter = 0
    for root in sorted(graph):
        if root in index:
            continue
        work = [(root, iter(sorted(graph[root])))]
        index[root] = low[root] = counter
        counter += 1
        stack.append(root)
        on_stack.add(root)
        while work:
            node, children = work[-1]
            child = next(children, None)
            if child is None:
                work.pop()
                if work:
                    low[work[-1][0]] = min(low[work[-1][0]], low[node])
                if low[node] == index[node]:
                    component = []
                    while True:
                        top = stack.pop()
                        on_stack.discard(top)
                        component.append(top)
                        if top == node:
                            break
                    if len(component) > 1:
                        cycles.append(sorted(component))
            elif child not in index:
                index[child] = low[child] = counter
                counter += 1
                stack.append(child)
                on_stack.add(child)
                work.append((child, iter(sorted(graph[child]))))
            elif child in on_stack:
                low[node] = min(low[node], index[child])
    # A package's __init__ re-exporting its submodules, which import siblings through the
    # package, is Python's ordinary layout, not a cycle between concepts.
    real = [c for c in cycles if not _is_package_reexport(c, graph)]
    assert not real, f"import cycles: {real}"


def _is_package_reexport(component: list[str], graph: dict[str, set[str]]) -> bool:
    inits = [m for m in component if MODULES[m].name == "__init__.py"]
    if not inits:
        return False
    rest = set(component) - set(inits)
    # Without the package __init__ edges, is the component acyclic?
    sub = {m: graph[m] & rest for m in rest}
    seen: set[str] = set()
    done: set[str] = set()

    def cyclic(m: str) -> bool:
        if m in done:
            return False
        if m in seen:
            return True
        seen.add(m)
        if any(cyclic(n) for n in sub[m]):
            return True
        done.add(m)
        return False

    return not any(cyclic(m) for m in rest)


FORBIDDEN_IN_PIPELINE = ("recorder", "replay", "sim", "annotate", "kejia", "mcap", "rerun",
                         "polars")


@pytest.mark.parametrize("module", sorted(m for m in MODULES if m.startswith("pipeline")))
def test_pipeline_imports_no_outer_room(module: str) -> None:
    bad = sorted(n for n in _all_imports(TREES[module])
                 if n.split(".")[0] in FORBIDDEN_IN_PIPELINE)
    assert not bad, f"{MODULES[module]} imports {bad}"


def _io_calls(tree: ast.Module) -> list[str]:
    found = []
    for node in ast.walk(tree):
        if not isinstance(node, ast.Call):
            continue
        func = node.func
        text = ast.unparse(func)
        if "files(" in text:  # importlib.resources.files(...): shipped package data
            continue
        if isinstance(func, ast.Name) and func.id in _IO_NAMES:
            found.append(f"line {node.lineno}: {text}(...)")
        elif isinstance(func, ast.Attribute) and func.attr in _IO_ATTRS:
            receiver = ast.unparse(func.value)
            root = receiver.split(".")[0].split("(")[0]
            path_like = "path" in receiver.lower() or "file" in receiver.lower()
            if func.attr in {"read_text", "write_text", "read_bytes", "write_bytes"} \
                    or root in _IO_RECEIVERS or path_like:
                found.append(f"line {node.lineno}: {text}(...)")
    return found


@pytest.mark.parametrize("module", sorted(m for m in MODULES if m.startswith("pipeline")))
def test_pipeline_does_no_file_io(module: str) -> None:
    calls = _io_calls(TREES[module])
    assert not calls, f"{MODULES[module]} does file I/O: {calls}"


@pytest.mark.parametrize("module", sorted(m for m in MODULES if m.startswith("recorder")))
def test_recorder_reaches_the_simulator_only_through_the_registry(module: str) -> None:
    bad = sorted(n for n in _all_imports(TREES[module]) if n.split(".")[0] == "sim")
    assert not bad, f"{MODULES[module]} imports {bad}"


def test_the_checks_see_what_they_check() -> None:
    """The scanners find what they look for (so a passing house test means something)."""
    tree = ast.parse("import json\nfrom pathlib import Path\n"
                     "def f(p):\n    return json.load(open(p)), Path(p).read_text()\n")
    assert len(_io_calls(tree)) == 3
    ok = ast.parse("from importlib.resources import files\n"
                   "def f():\n    return files('pipeline').joinpath('x.txt').read_text()\n")
    assert _io_calls(ok) == []
    assert "pipeline.kb" in MODULES and "sim" in MODULES and "recorder.sources" in MODULES
    assert "pipeline.kb" in _top_level_imports(TREES["pipeline.grounding"], "pipeline.grounding")
