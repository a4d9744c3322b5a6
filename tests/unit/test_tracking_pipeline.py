"""The per-frame pipeline and its async adapter, with a scripted detector and a colour embedder."""

from __future__ import annotations

import asyncio
import threading
from collections.abc import AsyncIterator, Sequence

import numpy as np
import pytest

from lookout.observations import Box, Detection
from lookout.tracking.async_pipeline import AsyncTrackingPipeline
from lookout.tracking.config import TUNED_FPS
from lookout.tracking.pipeline import TrackingPipeline
from lookout.vision.roi import PassBudget

DT = 1 / TUNED_FPS  # frames at the rate the tracker's defaults were tuned at

W, H = 320, 180
COLOURS = [(0, 0, 255), (255, 0, 0), (0, 255, 0)]


def scene(t: int) -> list[tuple[int, Box]]:
    """Person 0 walks right, person 1 stands still, person 2 walks left."""
    return [
        (0, (20.0 + 3 * t, 40.0, 20.0, 60.0)),
        (1, (150.0, 40.0, 20.0, 60.0)),
        (2, (280.0 - 2 * t, 90.0, 20.0, 60.0)),
    ]


def render(t: int) -> np.ndarray:
    frame = np.full((H, W, 3), 40, np.uint8)
    frame[0, 0, 0] = t  # the scripted detector reads the frame index here
    for who, (x, y, w, h) in scene(t):
        frame[int(y) : int(y + h), int(x) : int(x + w)] = COLOURS[who]
    return frame


class ScriptedDetector:
    def __init__(self) -> None:
        self.rois: list[list[Box]] = []

    def detect(self, frame: np.ndarray, rois: Sequence[Box] = (), full_frame: bool = True) -> list[Detection]:
        self.rois.append(list(rois))
        return [Detection(box, 0.9) for _, box in scene(int(frame[0, 0, 0]))]


class ColourEmbedder:
    dim = 3

    def __init__(self) -> None:
        self.boxes = 0

    def embed(self, frame: np.ndarray, boxes: Sequence[Box]) -> np.ndarray:
        self.boxes += len(boxes)
        rows = []
        for x, y, w, h in boxes:
            crop = frame[int(y) : int(y + h), int(x) : int(x + w)].reshape(-1, 3).mean(axis=0) + 1.0
            rows.append(crop / np.linalg.norm(crop))
        return np.asarray(rows, np.float32)


def test_pipeline_enrolls_from_a_point_and_tracks_with_rois() -> None:
    detector, embedder = ScriptedDetector(), ColourEmbedder()
    pipe = TrackingPipeline(detector, embedder)
    assert pipe.enroll(render(0), "red", point=(30, 70)) == scene(0)[0][1]
    for t in range(1, 30):
        obs = pipe.step(render(t), t * DT)["red"]
        assert obs.state == "tracked"
        assert obs.box is not None
        assert abs(obs.box[0] - scene(t)[0][1][0]) < 6
    (roi,) = detector.rois[-1]
    x = scene(29)[0][1][0]
    assert roi[0] < x < roi[0] + roi[2]
    assert pipe.last_times.detections == 3
    # uncrowded: the gallery offer needs an encoding, and the companions' looks a few (bystander_look_s)
    assert pipe.last_times.embedded <= 1 + pipe.tracker.config.bystander_count


def test_pipeline_without_rois_asks_for_the_full_frame_only() -> None:
    detector = ScriptedDetector()
    pipe = TrackingPipeline(detector, ColourEmbedder(), use_rois=False)
    pipe.enroll(render(0), "red", box=(20, 40, 20, 60))
    pipe.step(render(1), DT)
    assert detector.rois == [[], []]


async def _frames(n: int) -> AsyncIterator[tuple[float, np.ndarray]]:
    for t in range(1, n):
        yield t * DT, render(t)
        await asyncio.sleep(0)


async def test_async_track_gives_the_same_observations_in_order() -> None:
    sync = TrackingPipeline(ScriptedDetector(), ColourEmbedder(), use_rois=False)
    sync.enroll(render(0), "blue", point=(155, 60))
    expected = [sync.step(render(t), t * DT) for t in range(1, 20)]
    async with AsyncTrackingPipeline(
        TrackingPipeline(ScriptedDetector(), ColourEmbedder(), use_rois=False)
    ) as ap:
        await ap.enroll(render(0), "blue", point=(155, 60))
        got = [obs async for obs in ap.track(_frames(20))]
        assert got == expected
        single = await ap.step(render(20), 20 * DT)
        assert single["blue"].state == "tracked"


async def test_async_track_detects_the_next_frame_while_associating() -> None:
    next_detect_started = threading.Event()
    overlapped: list[bool] = []

    class WatchingDetector(ScriptedDetector):
        def detect(
            self, frame: np.ndarray, rois: Sequence[Box] = (), full_frame: bool = True
        ) -> list[Detection]:
            if int(frame[0, 0, 0]) == 2:
                next_detect_started.set()
            return super().detect(frame, rois, full_frame)

    class WaitingEmbedder(ColourEmbedder):
        def embed(self, frame: np.ndarray, boxes: Sequence[Box]) -> np.ndarray:
            if int(frame[0, 0, 0]) == 1:
                overlapped.append(next_detect_started.wait(timeout=5.0))
            return super().embed(frame, boxes)

    pipe = TrackingPipeline(WatchingDetector(), WaitingEmbedder())
    pipe.enroll(render(0), "red", point=(30, 70))
    async with AsyncTrackingPipeline(pipe) as ap:
        got = [obs async for obs in ap.track(_frames(5))]
    assert len(got) == 4
    assert overlapped
    assert all(overlapped)


async def test_async_track_without_overlap_is_the_one_after_the_other_pipeline() -> None:
    sync_detector, detector = ScriptedDetector(), ScriptedDetector()
    sync = TrackingPipeline(sync_detector, ColourEmbedder())
    sync.enroll(render(0), "red", point=(30, 70))
    expected = [sync.step(render(t), t * DT) for t in range(1, 20)]
    pipe = TrackingPipeline(detector, ColourEmbedder())
    pipe.enroll(render(0), "red", point=(30, 70))
    async with AsyncTrackingPipeline(pipe, overlap=False) as ap:
        got = [obs async for obs in ap.track(_frames(20))]
    assert got == expected
    assert detector.rois == sync_detector.rois  # each frame's regions planned after the frame before


async def test_async_track_does_not_block_the_event_loop() -> None:
    release = threading.Event()

    class BlockingDetector(ScriptedDetector):
        def detect(
            self, frame: np.ndarray, rois: Sequence[Box] = (), full_frame: bool = True
        ) -> list[Detection]:
            if int(frame[0, 0, 0]) == 1:
                assert release.wait(timeout=5.0), "the event loop was blocked"
            return super().detect(frame, rois, full_frame)

    pipe = TrackingPipeline(BlockingDetector(), ColourEmbedder())
    pipe.enroll(render(0), "red", point=(30, 70))

    async def consume() -> int:
        return len([obs async for obs in ap.track(_frames(3))])

    async with AsyncTrackingPipeline(pipe) as ap:
        task = asyncio.create_task(consume())
        for _ in range(3):
            await asyncio.sleep(0)
        release.set()  # only reachable while the detector runs if the loop is free
        assert await task == 2


async def test_async_track_closed_early_leaves_nothing_running() -> None:
    pipe = TrackingPipeline(ScriptedDetector(), ColourEmbedder())
    pipe.enroll(render(0), "red", point=(30, 70))
    async with AsyncTrackingPipeline(pipe) as ap:
        stream = ap.track(_frames(10))
        async for _ in stream:
            break
        await stream.aclose()


def test_bad_frame_is_a_clear_error() -> None:
    from lookout.errors import VisionError

    pipe = TrackingPipeline(ScriptedDetector(), ColourEmbedder())
    with pytest.raises(VisionError, match="H x W x 3"):
        pipe.step(np.zeros((10, 10), np.uint8), DT)


def test_default_tracker_takes_the_appearance_gates_of_the_embedder_kind() -> None:
    from lookout.errors import ConfigError
    from lookout.tracking.config import APPEARANCE_GATES, TrackerConfig

    class FusedLike(ColourEmbedder):
        kind = "fused"

    fused = TrackingPipeline(ScriptedDetector(), FusedLike()).tracker.config
    plain = TrackingPipeline(ScriptedDetector(), ColourEmbedder()).tracker.config
    assert (fused.max_min_appearance_cost, fused.max_avg_appearance_cost) == APPEARANCE_GATES["fused"]
    assert (plain.max_min_appearance_cost, plain.max_avg_appearance_cost) == APPEARANCE_GATES["histogram"]
    assert APPEARANCE_GATES["fused"][0] > APPEARANCE_GATES["histogram"][0]
    assert TrackerConfig.for_embedder("cnn", seed=3).seed == 3
    with pytest.raises(ConfigError, match="no appearance gates"):
        TrackerConfig.for_embedder("sift")


def test_reduced_full_frame_rate_keeps_a_lost_actor_in_its_region() -> None:
    class Empty:
        def __init__(self) -> None:
            self.passes: list[tuple[int, bool]] = []

        def detect(
            self, frame: np.ndarray, rois: Sequence[Box] = (), full_frame: bool = True
        ) -> list[Detection]:
            self.passes.append((len(rois), full_frame))
            return []

    detector = Empty()
    pipe = TrackingPipeline(detector, ColourEmbedder(), full_frame_every=3)
    frame = np.zeros((120, 160, 3), np.uint8)
    pipe.enroll(frame, "a", box=(60.0, 30.0, 20.0, 50.0))
    states = [pipe.step(frame, k * DT)["a"].state for k in range(1, 7)]
    coast = round(pipe.tracker.config.coast_s / DT)
    assert states == ["tracked"] * coast + ["lost"] * (6 - coast)  # coasting, then lost
    assert detector.passes[1:] == [(1, True), (1, False), (1, False), (1, True), (1, False), (1, False)]


def test_the_pixel_budget_spaces_out_the_full_frame_pass_with_more_actors() -> None:
    class Passes(ScriptedDetector):
        def detect(
            self, frame: np.ndarray, rois: Sequence[Box] = (), full_frame: bool = True
        ) -> list[Detection]:
            self.full.append(full_frame)
            return super().detect(frame, rois, full_frame)

    def full_passes(actors: int) -> tuple[str, int]:
        detector = Passes()
        detector.full = []
        # full pass: 320 x 180 letterboxed to 320 x 192 = 61,440 px; an ROI pass: 128 x 128 = 16,384 px
        pipe = TrackingPipeline(detector, ColourEmbedder(), budget=PassBudget(80_000, 320, 128))
        for who in range(actors):
            pipe.enroll(render(0), f"a{who}", box=scene(0)[who][1])
        detector.full.clear()
        detector.rois.clear()
        for t in range(1, 7):
            pipe.step(render(t), t * DT)
        pixels = sum(61_440 * f + 16_384 * len(r) for f, r in zip(detector.full, detector.rois, strict=True))
        return "".join("F" if f else "." for f in detector.full), pixels

    assert full_passes(1)[0] == "FFFFFF"
    schedule, pixels = full_passes(3)
    assert 0 < schedule.count("F") < 6
    assert pixels <= 6 * 80_000


def test_the_pipeline_follows_a_textured_look_the_detector_misses() -> None:
    look = np.random.default_rng(7).integers(0, 255, (60, 20, 3), dtype=np.uint8)

    def textured(t: int) -> np.ndarray:
        frame = np.full((H, W, 3), 40, np.uint8)
        frame[0, 0, 0] = t
        x = 40 + 3 * t
        frame[40:100, x : x + 20] = look
        return frame

    class FirstFramesOnly:
        def detect(
            self, frame: np.ndarray, rois: Sequence[Box] = (), full_frame: bool = True
        ) -> list[Detection]:
            t = int(frame[0, 0, 0])
            return [Detection((40.0 + 3 * t, 40.0, 20.0, 60.0), 0.9)] if t < 3 else []

    pipe = TrackingPipeline(FirstFramesOnly(), ColourEmbedder())
    assert pipe.locator is not None  # LookOut's tracker follows looks, so the pipeline makes a locator
    pipe.enroll(textured(0), "a", box=(40.0, 40.0, 20.0, 60.0))
    for t in (1, 2):
        assert pipe.step(textured(t), t * DT)["a"].visible
    held = [pipe.step(textured(t), t * DT)["a"] for t in range(3, 12)]
    assert all(o.state == "tracked" and not o.measured for o in held)
    last = held[-1].estimated_box
    assert last is not None
    centre = last[0] + last[2] / 2
    assert abs(centre - (40 + 3 * 11 + 10)) <= 3  # the look, not a stale prediction, placed the box


def test_a_short_budget_gives_the_full_frame_pass_instead_of_a_lost_actors_wide_region() -> None:
    class Hiding(ScriptedDetector):
        """Person 1 walks out of view at frame 3; records (full frame?, widest ROI side) per call."""

        def __init__(self) -> None:
            super().__init__()
            self.passes: list[tuple[bool, float]] = []

        def detect(
            self, frame: np.ndarray, rois: Sequence[Box] = (), full_frame: bool = True
        ) -> list[Detection]:
            self.passes.append((full_frame, max((r[2] for r in rois), default=0.0)))
            t = int(frame[0, 0, 0])
            return [Detection(box, 0.9) for who, box in scene(t) if who != 1 or t < 3]

    def passes(pixels: int) -> list[tuple[bool, float]]:
        detector = Hiding()
        # full pass 320 x 192 = 61,440 px; an ROI pass 128 x 128 = 16,384 px; ROIs wider than
        # 128 / 1.25 = 102.4 px show people no larger than the full pass does
        pipe = TrackingPipeline(detector, ColourEmbedder(), budget=PassBudget(pixels, 320, 128))
        pipe.enroll(render(0), "walker", box=scene(0)[0][1])
        pipe.enroll(render(0), "stander", box=scene(0)[1][1])
        detector.passes.clear()
        for t in range(1, 16):
            pipe.step(render(t), t * DT)
        assert pipe.tracker.status("stander").state == "lost"
        return detector.passes

    # From frame 7 the stander's region is 180 px wide. The full pass and the walker's ROI take
    # 77,824 px; with the stander's region too, 94,208 px.
    short, ample = passes(78_000)[6:], passes(1_000_000)[6:]
    assert all(full for full, _ in short + ample)
    assert all(widest == 180 for _, widest in ample)
    widths = [widest for _, widest in short]
    assert widths.count(90) > widths.count(180)
