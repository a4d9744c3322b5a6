"""Loading and validating script files: every error with its JSON path, cross-field checks, schema."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import pytest

from behaviors.frame import FrameBehavior
from cues.speech import SpeechCue
from lookout.errors import ScriptError
from lookout.script.loader import json_path, load_script, parse_script
from lookout.script.model import ScriptFile
from lookout.script.schema import script_json_schema
from tests.unit.script_support import cue, frame_step, script_data

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
PRODUCT_EXAMPLE = {
    "lookout_script_version": 1,
    "name": "park-long-take",
    "actors": [{"id": "red", "kind": "person"}, {"id": "blue", "kind": "person"}],
    "commands": {
        "automatic": "lookout go",
        "manual": "lookout stop",
        "next": "lookout next",
        "restart": "lookout again",
    },
    "scripts": [
        {
            "id": "main",
            "call_phrase": "lookout main",
            "steps": [
                {
                    "behavior": {
                        "type": "frame",
                        "transition_s": 1.5,
                        "zoom": 1.0,
                        "targets": [
                            {"actor": "red", "at": [0.33, 0.45], "leniency": [0.10, 0.06]},
                            {"actor": "blue", "at": [0.66, 0.45], "leniency": [0.05, 0.05]},
                        ],
                    },
                    "until": {"type": "speech", "phrase": "cut to blue"},
                },
                {
                    "behavior": {
                        "type": "path",
                        "actor": "blue",
                        "points": [[0.3, 0.5], [0.5, 0.5], [0.7, 0.4]],
                        "duration_s": 6,
                    },
                    "until": {"type": "landing_zone", "actor": "blue", "zone": [0.7, 0.2, 0.95, 0.8]},
                },
                {
                    "behavior": {"type": "pan", "yaw_deg": -30, "pitch_deg": 0, "speed_dps": 20},
                    "until": {"type": "elapsed", "seconds": 3},
                },
                {
                    "behavior": {
                        "type": "frame",
                        "targets": [{"actor": "red", "at": [0.5, 0.4], "leniency": [0.2, 0.1]}],
                        "shake": 0.3,
                    },
                    "until": {"type": "actor_size", "actor": "red", "min_height": 0.6},
                },
                {
                    "behavior": {"type": "bank", "gain": 0.5},
                    "until": {"type": "actor_disappears", "actor": "red", "after_s": 1.0},
                },
                {"behavior": {"type": "hold"}},
            ],
        }
    ],
}


def _issues(data: Any) -> list[tuple[str, str]]:
    with pytest.raises(ScriptError) as caught:
        parse_script(data)
    return caught.value.issues


def _paths(data: Any) -> list[str]:
    return [path for path, _ in _issues(data)]


def test_product_example_loads_frozen_with_every_kind() -> None:
    script = parse_script(PRODUCT_EXAMPLE)
    steps = script.scripts[0].steps
    assert [step.behavior.type for step in steps] == ["frame", "path", "pan", "frame", "bank", "hold"]
    assert [step.until.type if step.until else None for step in steps] == [
        "speech",
        "landing_zone",
        "elapsed",
        "actor_size",
        "actor_disappears",
        None,
    ]
    assert isinstance(steps[0].behavior, FrameBehavior)
    assert isinstance(steps[0].until, SpeechCue)
    assert steps[0].behavior.targets[1].at == (0.66, 0.45)
    with pytest.raises(ValueError, match="frozen"):
        script.name = "other"  # type: ignore[misc]
    assert hash(script) == hash(parse_script(PRODUCT_EXAMPLE))


def test_defaults_for_commands_actor_kind_and_behavior_fields() -> None:
    data = script_data()
    data["actors"] = [{"id": "red"}, {"id": "blue"}]
    script = parse_script(data)
    assert script.commands.model_dump() == {
        "automatic": "lookout go",
        "manual": "lookout stop",
        "next": "lookout next",
        "restart": "lookout again",
    }
    assert script.actors[0].kind == "person"
    behavior = script.scripts[0].steps[0].behavior
    assert (behavior.zoom, behavior.shake, behavior.transition_s) == (1.0, 0.0, 1.0)


@pytest.mark.parametrize("example", sorted(EXAMPLES.glob("*.json")), ids=lambda p: p.name)
def test_every_example_is_valid(example: Path) -> None:
    assert isinstance(load_script(example), ScriptFile)


def test_examples_include_the_study_storyboard_and_the_demo() -> None:
    study = load_script(EXAMPLES / "user-study-park.json")
    assert {actor.id for actor in study.actors} == {"red", "blue"}
    kinds = {step.behavior.type for step in study.scripts[0].steps}
    cues = {step.until.type for step in study.scripts[0].steps if step.until}
    whip = study.scripts[0].steps[1].behavior
    assert "path" in kinds
    assert "speech" in cues
    assert whip.transition_s <= 0.5
    demo = load_script(EXAMPLES / "demo-walker.json")
    assert [actor.id for actor in demo.actors] == ["walker"]
    assert [step.behavior.type for step in demo.scripts[0].steps] == ["frame", "pan", "frame"]
    assert demo.scripts[0].steps[0].behavior.request(0.0).targets[0].at[0] < 0.5


def test_every_structural_error_is_listed_with_its_path() -> None:
    data = script_data(
        {
            "behavior": {
                "type": "frame",
                "zoom": 3,
                "targets": [{"actor": "red", "at": [1.2, 0.5], "leniency": [0.0, -0.1]}],
            },
            "until": {"type": "teleport"},
        },
        {"behavior": {"type": "path", "actor": "red", "points": [[0.5, 0.5]], "duration_s": 0}},
        {"behavior": {"type": "pan", "yaw_deg": "30"}, "untill": cue("elapsed", seconds=1)},
        {"behavior": {}},
    )
    data["lookout_script_version"] = 2
    issues = dict(_issues(data))
    assert set(issues) == {
        "lookout_script_version",
        "scripts[0].steps[0].behavior.zoom",
        "scripts[0].steps[0].behavior.targets[0].at",
        "scripts[0].steps[0].behavior.targets[0].leniency",
        "scripts[0].steps[0].until",
        "scripts[0].steps[1].behavior.points",
        "scripts[0].steps[1].behavior.duration_s",
        "scripts[0].steps[2].behavior.yaw_deg",
        "scripts[0].steps[2].untill",
        "scripts[0].steps[3].behavior",
    }
    assert "version 2" in issues["lookout_script_version"]
    assert "outside the frame" in issues["scripts[0].steps[0].behavior.targets[0].at"]
    assert "unknown cue type 'teleport'" in issues["scripts[0].steps[0].until"]
    assert "unknown field" in issues["scripts[0].steps[2].untill"]
    assert "needs a 'type'" in issues["scripts[0].steps[3].behavior"]


def test_unknown_behavior_type_names_the_known_ones() -> None:
    [(path, message)] = _issues(script_data({"behavior": {"type": "zoom"}}))
    assert path == "scripts[0].steps[0].behavior"
    assert "unknown behavior type 'zoom'" in message
    assert "'frame'" in message


def test_empty_scripts_and_steps_are_rejected() -> None:
    data = script_data()
    data["scripts"] = []
    assert _paths(data) == ["scripts"]
    data["scripts"] = [{"id": "main", "steps": []}]
    assert _paths(data) == ["scripts[0].steps"]


def test_undeclared_actors_are_reported_where_referred_to() -> None:
    data = script_data(
        frame_step("green", until=cue("landing_zone", actor="ghost", zone=[0.1, 0.1, 0.5, 0.5])),
        {"behavior": {"type": "path", "actor": "green", "points": [[0.1, 0.1], [2, 2]], "duration_s": 1}},
    )
    issues = dict(_issues(data))
    assert set(issues) == {
        "scripts[0].steps[0].behavior.targets[0].actor",
        "scripts[0].steps[0].until.actor",
        "scripts[0].steps[1].behavior.actor",
        "scripts[0].steps[1].behavior.points[1]",
    }
    assert "actor 'ghost' is not declared" in issues["scripts[0].steps[0].until.actor"]
    assert "'blue', 'red'" in issues["scripts[0].steps[0].until.actor"]


def test_duplicate_ids_are_reported_at_the_repeat() -> None:
    data = script_data()
    data["actors"].append({"id": "red", "kind": "car"})
    data["scripts"].append({"id": "main", "steps": [frame_step()]})
    issues = dict(_issues(data))
    assert issues == {
        "actors[2].id": "duplicate actor id 'red' (first at actors[0].id)",
        "scripts[1].id": "duplicate script id 'main' (first at scripts[0].id)",
    }


def test_confusable_and_unknown_phrases_are_reported_with_both_phrases() -> None:
    data = script_data(
        frame_step(until=cue("speech", phrase="cut to blue")),
        frame_step(until=cue("speech", phrase="cut to glue")),
        frame_step(until=cue("speech", phrase="lookout next")),
    )
    data["commands"] = {"manual": "lookout blorptastic"}
    data["scripts"].append({"id": "b", "call_phrase": "lookout maine", "steps": [frame_step()]})
    issues = _issues(data)
    assert [path for path, _ in issues] == [
        "commands.manual",
        "scripts[0].steps[1].until.phrase",
        "scripts[0].steps[2].until.phrase",
        "scripts[1].call_phrase",
    ]
    messages = [message for _, message in issues]
    assert "'blorptastic'" in messages[0]
    assert "'cut to glue'" in messages[1]
    assert "'cut to blue'" in messages[1]
    assert "same as 'next' command" in messages[2]
    assert "'lookout maine'" in messages[3]
    assert "'lookout main'" in messages[3]


def test_phrases_are_checked_even_when_other_fields_fail() -> None:
    data = script_data(
        frame_step(until=cue("speech", phrase="cut to blue")),
        frame_step(until={"type": "speech", "phrase": "cut to glue", "loud": True}),
    )
    assert _paths(data) == ["scripts[0].steps[1].until.loud", "scripts[0].steps[1].until.phrase"]


def test_numbers_given_as_strings_booleans_or_nan_are_rejected() -> None:
    data = script_data(
        {"behavior": {"type": "bank", "gain": True}}, {"behavior": {"type": "hold", "shake": "0.1"}}
    )
    assert _paths(data) == ["scripts[0].steps[0].behavior.gain", "scripts[0].steps[1].behavior.shake"]
    with pytest.raises(ScriptError, match="finite number"):
        load_script(json.dumps(script_data({"behavior": {"type": "bank", "gain": float("nan")}})))


def test_text_syntax_errors_carry_line_and_column() -> None:
    with pytest.raises(ScriptError) as caught:
        load_script('{\n  "name": "x",\n  "scripts" []\n}', name="broken.json")
    [(path, message)] = caught.value.issues
    assert path == "$"
    assert "line 3, column 13" in message
    assert str(caught.value).startswith("broken.json: $: JSON syntax error")


def test_unreadable_and_non_object_files(tmp_path: Path) -> None:
    with pytest.raises(ScriptError, match="cannot read file"):
        load_script(tmp_path / "missing.json")
    (tmp_path / "bin.json").write_bytes(b"\xff\xfe{}")
    with pytest.raises(ScriptError, match="not UTF-8"):
        load_script(tmp_path / "bin.json")
    assert _paths([1, 2]) == ["$"]


def test_json_path_formatting() -> None:
    assert json_path(("scripts", 0, "steps", 2, "behavior", "targets", 0, "at")) == (
        "scripts[0].steps[2].behavior.targets[0].at"
    )
    assert json_path(()) == "$"


def test_schema_is_draft_2020_12_with_every_kind() -> None:
    schema = script_json_schema()
    assert schema["$schema"] == "https://json-schema.org/draft/2020-12/schema"
    assert schema["required"] == ["lookout_script_version", "name", "scripts"]
    step = schema["$defs"]["Step"]["properties"]
    assert set(step["behavior"]["discriminator"]["mapping"]) == {"frame", "path", "pan", "bank", "hold"}
    cue_union = step["until"]["anyOf"][0]
    assert set(cue_union["discriminator"]["mapping"]) == {
        "speech",
        "elapsed",
        "actor_appears",
        "actor_disappears",
        "landing_zone",
        "actor_size",
    }
    assert schema["$defs"]["FrameBehavior"]["required"] == ["type", "targets"]
    at = schema["$defs"]["FrameTarget"]["properties"]["at"]
    assert at["prefixItems"][0] == {"type": "number", "minimum": 0.0, "maximum": 1.0}
    json.dumps(schema)  # serialisable as published


def test_data_that_is_not_json_is_an_error() -> None:
    with pytest.raises(ScriptError, match="not JSON data"):
        parse_script({"name": {1, 2}})
    nan = script_data({"behavior": {"type": "bank", "gain": float("nan")}})
    assert _paths(nan) == ["scripts[0].steps[0].behavior.gain"]
