"""Every relative link in the user-facing Markdown resolves to a file or folder of the repository."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
DOCS = sorted({ROOT / "README.md", ROOT / "bench" / "RESULTS.md", ROOT / "experiments" / "README.md",
               ROOT / "CHANGELOG.md", *(ROOT / "docs").rglob("*.md")})
LINK = re.compile(r"!?\[(?:[^\]\\]|\\.)*\]\(\s*<?([^)\s>]+)>?(?:\s+\"[^\"]*\")?\s*\)")
CODE = re.compile(r"```.*?```|`[^`\n]*`", re.S)


def relative_links(text: str) -> list[str]:
    """Targets of ``[text](target)`` and ``![alt](target)`` outside code, without URLs and anchors."""
    text = CODE.sub("", text)
    text = re.sub(r"(?m)^(?: {4}|\t).*$", "", text)  # indented code blocks
    out = []
    for target in LINK.findall(text):
        if re.match(r"^[a-z][a-z0-9+.-]*:", target, re.I) or target.startswith("#"):
            continue
        out.append(target.split("#", 1)[0])
    return out


def test_the_link_finder_finds_links_and_skips_code_and_urls():
    text = "[a](x/y.md#s) ![p](img.png) [u](https://e.org) [h](#top) `[c](no.md)`\n\n    [i](no2.md)\n"
    assert relative_links(text) == ["x/y.md", "img.png"]


@pytest.mark.parametrize("doc", DOCS, ids=[str(p.relative_to(ROOT)) for p in DOCS])
def test_relative_links_resolve(doc: Path):
    broken = [t for t in relative_links(doc.read_text(encoding="utf-8")) if not (doc.parent / t).exists()]
    assert not broken, f"{doc.relative_to(ROOT)}: broken links {broken}"
