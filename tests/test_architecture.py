"""The house's shape: no import circle, no import that runs back up a layer, small rooms."""

from __future__ import annotations

import ast
from pathlib import Path

SRC = Path(__file__).resolve().parents[1] / "src"
# experiments' subpackages, bottom to top: a module imports only from its own subpackage or
# from one below it (and boxpush, which never imports experiments)
LAYERS = {"rundir": 0, "config": 1, "launch": 2, "viz": 3, "report": 3, "run": 4,
          "fronts": 4, "tuning": 4, "cli": 5, "__main__": 6}
MAX_LINES = 500


def _module(path: Path) -> str:
    parts = list(path.relative_to(SRC).with_suffix("").parts)
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _imports(path: Path) -> set[str]:
    """Every module ``path`` imports, at the top or inside a function, absolute."""
    name = _module(path)
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    found = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            found |= {a.name for a in node.names}
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                up = package.split(".")[: len(package.split(".")) - (node.level - 1)]
                base = ".".join(up + ([base] if base else []))
            found.add(base)
            found |= {f"{base}.{a.name}" for a in node.names}  # ``from pkg import module``
    return found


def _graph() -> dict[str, set[str]]:
    files = {_module(p): p for p in SRC.glob("**/*.py") if "egg-info" not in str(p)}
    known = set(files)
    return {m: {i for i in _imports(p) if i in known and i != m} for m, p in files.items()}


def test_no_import_circle():
    graph = _graph()
    # a package's __init__ importing its own modules is not a circle of the house
    edges = {m: {i for i in deps if not m.startswith(i + ".")} for m, deps in graph.items()}
    state: dict[str, int] = {}
    cycles = []

    def visit(m: str, path: list[str]) -> None:
        state[m] = 1
        for n in sorted(edges.get(m, ())):
            if state.get(n) == 1:
                cycles.append(path[path.index(n):] + [n] if n in path else [m, n])
            elif n not in state:
                visit(n, path + [n])
        state[m] = 2

    for m in sorted(edges):
        if m not in state:
            visit(m, [m])
    assert not cycles, "import circles: " + "; ".join(" -> ".join(c) for c in cycles)


def _layer(module: str) -> int | None:
    parts = module.split(".")
    return LAYERS.get(parts[1]) if parts[0] == "experiments" and len(parts) > 1 else None


def test_no_import_runs_back_up():
    wrong = []
    for m, deps in _graph().items():
        if m.startswith("boxpush"):
            wrong += [f"{m} -> {d}" for d in deps if not d.startswith("boxpush")]
            continue
        here = _layer(m)
        for d in deps:
            there = _layer(d)
            if here is None or there is None or m.split(".")[1] == d.split(".")[1]:
                continue
            if there >= here:
                wrong.append(f"{m} -> {d}")
    assert not wrong, "imports against the layers: " + ", ".join(sorted(wrong))


def test_the_core_knows_nothing_of_hydra_or_the_experiments():
    for p in (SRC / "boxpush").glob("**/*.py"):
        names = _imports(p)
        assert not {n for n in names if n.split(".")[0] in ("hydra", "omegaconf",
                                                             "experiments")}, p


def test_no_source_file_over_500_lines():
    big = {str(p.relative_to(SRC)): n for p in SRC.glob("**/*.py")
           if (n := len(p.read_text().splitlines())) > MAX_LINES}
    assert not big, big
