"""The house rules of mgs_mj (issue 11), checked on the source: small modules and
functions, no import cycles, and no reference to files a clone does not have."""

from __future__ import annotations

import ast
from pathlib import Path

PACKAGE = Path(__file__).resolve().parents[1] / "mgs_mj"
MAX_MODULE_LINES = 500
MAX_FUNCTION_LINES = 80
LAYERS = ("params", "progress", "physics", "motion", "sim", "io", "studies", "control", "diagnose", "viz", "design",
          "cli")
"""The package's layers, in order: each may import only from layers before it (README, Layout)."""


def _modules() -> dict[str, Path]:
    out = {}
    for path in sorted(PACKAGE.rglob("*.py")):
        parts = path.relative_to(PACKAGE.parent).with_suffix("").parts
        name = ".".join(parts[:-1] if parts[-1] == "__init__" else parts)
        out[name] = path
    return out


def _imports(name: str, path: Path, known: set[str]) -> set[str]:
    """mgs_mj modules that ``name`` imports anywhere (top level or inside functions)."""
    pkg = name if path.name == "__init__.py" else name.rsplit(".", 1)[0]
    found = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            found |= {a.name for a in node.names}
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                base = ".".join(pkg.split(".")[: len(pkg.split(".")) - node.level + 1] + ([base] if base else []))
            found.add(base)
            found |= {f"{base}.{a.name}" for a in node.names}
    return {m for m in found if m in known and m != name}


def import_cycles() -> list[list[str]]:
    """Strongly connected groups of more than one module in the import graph."""
    mods = _modules()
    graph = {n: _imports(n, p, set(mods)) for n, p in mods.items()}
    # a package's __init__ importing its own submodules is not a cycle of concepts
    graph = {n: {m for m in deps if not m.startswith(n + ".")} for n, deps in graph.items()}
    index, low, stack, on, out = {}, {}, [], set(), []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        on.add(v)
        for w in graph[v]:
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            group = []
            while True:
                w = stack.pop()
                on.discard(w)
                group.append(w)
                if w == v:
                    break
            if len(group) > 1:
                out.append(sorted(group))

    for v in graph:
        if v not in index:
            visit(v)
    return out


def long_functions() -> list[str]:
    out = []
    for name, path in _modules().items():
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
                n = node.end_lineno - node.lineno + 1
                if n > MAX_FUNCTION_LINES:
                    out.append(f"{name}.{node.name}: {n} lines")
    return out


def long_modules() -> list[str]:
    return [f"{name}: {n} lines" for name, path in _modules().items()
            if (n := len(path.read_text().splitlines())) > MAX_MODULE_LINES]


def test_no_import_cycles():
    assert import_cycles() == []


def layer_violations() -> list[str]:
    mods = _modules()
    rank = {name: i for i, name in enumerate(LAYERS)}
    bad = []
    for name, path in mods.items():
        if name == "mgs_mj":
            continue
        layer = name.split(".")[1]
        for dep in _imports(name, path, set(mods)):
            if dep != "mgs_mj" and rank[dep.split(".")[1]] > rank[layer]:
                bad.append(f"{name} imports {dep}")
    return bad


def test_layers_import_only_from_the_layers_before_them():
    assert layer_violations() == []


def test_no_function_over_80_lines():
    assert long_functions() == []


def test_no_module_over_500_lines():
    assert long_modules() == []


def test_the_package_and_its_docs_stand_alone():
    """No reference to the workplace's shared folder or to a machine path."""
    root = PACKAGE.parent
    texts = [*PACKAGE.rglob("*.py"), *root.glob("docs/*.md"), root / "README.md", *root.glob("experiments/*.py")]
    bad = [str(p.relative_to(root)) for p in texts if "../shared" in p.read_text() or "/work/" in p.read_text()]
    assert bad == []


if __name__ == "__main__":
    for line in [*map(str, import_cycles()), *layer_violations(), *long_functions(), *long_modules()]:
        print(line)
