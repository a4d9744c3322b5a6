"""Per-actor standing (tracked / uncertain / lost) and the announcements the daemon makes from it."""

from __future__ import annotations

import pytest

from lookout.observations import ActorObservation, FrameObservation, TrackState
from lookout.runtime.actor_watch import ActorWatch

BOX = (10.0, 10.0, 20.0, 60.0)


def _actor(kind: str) -> ActorObservation:
    if kind == "uncertain":
        return ActorObservation("a", BOX, "tracked", uncertain=True)
    if kind == "held":
        return ActorObservation("a", BOX, "tracked", measured=False)
    state: TrackState = "tracked" if kind == "tracked" else ("recovering" if kind == "recovering" else "lost")
    return ActorObservation("a", BOX if state == "tracked" else None, state)


@pytest.mark.parametrize(
    ("observation", "standing", "visible"),
    [
        (ActorObservation("a", BOX, "tracked"), "tracked", True),
        (ActorObservation("a", BOX, "tracked", measured=False), "tracked", False),  # coasting briefly
        (ActorObservation("a", BOX, "tracked", uncertain=True), "uncertain", False),
        (ActorObservation("a", None, "recovering"), "uncertain", False),
        (ActorObservation("a", None, "lost"), "lost", False),
    ],
)
def test_standing_and_visibility(observation: ActorObservation, standing: str, visible: bool) -> None:
    assert observation.standing == standing
    assert observation.visible is visible


def _said(pattern: str, dt: float = 0.1) -> list[tuple[float, str]]:
    """One frame per character every `dt`: t tracked, u uncertain, r recovering, l lost, h held on an
    estimate (coasting or the template locator)."""
    names = {"t": "tracked", "u": "uncertain", "r": "recovering", "l": "lost", "h": "held"}
    watch = ActorWatch()
    out = []
    for k, c in enumerate(pattern):
        frame = FrameObservation(k * dt, (640, 360), {"a": _actor(names[c])})
        out += [(round(k * dt, 3), text) for _, text in watch.observe(frame, ["a"])]
    return out


def test_lost_is_said_after_more_than_a_second_and_found_once_when_back() -> None:
    # lost from 0.3 s: said at 1.4 s (more than 1 s); tracked again from 1.6 s: found at 2.1 s (0.5 s on)
    assert _said("ttt" + "l" * 13 + "t" * 10) == [(1.4, "lost a"), (2.1, "found a")]


def test_a_short_loss_or_doubt_says_nothing() -> None:
    assert _said("tt" + "l" * 10 + "tt" + "u" * 10 + "ttttttt") == []


def test_uncertain_recovering_and_held_count_as_lost() -> None:
    assert _said("t" + "uuuuurrrrrrr" + "t") == [(1.2, "lost a")]
    assert _said("t" + "h" * 12) == [(1.2, "lost a")]  # the camera has not followed a for over 1 s


def test_a_flickering_track_is_announced_once_not_on_every_flicker() -> None:
    said = _said("t" + "l" * 12 + "tlt" * 10 + "t" * 6)
    assert [text for _, text in said] == ["lost a", "found a"]


def test_an_actor_that_never_comes_back_is_announced_once() -> None:
    assert _said("t" + "l" * 100) == [(1.2, "lost a")]
