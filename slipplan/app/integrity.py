"""Verifying stored files: what a crash, a full disk or a flipped bit can leave, found before it is used.

Every Parquet file slipplan writes has page checksums (CRC32 of each data page) and its provenance
JSON in the schema metadata.  A file that no other file vouches for also records the SHA-256 of
its own content (``"content_sha256"``: of the values it reads back as, which a flipped bit in a
page header or the footer would change too).  A file written after others records their
SHA-256 digests (``"files"``), so the last file of a set vouches for the whole set:

* a run directory: ``summary.parquet``, written last, records the digests of its trajectory,
  iterations and config files;
* Table 3: ``table3.parquet``, written last, records those of ``table3.csv`` and ``table3.md``.

:func:`damage` says what is wrong with a file (missing, truncated, a failed checksum, unreadable
provenance, a sibling whose digest differs), or returns "" when it is sound.
"""

from __future__ import annotations

import hashlib
import json
from pathlib import Path

import pyarrow as pa
import pyarrow.parquet as pq

PROVENANCE_KEY = b"slipplan"


def sha256(path: str | Path) -> str:
    """The SHA-256 digest of a file's bytes, as hex."""
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


def digests(paths) -> dict[str, str]:
    """{file name: SHA-256} of files that share a directory (recorded by the file written after them)."""
    return {Path(p).name: sha256(p) for p in paths}


def content_digest(table: pa.Table, meta: dict) -> str:
    """SHA-256 of a table's values (as Python values: the same after a round trip), its pandas metadata
    and the provenance ``meta`` it is stored with (without the digest itself)."""
    pandas_meta = (table.schema.metadata or {}).get(b"pandas", b"")
    provenance = json.dumps({k: v for k, v in meta.items() if k != "content_sha256"}, sort_keys=True)
    text = json.dumps(table.to_pydict(), default=str).encode() + pandas_meta + provenance.encode()
    return hashlib.sha256(text).hexdigest()


def read_provenance(path: str | Path) -> dict:
    """The provenance dict stored in a Parquet file's schema metadata."""
    return json.loads(pq.read_schema(path).metadata[PROVENANCE_KEY])


def damage(path: str | Path) -> str:
    """'' if the Parquet file at ``path`` and the files it vouches for are sound, else what is wrong."""
    path = Path(path)
    if not path.is_file():
        return "missing"
    try:
        table = pq.read_table(path, page_checksum_verification=True)
        meta = read_provenance(path)
    except (OSError, pa.ArrowException, KeyError, TypeError, ValueError) as err:
        return f"unreadable ({str(err).splitlines()[0][:120]})"
    if "content_sha256" in meta and content_digest(table, meta) != meta["content_sha256"]:
        return "its values differ from the digest it recorded"
    for name, digest in (meta.get("files") or {}).items():
        sibling = path.with_name(name)
        if not sibling.is_file():
            return f"{name} is missing"
        if sha256(sibling) != digest:
            return f"{name} differs from the digest recorded in {path.name}"
    return ""


def remove_damaged(paths, dry_run: bool = False) -> list[tuple[Path, str]]:
    """Delete every file of ``paths`` that exists but is damaged; return (path, why) of each one.

    A deleted file is missing to the workflow, which then recomputes it.  ``dry_run``: delete nothing.
    """
    removed = []
    for path in map(Path, paths):
        if path.exists():
            why = damage(path)
            if why:
                if not dry_run:
                    path.unlink()
                removed.append((path, why))
    return removed
