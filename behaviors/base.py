"""What every behavior shares: zoom, shake and transition time, and the request it makes of control."""

from __future__ import annotations

from typing import Annotated, Any, Literal

from pydantic import ConfigDict, Field, PlainValidator, WithJsonSchema

from lookout.control.request import ControlRequest, RequestKind
from lookout.script.fields import ScriptPart, require_type

ZOOM_LEVELS = (1.0, 1.5, 2.0)
"""The star camera's attainable zoom levels (paper, Camera Zoom)."""


def _check_zoom(zoom: object) -> float | str:
    if zoom == "auto":
        return "auto"
    if isinstance(zoom, bool) or not isinstance(zoom, int | float) or zoom not in ZOOM_LEVELS:
        levels = ", ".join(f"{level:g}" for level in ZOOM_LEVELS)
        raise ValueError(f"zoom {zoom!r} is not a zoom level; use one of {levels} or auto")
    return float(zoom)


Zoom = Annotated[
    float | Literal["auto"],
    PlainValidator(_check_zoom),
    WithJsonSchema(
        {"anyOf": [{"type": "number", "enum": list(ZOOM_LEVELS)}, {"type": "string", "const": "auto"}]}
    ),
]
"""A zoom level, or "auto": the level that keeps the framed actors `zoom_height` tall (one error path)."""


class Behavior(ScriptPart):
    """A camera behavior of one step; subclasses fix `type` and say what they ask of the controller."""

    model_config = ConfigDict(json_schema_extra=require_type)

    type: str
    zoom: Zoom = Field(
        1.0,
        description="Star camera zoom level, or auto: the level keeping the framed actors zoom_height tall",
    )
    zoom_height: float = Field(
        0.4, gt=0.0, le=1.0, description="With zoom auto: framed actors' height, fraction of the star frame"
    )
    shake: float = Field(0.0, ge=0.0, le=1.0, description="Intentional shake, 0 (none) to 1")
    transition_s: float = Field(
        1.0, ge=0.0, le=30.0, description="Seconds the controller blends into this behavior"
    )

    def actors(self) -> tuple[str, ...]:
        """The actor ids this behavior refers to, in order."""
        return ()

    def request(self, elapsed_s: float) -> ControlRequest:
        """What the behavior asks of the controller `elapsed_s` seconds after its step began."""
        return self._request("hold")

    def describe(self) -> str:
        """A few words to speak to the operator about this behavior."""
        return self.type

    def _request(self, kind: RequestKind, **fields: Any) -> ControlRequest:
        auto = self.zoom == "auto"
        return ControlRequest(
            kind=kind,
            zoom=ZOOM_LEVELS[0] if self.zoom == "auto" else self.zoom,
            zoom_height=self.zoom_height if auto else None,
            shake=self.shake,
            transition_s=self.transition_s,
            **fields,
        )
