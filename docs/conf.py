"""Sphinx configuration of lwprfq's documentation site.

Built offline (``python -m sphinx -W -n -b html docs docs/_build/html``): the
theme ships its assets, nothing is fetched, and the notebooks are rendered
with the outputs committed in them (``nbval`` reruns them in the test suite;
here they are not executed).  ``tests/test_docs.py`` builds it with warnings
as errors and every cross-reference resolved.
"""

from __future__ import annotations

import importlib
import inspect
import re
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))  # the checkout's lwprfq, whether or not it is installed

from lwprfq import __version__  # noqa: E402
from lwprfq.reporting.files import README_END, README_START  # noqa: E402

project = "lwprfq"
author = "the lwprfq developers"
copyright = "2026, the lwprfq developers"
version = release = __version__

extensions = [
    "sphinx.ext.autodoc",
    "sphinx.ext.mathjax",
    "sphinx.ext.autosummary",
    "numpydoc",
    "myst_nb",
]

exclude_patterns = ["_build", "_generated", "**.ipynb_checkpoints"]
source_suffix = {".md": "myst-nb", ".ipynb": "myst-nb"}

# the notebooks as committed: their outputs are the records' (nbval checks them), nothing is executed here
nb_execution_mode = "off"
# a table a notebook displays (lwprfq.reporting.markdown) is Markdown with pipes: rendered as MyST, not CommonMark
nb_render_markdown_format = "myst"
myst_enable_extensions = ["dollarmath"]
myst_heading_anchors = 3
# a notebook's first heading is its title; its later '#' headings are sections of that page
myst_title_to_header = False
suppress_warnings = ["myst.header"]

autodoc_default_options = {"members": True, "show-inheritance": True}
autodoc_member_order = "bysource"
autodoc_inherit_docstrings = False  # gymnasium's own docstrings are gymnasium's to render
autodoc_typehints = "none"  # the numpydoc Parameters sections say the types
numpydoc_show_class_members = False
numpydoc_xref_param_type = False
numpydoc_validation_checks = set()

nitpicky = True
# names of other libraries: there is no inventory of theirs offline, so their references are left as text
nitpick_ignore_regex = [
    (r"py:.*", r"(numpy|np|scipy|gymnasium|sklearn|minari|joblib|dask|matplotlib|numba|pathlib|tqdm)(\..*)?"),
    (r"py:.*", r"(Path|Generator|SeedSequence|EnvSpec|Axes|Figure|Client|dataclass)"),
]

html_theme = "pydata_sphinx_theme"
html_title = f"lwprfq {version}"
html_theme_options = {
    "navigation_with_keys": False,
    "logo": {"text": "lwprfq"},
    "show_toc_level": 2,
    "secondary_sidebar_items": ["page-toc"],
}
html_static_path = ["_static"]
html_favicon = "_static/lwprfq.svg"
html_logo = "_static/lwprfq.svg"
# the page starts light (the reader's switch stays); without it the theme reports an empty mode as an error
html_context = {"default_mode": "light"}
html_show_sourcelink = False


def canonical(target: str) -> str | None:
    """Where the object that ``target`` names is documented: its module's name and its qualified name.

    The public names are re-exported (``lwprfq.LWPR`` is ``lwprfq.lwpr.model.LWPR``); the API reference
    documents each object once, in the module that defines it, and references through any other path
    (the docstrings use the shortest one a user imports) are sent there.
    """
    parts = target.split(".")
    for cut in range(len(parts) - 1, 0, -1):
        try:
            obj = importlib.import_module(".".join(parts[:cut]))
        except ImportError:
            continue
        try:
            for name in parts[cut:]:
                owner, obj = obj, getattr(obj, name)
        except AttributeError:
            return None
        if inspect.ismodule(obj):
            return obj.__name__
        if inspect.isclass(obj) or inspect.isfunction(obj):
            return f"{obj.__module__}.{obj.__qualname__}"
        if inspect.isclass(owner):  # a method, property or attribute: its class's canonical name
            home = canonical(f"{owner.__module__}.{owner.__qualname__}")
            return f"{home}.{parts[-1]}" if home else None
        return None
    return None


def resolve_alias(app, env, node, contnode):
    """Resolve a Python reference the domain did not: through a re-export, or relative to where it is written.

    A target is tried as written (``lwprfq.LWPR``), then in the module and class the reference is written in
    (``FittedQ`` in ``lwprfq.fitted_q``'s docstring), each sent to where the object is documented
    (:func:`canonical`); a module constant is found by its name alone when one documented object has it.
    """
    if node.get("refdomain") != "py":
        return None
    target, module, cls = node["reftarget"], node.get("py:module"), node.get("py:class")
    candidates = [target] if target.startswith("lwprfq") else []
    candidates += [f"{module}.{cls}.{target}"] * bool(module and cls) + [f"{module}.{target}"] * bool(module)
    py = env.get_domain("py")
    for candidate in candidates:
        home = canonical(candidate)
        if home is not None and home != target:
            found = py.resolve_xref(env, node["refdoc"], app.builder, node["reftype"], home, node, contnode)
            if found is not None:
                return found
    if not target.startswith("_"):
        fuzzy = node.deepcopy()
        fuzzy["refspecific"] = True
        return py.resolve_xref(env, node["refdoc"], app.builder, node["reftype"], target.split(".")[-1], fuzzy,
                               contnode)
    return None


#: a notebook named in the README's or the ledger's text, in code or not
NOTEBOOK = re.compile(r"`?notebooks/(\d\d_\w+)\.ipynb`?")


def with_notebook_links(text: str) -> str:
    """``text`` with every notebook it names a link to that notebook's page (beside ``replication/``'s pages)."""
    return NOTEBOOK.sub(lambda m: f"[{m.group(1)}]({m.group(1)}.ipynb)", text)


def write_if_changed(path: Path, text: str) -> None:
    """Write ``text`` unless ``path`` holds it already: an unchanged file keeps the incremental build's cache."""
    path.parent.mkdir(exist_ok=True)
    if not path.exists() or path.read_text() != text:
        path.write_text(text)


def linked_reports(app) -> None:
    """The claims ledger (``paper_figures/claims.md``) and the README's results, each notebook they name a link.

    Written to ``docs/_generated/`` (not sources: ``replication/ledger.md`` and ``results.md`` include them)
    at every build, so that the pages are the committed reports, whatever ``python -m lwprfq figures`` last
    wrote.  The results' figures are paths from the checkout's root, made relative to that folder.
    """
    out = Path(app.srcdir) / "_generated"
    write_if_changed(out / "claims.md", with_notebook_links((ROOT / "paper_figures" / "claims.md").read_text()))
    readme = (ROOT / "README.md").read_text()
    results = readme.split(README_START, 1)[1].split(README_END, 1)[0]
    results = with_notebook_links(results).replace("](paper_figures/", "](../../paper_figures/")
    write_if_changed(out / "results.md", results)


def setup(app):
    app.connect("builder-inited", linked_reports)
    app.connect("missing-reference", resolve_alias)
