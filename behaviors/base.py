"""What every behavior shares: zoom, shake and transition time, and the request it makes of control."""

from __future__ import annotations

from typing import Annotated, Any

from pydantic import AfterValidator, ConfigDict, Field

from lookout.control.request import ControlRequest, RequestKind
from lookout.script.fields import ScriptPart, require_type

ZOOM_LEVELS = (1.0, 1.5, 2.0)
"""The star camera's attainable zoom levels (paper, Camera Zoom)."""


def _check_zoom(zoom: float) -> float:
    if zoom not in ZOOM_LEVELS:
        levels = ", ".join(f"{level:g}" for level in ZOOM_LEVELS)
        raise ValueError(f"zoom {zoom:g} is not a zoom level; use one of {levels}")
    return zoom


Zoom = Annotated[float, AfterValidator(_check_zoom), Field(json_schema_extra={"enum": list(ZOOM_LEVELS)})]


class Behavior(ScriptPart):
    """A camera behavior of one step; subclasses fix `type` and say what they ask of the controller."""

    model_config = ConfigDict(json_schema_extra=require_type)

    type: str
    zoom: Zoom = Field(1.0, description="Star camera zoom level")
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
        return ControlRequest(
            kind=kind, zoom=self.zoom, shake=self.shake, transition_s=self.transition_s, **fields
        )
