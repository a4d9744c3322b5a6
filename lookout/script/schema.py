"""The published JSON Schema of the version-1 script file."""

from __future__ import annotations

from typing import Any

from lookout.script.model import ScriptFile


def script_json_schema() -> dict[str, Any]:
    """The JSON Schema (draft 2020-12) of a script file, as produced from the model."""
    return ScriptFile.model_json_schema(mode="validation")
