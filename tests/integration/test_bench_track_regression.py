"""LookOut's TP on one short real sequence must not drop below its recorded value (minus a margin)."""

from __future__ import annotations

from pathlib import Path

import pytest
from rich.console import Console

from lookout.bench.sequences import load
from lookout.bench.track import benchmark, load_perception
from lookout.settings import load_settings

SEQUENCE = "otb/Human3_f0001-0199"
RUNS = 3
RECORDED_TP = 0.288
"""LookOut's TP ratio on SEQUENCE (mean of RUNS seeds) when this test was last calibrated: the tracker with
the time base and the contrast test (0c71fc9), measured in the development harness on a recording made
by main at 12e0068 (docs/benchmarks.md, Tracker benchmark, issue 12); the time base alone gave 0.455 there,
the contrast test gives up the walker at its pole more often. Earlier: 0.278 (tracker 1c27a85, histogram
gates 0.10/0.15), 0.490 (tracker 3514d4a), 0.717 (tracker 77843ab, update counts at 30 fps)."""
MARGIN = 0.03


@pytest.mark.slow
@pytest.mark.data
def test_lookout_tp_does_not_regress(tracking_root: Path) -> None:
    settings = load_settings(vision={"threads": 1})
    sequence = load(tracking_root / SEQUENCE, tracking_root)
    result, _, _ = benchmark(
        [sequence],
        ["lookout"],
        RUNS,
        load_perception(settings),
        settings.cache,
        "lookout",
        Console(quiet=True),
        embedder=settings.vision.embedder,
    )
    tp = result["summary"]["lookout"]["TP"]
    assert tp >= RECORDED_TP - MARGIN, (
        f"LookOut TP on {SEQUENCE} fell to {tp:.3f} (recorded {RECORDED_TP:.3f})"
    )
