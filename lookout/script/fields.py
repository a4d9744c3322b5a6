"""Field types shared by the script model, behaviors/ and cues/: ids, screen points, radii, phrases."""

from __future__ import annotations

from typing import Annotated, Any

from pydantic import (
    AfterValidator,
    BaseModel,
    ConfigDict,
    Field,
    StringConstraints,
    ValidationInfo,
    WithJsonSchema,
)
from pydantic.config import JsonDict

from lookout.script.limits import MAX_PHRASE_CHARS, MAX_PHRASE_WORDS
from lookout.script.phrases import normalise_phrase


class ScriptPart(BaseModel):
    """Base of every script model object: frozen; unknown fields, NaN and infinities rejected."""

    model_config = ConfigDict(frozen=True, extra="forbid", allow_inf_nan=False)


def require_type(schema: JsonDict) -> None:
    """JSON Schema hook for behaviors and cues: `type` has a default in Python but is required in files."""
    required = schema.setdefault("required", [])
    if isinstance(required, list) and "type" not in required:
        required.insert(0, "type")


def _unit_number_schema() -> dict[str, Any]:
    return {"type": "number", "minimum": 0.0, "maximum": 1.0}


def _pair_schema(item: dict[str, Any], description: str) -> WithJsonSchema:
    return WithJsonSchema(
        {
            "type": "array",
            "prefixItems": [item, item],
            "items": False,
            "minItems": 2,
            "maxItems": 2,
            "description": description,
        }
    )


def _check_point(point: tuple[float, float]) -> tuple[float, float]:
    if not all(0.0 <= value <= 1.0 for value in point):
        raise ValueError(f"point [{point[0]:g}, {point[1]:g}] is outside the frame; x, y must be in [0, 1]")
    return point


def _check_radii(radii: tuple[float, float]) -> tuple[float, float]:
    if not all(0.0 < value <= 1.0 for value in radii):
        raise ValueError(f"radii [{radii[0]:g}, {radii[1]:g}] must both be in (0, 1]")
    return radii


def _check_zone(zone: tuple[float, float, float, float]) -> tuple[float, float, float, float]:
    x0, y0, x1, y1 = zone
    if not all(0.0 <= value <= 1.0 for value in zone):
        raise ValueError(f"zone [{x0:g}, {y0:g}, {x1:g}, {y1:g}] is outside the frame; use values in [0, 1]")
    if not (x0 < x1 and y0 < y1):
        raise ValueError(f"zone [{x0:g}, {y0:g}, {x1:g}, {y1:g}] is empty; need x0 < x1 and y0 < y1")
    return zone


DECLARED_ACTORS = "declared_actors"
"""Validation context key: the set of actor ids the file declares; references are checked against it."""


def _check_declared(actor: str, info: ValidationInfo) -> str:
    context = info.context
    if isinstance(context, dict) and DECLARED_ACTORS in context:
        declared = context[DECLARED_ACTORS]
        if actor not in declared:
            known = ", ".join(f"'{a}'" for a in sorted(declared)) or "none"
            raise ValueError(f"actor '{actor}' is not declared in actors (declared: {known})")
    return actor


def _check_phrase(text: str) -> str:
    phrase = normalise_phrase(text)
    if not phrase:
        raise ValueError(f"phrase {text!r} has no words")
    words = len(phrase.split())
    if words > MAX_PHRASE_WORDS:
        raise ValueError(f"phrase has {words} words; a phrase may have at most {MAX_PHRASE_WORDS}")
    if len(text) > MAX_PHRASE_CHARS:
        raise ValueError(
            f"phrase is {len(text)} characters long; a phrase may have at most {MAX_PHRASE_CHARS}"
        )
    return phrase


ActorId = Annotated[
    str,
    StringConstraints(pattern=r"^[A-Za-z0-9_-]{1,32}$"),
    Field(description="An actor id: 1 to 32 letters, digits, '_' or '-'"),
]

ActorRef = Annotated[
    str,
    StringConstraints(pattern=r"^[A-Za-z0-9_-]{1,32}$"),
    AfterValidator(_check_declared),
    Field(description="The id of an actor declared in `actors`"),
]

ScriptId = Annotated[
    str,
    StringConstraints(pattern=r"^[A-Za-z0-9_-]{1,32}$"),
    Field(description="A script id: letters, digits, '_' or '-'"),
]

Point = Annotated[
    tuple[float, float],
    AfterValidator(_check_point),
    _pair_schema(_unit_number_schema(), "A screen point [x, y] as fractions of the frame, x right, y down"),
]

Radii = Annotated[
    tuple[float, float],
    AfterValidator(_check_radii),
    _pair_schema(
        {"type": "number", "exclusiveMinimum": 0.0, "maximum": 1.0},
        "Leniency ellipse radii [r_x, r_y] as fractions of the frame width and height",
    ),
]

Zone = Annotated[
    tuple[float, float, float, float],
    AfterValidator(_check_zone),
    WithJsonSchema(
        {
            "type": "array",
            "prefixItems": [_unit_number_schema()] * 4,
            "items": False,
            "minItems": 4,
            "maxItems": 4,
            "description": "A screen rectangle [x0, y0, x1, y1] as fractions of the frame, x0 < x1, y0 < y1",
        }
    ),
]

Phrase = Annotated[
    str,
    AfterValidator(_check_phrase),
    Field(
        min_length=1,
        max_length=MAX_PHRASE_CHARS,
        description=f"Spoken words (at most {MAX_PHRASE_WORDS}); stored lower case without punctuation",
    ),
]

Seconds = Annotated[float, Field(ge=0.0, le=3600.0)]
"""A duration in seconds, 0 allowed."""
