"""The texts of the speech benchmark: near-misses of two example scripts' phrases, and on-set talk.

Near-misses are a word or a sound away from a command, call phrase or cue of their script; the
everyday sentences are what a film crew says between and during takes. None is a phrase itself.
"""

from __future__ import annotations

SCRIPTS: tuple[str, ...] = ("user-study-park", "cyclist-follow")
"""The example scripts (examples/NAME.json) whose commands, call phrases and cues are spoken."""

NEAR_MISSES: dict[str, tuple[str, ...]] = {
    "user-study-park": (
        "lookout goes", "lookout slow", "lookout though", "lookout shop", "lookout step", "lookout stops",
        "lookout text", "lookout neck", "lookout gain", "lookout against", "lookout story", "lookout risky",
        "lookout tower", "look at it go", "look out below", "where is the mat", "where is the man",
        "where was the map", "follow him", "hollow me", "follow my lead", "that is a rap", "that is a trap",
        "what is a wrap",
    ),
    "cyclist-follow": (
        "camera gold", "camera slow", "camera shop", "camera stops", "camera step", "camera neck",
        "camera text", "camera gain", "camera against", "camera wide", "camera right", "camera red",
        "camera lose", "camera juice", "camera news", "camera goes", "camera man", "camera bag",
        "camera ready", "lean into the term", "lean into the tent", "mean into the turn", "lean on the turn",
        "clean into the turn",
    ),
}  # fmt: skip

EVERYDAY: tuple[str, ...] = (
    "okay once more from the gate", "is the mic still on", "that was great let's do one more",
    "back to one everybody", "can we get a little more light on her face", "hold for sound please",
    "there's a plane going over", "quiet on set please", "check the gate", "we're moving on",
    "last looks please", "we are losing the light", "where is the boom operator", "let's reset",
    "she is walking too fast", "give me two minutes", "the battery is low on the monitor",
    "can you hear me at the back", "the focus was soft on that one", "who has the slate",
    "we need a new card", "turn over", "that's lunch everyone", "coffee is on the truck",
    "watch your step", "mind the cables", "stand by", "going again", "first positions please",
    "pick it up from the last line", "he missed his mark", "can we go a bit slower", "stop talking please",
    "look at the sky", "the next setup is the wide shot", "the camera is heavy today",
    "what time do we finish", "let's go for a take", "the light is perfect now", "hold the door",
    "where is the director", "we are still rolling", "everyone back in please", "one more for safety",
    "nice and easy", "follow the car this time", "again from the top", "keep the camera low",
)  # fmt: skip

WARM_UP = "testing the microphone one two three"
"""Said first in every stream: a live stream never starts cold (the cepstral mean adapts first)."""
