"""The docs hold promises: every test they name exists, every link resolves, nothing outside is cited,
and every measured figure they quote is the generated one (docs/measured.json)."""

import importlib.util
import re
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
PAGES = [REPO / "README.md", *sorted((REPO / "docs").glob("*.md"))]
TESTS = "\n".join(p.read_text() for p in (REPO / "tests").rglob("test_*.py"))
_SPEC = importlib.util.spec_from_file_location("measured", REPO / "scripts" / "measured.py")
measured = importlib.util.module_from_spec(_SPEC)
_SPEC.loader.exec_module(measured)
#: A quoted figure: a number, its unit, and its key in parentheses, "0.91 s (`cold_process_cached_s`";
#: a key is a figure's name: it ends in _s, _ms or _ms_p95, or starts with speedup_ (not a test's name).
QUOTE = re.compile(r"(\d+(?:\.\d+)?)(?:\s?(ms|s|×))?\s+\(`((?!test_)\w+_(?:s|ms|ms_p95)|speedup_\w+)`")


def misquoted(text: str, figures: dict[str, dict]) -> list[str]:
    """Each figure ``text`` quotes that is not the source's value at the quote's precision, or its unit."""
    wrong = []
    for number, unit, key in QUOTE.findall(text):
        entry = figures.get(key)
        decimals = len(number.partition(".")[2])
        if entry is None or f"{entry['value']:.{decimals}f}" != number or unit not in ("", entry["unit"]):
            wrong.append(f"{number} {unit} ({key}): source {entry and (entry['value'], entry['unit'])}")
    return wrong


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


def test_every_measured_figure_the_docs_quote_is_the_generated_one():
    figures = measured.load()
    pages = [*PAGES, REPO / "Makefile", REPO / "Snakefile"]
    wrong = {p.name: misquoted(p.read_text(), figures) for p in pages}
    assert {name: w for name, w in wrong.items() if w} == {}
    page = measured.PAGE.read_text()
    assert page == measured.render_page(page, figures), "run: python scripts/measured.py render"
    assert all(f"| `{key}` |" in page for key in figures)


def test_the_figure_check_finds_a_changed_number_a_wrong_unit_and_an_unknown_key():
    figures = {"cold_process_cached_s": {"value": 0.9134, "unit": "s", "command": "make bench", "what": "x"}}
    assert misquoted("0.91 s (`cold_process_cached_s`) or 1\n  (`cold_process_cached_s`)", figures) == []
    for text in ("1.3 s (`cold_process_cached_s`)", "0.91 ms (`cold_process_cached_s`)", "3 s\n(`start_s`)"):
        assert len(misquoted(text, figures)) == 1, text


@pytest.mark.parametrize(
    "page, opening",
    [("api.md", "`list(CONTROLLERS)` names them all ("), ("configuration.md", "one option per controller (")],
)
def test_the_docs_lists_of_controllers_name_every_registered_one_in_its_order(page, opening):
    from slipplan.tracking.controllers import CONTROLLERS

    text = " ".join((REPO / "docs" / page).read_text().split())
    listed = text.split(opening, 1)[1].split(")", 1)[0]
    assert re.findall(r"`(\w+)`", listed) == list(CONTROLLERS)
