"""The layout shows the design: the core knows no physics engine or plotting, and no import cycles.

Every import in ``pipeline/`` and ``validate/`` is read from the source (also
those inside functions; those under ``if TYPE_CHECKING:`` are annotations and
do not count).  The core is ``pipeline/`` except the command line
(``pipeline.app``), which may import both.
"""

from __future__ import annotations

import ast
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("pipeline", "validate")
FORBIDDEN_IN_CORE = ("validate", "mujoco", "matplotlib")

#: The layers, from the bottom up, each a list of module prefixes (docs/architecture.md draws them).
LAYERS = (
    ("foundation", ("pipeline", "pipeline.errors", "pipeline.schema")),
    ("model", ("pipeline.model",)),
    ("formulation", ("pipeline.formulation",)),
    ("solve", ("pipeline.solve",)),
    ("scenario", ("pipeline.scenario",)),
    ("files", ("pipeline.files",)),
    ("template", ("pipeline.template",)),
    ("analysis", ("pipeline.analysis",)),
    ("predict", ("pipeline.predict",)),
    ("results", ("pipeline.results",)),
    ("physics", ("validate",)),
    ("app", ("pipeline.app",)),
)


def module_name(path: Path) -> str:
    parts = list(path.relative_to(ROOT).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts = parts[:-1]
    return ".".join(parts)


def is_core(module: str) -> bool:
    return module.split(".")[0] == "pipeline" and not module.startswith("pipeline.app")


def layer_of(module: str) -> int:
    """The index in ``LAYERS`` of the longest prefix that names the module."""
    best, level = -1, None
    for k, (_, prefixes) in enumerate(LAYERS):
        for prefix in prefixes:
            if (module == prefix or module.startswith(prefix + ".")) and len(prefix) > best:
                best, level = len(prefix), k
    assert level is not None, f"{module} is in no layer of LAYERS"
    return level


def with_parents(module: str) -> set[str]:
    """The module and the packages whose ``__init__`` importing it runs."""
    parts = module.split(".")
    return {".".join(parts[:k]) for k in range(1, len(parts) + 1)}


def _type_checking_nodes(tree: ast.AST) -> set[int]:
    skip = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.If) and "TYPE_CHECKING" in ast.unparse(node.test):
            for child in node.body:
                skip.update(id(n) for n in ast.walk(child))
    return skip


def imports_of(path: Path) -> set[str]:
    """Modules a file imports (absolute names; relative imports resolved), TYPE_CHECKING blocks excluded."""
    tree = ast.parse(path.read_text(), str(path))
    skip = _type_checking_nodes(tree)
    here = module_name(path).split(".")
    package = here if path.name == "__init__.py" else here[:-1]
    out = set()
    for node in ast.walk(tree):
        if id(node) in skip:
            continue
        if isinstance(node, ast.Import):
            out.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                base = ".".join(package[: len(package) - node.level + 1] + ([base] if base else []))
            out.add(base)
            for alias in node.names:               # "from pkg import module" imports the module
                candidate = f"{base}.{alias.name}"
                if _source_of(candidate) is not None:
                    out.add(candidate)
    return out


def _source_of(module: str) -> Path | None:
    base = ROOT.joinpath(*module.split("."))
    for path in (base.with_suffix(".py"), base / "__init__.py"):
        if path.is_file():
            return path
    return None


def project_modules() -> dict[str, Path]:
    return {module_name(p): p for pkg in PACKAGES for p in sorted((ROOT / pkg).rglob("*.py"))}


def graph() -> dict[str, set[str]]:
    """Module -> the project modules its imports run (their parent packages' ``__init__`` included)."""
    mods = project_modules()
    return {m: {j for i in imports_of(p) for j in with_parents(i) if j in mods and j != m
                and not m.startswith(j + ".")} for m, p in mods.items()}


def layer_violations(edges: dict[str, set[str]]) -> list[str]:
    out = []
    for m, targets in sorted(edges.items()):
        for target in sorted(targets):
            if layer_of(target) > layer_of(m):
                out.append(f"{m} ({LAYERS[layer_of(m)][0]}) imports {target} ({LAYERS[layer_of(target)][0]})")
    return out


def private_imports(mods: dict[str, Path]) -> list[str]:
    """``from module import _name`` of a project module, anywhere in the product code."""
    out = []
    for m, path in mods.items():
        for node in ast.walk(ast.parse(path.read_text(), str(path))):
            if isinstance(node, ast.ImportFrom) and (node.module or "").split(".")[0] in PACKAGES:
                out += [f"{m} imports {node.module}.{a.name}" for a in node.names if a.name.startswith("_")]
    return out


def local_imports_without_reason(mods: dict[str, Path]) -> list[str]:
    """Imports of a project module inside a function whose line carries no comment saying why."""
    out = []
    for m, path in mods.items():
        source = path.read_text()
        lines = source.splitlines()
        for fn in ast.walk(ast.parse(source, str(path))):
            if not isinstance(fn, (ast.FunctionDef, ast.AsyncFunctionDef)):
                continue
            for node in ast.walk(fn):
                if isinstance(node, (ast.Import, ast.ImportFrom)):
                    names = [node.module or ""] if isinstance(node, ast.ImportFrom) else [a.name for a in node.names]
                    if any(n.split(".")[0] in PACKAGES for n in names) and "#" not in lines[node.end_lineno - 1]:
                        out.append(f"{m}:{node.lineno} imports {', '.join(names)} inside {fn.name}")
    return out


def find_cycle(edges: dict[str, set[str]]) -> list[str] | None:
    """One import cycle (a list of modules, first = last), or None."""
    state, stack = {}, []

    def visit(m):
        state[m] = 1
        stack.append(m)
        for n in sorted(edges.get(m, ())):
            if state.get(n) == 1:
                return stack[stack.index(n):] + [n]
            if n not in state:
                found = visit(n)
                if found:
                    return found
        stack.pop()
        state[m] = 2
        return None

    for m in sorted(edges):
        if m not in state:
            found = visit(m)
            if found:
                return found
    return None


def core_violations(mods: dict[str, Path]) -> list[str]:
    out = []
    for m, path in mods.items():
        if is_core(m):
            for imp in sorted(imports_of(path)):
                if imp.split(".")[0] in FORBIDDEN_IN_CORE:
                    out.append(f"{m} imports {imp}")
    return out


def test_the_core_imports_no_physics_engine_plotting_or_validation():
    assert core_violations(project_modules()) == []


def test_the_modules_imports_form_no_cycle():
    assert find_cycle(graph()) is None


def test_every_module_imports_only_its_layer_and_those_below():
    assert layer_violations(graph()) == []


def test_no_private_name_is_imported_across_modules():
    assert private_imports(project_modules()) == []


def test_a_project_import_inside_a_function_says_why():
    assert local_imports_without_reason(project_modules()) == []


def test_the_checks_catch_what_they_look_for(tmp_path, monkeypatch):
    """Negative controls: a core module importing mujoco inside a function is caught, a TYPE_CHECKING one is not;
    a two-module cycle is found."""
    bad = tmp_path / "pipeline" / "bad.py"
    bad.parent.mkdir()
    bad.write_text("from typing import TYPE_CHECKING\nif TYPE_CHECKING:\n    import matplotlib\n"
                   "def f():\n    import mujoco\n    from validate import plan\n")
    monkeypatch.setattr(sys.modules[__name__], "ROOT", tmp_path)
    assert imports_of(bad) >= {"mujoco", "validate"} and "matplotlib" not in imports_of(bad)
    assert core_violations({"pipeline.bad": bad}) == ["pipeline.bad imports mujoco", "pipeline.bad imports validate"]
    assert find_cycle({"a": {"b"}, "b": {"c"}, "c": {"a"}}) == ["a", "b", "c", "a"]
    assert find_cycle({"a": {"b"}, "b": set()}) is None


def test_the_layer_private_and_local_import_checks_catch_what_they_look_for(tmp_path, monkeypatch):
    """Negative controls: the model importing the formulation is an upward import; importing a submodule runs its
    parents' ``__init__`` (an edge to the package); a private name and an unexplained local import are caught, a
    commented one is not."""
    assert layer_violations({"pipeline.model.body": {"pipeline.formulation.term"}}) == [
        "pipeline.model.body (model) imports pipeline.formulation.term (formulation)"]
    assert layer_violations({"pipeline.formulation.term": {"pipeline.model.body"}}) == []
    assert with_parents("pipeline.formulation.term") == {"pipeline", "pipeline.formulation",
                                                         "pipeline.formulation.term"}
    bad = tmp_path / "pipeline" / "model" / "bad.py"
    bad.parent.mkdir(parents=True)
    bad.write_text("from pipeline.model.body import _private\n"
                   "def f():\n    from pipeline.errors import InputError\n"
                   "    from pipeline.schema import Reader  # lazy: a reason\n")
    mods = {"pipeline.model.bad": bad}
    assert private_imports(mods) == ["pipeline.model.bad imports pipeline.model.body._private"]
    assert local_imports_without_reason(mods) == ["pipeline.model.bad:3 imports pipeline.errors inside f"]


@pytest.mark.parametrize("limit", [500])
def test_no_module_is_longer_than_the_limit(limit):
    """A soft guide, not the design: a module holds one concept, which rarely takes more than 400 lines; one past
    500 has grown a second concept to split off by what it decides, not by line count."""
    long = {m: len(p.read_text().splitlines()) for m, p in project_modules().items()}
    assert {m: n for m, n in long.items() if n > limit} == {}
