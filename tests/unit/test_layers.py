"""The package's layers: every module imports only from its own layer or those below (lazy imports included)."""

from __future__ import annotations

import ast
import subprocess
import sys
from pathlib import Path

PACKAGE = Path(__file__).resolve().parents[2] / "wmr_gym"
# bottom to top; a module may import from its own layer and the ones before it
LAYERS = ("model", "physics", "envs", "controllers", "rl", "experiments", "export", "commands")
TOP_LEVEL = {"registration": "envs"}  # wmr_gym/registration.py: the ids, part of the env layer


def layer_of(module: str) -> str | None:
    """The layer of a dotted module name of the package, None for the package itself."""
    parts = module.split(".")
    if parts[0] != "wmr_gym" or len(parts) == 1:
        return None
    return parts[1] if parts[1] in LAYERS else TOP_LEVEL.get(parts[1])


def imports_of(path: Path) -> list[str]:
    tree = ast.parse(path.read_text())
    found = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            found += [alias.name for alias in node.names]
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            found += [f"{node.module}.{alias.name}" for alias in node.names]
    return [name for name in found if name.startswith("wmr_gym")]


def upward_imports() -> list[str]:
    problems = []
    for path in sorted(PACKAGE.rglob("*.py")):
        module = ".".join(path.relative_to(PACKAGE.parent).with_suffix("").parts).removesuffix(".__init__")
        own = layer_of(module)
        if own is None:
            continue
        for name in imports_of(path):
            target = layer_of(name) or layer_of(name.rsplit(".", 1)[0])
            if target is not None and LAYERS.index(target) > LAYERS.index(own):
                problems.append(f"{module} ({own}) imports {name} ({target})")
    return problems


def test_no_module_imports_upward():
    assert upward_imports() == []


def test_every_module_sits_in_a_layer():
    loose = [p.stem for p in PACKAGE.glob("*.py") if p.stem not in ("__init__", *TOP_LEVEL)]
    assert loose == [], f"modules outside the layers' folders: {loose}"


def test_importing_the_package_loads_only_the_registration():
    code = "import sys, wmr_gym; print(' '.join(sorted(m for m in sys.modules if m.startswith('wmr_gym'))))"
    loaded = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout.split()
    assert loaded == ["wmr_gym", "wmr_gym.registration"]


def _module_of(name: str) -> str | None:
    """The package module a dotted import names (``wmr_gym.rl.policies.load_policy`` -> ``wmr_gym.rl.policies``)."""
    parts = name.split(".")
    for k in range(len(parts), 1, -1):
        candidate = PACKAGE.parent.joinpath(*parts[:k])
        if candidate.with_suffix(".py").is_file() or (candidate / "__init__.py").is_file():
            return ".".join(parts[:k])
    return None


def test_no_import_cycle_between_modules_lazy_imports_included():
    """Module A imports B (at its top or inside a function) and B imports A: a cycle is refused, since the order of
    the two modules' code then depends on which is imported first. Packages' __init__ re-exports are left out."""
    graph: dict[str, set[str]] = {}
    for path in sorted(PACKAGE.rglob("*.py")):
        if path.name == "__init__.py":
            continue
        module = ".".join(path.relative_to(PACKAGE.parent).with_suffix("").parts)
        targets = {_module_of(name) for name in imports_of(path)}
        graph[module] = {t for t in targets if t and t != module and not t.endswith("__init__")
                         and (PACKAGE.parent / Path(*t.split("."))).with_suffix(".py").is_file()}  # fmt: skip
    cycles = []
    for module, targets in graph.items():
        for target in targets:
            stack, seen = [target], set()
            while stack:
                node = stack.pop()
                if node == module:
                    cycles.append(f"{module} -> {target} -> ... -> {module}")
                    break
                if node not in seen:
                    seen.add(node)
                    stack.extend(graph.get(node, ()))
    assert cycles == []


def test_the_unit_tests_mirror_the_layers():
    """tests/unit/<layer>/ for each layer's tests: every folder is a layer of the package, every test file in one."""
    unit = Path(__file__).parent
    folders = sorted(p.name for p in unit.iterdir() if p.is_dir() and p.name != "__pycache__")
    assert folders and set(folders) <= set(LAYERS), folders
    assert sorted(p.name for p in unit.glob("test_*.py")) == ["test_layers.py"]  # the package-wide one
