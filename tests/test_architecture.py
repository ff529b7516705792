"""The layout holds: layers one way (import-linter contracts in pyproject.toml), no import cycles,
no module importing another's private names, ruff clean."""

import ast
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = ROOT / "src" / "fastrail"


def _modules():
    for path in sorted(PACKAGE.rglob("*.py")):
        rel = path.relative_to(PACKAGE.parent).with_suffix("")
        parts = list(rel.parts)
        is_package = parts[-1] == "__init__"
        if is_package:
            parts = parts[:-1]
        yield ".".join(parts), path, is_package


def _imports(name, path, is_package):
    """(imported module, imported names) of every `from ... import` in a fastrail module."""
    package = name if is_package else name.rsplit(".", 1)[0]
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")
                base = base[: len(base) - (node.level - 1)]
                module = ".".join(base + ([node.module] if node.module else []))
            else:
                module = node.module or ""
            if module.startswith("fastrail"):
                yield module, [a.name for a in node.names]
        elif isinstance(node, ast.Import):
            for a in node.names:
                if a.name.startswith("fastrail"):
                    yield a.name, []


def test_layer_contracts_kept():
    lint = pytest.importorskip("importlinter")
    del lint
    r = subprocess.run([sys.executable, "-c", "from importlinter.cli import lint_imports_command; lint_imports_command()"],
                       cwd=ROOT, capture_output=True, text=True)
    assert r.returncode == 0, r.stdout[-3000:] + r.stderr[-2000:]


def test_no_import_cycles():
    """Module-level graph (function-level imports included) without the root package's re-exports."""
    modules = {name for name, _, _ in _modules()}
    graph = {}
    for name, path, is_package in _modules():
        if name == "fastrail":
            continue
        deps = set()
        for module, names in _imports(name, path, is_package):
            for target in [f"{module}.{n}" for n in names] + [module]:
                if target in modules and target != "fastrail" and target != name:
                    deps.add(target)
                    break
        graph[name] = deps
    # a package's __init__ re-exporting its own modules is not a cycle of the design
    for name in list(graph):
        graph[name] = {d for d in graph[name] if not name.startswith(d + ".")}
    state, stack = {}, []

    def visit(n):
        state[n] = 1
        stack.append(n)
        for d in graph.get(n, ()):
            if state.get(d) == 1:
                raise AssertionError("import cycle: " + " -> ".join(stack[stack.index(d):] + [d]))
            if d not in state:
                visit(d)
        stack.pop()
        state[n] = 2

    for n in sorted(graph):
        if n not in state:
            visit(n)


def test_no_private_names_imported_across_modules():
    offenders = []
    for name, path, is_package in _modules():
        for module, names in _imports(name, path, is_package):
            for n in names:
                if n.startswith("_") and not n.startswith("__") and module != name:
                    offenders.append(f"{name} imports {module}.{n}")
    assert not offenders, "\n".join(offenders)


def test_ruff_clean():
    pytest.importorskip("ruff")
    r = subprocess.run([sys.executable, "-m", "ruff", "check", "--no-cache", "src", "tests", "bench"], cwd=ROOT,
                       capture_output=True, text=True)
    assert r.returncode == 0, r.stdout[-3000:]


def test_every_vehicle_kind_provides_the_vehicle_protocol():
    import fastrail
    from conftest import simple_vehicle
    from fastrail.vehicles import Vehicle, VehicleKind

    kinds = [fastrail.load_vehicle(n) for n in ("vt642", "vt642-hybrid", "mireo-2", "mireo-plus-b")]
    kinds += [simple_vehicle(), fastrail.load_vehicle(ROOT / "examples" / "formats" / "osrd_rolling_stock.json")]
    for v in kinds:
        assert isinstance(v, Vehicle) and isinstance(v, VehicleKind), v.kind
        assert v.timing_vehicle().kind and v.fastest_vehicle().kind == v.kind
    hybrid = kinds[1]
    assert hybrid.hybrid_active and hybrid.has_battery and hybrid.timing_vehicle() is hybrid.diesel
    assert not hybrid.fastest_vehicle().hybrid_active
    bev = kinds[3]
    assert bev.runs_on_battery and bev.cost_is_energy and bev.planning_vehicle().kind == "electric"
