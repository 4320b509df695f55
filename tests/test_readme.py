"""The code shown in README.md runs as shown and prints what the README says it prints."""

from __future__ import annotations

import contextlib
import io
import re
from pathlib import Path

import pytest

README = Path(__file__).resolve().parents[1] / "README.md"
#: every python block, with the output the README shows after it ("It prints:" and a text block)
BLOCKS = re.findall(r"```python\n(.*?)```\n(?:\nIt prints:\n\n```text\n(.*?)```\n)?", README.read_text(), re.S)


def test_every_python_block_shows_its_output():
    assert len(BLOCKS) >= 4 and all(shown for _, shown in BLOCKS)


@pytest.mark.parametrize("block, shown", BLOCKS, ids=[f"block{i}" for i in range(len(BLOCKS))])
def test_readme_block_prints_what_it_shows(block, shown):
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        exec(compile(block, str(README), "exec"), {})
    assert out.getvalue() == shown
