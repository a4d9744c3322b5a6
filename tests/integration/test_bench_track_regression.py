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
box_width_scale 0.7 (issue 12, 2026-12-25), re-recorded by `lookout bench track`'s recording path (the ROI
passes follow the new tracker): 57 of 198 frames on each of the three seeds. Lower than before on purpose:
the reported box is 0.7 of the detector's width, which gains on six of the nine single-target takes but
costs this one 24 TP frames (its walker's tiny-YOLO box is not wider than the annotated one; at
box_width_scale 1.0 the same recording gives 0.409; docs/benchmarks.md, "Box width"). Earlier: 0.409
(ac5b56e, 30 fps reading), 0.232 (ce5d0f2, durations read at 10 fps), 0.288 (0c71fc9, harness), 0.278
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
