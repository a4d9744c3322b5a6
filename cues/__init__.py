"""Cues: one module per kind, each exposing CUE, its model class with its watcher logic.

Adding a kind is adding a module: its CUE subclasses cues.base.Cue (or ConditionCue) with a unique
`type: Literal[...]` tag, and the script model's discriminated union picks it up.
"""

from __future__ import annotations

import functools

from cues.base import Cue
from lookout.script.registry import discover


@functools.cache
def cue_types() -> dict[str, type[Cue]]:
    """Every cue model by its `type` tag."""
    return discover(__name__, __path__, "CUE", Cue)  # type: ignore[type-abstract]
