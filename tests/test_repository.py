"""What a repository of this kind carries: its licence, how to cite it, and the protocol its experiments follow."""

from __future__ import annotations

import subprocess
import tomllib

import pytest
import yaml

import lwprfq
from lwprfq.__main__ import CHECKOUT
from lwprfq.reporting import claims

ROOT = CHECKOUT


def test_the_licence_file_is_the_licence_pyproject_declares():
    declared = tomllib.loads((CHECKOUT / "pyproject.toml").read_text())["project"]["license"]
    assert declared == "MIT" and (CHECKOUT / "LICENSE").read_text().startswith("MIT License\n")


def test_the_citation_file_cites_this_version_and_the_paper_it_replicates():
    citation = yaml.safe_load((CHECKOUT / "CITATION.cff").read_text())
    assert citation["cff-version"] == "1.2.0" and citation["type"] == "software"
    assert citation["version"] == lwprfq.__version__ and citation["license"] == "MIT"
    titles = [ref["title"] for ref in citation["references"]]
    assert titles[0] == "A Non-Parametric Approach to Approximate Dynamic Programming"
    assert all(ref["authors"] for ref in citation["references"])


def test_the_protocol_is_in_the_repository_and_every_pointer_to_it_resolves():
    protocol = (CHECKOUT / "docs" / "replication" / "protocol.md").read_text()
    for source in ("[paper]", "[ref]", "[choice]"):
        assert source in protocol
    assert "## Environments" in protocol and "## Evaluation criteria" in protocol
    texts = [CHECKOUT / "README.md", *sorted((CHECKOUT / "notebooks").glob("*.ipynb"))]
    for path in texts:
        text = path.read_text()
        assert "PROTOCOL.md" not in text, f"{path.name} points to a protocol file outside the repository"
    assert "docs/replication/protocol.md" in (CHECKOUT / "README.md").read_text()


def _git(*args) -> str:
    return subprocess.run(["git", "-C", str(ROOT), *args], check=True, capture_output=True, text=True).stdout.strip()


def _is_ancestor(older: str, newer: str) -> bool:
    return subprocess.run(["git", "-C", str(ROOT), "merge-base", "--is-ancestor", older, newer]).returncode == 0


def _history_or_skip():
    """The checks of the rules' order read git's history: a clone without it (``--depth``, an sdist) cannot say."""
    try:
        shallow = _git("rev-parse", "--is-shallow-repository")
    except (OSError, subprocess.CalledProcessError):
        pytest.skip("no git repository here: the rules' order is read from its history")
    if shallow != "false":
        pytest.skip("a shallow clone: the rules' order is read from the whole history (git fetch --unshallow)")


@pytest.mark.parametrize("name", sorted(claims.RULES))
def test_each_rule_names_the_commit_that_fixed_it_and_says_truly_whether_its_records_came_after(name):
    _history_or_skip()
    rule = claims.RULES[name]
    assert rule["line"] in (ROOT / rule["file"]).read_text()  # the rule as it stands is the one fixed then
    first = _git("log", "--reverse", "--format=%h %ad", "--date=short", "-S", rule["line"], "--", rule["file"])
    commit, date = first.splitlines()[0].split()
    assert _git("rev-parse", commit) == _git("rev-parse", rule["commit"]) and date == rule["date"], first
    added = [_git("log", "--reverse", "--format=%H", "--diff-filter=A", "--", f"data/results/{experiment}")
             for experiment in rule["judges"]]
    earliest = [h.splitlines()[0] for h in added if h]
    fixed = _git("rev-parse", rule["commit"])
    came_first = all(fixed != h and _is_ancestor(fixed, h) for h in earliest)
    assert came_first == rule["before_records"], (name, earliest)
