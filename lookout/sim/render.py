"""The annotated debug video: tracks, required points, leniency ellipses, augmented points, inner state."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from types import TracebackType

import cv2

from lookout.control.zoom import scale_point, scale_radii
from lookout.errors import DataError
from lookout.observations import Box, tracked_point
from lookout.recording import MjpegWriter
from lookout.sim.loop import FrameContext
from lookout.vision.base import Frame

_TRACK = (60, 220, 60)
_RECOVER = (0, 200, 255)
_TRUTH = (200, 200, 200)
_REQUIRED = (0, 230, 255)
_ELLIPSE = (40, 40, 230)
_AUGMENTED = (255, 120, 40)
_TEXT = (255, 255, 255)
_STAR = (230, 180, 60)  # the star camera's frame at its zoom


@dataclass(frozen=True, slots=True)
class ActorDebug:
    """The controller's inner state for one actor, in screen fractions."""

    augmented: tuple[float, float] | None = None
    weight: float | None = None
    h: tuple[float, float] | None = None


class VideoRenderer:
    """Writes one annotated frame per simulated frame to an MJPEG stream, flushed per frame (a crash leaves
    a file that plays up to the last frame; players assume 25 fps: `ffplay -framerate FPS FILE`)."""

    def __init__(self, path: Path, size: tuple[int, int], fps: float) -> None:
        try:
            self._writer = MjpegWriter(path)
        except OSError as exc:
            raise DataError(f"{path}: cannot open the video file: {exc}") from exc
        self.path = path
        self.fps = fps
        self._size = size

    def __enter__(self) -> VideoRenderer:
        return self

    def __exit__(
        self, exc_type: type[BaseException] | None, exc: BaseException | None, tb: TracebackType | None
    ) -> None:
        self.close()

    def write(self, context: FrameContext, actors: dict[str, ActorDebug]) -> None:
        """Draw the overlays for this frame and append it to the video."""
        self._writer.write(annotate(context, actors))

    def close(self) -> None:
        """Finish the video file."""
        self._writer.close()


def annotate(context: FrameContext, actors: dict[str, ActorDebug]) -> Frame:
    """A copy of the frame with every overlay drawn."""
    image = context.image.copy()
    h, w = image.shape[:2]

    def px(point: tuple[float, float]) -> tuple[int, int]:
        return round(point[0] * w), round(point[1] * h)

    if context.truth is not None:
        _box(image, context.truth, _TRUTH, 1)
    for actor, seen in context.observation.actors.items():
        if seen.box is None:
            continue
        colour = _TRACK if seen.state == "tracked" else _RECOVER
        _box(image, seen.box, colour, 2)
        x, y = round(seen.box[0]), round(seen.box[1])
        label_at = (x, max(12, y - 4))
        cv2.putText(image, f"{actor} {seen.state}", label_at, cv2.FONT_HERSHEY_SIMPLEX, 0.45, colour, 1)
        cv2.circle(image, px(tracked_point(seen.box, (w, h))), 3, colour, -1)
    # The script's points and radii are star-frame fractions: draw them where the controller puts them.
    scale = getattr(context.debug, "scale", (1.0, 1.0))
    if scale != (1.0, 1.0):
        x0, y0 = px(scale_point((0.0, 0.0), scale))
        x1, y1 = px(scale_point((1.0, 1.0), scale))
        cv2.rectangle(image, (x0, y0), (x1, y1), _STAR, 1)
    for target in context.request.targets if context.request.kind == "frame" else ():
        centre = px(scale_point(target.at, scale))
        radii = scale_radii(target.leniency, scale)
        axes = (max(1, round(radii[0] * w)), max(1, round(radii[1] * h)))
        cv2.ellipse(image, centre, axes, 0.0, 0.0, 360.0, _ELLIPSE, 1)
        cv2.drawMarker(image, centre, _REQUIRED, cv2.MARKER_CROSS, 12, 2)
        state = actors.get(target.actor)
        if state is not None and state.augmented is not None:
            cv2.circle(image, px(state.augmented), 5, _AUGMENTED, 2)
    lines = [
        f"t {context.t:6.2f}s  {context.behavior}",
        f"cue: {context.cue}",
        f"cmd yaw {context.command.yaw_dps:+6.1f}  pitch {context.command.pitch_dps:+6.1f} deg/s",
    ]
    for actor, state in sorted(actors.items()):
        parts = [actor]
        if state.weight is not None:
            parts.append(f"w {state.weight:.2f}")
        if state.h is not None:
            parts.append(f"h ({state.h[0]:.4f}, {state.h[1]:.4f})")
        lines.append("  ".join(parts))
    if context.view.clamped:
        lines.append("world edge reached")
    _text_block(image, lines)
    return image


def _text_block(image: Frame, lines: list[str]) -> None:
    """The lines once each, in white on a darkened panel (no outline: a second pass reads as a ghost)."""
    font, scale = cv2.FONT_HERSHEY_SIMPLEX, 0.45
    width = max((cv2.getTextSize(line, font, scale, 1)[0][0] for line in lines), default=0)
    h, w = image.shape[:2]
    bottom, right = min(h, 8 + 16 * len(lines)), min(w, 12 + width)
    panel = image[0:bottom, 0:right]
    panel[:] = (panel * 0.35).astype(image.dtype)
    for i, line in enumerate(lines):
        cv2.putText(image, line, (6, 16 + 16 * i), font, scale, _TEXT, 1, cv2.LINE_AA)


def _box(image: Frame, box: Box, colour: tuple[int, int, int], thickness: int) -> None:
    x, y, bw, bh = box
    cv2.rectangle(image, (round(x), round(y)), (round(x + bw), round(y + bh)), colour, thickness)
