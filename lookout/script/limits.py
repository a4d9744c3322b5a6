"""What a script file may cost to read: size, nesting depth and phrase limits, and a guarded JSON reader.

Every reader of a script (`script check`, `run`, `sim`, `gui`) goes through read_script_text and
parse_json, so a huge file is refused before it is read, JSON nested deeper than MAX_NESTING_DEPTH is
refused by a scan that does not recurse (RecursionError cannot happen), and a key given twice in one
object is an issue naming the key and its path, not a silent "last one wins".
"""

from __future__ import annotations

import json
import re
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from lookout.errors import ScriptError

MAX_SCRIPT_BYTES = 256 * 1024
"""A script file may be at most this many bytes (UTF-8); the examples are under 3 KB."""

MAX_NESTING_DEPTH = 32
"""Objects and arrays may nest at most this deep; a valid script needs 8."""

MAX_PHRASE_WORDS = 10
"""A spoken phrase may have at most this many words."""

MAX_PHRASE_CHARS = 100
"""A spoken phrase may be at most this many characters long."""

MAX_PHRASES = 100
"""A script file may use at most this many different phrases (commands, call and cue phrases)."""

MAX_ISSUES = 100
"""At most this many problems are listed for one file; a last line says how many more there are."""

Issue = tuple[str, str]

_TOKEN = re.compile(r'"[^"\\]*(?:\\.[^"\\]*)*"|[\[{]|[\]}]')


def json_path(loc: Sequence[int | str]) -> str:
    """A location as a JSON path: ('scripts', 0, 'id') -> 'scripts[0].id'; () -> '$'."""
    path = ""
    for part in loc:
        path += f"[{part}]" if isinstance(part, int) else (f".{part}" if path else str(part))
    return path or "$"


def too_big(size: int) -> Issue:
    """The issue of a file of `size` bytes, over MAX_SCRIPT_BYTES."""
    return ("$", f"the file is {size:,} bytes; a script file may have at most {MAX_SCRIPT_BYTES:,}")


def read_script_text(path: Path, label: str) -> str:
    """The text of script file `path`, read up to the size limit; ScriptError if unreadable or too big."""
    try:
        with path.open("rb") as file:
            raw = file.read(MAX_SCRIPT_BYTES + 1)
            if len(raw) > MAX_SCRIPT_BYTES:
                raise ScriptError([too_big(max(path.stat().st_size, len(raw)))], label)
    except OSError as exc:
        raise ScriptError([("$", f"cannot read file: {exc.strerror or exc}")], label) from exc
    try:
        return raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise ScriptError([("$", f"not UTF-8 text: {exc.reason} at byte {exc.start}")], label) from exc


def too_deep_at(text: str, limit: int = MAX_NESTING_DEPTH) -> int | None:
    """The offset of the first bracket in JSON `text` that nests deeper than `limit`, or None.

    A linear scan of strings and brackets, no recursion; for text that is not JSON it may be wrong,
    which only matters when the JSON parser would have refused the text anyway.
    """
    depth = 0
    for match in _TOKEN.finditer(text):
        token = match.group()
        if token in "[{":
            depth += 1
            if depth > limit:
                return match.start()
        elif token in "]}":
            depth -= 1
    return None


def _line_column(text: str, offset: int) -> tuple[int, int]:
    line = text.count("\n", 0, offset) + 1
    return line, offset - (text.rfind("\n", 0, offset) + 1) + 1


def parse_json(text: str, label: str) -> tuple[Any, list[Issue]]:
    """The data of JSON `text`, and an issue per duplicate key; ScriptError if too big, deep or not JSON."""
    if len(text) > MAX_SCRIPT_BYTES or len(text.encode("utf-8", "surrogatepass")) > MAX_SCRIPT_BYTES:
        raise ScriptError([too_big(len(text.encode("utf-8", "surrogatepass")))], label)
    deep = too_deep_at(text)
    if deep is not None:
        line, column = _line_column(text, deep)
        message = f"nested deeper than {MAX_NESTING_DEPTH} levels at line {line}, column {column}"
        raise ScriptError([("$", message)], label)
    duplicates: list[tuple[dict[str, Any], str]] = []

    def unique(pairs: list[tuple[str, Any]]) -> dict[str, Any]:
        obj = dict(pairs)
        if len(obj) != len(pairs):
            seen: set[str] = set()
            for key, _ in pairs:
                if key in seen:
                    duplicates.append((obj, key))
                seen.add(key)
        return obj

    try:
        data = json.loads(text, object_pairs_hook=unique)
    except json.JSONDecodeError as exc:
        message = f"JSON syntax error at line {exc.lineno}, column {exc.colno}: {exc.msg}"
        raise ScriptError([("$", message)], label) from exc
    return data, _duplicate_issues(data, duplicates)


def _duplicate_issues(data: Any, duplicates: list[tuple[dict[str, Any], str]]) -> list[Issue]:
    if not duplicates:
        return []
    paths = _paths_of({id(obj) for obj, _ in duplicates}, data)
    order = {key: position for position, key in enumerate(paths)}
    duplicates.sort(key=lambda found: order.get(id(found[0]), len(order)))
    return [
        (
            json_path([*paths.get(id(obj), []), key]),
            f"duplicate key '{key}': a key may appear once in an object (only the last value would count)",
        )
        for obj, key in duplicates
    ]


def _paths_of(wanted: set[int], data: Any) -> dict[int, list[int | str]]:
    """The location of each object whose id() is in `wanted`, in document order, found without recursion."""
    found: dict[int, list[int | str]] = {}
    stack: list[tuple[Any, list[int | str]]] = [(data, [])]
    while stack and len(found) < len(wanted):
        value, loc = stack.pop()
        if isinstance(value, dict):
            if id(value) in wanted:
                found[id(value)] = loc
            stack.extend((item, [*loc, key]) for key, item in reversed(value.items()))
        elif isinstance(value, list):
            stack.extend((item, [*loc, i]) for i, item in reversed(list(enumerate(value))))
    return found


def data_too_deep(data: Any, limit: int = MAX_NESTING_DEPTH) -> bool:
    """True when JSON `data` nests objects and arrays deeper than `limit` (checked without recursion)."""
    stack: list[tuple[Any, int]] = [(data, 0)]
    while stack:
        value, depth = stack.pop()
        if isinstance(value, dict | list | tuple):
            if depth + 1 > limit:
                return True
            items = value.values() if isinstance(value, dict) else value
            stack.extend((item, depth + 1) for item in items)
    return False


def capped(issues: list[Issue]) -> list[Issue]:
    """The first MAX_ISSUES issues, and a last one saying how many were left out."""
    if len(issues) <= MAX_ISSUES:
        return issues
    more = len(issues) - MAX_ISSUES
    return [*issues[:MAX_ISSUES], ("$", f"... and {more:,} more problem{'s' if more > 1 else ''}")]
