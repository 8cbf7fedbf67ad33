"""The measured figures of the docs: one source, docs/measured.json, shown as a table in docs/performance.md.

    python scripts/measured.py bench benchmarks/results.json   # every figure of a `make bench` run
    python scripts/measured.py record KEY VALUE --command "time make test" [--what "..."] [--unit s]
    python scripts/measured.py render                          # rewrite docs/performance.md's table

Each entry is KEY -> {value, unit, command, what}. ``make bench`` runs ``bench``; a wall time taken
from the shell (``time make test``) is stored with ``record``, in seconds. Both rewrite the table
between the ``measured`` markers of docs/performance.md. A page that quotes a figure writes it with
its key, ``0.91 s (`cold_process_cached_s`)``: tests/test_docs.py checks the number against here.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

DOCS = Path(__file__).resolve().parents[1] / "docs"
SOURCE, PAGE = DOCS / "measured.json", DOCS / "performance.md"
BEGIN, END = "<!-- measured:begin -->", "<!-- measured:end -->"
BENCH = "make bench"


def unit_of(key: str) -> str:
    """The unit a key names: ``*_ms*`` ms, ``*_s`` s, ``speedup_*`` ×."""
    if key.startswith("speedup_"):
        return "×"
    return "ms" if "_ms" in key else "s" if key.endswith("_s") else ""


def load(path: Path = SOURCE) -> dict[str, dict]:
    return json.loads(path.read_text())


def save(data: dict[str, dict], path: Path = SOURCE) -> None:
    path.write_text(json.dumps(data, indent=2, ensure_ascii=False) + "\n")


def record(data, key: str, value: float, command: str, what: str | None = None, unit: str | None = None):
    """Store ``value`` (4 significant digits, as ``make bench`` prints it) under ``key``."""
    entry = data.setdefault(key, {})
    if what is None and "what" not in entry:
        raise SystemExit(f"{key} is a new figure: say what it times (--what)")
    entry.update(value=float(f"{value:.4g}"), unit=unit or entry.get("unit") or unit_of(key), command=command)
    if what is not None:
        entry["what"] = what
    return data


def shown(value: float) -> str:
    """The table's precision: three significant digits, whole numbers from 100 on."""
    return f"{value:.0f}" if abs(value) >= 100 else f"{value:.3g}"


def table(data: dict[str, dict]) -> str:
    """The two tables: the figures of ``make bench``, and the wall times taken from the shell."""
    bench = ["| figure | value | what it times |", "| --- | --- | --- |"]
    shell = ["| figure | value | command | what it times |", "| --- | --- | --- | --- |"]
    for key, e in data.items():
        value = shown(e["value"]) + ("" if e["unit"] in ("", "×") else " ") + e["unit"]
        if e["command"] == BENCH:
            bench.append(f"| `{key}` | {value} | {e['what']} |")
        else:
            shell.append(f"| `{key}` | {value} | `{e['command']}` | {e['what']} |")
    head = "Timed from the shell (wall time on 2 cores, fresh results, the run index cached):"
    return "\n".join([*bench, "", head, "", *shell])


def render_page(text: str, data: dict[str, dict]) -> str:
    """``text`` with the block between the markers replaced by ``table(data)``."""
    start, end = text.index(BEGIN) + len(BEGIN), text.index(END)
    return f"{text[:start]}\n{table(data)}\n{text[end:]}"


def render(data: dict[str, dict]) -> None:
    PAGE.write_text(render_page(PAGE.read_text(), data))


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="action", required=True)
    bench = sub.add_parser("bench", help="store every figure of benchmarks/results.json")
    bench.add_argument("results", type=Path)
    one = sub.add_parser("record", help="store one figure (a wall time in seconds)")
    one.add_argument("key")
    one.add_argument("value", type=float)
    one.add_argument("--command", required=True, help="the command that was timed")
    one.add_argument("--what", help="what it times (required for a new key)")
    one.add_argument("--unit", help="default: from the key's suffix")
    sub.add_parser("render", help="rewrite the table of docs/performance.md")
    args = parser.parse_args(argv)
    data = load()
    if args.action == "bench":
        for key, value in json.loads(args.results.read_text()).items():
            record(data, key, value, BENCH)
    elif args.action == "record":
        record(data, args.key, args.value, args.command, args.what, args.unit)
    if args.action != "render":
        save(data)
    render(data)


if __name__ == "__main__":
    main()
