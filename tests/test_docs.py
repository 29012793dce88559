"""The documentation: no paragraph kept in two files, every relative link resolving."""

from __future__ import annotations

import re
from collections import defaultdict
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PAGES = sorted([ROOT / "README.md", ROOT / "bench" / "README.md", ROOT / "results" / "README.md",
                *(ROOT / "docs").rglob("*.md")])


def paragraphs(text: str) -> list[str]:
    """Blocks between blank lines, whitespace-normalised; code fences and table rows left out."""
    text = re.sub(r"```.*?```", "", text, flags=re.DOTALL)
    blocks = [" ".join(b.split()) for b in re.split(r"\n\s*\n", text)]
    return [b for b in blocks if len(b) >= 160 and not b.startswith("|")]


def test_no_paragraph_stands_in_two_files():
    where = defaultdict(set)
    for page in PAGES:
        for block in paragraphs(page.read_text()):
            where[block].add(page.relative_to(ROOT).as_posix())
    twice = {block[:90]: sorted(pages) for block, pages in where.items() if len(pages) > 1}
    assert twice == {}


def test_every_relative_link_resolves():
    broken = []
    for page in PAGES:
        for target in re.findall(r"\]\(([^)\s]+)\)", page.read_text()):
            if re.match(r"[a-z]+://|#|mailto:", target):
                continue
            if not (page.parent / target.split("#")[0]).exists():
                broken.append(f"{page.relative_to(ROOT)}: {target}")
    assert broken == []


def test_the_readme_stays_short():
    assert len((ROOT / "README.md").read_text().splitlines()) <= 200
