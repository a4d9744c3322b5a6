"""Builders shared by the script tests: minimal valid script data and tracker observations."""

from __future__ import annotations

import copy
from typing import Any

from lookout.observations import ActorObservation, Box, FrameObservation
from lookout.script.loader import parse_script
from lookout.script.model import ScriptFile

FRAME = (1000, 1000)
"""A square frame, so pixel values divided by 1000 are screen fractions."""


def cue(kind: str, **fields: Any) -> dict[str, Any]:
    """A cue of type `kind` as JSON data."""
    return {"type": kind, **fields}


def frame_step(
    actor: str = "red", at: tuple[float, float] = (0.5, 0.5), until: dict[str, Any] | None = None
) -> dict[str, Any]:
    """A frame step on one actor, ended by cue `until` when given."""
    step: dict[str, Any] = {"behavior": {"type": "frame", "targets": [{"actor": actor, "at": list(at)}]}}
    if until is not None:
        step["until"] = until
    return step


def script_data(
    *steps: dict[str, Any], actors: tuple[str, ...] = ("red", "blue"), **extra: Any
) -> dict[str, Any]:
    """A valid script file as JSON data: one script 'main' of `steps` (default: one frame step)."""
    data: dict[str, Any] = {
        "lookout_script_version": 1,
        "name": "test",
        "actors": [{"id": actor, "kind": "person"} for actor in actors],
        "scripts": [{"id": "main", "call_phrase": "lookout main", "steps": list(steps) or [frame_step()]}],
    }
    data.update(copy.deepcopy(extra))
    return data


def script_file(*steps: dict[str, Any], **extra: Any) -> ScriptFile:
    """script_data(...) validated."""
    return parse_script(script_data(*steps, **extra))


def box_at(x: float, y: float, height: float = 0.2, width: float = 0.1) -> Box:
    """A box (pixels in FRAME) whose tracked point is (x, y) in screen fractions, `height` of the frame."""
    w, h = width * FRAME[0], height * FRAME[1]
    return (x * FRAME[0] - w / 2, y * FRAME[1] - 0.2 * h, w, h)


def observation(t: float, **boxes: Box | None) -> FrameObservation:
    """Observations at `t`: each actor tracked with its box, or lost when given None."""
    actors = {
        actor: ActorObservation(actor, box, "tracked" if box is not None else "lost")
        for actor, box in boxes.items()
    }
    return FrameObservation(t, FRAME, actors)
