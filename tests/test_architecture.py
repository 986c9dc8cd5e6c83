"""The architecture the README describes, held by the source itself.

* Layers: a backend imports ``harness`` and never another backend; ``harness`` never imports ``backends``
  (the registry finds backend packages by name, through :func:`importlib.import_module`).
* No import cycles between kanewt's modules (imports inside functions count as well).
* Size: no module over 500 lines and no function over 80 lines, except compiled kernels, each of which
  says so in one docstring line starting ``Compiled kernel:`` with the reason.
* The tests mirror the packages: every test module sits in ``tests/<package>/`` for a package of ``harness/``
  (``tests/physics`` holds those of ``harness/physics/*``) or in ``tests/backends/<backend>/`` for a backend
  package; only this file, about the whole tree, sits at the top; no two test modules share a basename
  (pytest's default ``prepend`` import mode imports each by its basename).
"""

from __future__ import annotations

import ast
import functools
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
PACKAGES = ("harness", "backends")
MAX_MODULE_LINES = 500
MAX_FUNCTION_LINES = 80


def _modules() -> dict[str, Path]:
    mods: dict[str, Path] = {}
    for pkg in PACKAGES:
        for path in sorted((REPO / pkg).rglob("*.py")):
            parts = path.relative_to(REPO).with_suffix("").parts
            name = ".".join(parts[:-1] if parts[-1] == "__init__" else parts)
            mods[name] = path
    return mods


MODULES = _modules()


def _type_checking_nodes(tree: ast.AST) -> set[int]:
    """ids of the nodes inside ``if TYPE_CHECKING:`` blocks (imports for annotations only, never executed)."""
    inside: set[int] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.If) and "TYPE_CHECKING" in ast.unparse(node.test):
            for child in node.body:
                inside.update(id(n) for n in ast.walk(child))
    return inside


def _imports(name: str, path: Path) -> set[str]:
    """kanewt modules imported by ``name`` at run time (absolute and relative, at any depth of the file;
    imports for type annotations only, under ``if TYPE_CHECKING:``, are not dependencies)."""
    tree = ast.parse(path.read_text(encoding="utf-8"))
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    annotations_only = _type_checking_nodes(tree)
    found: set[str] = set()
    for node in ast.walk(tree):
        if id(node) in annotations_only:
            continue
        targets: list[str] = []
        if isinstance(node, ast.Import):
            targets = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                up = package.split(".")[: len(package.split(".")) - node.level + 1]
                base = ".".join([*up, base] if base else up)
            targets = [base] + [f"{base}.{a.name}" for a in node.names]
        for t in targets:
            while t and t not in MODULES:
                t = t.rpartition(".")[0]
            if t and t != name:
                found.add(t)
    return found


@functools.cache
def graph() -> dict[str, set[str]]:
    """Each module's kanewt imports; parsed on first use (by the one worker running the graph tests), not at
    collection."""
    return {name: _imports(name, path) for name, path in MODULES.items()}


#: The tests that read :func:`graph` run on one xdist worker, so that only one parses the tree.
GRAPH_TESTS = pytest.mark.xdist_group("architecture_import_graph")


def _backend_of(module: str) -> str | None:
    parts = module.split(".")
    return parts[1] if parts[0] == "backends" and len(parts) > 1 else None


@GRAPH_TESTS
def test_harness_never_imports_a_backend() -> None:
    bad = sorted(f"{m} -> {t}" for m, ts in graph().items() if m.startswith("harness") for t in ts
                 if t.startswith("backends"))
    assert not bad, bad


@GRAPH_TESTS
def test_no_backend_imports_another_backend() -> None:
    bad = sorted(f"{m} -> {t}" for m, ts in graph().items() for t in ts
                 if _backend_of(m) and _backend_of(t) and _backend_of(t) != _backend_of(m))
    assert not bad, bad


@GRAPH_TESTS
def test_no_import_cycles() -> None:
    """Tarjan's strongly connected components of the module graph; a package importing its own
    submodules (``__init__`` re-exports) is not a cycle unless a submodule imports the package back."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    cycles: list[list[str]] = []

    def edges(m: str) -> list[str]:
        return [t for t in graph()[m] if not (m.startswith(t + ".") and MODULES[t].name == "__init__.py")]

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        for w in edges(v):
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
                cycles.append(sorted(comp))

    for m in sorted(MODULES):
        if m not in index:
            visit(m)
    assert not cycles, cycles


@pytest.mark.parametrize("name", sorted(MODULES))
def test_module_size(name: str) -> None:
    n = len(MODULES[name].read_text(encoding="utf-8").splitlines())
    assert n <= MAX_MODULE_LINES, f"{MODULES[name].relative_to(REPO)} has {n} lines (> {MAX_MODULE_LINES})"


def _long_functions(path: Path) -> list[str]:
    tree = ast.parse(path.read_text(encoding="utf-8"))
    out = []
    for node in ast.walk(tree):
        if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef):
            length = node.end_lineno - node.lineno + 1
            doc = ast.get_docstring(node) or ""
            kernel = any(line.strip().startswith("Compiled kernel:") for line in doc.splitlines())
            if length > MAX_FUNCTION_LINES and not kernel:
                out.append(f"{path.relative_to(REPO)}:{node.lineno} {node.name} ({length} lines)")
    return out


def test_function_size() -> None:
    long = [f for path in MODULES.values() for f in _long_functions(path)]
    assert not long, long


TESTS = REPO / "tests"


def _test_modules() -> list[Path]:
    return sorted(p for p in TESTS.rglob("test_*.py") if "__pycache__" not in p.parts)


def test_tests_mirror_the_packages() -> None:
    """Each test module's folder is ``tests/<harness package>`` or ``tests/backends/<backend package>``."""
    harness_pkgs = {p.parent.name for p in (REPO / "harness").glob("*/__init__.py")}
    backend_pkgs = {p.parent.name for p in (REPO / "backends").glob("*/__init__.py")}
    bad = []
    for path in _test_modules():
        folder = path.parent.relative_to(TESTS).parts
        top_level = folder == () and path.name == "test_architecture.py"
        mirrored = (len(folder) == 1 and folder[0] in harness_pkgs) or (
            len(folder) == 2 and folder[0] == "backends" and folder[1] in backend_pkgs)
        if not (top_level or mirrored):
            bad.append(str(path.relative_to(REPO)))
    assert not bad, f"test modules outside tests/<package>/ or tests/backends/<backend>/: {bad}"


def test_test_module_basenames_are_unique() -> None:
    seen: dict[str, list[str]] = {}
    for path in _test_modules():
        seen.setdefault(path.name, []).append(str(path.relative_to(REPO)))
    assert not {k: v for k, v in seen.items() if len(v) > 1}
