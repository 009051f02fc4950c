"""The shape of the code: no import circles (counting imports inside functions), dynamics never imports planner."""

from __future__ import annotations

import ast
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("dynamics", "planner")


def _modules(root: Path = ROOT) -> dict[str, Path]:
    out = {}
    for pkg in PACKAGES:
        for f in sorted((root / pkg).rglob("*.py")):
            parts = list(f.relative_to(root).with_suffix("").parts)
            if parts[-1] == "__init__":
                parts = parts[:-1]
            out[".".join(parts)] = f
    return out


def _owner(name: str, modules) -> str | None:
    """The module an imported dotted name lives in (the longest prefix that is a module of ours)."""
    while name and name not in modules:
        name = name.rpartition(".")[0]
    return name or None


def _ancestors(name: str) -> list[str]:
    parts = name.split(".")
    return [".".join(parts[:i]) for i in range(1, len(parts))]


def import_graph(root: Path = ROOT) -> dict[str, set[str]]:
    """Module -> the modules of ours it imports, wherever the import statement stands (module level or inside a
    function), with the packages Python runs on the way (importing ``a.b.c`` runs ``a`` and ``a.b``) except the
    importer's own packages (being run already)."""
    modules = _modules(root)
    graph: dict[str, set[str]] = {}
    for name, path in modules.items():
        package = name if path.name == "__init__.py" else name.rpartition(".")[0]
        own = set(_ancestors(name)) | {name}
        targets: set[str] = set()
        for node in ast.walk(ast.parse(path.read_text())):
            names: list[str] = []
            if isinstance(node, ast.Import):
                names = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom):
                base = node.module or ""
                if node.level:
                    up = package.split(".")[:len(package.split(".")) - (node.level - 1)]
                    base = ".".join(up + ([base] if base else []))
                names = [base] + [f"{base}.{a.name}" for a in node.names]
            for n in names:
                m = _owner(n, modules)
                if m is not None:
                    targets |= {m, *(a for a in _ancestors(m) if a in modules)}
        graph[name] = targets - own
    return graph


def cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """Strongly connected components of more than one module (Tarjan)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on: set[str] = set()
    out: list[list[str]] = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        on.add(v)
        for w in sorted(graph.get(v, ())):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                out.append(sorted(comp))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return out


def test_the_import_graph_finds_a_circle_hidden_in_a_function_or_in_a_package(tmp_path):
    """The check itself: an import inside a function counts, and so does a package's __init__ run on the way."""
    files = {"planner/__init__.py": "", "planner/a.py": "from planner.b import g\n",
             "planner/b.py": "def g():\n    from planner import a\n",
             "planner/pkg/__init__.py": "from planner.y import h\n", "planner/pkg/x.py": "def f():\n    pass\n",
             "planner/y.py": "from planner.pkg.x import f\n\n\ndef h():\n    pass\n",
             "planner/pkg/z.py": "from planner.pkg.x import f\n", "dynamics/__init__.py": ""}
    for name, text in files.items():
        (tmp_path / name).parent.mkdir(parents=True, exist_ok=True)
        (tmp_path / name).write_text(text)
    graph = import_graph(tmp_path)
    assert graph["planner.pkg.z"] == {"planner.pkg.x"}  # its own package is already being run
    assert cycles(graph) == [["planner.a", "planner.b"], ["planner.pkg", "planner.y"]]


def test_no_import_circle_in_planner_or_dynamics():
    assert cycles(import_graph()) == []


def test_dynamics_never_imports_planner():
    graph = import_graph()
    assert {m: sorted(t for t in ts if t.startswith("planner")) for m, ts in graph.items()
            if m.startswith("dynamics") and any(t.startswith("planner") for t in ts)} == {}


def test_no_module_getattr_hides_an_import():
    found = []
    for name, path in _modules().items():
        for node in ast.parse(path.read_text()).body:
            if isinstance(node, ast.FunctionDef) and node.name == "__getattr__":
                found.append(name)
    assert found == []


#: Longest a planner module may be [lines]: a module longer than this holds more than one job.
MAX_MODULE_LINES = 500


def test_no_planner_module_is_over_500_lines():
    long = {name: n for name, path in _modules().items() if name.startswith("planner")
            and (n := len(path.read_text().splitlines())) > MAX_MODULE_LINES}
    assert long == {}
