"""The hand-written Markdown (README, docs/, the results' READMEs) links only to files and
headings that exist."""

from __future__ import annotations

import re
import subprocess
from collections.abc import Iterator
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
# the reports a command writes (their links follow the run files, some not committed)
GENERATED = re.compile(r"^results/.+/(?!README\.md$)[^/]+\.md$")
LINK = re.compile(r"\]\(([^)\s]+)\)")
HEADING = re.compile(r"^#{1,6}\s+(.*?)\s*#*\s*$", re.M)


def _prose(path: Path) -> str:
    """The file without its fenced code blocks (their brackets are not links)."""
    return re.sub(r"^```.*?^```", "", path.read_text(encoding="utf-8"), flags=re.S | re.M)


def _slug(heading: str) -> str:
    """GitHub's anchor of a heading: lower case, punctuation dropped, spaces to hyphens."""
    return re.sub(r"[^\w\- ]", "", heading.strip().lower()).replace(" ", "-")


def anchors(path: Path) -> Iterator[str]:
    """The anchors of a file's headings (a repeated heading gets -1, -2...)."""
    seen: dict[str, int] = {}
    for m in HEADING.finditer(_prose(path)):
        s = _slug(m.group(1))
        seen[s] = seen.get(s, 0) + 1
        yield s if seen[s] == 1 else f"{s}-{seen[s] - 1}"


def broken_links(files: list[Path], root: Path) -> list[str]:
    """``file: link`` for each relative link whose file or heading does not exist."""
    bad = []
    for f in files:
        for link in LINK.findall(_prose(f)):
            if re.match(r"[a-z][a-z0-9+.-]*:", link):  # http:, mailto: ...
                continue
            path, _, frag = link.partition("#")
            target = (f.parent / path) if path else f
            if not target.exists():
                bad.append(f"{f.relative_to(root)}: {link} (no such file)")
            elif frag and target.suffix == ".md" and frag not in set(anchors(target)):
                bad.append(f"{f.relative_to(root)}: {link} (no such heading)")
    return bad


def _hand_written() -> list[Path]:
    out = subprocess.run(["git", "ls-files", "*.md"], cwd=ROOT, capture_output=True,
                         text=True, check=True).stdout.split()
    return [ROOT / f for f in out if not GENERATED.match(f)]


def test_hand_written_markdown_links_resolve():
    files = _hand_written()
    assert any(f.name == "README.md" and f.parent == ROOT for f in files)
    assert len(files) > 10
    assert broken_links(files, ROOT) == []


def test_broken_links_are_found(tmp_path):
    (tmp_path / "b.md").write_text("# One heading\n\n## The `noise` sweep (30 seeds)\n")
    a = tmp_path / "a.md"
    a.write_text("[ok](b.md#one-heading) [ok](b.md#the-noise-sweep-30-seeds) "
                 "[web](https://example.org/x) [self](#top)\n\n# Top\n\n"
                 "[gone](c.md) [nohead](b.md#two)\n```\n[code](not-a-link.md)\n```\n")
    assert broken_links([a], tmp_path) == ["a.md: c.md (no such file)",
                                           "a.md: b.md#two (no such heading)"]
