"""Frame hooks: outputs fed every tracked and controlled frame (the debug video, the live monitor).

A hook that raises is logged, said and dropped: a debug output never stops the daemon, nor the others.
"""

from __future__ import annotations

import logging
from collections.abc import Callable, Sequence

from lookout.camera.base import CameraFrame
from lookout.control.controller import ControlOutput
from lookout.observations import FrameObservation
from lookout.runtime.events import Severity
from lookout.script.runner import RunnerOutput

log = logging.getLogger(__name__)

FrameHook = Callable[[CameraFrame, FrameObservation, RunnerOutput, ControlOutput], None]
"""Called after each frame is tracked and controlled (the debug video)."""


class FrameHooks:
    """The frame hooks of one LookOut, called in order; one that fails is dropped and said."""

    def __init__(
        self, hooks: FrameHook | Sequence[FrameHook] | None, say: Callable[[Severity, str, str], None]
    ) -> None:
        self._hooks = [] if hooks is None else [hooks] if callable(hooks) else list(hooks)
        self._say = say

    def __call__(
        self, frame: CameraFrame, observation: FrameObservation, out: RunnerOutput, output: ControlOutput
    ) -> None:
        """Hand one frame to every hook still running."""
        for hook in tuple(self._hooks):
            try:
                hook(frame, observation, out, output)
            except Exception as exc:  # a debug output must never stop the loop, nor the other outputs
                log.error("frame hook failed", exc_info=exc)
                self._hooks.remove(hook)
                name = getattr(hook, "name", "debug output")
                self._say("warning", f"{name} stopped: {exc}", "debug")
