"""The wording of config errors: one line naming the key, the options or settings there are, a close match.

Used by every command line: ``slipplan`` and ``slipplan-batch`` (via :mod:`slipplan.app.workflow`)
and ``slipplan-track``.
"""

from __future__ import annotations

import difflib
import re
from dataclasses import fields

from slipplan.app.compose import config_groups
from slipplan.app.config import SECTIONS, SlipplanConf


def composition_error(job: list[str], err: Exception) -> str:
    """Hydra's composition error in one line, with the options or keys there are and a close match."""
    text = f"{err} {err.__cause__ or ''}"
    missing = re.search(r"Could not find '([\w/]+)/([^']+)'", text)
    if missing:
        group, choice = missing.groups()
        options = re.findall(r"^\t(\S+)$", text, flags=re.M)
        listed = f" (options: {', '.join(options)})" if options else ""
        return f"{group}={choice}: {group} has no option {choice!r}{did_you_mean(choice, options)}{listed}"
    unknown = re.search(r"Could not override '([^']*)'", text)
    if unknown:
        key = unknown.group(1)
        if not key:
            return f"{' '.join(job)}: an override needs a key (key=value)"
        section, _, name = key.rpartition(".")
        known = [f"{section}.{k}" if section else k for k in schema_keys(section)]
        return f"{key}: no such setting{did_you_mean(key, known)}"
    invalid = re.search(r"Invalid value '([^']*)', expected one of \[([^\]]*)\]", text)
    if invalid:
        value, allowed = invalid.groups()
        key = re.search(r"full_key: (\S+)", text)
        where = key.group(1) if key else " ".join(job)
        return f"{where}: must be one of {allowed}, got {value!r}{did_you_mean(value, allowed.split(', '))}"
    converted = re.search(r"Value '([^']*)' of type '\w+' could not be converted to (\w+)", text)
    if converted:
        key = re.search(r"full_key: (\S+)", text)
        kind = {"Float": "a number", "Integer": "an integer"}.get(converted.group(2), converted.group(2))
        return f"{key.group(1) if key else ' '.join(job)}: must be {kind}, got {converted.group(1)!r}"
    boolean = re.search(r"Value '([^']*)' is not a valid bool", text)
    if boolean:
        key = re.search(r"full_key: (\S+)", text)
        return f"{key.group(1) if key else ' '.join(job)}: must be true or false, got {boolean.group(1)!r}"
    if "Config group override must be a string" in text:
        return f"{' '.join(job)}: a config group needs the name of one of its options"
    first = next((line.strip() for line in str(err).splitlines() if line.strip()), type(err).__name__)
    return f"{' '.join(job)}: {first}"


def did_you_mean(name: str, names) -> str:
    """'; did you mean <the closest of names>?', or '' if none is close."""
    close = difflib.get_close_matches(name, list(names), n=1)
    return f"; did you mean {close[0]!r}?" if close else ""


def schema_keys(section: str) -> list[str]:
    """The settings of a config section ('' for the top level: its keys and config groups)."""
    if not section:
        return sorted({f.name for f in fields(SlipplanConf)} | set(config_groups()))
    schema = SECTIONS.get(section)
    return [f.name for f in fields(schema)] if schema else []
