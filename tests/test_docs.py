"""The documentation site builds with no warning, and renders in a real browser.

The build is Sphinx's with warnings as errors and every cross-reference
resolved (``-W -n``), as the README gives it.  The browser is Chromium,
headless, driven by Playwright: the start page, a notebook page with its
figures, the claims ledger and the API page of ``LWPR`` must show every image,
link only to pages and anchors that exist, and raise no script error.  The
screenshots are kept beside the built site (``_build/screenshots``) to be
looked at.  ``.ci/run`` installs Debian's chromium where it is missing and
sets ``LWPRFQ_REQUIRE_BROWSER=1``, so that there a missing browser fails the
test instead of skipping it.
"""

from __future__ import annotations

import functools
import html.parser
import http.server
import json
import os
import shutil
import subprocess
import sys
import threading
import urllib.parse
from pathlib import Path

import pytest

CHECKOUT = Path(__file__).resolve().parents[1]
DOCS = CHECKOUT / "docs"
#: the pages the browser opens: the start page, a notebook with figures, the ledger, the API page of LWPR, and
#: the results with every committed figure
PAGES = ("index.html", "replication/02_mountain_car_figures.html", "replication/ledger.html", "api/lwpr.html",
         "replication/results.html")
#: Chromium as root in a closed network: no sandbox, no GPU, none of its calls home (refused here, slowly)
CHROMIUM_ARGS = ["--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run", "--disable-background-networking",
                 "--disable-component-update", "--disable-sync"]

pytestmark = pytest.mark.xdist_group("docs")


@pytest.fixture(scope="module")
def site(tmp_path_factory) -> Path:
    """The site, built from the checkout into a scratch folder (the doctree cache too); in the checkout the build
    writes only the linked reports of ``docs/_generated/``, which git ignores."""
    out = tmp_path_factory.mktemp("docs")
    proc = subprocess.run([sys.executable, "-m", "sphinx", "-W", "--keep-going", "-n", "-q", "-b", "html",
                           "-d", str(out / "doctrees"), str(DOCS), str(out / "html")],
                          capture_output=True, text=True, cwd=CHECKOUT)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert "WARNING" not in proc.stderr and "ERROR" not in proc.stderr, proc.stderr
    return out / "html"


def test_the_site_builds_with_every_page_and_name(site):
    notebooks = sorted(p.stem for p in (CHECKOUT / "notebooks").glob("*.ipynb"))
    assert notebooks and all((site / "replication" / f"{n}.html").exists() for n in notebooks)
    for n in notebooks:  # a table a notebook displays is a table on its page, not its Markdown text
        page = (site / "replication" / f"{n}.html").read_text()
        assert "<p>| " not in page, n
    assert (site / "replication" / "01_table1_inverted_pendulum.html").read_text().count("<table") >= 3
    lwpr = (site / "api" / "lwpr.html").read_text()
    assert 'id="lwprfq.lwpr.model.LWPR"' in lwpr and 'id="lwprfq.lwpr.model.LWPR.predict_jacobian"' in lwpr
    # every name `import lwprfq` gives is documented, once, where it is defined
    import lwprfq

    documented = "".join(p.read_text() for p in (site / "api").glob("*.html"))
    for name in set(lwprfq.__all__) - {"__version__"}:
        obj = getattr(lwprfq, name)
        assert documented.count(f'id="{obj.__module__}.{obj.__qualname__}"') == 1, name


def test_every_guide_page_is_linked_from_the_guide_and_the_start_page(site):
    start, guide = (site / "index.html").read_text(), (site / "guide" / "index.html").read_text()
    for page in sorted((DOCS / "guide").glob("*.md")):
        if page.stem != "index":
            assert f'href="guide/{page.stem}.html"' in start and f'href="{page.stem}.html"' in guide, page.name


def stray_outputs(notebook: Path) -> list[str]:
    """The outputs of ``notebook`` a reader should not see: a cell's bare return value that is not a table (the
    ``(0.0, 12.0)`` of ``ax.set_ylim``, a matplotlib object), and anything written to standard error."""
    stray = []
    for i, cell in enumerate(json.loads(notebook.read_text())["cells"]):
        for out in cell.get("outputs", []):
            if out["output_type"] == "execute_result" and "text/markdown" not in out["data"]:
                stray.append(f"{notebook.name} cell {i}: {''.join(out['data'].get('text/plain', ''))[:60]}")
            if out["output_type"] == "stream" and out["name"] == "stderr":
                stray.append(f"{notebook.name} cell {i}: stderr {''.join(out['text'])[:60]}")
    return stray


def test_the_notebooks_show_no_stray_outputs(tmp_path):
    assert [s for nb in sorted((CHECKOUT / "notebooks").glob("*.ipynb")) for s in stray_outputs(nb)] == []
    bad = tmp_path / "bad.ipynb"  # the check sees what it should
    bad.write_text(json.dumps({"cells": [{"cell_type": "code", "outputs": [
        {"output_type": "execute_result", "data": {"text/plain": "(0.0, 12.0)"}},
        {"output_type": "stream", "name": "stderr", "text": "UserWarning"}]}]}))
    assert len(stray_outputs(bad)) == 2


class Links(html.parser.HTMLParser):
    """The ids of a page and the targets of its links."""

    def __init__(self):
        super().__init__()
        self.ids, self.hrefs = set(), []

    def handle_starttag(self, tag, attrs):
        attrs = dict(attrs)
        if attrs.get("id"):
            self.ids.add(attrs["id"])
        if tag == "a" and attrs.get("href"):
            self.hrefs.append(attrs["href"])


def parsed(path: Path) -> Links:
    links = Links()
    links.feed(path.read_text())
    return links


def internal_targets(site: Path, page: str) -> list[tuple[Path, str]]:
    """(file, anchor) of every link of ``page`` that stays in the site."""
    out = []
    for href in parsed(site / page).hrefs:
        url = urllib.parse.urlsplit(href)
        if url.scheme or url.netloc or href.startswith("mailto:"):
            continue
        file = (site / page).parent / urllib.parse.unquote(url.path) if url.path else site / page
        out.append((file.resolve(), url.fragment))
    return out


def test_every_internal_link_of_the_checked_pages_resolves(site):
    broken = []
    for page in PAGES:
        for file, anchor in internal_targets(site, page):
            target = file / "index.html" if file.is_dir() else file
            if not target.exists() or (anchor and target.suffix == ".html" and anchor not in parsed(target).ids):
                broken.append(f"{page} -> {target.relative_to(site.resolve())}#{anchor}")
    assert not broken, broken


def browser() -> str | None:
    """The Chromium to drive: ``$LWPRFQ_BROWSER``, else Debian's."""
    return os.environ.get("LWPRFQ_BROWSER") or shutil.which("chromium") or shutil.which("chromium-browser")


@pytest.fixture(scope="module")
def served(site):
    """The built site on a loopback HTTP server, as a reader's browser gets it."""
    handler = functools.partial(QuietHandler, directory=str(site))
    server = http.server.ThreadingHTTPServer(("127.0.0.1", 0), handler)
    thread = threading.Thread(target=server.serve_forever, daemon=True)
    thread.start()
    yield f"http://127.0.0.1:{server.server_address[1]}"
    server.shutdown()


class QuietHandler(http.server.SimpleHTTPRequestHandler):
    def log_message(self, *args):  # the test reports what failed; the server's log is noise
        pass


def test_the_pages_render_in_headless_chromium(site, served):
    chromium = browser()
    if chromium is None:
        if os.environ.get("LWPRFQ_REQUIRE_BROWSER"):
            pytest.fail("LWPRFQ_REQUIRE_BROWSER is set but no chromium was found (apt-get install chromium)")
        pytest.skip("no chromium here (Debian: apt-get install chromium); .ci/run installs it")
    from playwright.sync_api import sync_playwright

    shots = site.parent / "screenshots"
    shots.mkdir(exist_ok=True)
    problems = []
    with sync_playwright() as p:
        chrome = p.chromium.launch(executable_path=chromium, args=CHROMIUM_ARGS)
        for page_path in PAGES:
            page = chrome.new_page(viewport={"width": 1280, "height": 900})
            errors, failed = [], []
            page.on("pageerror", lambda err, errors=errors: errors.append(str(err)))
            page.on("console", lambda msg, errors=errors: errors.append(msg.text) if msg.type == "error" else None)
            page.on("requestfailed", lambda req, failed=failed: failed.append(req.url))
            response = page.goto(f"{served}/{page_path}", wait_until="load")
            images = page.evaluate("""() => Array.from(document.images).map(
                img => ({src: img.currentSrc || img.src, ok: img.complete && img.naturalWidth > 0}))""")
            page.screenshot(path=str(shots / (page_path.replace("/", "_") + ".png")), full_page=False)
            problems += [f"{page_path}: HTTP {response.status}"] * (response.status != 200)
            problems += [f"{page_path}: script error {e}" for e in errors]
            problems += [f"{page_path}: request failed {u}" for u in failed]
            problems += [f"{page_path}: image did not load {i['src']}" for i in images if not i["ok"]]
            if page_path.startswith("replication/02"):
                problems += [f"{page_path}: only {len(images)} images"] * (len(images) < 4)  # figures 1 to 4
            if page_path == "replication/results.html":  # every figure the README's results show
                wanted = {p.name for p in (CHECKOUT / "paper_figures").glob("*.png")}
                shown = {i["src"].rsplit("/", 1)[-1] for i in images}
                problems += [f"{page_path}: {name} not shown" for name in sorted(wanted - shown)
                             if f"paper_figures/{name}" in (CHECKOUT / "README.md").read_text()]
            page.close()
        chrome.close()
    assert not problems, problems
