"""The docs read as reference: within their lengths, no lab-notebook marks (clock times, dates,
commit hashes), no reference a reader of the repository cannot follow, and every link resolves."""

from __future__ import annotations

import re
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
DOCS = sorted((ROOT / "docs").glob("*.md"))
PAGES = [ROOT / "README.md", *DOCS]
MAX_LINES = {"README.md": 250, "control.md": 400, "performance.md": 400}
CLOCK_OR_DATE = re.compile(r"\b([01][0-9]|2[0-3]):[0-5][0-9]\b|\b20[0-9]{2}-[01][0-9]-[0-3][0-9]\b")
COMMIT = re.compile(r"\b(?=[0-9a-f]*[a-f])(?=[0-9a-f]*[0-9])[0-9a-f]{7,40}\b")
DANGLING = re.compile(r"\b[Ii]ssue [0-9]+|\bSPEC\b")
LINK = re.compile(r"\]\(([^)\s]+)\)")


def tracked(*patterns: str) -> list[Path]:
    names = subprocess.run(["git", "ls-files", *patterns], cwd=ROOT, capture_output=True,
                           text=True, check=True).stdout.split()
    return [ROOT / name for name in names]


def anchor(heading: str) -> str:
    """GitHub's anchor of a Markdown heading."""
    text = re.sub(r"[`*_]", "", heading.strip().lower())
    return re.sub(r"[^\w\- ]", "", text).replace(" ", "-")


def anchors(page: Path) -> set[str]:
    text = re.sub(r"```.*?```", "", page.read_text(), flags=re.S)
    return {anchor(m) for m in re.findall(r"^#+ (.+)$", text, flags=re.M)}


@pytest.mark.parametrize("page", PAGES, ids=lambda p: p.name)
def test_each_page_is_within_its_length(page):
    assert len(page.read_text().splitlines()) <= MAX_LINES.get(page.name, 400)


@pytest.mark.parametrize("page", PAGES, ids=lambda p: p.name)
def test_no_page_carries_a_clock_time_a_date_or_a_commit_hash(page):
    text = page.read_text()
    assert CLOCK_OR_DATE.findall(text) == []
    assert COMMIT.findall(text) == []


def test_code_config_and_docs_cite_nothing_outside_the_repository():
    files = tracked("*.py", "*.yaml", "*.md", "*.sh", "*.xml", "*.cfg")
    found = [f"{path.relative_to(ROOT)}:{number}" for path in files
             if path.name != Path(__file__).name
             for number, line in enumerate(path.read_text().splitlines(), 1)
             if DANGLING.search(line)]
    assert found == []


@pytest.mark.parametrize("page", PAGES, ids=lambda p: p.name)
def test_every_link_resolves_to_a_file_and_its_heading(page):
    broken = []
    for target in LINK.findall(page.read_text()):
        if target.startswith(("http://", "https://", "mailto:")):
            continue
        path, _, fragment = target.partition("#")
        linked = (page.parent / path).resolve() if path else page
        if not linked.exists():
            broken.append(target)
        elif fragment and linked.suffix == ".md" and fragment not in anchors(linked):
            broken.append(target)
    assert broken == []


def test_the_checks_catch_what_they_look_for():
    assert CLOCK_OR_DATE.search("At 17:30 on 2026-12-18") and not CLOCK_OR_DATE.search("1:30 V")
    assert COMMIT.search("built at cb6ab6f") and not COMMIT.search("4167000 and deadbeef")
    number = 14  # built, so that this file itself cites nothing
    assert DANGLING.search(f"see issue {number}") and DANGLING.search(f"SPEC {'section'} 6")
    assert anchor("Identifying a stage: the excitation node") == (
        "identifying-a-stage-the-excitation-node")
