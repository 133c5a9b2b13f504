"""The package graph as a test (docs/architecture.md, "Packages").

Every import in ``packages/*/src`` is read with ``ast`` and checked against what the importing
distribution declares in its ``pyproject.toml``: a ``sinewy.<name>`` import needs ``sinewy-<name>``
among its dependencies or extras, and a third-party import needs its distribution declared
(directly, or by a declared sinewy distribution). On top, the two rules the architecture states
outright: core imports no plugin, and the offline converter imports no runtime plugin.
"""

from __future__ import annotations

import ast
import importlib.metadata
import re
import sys
import tomllib
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ROOT / "packages"
#: Distributions that run in a game; the offline converters may import none of them.
RUNTIME = {"sinewy-render", "sinewy-input", "sinewy-audio", "sinewy-anim", "sinewy-fonts",
           "sinewy-collision"}
OFFLINE = {"sinewy-fbx", "sinewy-gltf", "sinewy-offline"}


def _requirement_name(requirement: str) -> str:
    return re.split(r"[\s<>=!~;\[(]", requirement.strip(), maxsplit=1)[0].lower().replace("_", "-")


def _project(folder: Path) -> dict:
    return tomllib.loads((folder / "pyproject.toml").read_text())["project"]


def declared(folder: Path) -> tuple[set[str], set[str]]:
    """(required, optional) distribution names of the package in ``folder``."""
    project = _project(folder)
    required = {_requirement_name(r) for r in project.get("dependencies", [])}
    optional = {_requirement_name(r) for extra in project.get("optional-dependencies", {}).values()
                for r in extra}
    return required, optional - required


def distributions() -> dict[str, Path]:
    return {_project(p.parent)["name"]: p.parent for p in sorted(PACKAGES.glob("*/pyproject.toml"))}


def imports(source: Path) -> list[tuple[int, str]]:
    """(line, top-level dotted name) of every absolute import in ``source``."""
    found = []
    for node in ast.walk(ast.parse(source.read_text(), str(source))):
        if isinstance(node, ast.Import):
            found += [(node.lineno, alias.name) for alias in node.names]
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            found.append((node.lineno, node.module))
    return found


def owner_of(module: str, module_owners: dict[str, list[str]]) -> str | None:
    """The distribution a module comes from (``sinewy.x`` -> ``sinewy-x``), ``None`` for stdlib."""
    parts = module.split(".")
    if parts[0] == "sinewy" and len(parts) > 1:
        return f"sinewy-{parts[1]}"
    if parts[0] in sys.stdlib_module_names or parts[0] == "__future__":
        return None
    owners = module_owners.get(parts[0])
    return owners[0].lower().replace("_", "-") if owners else parts[0]


def reachable(name: str, dists: dict[str, Path], seen: set[str] | None = None) -> set[str]:
    """Every distribution ``name`` pulls in through the required dependencies of sinewy ones."""
    seen = set() if seen is None else seen
    if name in seen:
        return seen
    seen.add(name)
    if name in dists:
        for dependency in declared(dists[name])[0]:
            reachable(dependency, dists, seen)
    return seen


def violations(dists: dict[str, Path]) -> list[str]:
    module_owners = {k: list(v) for k, v in importlib.metadata.packages_distributions().items()}
    problems = []
    for name, folder in dists.items():
        required, optional = declared(folder)
        allowed = {name}
        for dependency in required | optional:
            allowed |= reachable(dependency, dists)
        for source in sorted((folder / "src").rglob("*.py")):
            for line, module in imports(source):
                owner = owner_of(module, module_owners)
                where = f"{source.relative_to(folder.parent)}:{line} imports {module}"
                if owner is None:
                    continue
                if owner not in allowed:
                    problems.append(f"{where}: {owner} is not declared by {name}")
                if name == "sinewy-core" and owner.startswith("sinewy-") and owner != name:
                    problems.append(f"{where}: core imports no plugin")
                if name in OFFLINE and owner in RUNTIME:
                    problems.append(f"{where}: an offline converter imports no runtime plugin")
    return problems


def test_every_import_is_declared_and_allowed():
    problems = violations(distributions())
    assert not problems, "\n".join(problems)


def test_a_planted_forbidden_import_fails(tmp_path):
    """The check itself: a copy of core that imports render, and an fbx that imports anim."""
    dists = distributions()
    for name, planted in (("sinewy-core", "from sinewy.render import Camera3D\n"),
                          ("sinewy-fbx", "import sinewy.anim.animator\n"),
                          ("sinewy-audio", "import moderngl\n")):
        copy = tmp_path / name
        (copy / "src").mkdir(parents=True)
        (copy / "pyproject.toml").write_text((dists[name] / "pyproject.toml").read_text())
        (copy / "src" / "planted.py").write_text(planted)
        found = violations({**dists, name: copy})
        assert any("planted.py" in problem for problem in found), name


@pytest.mark.parametrize("name", sorted(n for n, p in distributions().items()
                                         if (p / "src").is_dir()))
def test_plugin_distribution_declares_its_entry_point(name):
    """Every distribution with code registers one plugin in ``sinewy.plugins`` (the ``sinewy``
    distribution only gathers the usual plugins)."""
    project = _project(distributions()[name])
    plugins = project.get("entry-points", {}).get("sinewy.plugins", {})
    assert len(plugins) == 1, f"{name}: expected one sinewy.plugins entry point, got {plugins}"
