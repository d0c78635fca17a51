"""The documentation's Python blocks run as written and print what the text says they print.

Every ```` ```python ```` block of ``README.md`` and ``docs/**/*.md`` is executed in a fresh
namespace; the ```` ```text ```` block that follows it (at most a blank line apart) is its
expected output, compared line by line after stripping trailing spaces. A Python block without
such an output block fails: every snippet states what it gives. The README's length (it is for
users: at most 200 lines) and the relative links of the documentation (files and headings) are
checked too.
"""

from __future__ import annotations

import contextlib
import io
import re
from dataclasses import dataclass
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
DOCUMENTS = [ROOT / "README.md", *sorted((ROOT / "docs").rglob("*.md"))]
README_MAX_LINES = 200
#: Lines between the end of a Python block and the start of its output block.
MAX_GAP = 1
FENCE = re.compile(r"^```(\S*)\s*$")
LINK = re.compile(r"\[[^\]]*\]\(([^)\s]+)\)")


@dataclass(frozen=True)
class Block:
    """A fenced block: its info string, its text and the lines it spans (1-based, fences included)."""

    info: str
    text: str
    first: int
    last: int


@dataclass(frozen=True)
class Snippet:
    """A Python block and the output its document states for it."""

    document: Path
    line: int
    code: str
    expected: str | None

    @property
    def label(self) -> str:
        return f"{self.document.relative_to(ROOT)}:{self.line}"


def fenced_blocks(markdown: str) -> list[Block]:
    """The top-level fenced blocks of a Markdown text, in order."""
    blocks: list[Block] = []
    opened: tuple[str, int] | None = None
    body: list[str] = []
    for number, line in enumerate(markdown.splitlines(), start=1):
        fence = FENCE.match(line)
        if opened is None:
            if fence:
                opened, body = (fence.group(1), number), []
        elif fence and not fence.group(1):
            blocks.append(Block(opened[0], "\n".join(body), opened[1], number))
            opened = None
        else:
            body.append(line)
    if opened is not None:
        raise ValueError(f"a fenced block opened at line {opened[1]} is never closed")
    return blocks


def snippets(document: Path) -> list[Snippet]:
    """The Python blocks of ``document``, each with the output block that follows it (or None)."""
    blocks = fenced_blocks(document.read_text(encoding="utf-8"))
    found = []
    for i, block in enumerate(blocks):
        if block.info != "python":
            continue
        after = blocks[i + 1] if i + 1 < len(blocks) else None
        expected = None
        if after is not None and after.info == "text" and after.first - block.last - 1 <= MAX_GAP:
            expected = after.text
        found.append(Snippet(document, block.first, block.text, expected))
    return found


def anchor(heading: str) -> str:
    """GitHub's anchor of a heading: lower case, punctuation dropped, spaces as hyphens."""
    return re.sub(r"[^\w\- ]", "", heading.strip().lower()).replace(" ", "-")


def anchors(document: Path) -> set[str]:
    """The anchors of the headings of ``document`` (outside fenced blocks)."""
    text = document.read_text(encoding="utf-8")
    for block in fenced_blocks(text):
        text = text.replace(block.text, "")
    return {anchor(line.lstrip("#")) for line in text.splitlines() if re.match(r"#{1,6} ", line)}


SNIPPETS = [s for document in DOCUMENTS for s in snippets(document)]


def test_the_readme_has_snippets() -> None:
    assert any(s.document.name == "README.md" for s in SNIPPETS)


@pytest.mark.parametrize("snippet", SNIPPETS, ids=[s.label for s in SNIPPETS])
def test_snippet_prints_what_the_document_states(snippet: Snippet) -> None:
    assert snippet.expected is not None, f"{snippet.label}: no ```text block with its output follows it"
    output = io.StringIO()
    with contextlib.redirect_stdout(output):
        exec(compile(snippet.code, snippet.label, "exec"), {"__name__": "__snippet__"})
    printed = [line.rstrip() for line in output.getvalue().strip().splitlines()]
    stated = [line.rstrip() for line in snippet.expected.strip().splitlines()]
    assert printed == stated


def test_the_readme_is_short() -> None:
    lines = len((ROOT / "README.md").read_text(encoding="utf-8").splitlines())
    assert lines <= README_MAX_LINES, f"README.md has {lines} lines (at most {README_MAX_LINES})"


@pytest.mark.parametrize("document", DOCUMENTS, ids=[str(d.relative_to(ROOT)) for d in DOCUMENTS])
def test_relative_links_resolve(document: Path) -> None:
    broken = []
    for target in LINK.findall(document.read_text(encoding="utf-8")):
        if re.match(r"[a-z]+:", target):
            continue
        file, _, fragment = target.partition("#")
        path = (document.parent / file).resolve() if file else document
        if not path.exists() or (fragment and path.is_file() and fragment not in anchors(path)):
            broken.append(target)
    assert not broken, f"{document.relative_to(ROOT)}: links to missing files or headings {broken}"
