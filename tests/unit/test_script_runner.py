"""The script runner state machine: modes, cues, commands, script calls, transitions and feedback."""

from __future__ import annotations

from typing import Any

import pytest

from lookout.control.request import PanMotion
from lookout.errors import ScriptError
from lookout.runtime.lookout_state import script_phrases
from lookout.script.loader import parse_script
from lookout.script.runner import RunnerOutput, ScriptRunner, Transition
from tests.unit.script_support import box_at, cue, frame_step, observation, script_data, script_file

SPEECH = {"type": "speech", "phrase": "cut to blue"}


def _runner(*steps: dict[str, Any], automatic_at: float | None = 0.0, **extra: Any) -> ScriptRunner:
    runner = ScriptRunner(script_file(*steps, **extra))
    runner.start(0.0)
    if automatic_at is not None:
        runner.command(automatic_at, "automatic")
    return runner


def _kinds(out: RunnerOutput) -> list[str]:
    return [feedback.kind for feedback in out.feedback]


def test_starts_manual_with_no_request_and_says_how_to_go_automatic() -> None:
    runner = ScriptRunner(script_file(frame_step(until=cue("elapsed", seconds=1))))
    out = runner.start(10.0)
    assert (out.mode, out.script_id, out.step_index, out.request) == ("manual", "main", 0, None)
    assert _kinds(out) == ["mode"]
    assert "lookout go" in out.feedback[0].text
    assert runner.tick(20.0).step_index == 0  # cues are not watched in manual mode


def test_first_input_starts_the_runner_implicitly() -> None:
    out = ScriptRunner(script_file()).tick(5.0)
    assert out.mode == "manual"
    assert _kinds(out) == ["mode"]
    assert out.step_started_t == 5.0


def test_automatic_restarts_the_step_with_a_transition_from_manual() -> None:
    runner = _runner(frame_step(until=cue("elapsed", seconds=2)), frame_step("blue"), automatic_at=None)
    out = runner.hear(5.0, "Lookout go!")
    assert out.mode == "automatic"
    assert _kinds(out) == ["mode"]
    assert out.transitions == (Transition(5.0, None, 0, 1.0, None, "main"),)
    assert out.request is not None
    assert out.request.kind == "frame"
    assert out.request.targets[0].actor == "red"
    assert runner.tick(6.9).step_index == 0  # elapsed counts from going automatic, not from start
    assert runner.tick(7.0).step_index == 1


def test_manual_command_releases_control_and_stops_watching() -> None:
    runner = _runner(frame_step(until=cue("elapsed", seconds=1)), frame_step("blue"))
    out = runner.command(0.5, "manual")
    assert out.mode == "manual"
    assert out.request is None
    assert _kinds(out) == ["mode"]
    assert runner.tick(3.0).step_index == 0
    assert runner.request(3.0) is None


def test_repeated_mode_commands_are_ignored_with_feedback() -> None:
    runner = _runner()
    assert _kinds(runner.command(1.0, "automatic")) == ["ignored"]
    runner.command(2.0, "manual")
    out = runner.command(3.0, "manual")
    assert _kinds(out) == ["ignored"]
    assert out.transitions == ()


def test_speech_cue_fires_only_in_its_step() -> None:
    runner = _runner(
        frame_step(until=SPEECH), frame_step("blue", until=cue("speech", phrase="wrap it up")), frame_step()
    )
    out = runner.hear(1.0, "wrap it up")  # the next step's cue: ignored
    assert out.step_index == 0
    assert out.transitions == ()
    assert _kinds(out) == ["ignored"]
    assert "not the cue now" in out.feedback[0].text
    out = runner.hear(2.0, "cut to blue")
    assert out.step_index == 1
    assert _kinds(out) == ["cue"]
    assert out.transitions == (Transition(2.0, 0, 1, 1.0, "main", "main"),)
    assert "cut to blue" in out.feedback[0].text
    assert "step 2 of 3" in out.feedback[0].text
    out = runner.hear(3.0, "cut to blue")  # the previous step's cue: ignored now
    assert out.step_index == 1
    assert _kinds(out) == ["ignored"]


def test_cue_phrase_in_manual_mode_is_ignored() -> None:
    runner = _runner(frame_step(until=SPEECH), frame_step("blue"), automatic_at=None)
    out = runner.hear(1.0, "cut to blue")
    assert out.step_index == 0
    assert _kinds(out) == ["ignored"]
    assert "manual mode" in out.feedback[0].text


def test_phrase_the_file_does_not_use_is_ignored() -> None:
    out = _runner().hear(1.0, "hello there")
    assert _kinds(out) == ["ignored"]
    assert "not a phrase of this script file" in out.feedback[0].text


def test_elapsed_cue_fires_on_the_first_input_at_or_after_its_time() -> None:
    runner = _runner(frame_step(until=cue("elapsed", seconds=0.3)), frame_step("blue"))
    assert runner.tick(0.1).step_index == 0
    assert runner.tick(0.2).step_index == 0
    out = runner.tick(0.1 + 0.2)  # 0.30000000000000004 and 0.3 both count
    assert out.step_index == 1
    assert _kinds(out) == ["cue"]
    assert out.transitions[0].t == pytest.approx(0.3)


def test_condition_already_true_fires_on_the_first_observation_of_the_step() -> None:
    runner = _runner(
        frame_step(until=cue("elapsed", seconds=1)),
        frame_step("blue", until=cue("actor_appears", actor="blue")),
        frame_step("red"),
    )
    out = runner.observe(observation(1.0, blue=box_at(0.5, 0.5)))
    assert out.step_index == 1  # elapsed fired; the appears cue is not judged on the same input
    out = runner.observe(observation(1.1, blue=box_at(0.5, 0.5)))
    assert out.step_index == 2
    assert "blue appeared" in out.feedback[0].text


def test_one_transition_per_input_even_when_the_next_cue_is_also_true() -> None:
    runner = _runner(
        frame_step(until=cue("actor_appears", actor="red")),
        frame_step(until=cue("actor_appears", actor="red")),
        frame_step(until=cue("actor_appears", actor="red")),
        frame_step(),
    )
    steps = [runner.observe(observation(0.1 * i, red=box_at(0.5, 0.5))).step_index for i in range(1, 5)]
    assert steps == [1, 2, 3, 3]


def test_after_s_needs_the_condition_to_hold_continuously() -> None:
    runner = _runner(frame_step(until=cue("actor_disappears", actor="red", after_s=1.0)), frame_step("blue"))
    seen, gone = box_at(0.5, 0.5), None
    assert runner.observe(observation(0.0, red=gone)).step_index == 0
    assert runner.observe(observation(0.8, red=seen)).step_index == 0  # back in sight: timer resets
    assert runner.observe(observation(1.0, red=gone)).step_index == 0
    assert runner.tick(1.9).step_index == 0
    out = runner.tick(2.0)  # time alone completes the continuous second
    assert out.step_index == 1
    assert "red disappeared" in out.feedback[0].text


def test_actor_never_enrolled_never_appears_and_counts_as_disappeared() -> None:
    appears = _runner(frame_step(until=cue("actor_appears", actor="blue")), frame_step())
    for i in range(50):
        assert appears.observe(observation(0.1 * i, red=box_at(0.5, 0.5))).step_index == 0
    disappears = _runner(frame_step(until=cue("actor_disappears", actor="blue", after_s=0.5)), frame_step())
    assert disappears.observe(observation(0.2, red=box_at(0.5, 0.5))).step_index == 0
    assert disappears.observe(observation(0.6, red=box_at(0.5, 0.5))).step_index == 0
    assert disappears.observe(observation(0.7, red=box_at(0.5, 0.5))).step_index == 1


def test_landing_zone_and_size_cues_use_the_tracked_point_and_height_fraction() -> None:
    zone = _runner(
        frame_step(until=cue("landing_zone", actor="red", zone=[0.6, 0.2, 0.9, 0.8])), frame_step()
    )
    assert zone.observe(observation(0.1, red=box_at(0.55, 0.5))).step_index == 0
    assert zone.observe(observation(0.2, red=box_at(0.65, 0.5))).step_index == 1
    size = _runner(frame_step(until=cue("actor_size", actor="red", min_height=0.5)), frame_step())
    assert size.observe(observation(0.1, red=box_at(0.5, 0.5, height=0.4))).step_index == 0
    assert size.observe(observation(0.2, red=box_at(0.5, 0.5, height=0.5))).step_index == 1


def test_last_step_holds_when_its_cue_fires_and_says_so() -> None:
    runner = _runner(frame_step(until=cue("elapsed", seconds=1)), frame_step("blue", until=SPEECH))
    runner.tick(1.0)
    out = runner.hear(2.0, "cut to blue")
    assert (out.step_index, out.ended, _kinds(out)) == (1, True, ["end"])
    assert "holding the last step" in out.feedback[0].text
    assert out.transitions == ()
    assert out.request is not None
    assert out.request.targets[0].actor == "blue"
    again = runner.hear(3.0, "cut to blue")
    assert _kinds(again) == ["ignored"]
    assert "has ended" in again.feedback[0].text
    assert _kinds(runner.command(4.0, "next")) == ["ignored"]


def test_step_without_cue_lasts_until_a_command() -> None:
    runner = _runner(frame_step(), frame_step("blue"))
    assert runner.tick(1000.0).step_index == 0
    out = runner.command(1001.0, "next")
    assert out.step_index == 1
    assert _kinds(out) == ["step"]
    assert out.transitions == (Transition(1001.0, 0, 1, 1.0, "main", "main"),)


def test_next_and_restart_move_the_script_in_manual_mode_without_transitions() -> None:
    runner = _runner(frame_step(), frame_step("blue"), frame_step(), automatic_at=None)
    out = runner.hear(1.0, "lookout next")
    assert (out.step_index, out.transitions, out.request) == (1, (), None)
    assert "manual mode" in out.feedback[0].text
    out = runner.hear(2.0, "lookout again")
    assert out.step_index == 0
    assert _kinds(out) == ["step"]
    assert out.transitions == ()


def test_restart_in_automatic_returns_to_the_first_step() -> None:
    runner = _runner(frame_step(), frame_step("blue"))
    runner.command(1.0, "next")
    out = runner.command(2.0, "restart")
    assert out.step_index == 0
    assert out.transitions == (Transition(2.0, 1, 0, 1.0, "main", "main"),)


def _two_scripts() -> dict[str, Any]:
    data = script_data(frame_step(until=SPEECH), frame_step("blue"))
    data["scripts"].append({"id": "wide", "call_phrase": "lookout wide", "steps": [frame_step("blue")]})
    return data


def test_call_phrase_jumps_to_another_script_at_any_time() -> None:
    runner = ScriptRunner(parse_script(_two_scripts()))
    runner.start(0.0)
    runner.command(0.0, "automatic")
    out = runner.hear(1.0, "lookout wide")
    assert (out.script_id, out.step_index, _kinds(out)) == ("wide", 0, ["script"])
    assert out.transitions == (Transition(1.0, 0, 0, 1.0, "main", "wide"),)
    assert _kinds(runner.hear(2.0, "cut to blue")) == ["ignored"]  # main's cue, main is not current
    out = runner.hear(3.0, "lookout main")
    assert (out.script_id, out.step_index) == ("main", 0)
    assert runner.hear(4.0, "cut to blue").step_index == 1


def test_a_command_takes_the_input_and_no_cue_is_judged_on_it() -> None:
    runner = _runner(frame_step(until=cue("elapsed", seconds=1)), frame_step(), frame_step())
    out = runner.command(5.0, "next")  # the elapsed cue is also due now
    assert out.step_index == 1
    assert len(out.transitions) == 1
    assert _kinds(out) == ["step"]


def test_time_going_backwards_counts_as_the_latest_time() -> None:
    runner = _runner(frame_step(until=cue("elapsed", seconds=1)), frame_step())
    runner.tick(0.9)
    out = runner.observe(observation(0.5, red=box_at(0.5, 0.5)))
    assert out.t == 0.9
    assert out.step_index == 0


def test_path_request_moves_one_segment_per_equal_share_of_the_time() -> None:
    path = {"type": "path", "actor": "red", "points": [[0.2, 0.5], [0.4, 0.5], [0.4, 0.9]], "duration_s": 6}
    runner = _runner({"behavior": path}, automatic_at=10.0)
    request = runner.request(12.0)  # a third of the time: two thirds of the first (short) segment
    assert request is not None
    assert request.targets[0].at == pytest.approx((0.2 + 0.2 * 2 / 3, 0.5))
    assert runner.request(13.0).targets[0].at == pytest.approx((0.4, 0.5))  # type: ignore[union-attr]
    late = runner.request(100.0)
    assert late is not None
    assert late.targets[0].at == pytest.approx((0.4, 0.9))


def test_pan_request_is_relative_to_the_step_start() -> None:
    pan = {"type": "pan", "yaw_deg": -30, "pitch_deg": 5, "speed_dps": 20, "transition_s": 0.4}
    runner = _runner(frame_step(until=cue("elapsed", seconds=2)), {"behavior": pan})
    out = runner.tick(2.0)
    assert out.step_started_t == 2.0
    assert out.transitions[0].transition_s == 0.4
    assert out.request is not None
    assert out.request.kind == "pan"
    assert out.request.pan == PanMotion(-30.0, 5.0, 20.0)


def test_script_phrases_lists_commands_calls_then_cues_once() -> None:
    data = _two_scripts()
    data["scripts"][1]["steps"] = [frame_step(until=SPEECH)]
    phrases = script_phrases(parse_script(data))
    assert phrases == (
        "lookout go",
        "lookout stop",
        "lookout next",
        "lookout again",
        "lookout main",
        "lookout wide",
        "cut to blue",
    )


def test_unknown_command_or_script_is_a_script_error() -> None:
    runner = _runner()
    with pytest.raises(ScriptError, match="unknown command 'jump'"):
        runner.command(1.0, "jump")  # type: ignore[arg-type]
    with pytest.raises(ScriptError, match="no script with id 'nope'"):
        runner.call(1.0, "nope")
    assert runner.tick(2.0).step_index == 0
