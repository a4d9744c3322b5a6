"""A short soak: the whole loop (looped real footage, the emulated board on a pty in its own process driven
through the real driver, speech from WAV through the recogniser) with one fault of each kind.

Real time runs here: the test asserts outcomes (no task died, the board came to zero speed and stayed
there during every fault that takes control away, the loop recovered from each, the malformed script
was refused), never durations; `lookout bench soak` reports the times.
"""

from __future__ import annotations

import asyncio
from pathlib import Path

import pytest

from lookout.bench.soak import FOOTAGE, KINDS, NEEDS_ZERO, SoakConfig, soak
from lookout.settings import load_settings
from lookout.vision.build import build_models
from tests.integration.test_audio_speech import speech_tools  # noqa: F401

pytestmark = [pytest.mark.data, pytest.mark.slow]


@pytest.mark.usefixtures("speech_tools")
def test_a_short_soak_survives_one_fault_of_each_kind(tracking_root: Path) -> None:
    settings = load_settings()
    build_models(settings)
    cfg = SoakConfig(
        footage=tracking_root.parent / FOOTAGE, faults=len(KINDS), every_s=6.0, first_fault_s=3.0
    )
    lines: list[str] = []
    result = asyncio.run(soak(cfg, settings, lines.append))
    report = "\n".join(lines)
    assert result["criteria"]["no_task_death"], (result["task_deaths"], result["task_errors"], report)
    assert [f["kind"] for f in result["faults"]] == list(KINDS)
    for fault in result["faults"]:
        assert fault["recovered_s"] is not None, report
        if fault["kind"] in NEEDS_ZERO:
            assert fault["zero_ms"] is not None, f"the board never came to zero speed for good: {report}"
    reload = result["faults"][KINDS.index("bad_reload")]
    assert "refused" in reload["note"], reload["note"]
    assert "changed" not in reload["note"], reload["note"]
