"""Load and validate a script file, collecting every problem with its JSON path.

The text is read and parsed within the limits of lookout.script.limits (size, nesting depth, duplicate
keys). Validation is then in two passes over the same JSON. The model pass (pydantic, strict: no numbers as
strings) reports every structural error, and every actor referred to but not declared (the declared
ids go in as validation context). The cross-field pass works on the raw JSON, so it runs even where
the model pass failed: duplicate actor and script ids, and the phrase check (unknown words, phrases too
alike; see lookout.script.phrases).
"""

from __future__ import annotations

import json
from collections.abc import Iterator
from pathlib import Path
from typing import Any

from pydantic import ValidationError
from pydantic_core import ErrorDetails

from behaviors import behavior_types
from cues import cue_types
from lookout.errors import ScriptError
from lookout.script.fields import DECLARED_ACTORS
from lookout.script.limits import (
    MAX_NESTING_DEPTH,
    MAX_SCRIPT_BYTES,
    Issue,
    capped,
    data_too_deep,
    json_path,
    parse_json,
    read_script_text,
    too_big,
)
from lookout.script.model import COMMAND_NAMES, SCRIPT_VERSION, Commands, ScriptFile
from lookout.script.phrases import PhraseUse, phrase_issues

__all__ = ["json_path", "load_script", "parse_script", "validate_json"]


def load_script(source: Path | str, name: str | None = None) -> ScriptFile:
    """A validated script file from a path (a Path) or from JSON text (a str).

    Raises ScriptError listing every (json_path, message) problem; `name` (default: the file path, or
    "<text>") is the ScriptError's source.
    """
    if isinstance(source, Path):
        label = name or str(source)
        text = read_script_text(source, label)
    else:
        label, text = name or "<text>", source
    data, issues = parse_json(text, label)
    return validate_json(text, data, label, issues)


def parse_script(data: Any, name: str = "<data>") -> ScriptFile:
    """A validated script file from already-parsed JSON data; raises ScriptError like load_script."""
    if data_too_deep(data):
        raise ScriptError([("$", f"nested deeper than {MAX_NESTING_DEPTH} levels")], name)
    try:
        text = json.dumps(data)
    except (TypeError, ValueError) as exc:
        raise ScriptError([("$", f"not JSON data: {exc}")], name) from exc
    size = len(text.encode("utf-8", "surrogatepass"))
    if size > MAX_SCRIPT_BYTES:
        raise ScriptError([too_big(size)], name)
    return validate_json(text, data, name, [])


def validate_json(text: str, data: Any, label: str, issues: list[Issue]) -> ScriptFile:
    """The script file of JSON `text` (parsed as `data`, with `issues` so far); ScriptError listing all."""
    actors = data.get("actors", []) if isinstance(data, dict) else None
    declared = _unique_ids(actors, "actors", "actor")
    # Actor references are checked against the declared ids during the model pass (exact paths).
    context = {DECLARED_ACTORS: declared.ids} if isinstance(actors, list) else None
    model: ScriptFile | None = None
    try:
        model = ScriptFile.model_validate_json(text, strict=True, context=context)
    except ValidationError as exc:
        issues += _model_issues(exc.errors())
    if isinstance(data, dict):
        issues += declared.issues + _unique_ids(data.get("scripts"), "scripts", "script").issues
        issues += phrase_issues(_phrase_uses(data))
    if issues or model is None:
        raise ScriptError(capped(list(dict.fromkeys(issues))), label)
    return model


def _model_issues(errors: list[ErrorDetails]) -> list[Issue]:
    tags = set(behavior_types()) | set(cue_types())
    issues = []
    # Every location that has an error inside it (linear in the errors, not quadratic).
    inside = {tuple(error["loc"])[:n] for error in errors for n in range(len(error["loc"]))}
    for error in errors:
        loc = tuple(error["loc"])
        # A tuple counts only its valid items against min_length: skip that echo of an inner error.
        if error["type"] == "too_short" and loc in inside:
            continue
        # A discriminated union puts the tag in the location: drop it (behavior.frame.targets).
        path = [p for i, p in enumerate(loc) if not (i and loc[i - 1] in ("behavior", "until") and p in tags)]
        issues.append((json_path(path), _message(error, path)))
    return issues


def _message(error: ErrorDetails, loc: list[int | str]) -> str:
    kind, ctx = error["type"], error.get("ctx", {})
    where = "behavior" if "behavior" in loc[-1:] else "cue"
    if kind == "union_tag_invalid":
        return f"unknown {where} type {ctx.get('tag')!r}; expected one of {ctx.get('expected_tags')}"
    if kind == "union_tag_not_found":
        known = ", ".join(repr(t) for t in (behavior_types() if where == "behavior" else cue_types()))
        return f"{where} needs a 'type', one of {known}"
    if kind == "extra_forbidden":
        return "unknown field (not part of script version 1)"
    if kind == "missing":
        return "required field is missing"
    if kind == "literal_error" and loc == ["lookout_script_version"]:
        return _version_message(error["input"])
    if kind == "literal_error" or kind.endswith("_type"):
        return f"{error['msg']}, not {_shown(error['input'])}"
    if kind == "string_too_long":
        return f"too long: {len(str(error['input'])):,} characters, at most {ctx.get('max_length')}"
    if kind == "too_short":
        return f"needs at least {ctx.get('min_length')} item(s), got {ctx.get('actual_length')}"
    if kind == "string_pattern_mismatch":
        return f"{_shown(error['input'])} is not an id: use 1 to 32 letters, digits, '_' or '-'"
    if kind == "value_error":
        return str(ctx.get("error", error["msg"]))
    return error["msg"]


def _version_message(got: Any) -> str:
    if isinstance(got, int) and not isinstance(got, bool):
        return f"unsupported script version {got}; this LookOut reads version {SCRIPT_VERSION}"
    what = "a string" if isinstance(got, str) else f"a JSON {_json_type(got)}"
    return (
        f"the version must be the number {SCRIPT_VERSION}, not {what} ({_shown(got)}): "
        f'write "lookout_script_version": {SCRIPT_VERSION}'
    )


def _json_type(value: Any) -> str:
    kinds = {bool: "boolean", float: "number", dict: "object", list: "array", type(None): "null"}
    return kinds.get(type(value), type(value).__name__)


def _phrase_uses(data: dict[str, Any]) -> list[PhraseUse]:
    uses = _command_phrases(data.get("commands"))
    for path, script in _items(data.get("scripts"), "scripts"):
        call = script.get("call_phrase")
        if isinstance(call, str):
            uses.append(PhraseUse(f"{path}.call_phrase", "call phrase", call))
        for step_path, step in _items(script.get("steps"), f"{path}.steps"):
            cue = step.get("until")
            if not isinstance(cue, dict) or cue.get("type") not in cue_types():
                continue
            for field in cue_types()[cue["type"]].phrase_fields:
                if isinstance(cue.get(field), str):
                    uses.append(PhraseUse(f"{step_path}.until.{field}", "cue phrase", cue[field]))
    return uses


class _Ids:
    def __init__(self) -> None:
        self.ids: set[str] = set()
        self.issues: list[Issue] = []


def _unique_ids(items: Any, path: str, what: str) -> _Ids:
    found = _Ids()
    first: dict[str, str] = {}
    for item_path, item in _items(items, path):
        ident = item.get("id")
        if not isinstance(ident, str):
            continue
        if ident in first:
            message = f"duplicate {what} id '{ident}' (first at {first[ident]})"
            found.issues.append((f"{item_path}.id", message))
        else:
            first[ident] = f"{item_path}.id"
        found.ids.add(ident)
    return found


def _command_phrases(commands: Any) -> list[PhraseUse]:
    given = commands if isinstance(commands, dict) else {}
    defaults = Commands()
    uses = []
    for name in COMMAND_NAMES:
        phrase = given.get(name, defaults.phrase(name))
        if isinstance(phrase, str):
            uses.append(PhraseUse(f"commands.{name}", f"'{name}' command", phrase))
    return uses


def _items(items: Any, path: str) -> Iterator[tuple[str, dict[str, Any]]]:
    if isinstance(items, list):
        for i, item in enumerate(items):
            if isinstance(item, dict):
                yield f"{path}[{i}]", item


def _shown(value: Any, limit: int = 40) -> str:
    text = repr(value)
    return text if len(text) <= limit else text[: limit - 3] + "..."
