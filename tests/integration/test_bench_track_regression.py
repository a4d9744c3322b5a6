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
RECORDED_TP = 0.409
"""LookOut's TP ratio on SEQUENCE (mean of RUNS seeds) when this test was last calibrated: main at ac5b56e
(the update counts read at the 30 fps they were tuned at, contrast 0.9), re-recorded by `lookout bench
track`'s recording path (the ROI passes follow the new tracker). The development harness on a frozen
12e0068 recording gives 0.717 for the same tracker: the re-recording's detections, not the tracker, make
the difference. Earlier: 0.232 (ce5d0f2, durations read at 10 fps), 0.288 (0c71fc9, harness), 0.278
(1c27a85), 0.490 (3514d4a)."""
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
