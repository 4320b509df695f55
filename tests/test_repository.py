"""What a repository of this kind carries: its licence, how to cite it, and the protocol its experiments follow."""

from __future__ import annotations

import tomllib

import yaml

import lwprfq
from lwprfq.__main__ import CHECKOUT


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
