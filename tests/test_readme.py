"""The code shown in README.md and in the user guide runs as shown and prints what the page says it prints."""

from __future__ import annotations

import contextlib
import io
import re
from pathlib import Path

import pytest

CHECKOUT = Path(__file__).resolve().parents[1]
README = CHECKOUT / "README.md"
#: the guide's own pages (most of the guide includes the README's sections, whose blocks are run from the README)
GUIDE = sorted((CHECKOUT / "docs" / "guide").glob("*.md"))
PYTHON_BLOCK = re.compile(r"```python\n(.*?)```\n(?:\nIt prints:\n\n```text\n(.*?)```\n)?", re.S)


def blocks(page: Path) -> list[tuple[str, str]]:
    """Every python block of ``page``, with the output the page shows after it ("It prints:" and a text block)."""
    return PYTHON_BLOCK.findall(page.read_text())


BLOCKS = [(page, code, shown) for page in [README, *GUIDE] for code, shown in blocks(page)]


def test_every_python_block_shows_its_output():
    assert len(blocks(README)) >= 4 and all(shown for _, _, shown in BLOCKS)
    assert any(page.name == "minari.md" for page, _, _ in BLOCKS)


@pytest.mark.parametrize("page, block, shown", BLOCKS,
                         ids=[f"{page.stem}-block{i}" for i, (page, _, _) in enumerate(BLOCKS)])
def test_page_block_prints_what_it_shows(page, block, shown):
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        exec(compile(block, str(page), "exec"), {})
    assert out.getvalue() == shown
