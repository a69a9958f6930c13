"""The JSON layouts documented in ``docs/reference/json.md``, read back so that the tests
can check them against the commands' output: under each heading ``## `beamcheck NAME` ``
the first column of the table holds key paths (``a``, ``a.b``, ``a[].b``)."""

from __future__ import annotations

import re

_HEADING = re.compile(r"^## `beamcheck (\w+)`\s*$")
_ROW = re.compile(r"^\| `([^`]+)` \|")


def documented_keys(markdown: str) -> dict[str, list[str]]:
    """command -> the key paths its table lists."""
    keys, command = {}, None
    for line in markdown.splitlines():
        if match := _HEADING.match(line):
            command = match.group(1)
            keys[command] = []
        elif command and (match := _ROW.match(line)):
            keys[command].append(match.group(1))
    return keys


def missing_keys(output: dict, paths) -> list[str]:
    """The paths that ``output`` lacks (a path through an empty list counts as present)."""
    return [path for path in paths if not _has(output, path.split("."))]


def _has(value, parts: list[str]) -> bool:
    if not parts:
        return True
    key, rest = parts[0], parts[1:]
    if key.endswith("[]"):
        items = value.get(key[:-2]) if isinstance(value, dict) else None
        if not isinstance(items, list):
            return False
        return not items or _has(items[0], rest)
    return isinstance(value, dict) and key in value and _has(value[key], rest)
