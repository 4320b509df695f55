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
    proc = subprocess.run([sys.executable, "-m", "ruff", "check", "lwprfq", "tests", "conftest.py", "docs/conf.py"],
                          capture_output=True, text=True, cwd=CHECKOUT)
    assert proc.returncode == 0, proc.stdout + proc.stderr


def module_name(path: Path) -> str:
    parts = path.relative_to(CHECKOUT).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def private(name: str) -> bool:
    return name.startswith("_") and not (name.startswith("__") and name.endswith("__"))


def within(importer: str, owner: str) -> bool:
    """Whether ``importer`` lies in the package ``owner`` or below it."""
    return importer == owner or importer.startswith(owner + ".")


def import_target(node: ast.ImportFrom, here: str) -> str:
    """The absolute module a ``from ... import`` names, from the package ``here`` it is written in."""
    if not node.level:
        return node.module
    base = here.split(".")
    return ".".join(base[: len(base) - node.level + 1] + ([node.module] if node.module else []))


def is_module(full: str) -> bool:
    path = CHECKOUT / Path(*full.split("."))
    return path.is_dir() or path.with_suffix(".py").exists()


def from_import_crossings(node: ast.ImportFrom, me: str, here: str, modules: dict) -> list[str]:
    """The private modules and names one ``from ... import`` takes from outside their package."""
    target = import_target(node, here)
    parts = target.split(".")
    found = [f"{me} imports {target}" for i, part in enumerate(parts)  # a private module on the way
             if private(part) and not within(me, ".".join(parts[:i]))]
    for alias in node.names:
        full = f"{target}.{alias.name}"
        module = is_module(full)
        if private(alias.name) and not module:
            found.append(f"{me} imports the private name {full}")
        elif private(alias.name) and not within(me, target):
            found.append(f"{me} imports the private module {full}")
        if module:
            modules[alias.asname or alias.name] = full
    return found


def crossings(path: Path, me: str | None = None, source: str | None = None) -> list[str]:
    """Every private module or name that ``path`` imports or reads from outside its owner's package.

    ``me`` and ``source`` stand for the module's name and text (a probe's, which lives outside the package).
    """
    me = me or module_name(path)
    here = me if path.name == "__init__.py" else me.rpartition(".")[0]
    tree = ast.parse(source if source is not None else path.read_text())
    found, modules = [], {}
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom):
            found += from_import_crossings(node, me, here, modules)
        elif isinstance(node, ast.Import):
            found += [f"{me} imports {alias.name}" for alias in node.names
                      if alias.name.startswith("lwprfq") and any(private(p) for p in alias.name.split("."))
                      and not within(me, alias.name.rpartition(".")[0])]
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


def test_the_private_name_check_catches_what_it_should(tmp_path):
    # the probe is parsed as if it were lwprfq/experiments/_house_probe.py, but lives in a scratch folder:
    # no file appears in the package while the other tests (and ruff) run beside this one
    source = "from . import paper\nfrom ..lwpr._learning import W_UPDATE\nx = paper._hidden\n"
    probe = tmp_path / "_house_probe.py"
    probe.write_text(source)
    assert crossings(probe, "lwprfq.experiments._house_probe") == [
        "lwprfq.experiments._house_probe imports lwprfq.lwpr._learning",
        "lwprfq.experiments._house_probe reads lwprfq.experiments.paper._hidden"]
    assert not (PACKAGE / "experiments" / "_house_probe.py").exists()


def defined_private(tree: ast.AST) -> set[str]:
    """The private names a module defines: functions, classes, module names, attributes it sets on ``self``
    or ``cls``, and strings that name them (``__slots__``, ``getattr``)."""
    out = set()
    for node in ast.walk(tree):
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)):
            out.add(node.name)
        elif (isinstance(node, ast.Attribute) and isinstance(node.ctx, ast.Store)
              and isinstance(node.value, ast.Name) and node.value.id in ("self", "cls")):
            out.add(node.attr)
        elif isinstance(node, ast.Name) and isinstance(node.ctx, ast.Store):
            out.add(node.id)
        elif isinstance(node, ast.Constant) and isinstance(node.value, str):
            out.add(node.value)
    return {name for name in out if private(name)}


def private_uses(source: str, me: str) -> list[str]:
    """Every private attribute that module ``me`` reads or sets on an object other than ``self``/``cls`` and
    does not define itself: another module's private method or state, used through an object."""
    tree = ast.parse(source)
    mine = defined_private(tree)
    found = []
    for node in ast.walk(tree):
        if not (isinstance(node, ast.Attribute) and private(node.attr)) or node.attr in mine:
            continue
        owner = node.value
        if isinstance(owner, ast.Name) and owner.id in ("self", "cls"):
            continue  # a subclass's hook or its own state (QLearner's subclasses plug in so)
        if isinstance(owner, ast.Call) and isinstance(owner.func, ast.Name) and owner.func.id == "super":
            continue
        found.append(f"{me} line {node.lineno}: {ast.unparse(node)}")
    return found


def test_no_module_uses_another_modules_private_methods_or_state():
    found = [line for path in sorted(PACKAGE.rglob("*.py"))
             for line in private_uses(path.read_text(), module_name(path))]
    assert found == []


def test_the_private_method_check_catches_what_it_should():
    source = ("class Own:\n    def _mine(self):\n        return self._state\n\n"
              "def f(model, store, own: Own):\n    own._mine()\n    store._cache = 1\n"
              "    return model._predict_checked(store)\n")
    assert private_uses(source, "probe") == ["probe line 7: store._cache", "probe line 8: model._predict_checked"]


#: the layers, bottom first: a module may import from its own layer and those below it, never above
LAYERS = ("utils", "lwpr", "envs", "fitted_q", "experiments", "reporting")
#: top-level modules: the package's own (its version, its lazy names) and the command line over everything
TOP = {"lwprfq": -1, "lwprfq._version": -1, "lwprfq.__main__": len(LAYERS)}


def layer(module: str) -> int:
    if module in TOP:
        return TOP[module]
    return LAYERS.index(module.split(".")[1])


def lazy_exports() -> dict[str, str]:
    """``name -> module`` of the names ``lwprfq`` re-exports lazily (its ``__getattr__``)."""
    tree = ast.parse((PACKAGE / "__init__.py").read_text())
    table = next(node.value for node in tree.body if isinstance(node, ast.Assign)
                 and any(getattr(t, "id", None) == "_EXPORTS" for t in node.targets))
    return {name: f"lwprfq.{module}" for name, module in ast.literal_eval(table).items()}


def imports_of(path: Path, source: str | None = None) -> set[str]:
    """The lwprfq modules that ``path`` imports, anywhere in it (inside functions too); ``from lwprfq import X``
    counts as an import of the module that defines ``X`` (the package's lazy re-export hides it)."""
    me = module_name(path)
    here = me if path.name == "__init__.py" else me.rpartition(".")[0]
    lazy = lazy_exports() if me != "lwprfq" else {}
    found = set()
    for node in ast.walk(ast.parse(path.read_text() if source is None else source)):
        if isinstance(node, ast.ImportFrom):
            target = import_target(node, here)
            found |= {lazy[a.name] if target == "lwprfq" and a.name in lazy
                      else f"{target}.{a.name}" if is_module(f"{target}.{a.name}") else target for a in node.names}
        elif isinstance(node, ast.Import):
            found |= {alias.name for alias in node.names}
    return {m for m in found if m.split(".")[0] == "lwprfq"} - {me}


def import_graph() -> dict[str, set[str]]:
    return {module_name(path): imports_of(path) for path in sorted(PACKAGE.rglob("*.py"))}


def test_the_folders_are_the_layers():
    top = sorted(p.name for p in PACKAGE.iterdir() if p.name != "__pycache__")
    assert top == sorted(["__init__.py", "__main__.py", "_version.py", *LAYERS])


def test_no_module_imports_a_layer_above_its_own():
    found = [f"{m} imports {t}" for m, targets in import_graph().items() for t in sorted(targets)
             if layer(t) > layer(m)]
    assert found == []


def reachable(graph: dict[str, set[str]], start: str) -> set[str]:
    """Every module ``start`` imports, directly or through others."""
    seen, stack = set(), [start]
    while stack:
        for w in graph.get(stack.pop(), ()):
            if w not in seen:
                seen.add(w)
                stack.append(w)
    return seen


def cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """The groups of modules that import one another, directly or round a circle."""
    reach = {v: reachable(graph, v) for v in graph}
    groups = {frozenset({v} | {w for w in reach[v] if v in reach.get(w, ())}) for v in graph if v in reach[v]}
    return sorted(sorted(g) for g in groups)


def package_edges(graph: dict[str, set[str]]) -> dict[str, set[str]]:
    """The graph without a package's imports of its own modules (``__init__`` gathering its names)."""
    return {m: {t for t in ts if not t.startswith(m + ".")} for m, ts in graph.items()}


def test_no_two_modules_import_each_other():
    assert cycles(package_edges(import_graph())) == []


def test_the_layer_and_cycle_checks_catch_what_they_should():
    # a lower layer reaching an upper one through the package's lazy re-exports is an import of that upper module
    lwpr_model = PACKAGE / "lwpr" / "model.py"
    through_package = imports_of(lwpr_model, "from lwprfq import FittedQ\nfrom .. import LWPR\n")
    assert through_package == {"lwprfq.fitted_q", "lwprfq.lwpr"}
    assert any(layer(t) > layer("lwprfq.lwpr.model") for t in through_package)
    assert cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]
    assert cycles({"a": {"b"}, "b": set()}) == []
    assert layer("lwprfq.lwpr.model") < layer("lwprfq.fitted_q.iteration") < layer("lwprfq.reporting.stats")


#: every module of the package: their docstrings' examples run as doctests, wherever they are
MODULES = sorted(module_name(path) for path in PACKAGE.rglob("*.py") if module_name(path) != "lwprfq.__main__")


@pytest.mark.parametrize("name", MODULES)
def test_the_examples_in_the_docstrings_run(name):
    module = importlib.import_module(name)
    result = doctest.testmod(module, optionflags=doctest.NORMALIZE_WHITESPACE | doctest.ELLIPSIS)
    assert result.failed == 0
    source = (CHECKOUT / Path(*name.split("."))).with_suffix(".py")
    source = source if source.exists() else source.with_suffix("") / "__init__.py"
    assert (result.attempted > 0) == (">>> " in source.read_text())  # no example left out of the run


#: the layers whose every public name carries an example: LWPR, the environments, Fitted-Q
API_LAYERS = ("lwprfq.lwpr", "lwprfq.envs", "lwprfq.fitted_q")
#: their modules that a user may import (not private): each says what it exports in ``__all__``
API_MODULES = [m for m in MODULES if m.startswith(API_LAYERS) and not any(private(p) for p in m.split("."))]


def public_names() -> list[tuple[str, str]]:
    """(module, name) for the package's ``__all__`` and the ``__all__`` of every module of the API layers."""
    names = [("lwprfq", n) for n in importlib.import_module("lwprfq").__all__ if n != "__version__"]
    for name in API_MODULES:
        module = importlib.import_module(name)
        assert hasattr(module, "__all__"), f"{name} does not say what it exports (__all__)"
        names += [(name, n) for n in module.__all__]
    return names


def test_every_public_class_and_function_has_an_example():
    missing = []
    for module, name in public_names():
        obj = getattr(importlib.import_module(module), name)
        if (isinstance(obj, type) or callable(obj)) and "Examples\n" not in (obj.__doc__ or ""):
            missing.append(f"{module}.{name}")
    assert not missing, f"no Examples section: {missing}"


def test_the_example_check_sees_what_it_should():
    assert "lwprfq.lwpr.cformat" in API_MODULES and "lwprfq.fitted_q.baselines.nfq" in API_MODULES
    assert "lwprfq.lwpr._learning" not in API_MODULES and "lwprfq.experiments.control" not in API_MODULES
    assert ("lwprfq.fitted_q.offline", "load_minari") in public_names()


def test_only_compiled_kernels_are_exempt_from_the_complexity_rule():
    exempt = []
    for path in sorted(PACKAGE.rglob("*.py")):
        lines = path.read_text().splitlines()
        for node in ast.walk(ast.parse("\n".join(lines))):
            if isinstance(node, ast.FunctionDef) and "noqa: C901" in lines[node.lineno - 1]:
                names = {ast.unparse(d).split(".")[-1].split("(")[0] for d in node.decorator_list}
                exempt.append((node.name, bool(names & {"jit", "jit_no_refcount", "inline", "njit"})))
    assert exempt and all(compiled for _, compiled in exempt), exempt
