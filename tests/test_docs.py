"""The docs hold promises: every test they name exists, every link resolves, nothing outside is cited."""

import re
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
PAGES = [REPO / "README.md", *sorted((REPO / "docs").glob("*.md"))]
TESTS = "\n".join(p.read_text() for p in (REPO / "tests").rglob("test_*.py"))


@pytest.mark.parametrize("page", PAGES, ids=lambda p: p.name)
def test_every_test_a_page_names_exists(page):
    named = set(re.findall(r"`(test_\w+)`", page.read_text()))
    missing = sorted(name for name in named if f"def {name}(" not in TESTS)
    assert not missing, missing


@pytest.mark.parametrize("page", PAGES, ids=lambda p: p.name)
def test_every_link_of_a_page_resolves_inside_the_repository(page):
    for target in re.findall(r"\]\(([^)#]+)(?:#[^)]*)?\)", page.read_text()):
        assert (page.parent / target).resolve().exists(), target
    assert "READING.md" not in page.read_text() and "../shared" not in page.read_text()


def test_the_readme_is_a_front_door_of_at_most_200_lines():
    assert len((REPO / "README.md").read_text().splitlines()) <= 200
