"""Camera behaviors: one module per kind, each exposing BEHAVIOR, its model class with its logic.

Adding a kind is adding a module: its BEHAVIOR subclasses behaviors.base.Behavior with a unique
`type: Literal[...]` tag, and the script model's discriminated union picks it up.
"""

from __future__ import annotations

import functools

from behaviors.base import Behavior
from lookout.script.registry import discover


@functools.cache
def behavior_types() -> dict[str, type[Behavior]]:
    """Every behavior model by its `type` tag."""
    return discover(__name__, __path__, "BEHAVIOR", Behavior)
