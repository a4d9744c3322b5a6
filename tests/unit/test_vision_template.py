"""The template locator: finds an actor's last look near its predicted box, refuses poor matches."""

from __future__ import annotations

import numpy as np

from lookout.vision.template import TemplateLocator


def _scene(seed: int, person_at: tuple[int, int] | None) -> np.ndarray:
    rng = np.random.default_rng(seed)
    frame = np.full((240, 320, 3), 90, np.uint8) + rng.integers(0, 12, (240, 320, 3), dtype=np.uint8)
    if person_at is not None:
        x, y = person_at
        look = np.random.default_rng(99).integers(0, 255, (60, 24, 3), dtype=np.uint8)
        frame[y : y + 60, x : x + 24] = look
    return frame


def test_finds_the_look_where_it_moved() -> None:
    locator = TemplateLocator(min_score=0.7)
    locator.remember(_scene(1, (100, 80)), "red", (100, 80, 24, 60))
    found = locator.locate(_scene(2, (108, 84)), "red", (103, 81, 24, 60))
    assert found is not None
    assert abs(found[0] - 108) <= 1
    assert abs(found[1] - 84) <= 1
    assert found[2:] == (24, 60)


def test_no_match_when_the_look_is_gone_or_unknown() -> None:
    locator = TemplateLocator(min_score=0.7)
    locator.remember(_scene(1, (100, 80)), "red", (100, 80, 24, 60))
    assert locator.locate(_scene(3, None), "red", (100, 80, 24, 60)) is None
    assert locator.locate(_scene(3, (100, 80)), "blue", (100, 80, 24, 60)) is None
    locator.forget("red")
    assert locator.locate(_scene(3, (100, 80)), "red", (100, 80, 24, 60)) is None


def test_search_is_limited_to_near_the_prediction() -> None:
    locator = TemplateLocator(min_score=0.7, search=0.5)
    locator.remember(_scene(1, (100, 80)), "red", (100, 80, 24, 60))
    assert locator.locate(_scene(2, (250, 80)), "red", (100, 80, 24, 60)) is None


def test_a_tiny_box_leaves_no_template() -> None:
    locator = TemplateLocator()
    locator.remember(_scene(1, (100, 80)), "red", (100, 80, 4, 4))
    assert locator.locate(_scene(1, (100, 80)), "red", (100, 80, 4, 4)) is None


def test_a_look_without_texture_leaves_no_template() -> None:
    flat = np.full((240, 320, 3), 120, np.uint8)
    locator = TemplateLocator()
    locator.remember(flat, "red", (100, 80, 24, 60))
    assert locator.locate(flat, "red", (100, 80, 24, 60)) is None
