"""Each cue's parameters and watcher: given the inputs since its step began, has it fired."""

from __future__ import annotations

import pytest
from pydantic import ValidationError

from cues import cue_types
from cues.actor_appears import ActorAppearsCue
from cues.actor_disappears import ActorDisappearsCue
from cues.actor_size import ActorSizeCue
from cues.base import CueInput
from cues.elapsed import ElapsedCue
from cues.landing_zone import LandingZoneCue
from cues.speech import SpeechCue
from lookout.observations import ActorObservation, FrameObservation
from tests.unit.script_support import FRAME, box_at, observation


def test_registry_finds_one_module_per_cue() -> None:
    assert set(cue_types()) == {
        "speech",
        "elapsed",
        "actor_appears",
        "actor_disappears",
        "landing_zone",
        "actor_size",
    }


def test_speech_fires_on_its_normalised_phrase_only() -> None:
    cue = SpeechCue(phrase="Cut to Blue!")
    assert cue.phrase == "cut to blue"
    assert cue.phrases() == ("cut to blue",)
    watcher = cue.watch(0.0)
    assert not watcher.update(CueInput(1.0, phrase="cut to glue"))
    assert not watcher.update(CueInput(2.0, observation=observation(2.0)))
    assert watcher.update(CueInput(3.0, phrase="cut to blue"))
    with pytest.raises(ValidationError, match="has no words"):
        SpeechCue(phrase="?!")


def test_elapsed_fires_from_the_step_start() -> None:
    watcher = ElapsedCue(seconds=2.0).watch(10.0)
    assert not watcher.update(CueInput(11.99))
    assert watcher.update(CueInput(12.0))
    with pytest.raises(ValidationError):
        ElapsedCue(seconds=0.0)


def test_appears_with_after_s_needs_continuous_sight() -> None:
    watcher = ActorAppearsCue(actor="red", after_s=0.5).watch(0.0)
    seen = box_at(0.5, 0.5)
    assert not watcher.update(CueInput(0.0, observation=observation(0.0, red=seen)))
    assert not watcher.update(CueInput(0.3, observation=observation(0.3, red=None)))
    assert not watcher.update(CueInput(0.4, observation=observation(0.4, red=seen)))
    assert not watcher.update(CueInput(0.8, observation=observation(0.8, red=seen)))
    assert watcher.update(CueInput(0.9, observation=observation(0.9, red=seen)))


def test_recovering_actor_is_not_visible() -> None:
    recovering = FrameObservation(
        0.0, FRAME, {"red": ActorObservation("red", box_at(0.5, 0.5), "recovering")}
    )
    assert not ActorAppearsCue(actor="red").holds(recovering)
    assert ActorDisappearsCue(actor="red").holds(recovering)


def test_disappears_counts_an_unknown_actor_as_gone() -> None:
    watcher = ActorDisappearsCue(actor="ghost", after_s=1.0).watch(0.0)
    assert not watcher.update(CueInput(0.0))  # time alone does not start the condition
    assert not watcher.update(CueInput(0.5, observation=observation(0.5)))
    assert not watcher.update(CueInput(1.4))
    assert watcher.update(CueInput(1.5))


def test_landing_zone_uses_the_tracked_point_with_edges_included() -> None:
    cue = LandingZoneCue(actor="red", zone=(0.6, 0.2, 0.9, 0.8))
    assert cue.holds(observation(0.0, red=box_at(0.6, 0.8)))
    assert not cue.holds(observation(0.0, red=box_at(0.59, 0.5)))
    assert not cue.holds(observation(0.0, red=None))
    # box centre is inside the zone but the tracked point (20 % below the top) is above it
    tall = (700.0, 150.0, 100.0, 600.0)  # tracked point (0.75, 0.27), centre (0.75, 0.45)
    assert not LandingZoneCue(actor="red", zone=(0.6, 0.3, 0.9, 0.8)).holds(observation(0.0, red=tall))


@pytest.mark.parametrize(
    ("bounds", "height", "fires"),
    [
        ({"min_height": 0.5}, 0.5, True),
        ({"min_height": 0.5}, 0.49, False),
        ({"max_height": 0.2}, 0.2, True),
        ({"max_height": 0.2}, 0.3, False),
        ({"min_height": 0.2, "max_height": 0.4}, 0.3, True),
        ({"min_height": 0.2, "max_height": 0.4}, 0.5, False),
    ],
)
def test_actor_size_bounds(bounds: dict[str, float], height: float, fires: bool) -> None:
    cue = ActorSizeCue.model_validate({"actor": "red", **bounds})
    assert cue.holds(observation(0.0, red=box_at(0.5, 0.5, height=height))) is fires


def test_actor_size_needs_a_bound_in_order() -> None:
    with pytest.raises(ValidationError, match="needs min_height, max_height or both"):
        ActorSizeCue(actor="red")
    with pytest.raises(ValidationError, match="above max_height"):
        ActorSizeCue(actor="red", min_height=0.6, max_height=0.3)


def test_zone_must_be_inside_the_frame_and_not_empty() -> None:
    with pytest.raises(ValidationError, match="outside the frame"):
        LandingZoneCue(actor="red", zone=(0.5, 0.2, 1.2, 0.8))
    with pytest.raises(ValidationError, match="is empty"):
        LandingZoneCue(actor="red", zone=(0.5, 0.2, 0.5, 0.8))


def test_cue_actors_and_descriptions() -> None:
    assert ActorAppearsCue(actor="red").actors() == ("red",)
    assert ElapsedCue(seconds=3).actors() == ()
    assert ElapsedCue(seconds=3).phrases() == ()
    assert ActorDisappearsCue(actor="red").describe() == "red disappeared"
