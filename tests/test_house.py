"""The house rules: lint, doctests, and no module reaching into another's private names."""

from __future__ import annotations

import ast
import doctest
import importlib
import subprocess
import sys
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[1] / "lwprfq"
CHECKOUT = PACKAGE.parent


def test_ruff_finds_nothing():
    proc = subprocess.run([sys.executable, "-m", "ruff", "check", "lwprfq", "tests", "conftest.py"],
                          capture_output=True, text=True, cwd=CHECKOUT)
    assert proc.returncode == 0, proc.stdout + proc.stderr


def module_name(path: Path) -> str:
    parts = path.relative_to(CHECKOUT).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def private(name: str) -> bool:
    return name.startswith("_") and not (name.startswith("__") and name.endswith("__"))


def package_of(module: str) -> str:
    """The package a module belongs to (a package is its own)."""
    path = CHECKOUT / Path(*module.split("."))
    return module if path.is_dir() else module.rpartition(".")[0]


def within(importer: str, owner: str) -> bool:
    """Whether ``importer`` lies in the package ``owner`` or below it."""
    return importer == owner or importer.startswith(owner + ".")


def crossings(path: Path) -> list[str]:
    """Every private module or name that ``path`` imports or reads from outside its owner's package."""
    me = module_name(path)
    here = package_of(me)
    tree = ast.parse(path.read_text())
    found, modules = [], {}
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom):
            base = here.split(".")
            target = ".".join(base[: len(base) - node.level + 1] + ([node.module] if node.module else [])) \
                if node.level else node.module
            parts = target.split(".")
            for i, part in enumerate(parts):  # a private module on the way: only its own package may use it
                if private(part) and not within(me, ".".join(parts[:i])):
                    found.append(f"{me} imports {target}")
            for alias in node.names:
                full = f"{target}.{alias.name}"
                is_module = (CHECKOUT / Path(*full.split("."))).is_dir() or \
                    (CHECKOUT / Path(*full.split("."))).with_suffix(".py").exists()
                if private(alias.name):
                    if not is_module:
                        found.append(f"{me} imports the private name {full}")
                    elif not within(me, target):
                        found.append(f"{me} imports the private module {full}")
                if is_module:
                    modules[alias.asname or alias.name] = full
        elif isinstance(node, ast.Import):
            for alias in node.names:
                if any(private(p) for p in alias.name.split(".")) and alias.name.startswith("lwprfq"):
                    owner = ".".join(alias.name.split(".")[:-1])
                    if not within(me, owner):
                        found.append(f"{me} imports {alias.name}")
    for node in ast.walk(tree):  # module._name, read through an imported module of ours
        if (isinstance(node, ast.Attribute) and isinstance(node.value, ast.Name) and node.value.id in modules
                and private(node.attr) and modules[node.value.id].startswith("lwprfq")):
            owner = modules[node.value.id]
            sub = (CHECKOUT / Path(*owner.split("."), node.attr)).with_suffix(".py").exists()
            if not (sub and within(me, owner)):
                found.append(f"{me} reads {owner}.{node.attr}")
    return found


def test_no_module_uses_another_packages_private_names():
    found = [line for path in sorted(PACKAGE.rglob("*.py")) for line in crossings(path)]
    assert found == []


def test_the_private_name_check_catches_what_it_should(tmp_path, monkeypatch):
    fake = PACKAGE / "experiments" / "_house_probe.py"
    fake.write_text("from . import paper\nfrom ..lwpr._kernels import W_UPDATE\nx = paper._hidden\n")
    try:
        assert crossings(fake) == ["lwprfq.experiments._house_probe imports lwprfq.lwpr._kernels",
                                   "lwprfq.experiments._house_probe reads lwprfq.experiments.paper._hidden"]
    finally:
        fake.unlink()


#: the modules whose docstrings carry Examples, run as doctests
DOCTESTED = ["lwprfq.lwpr.model", "lwprfq.fitted_q", "lwprfq.envs.mountain_car", "lwprfq.envs.pendulum",
             "lwprfq.envs.product", "lwprfq.datasets", "lwprfq.arm", "lwprfq.wrappers"]


@pytest.mark.parametrize("name", DOCTESTED)
def test_the_examples_in_the_docstrings_run(name):
    module = importlib.import_module(name)
    result = doctest.testmod(module, optionflags=doctest.NORMALIZE_WHITESPACE | doctest.ELLIPSIS)
    assert result.attempted > 0 and result.failed == 0
