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
RECORDED_TP = 0.222
"""LookOut's TP ratio on SEQUENCE (mean of RUNS seeds) when this test was last calibrated: the tracker whose
companions' tracks are held while their actor's box covers them (issue 12, 2026-12-25), re-recorded by
`lookout bench track`'s recording path (the ROI passes follow the new tracker): 44 of 198 frames on each of
the three seeds. Lower than before on purpose: the rule gains on the nine single-target takes together (TP
0.679 -> 0.686, FP 0.195 -> 0.171) but this take falls from 57 to 44 frames (main's tracker gets 47 on this
recording): with and without the rule the tracker follows the passer-by who overtakes the walker (frames
115-116), so the walker is that actor's companion, and its held track keeps the contrast test failing when
the lost actor would be recovered on it (docs/benchmarks.md, "Companions held"). Earlier: 0.288
(box_width_scale 0.7), 0.409 (ac5b56e, 30 fps reading), 0.232 (ce5d0f2, durations read at 10 fps), 0.288
(0c71fc9, harness), 0.278 (1c27a85), 0.490 (3514d4a)."""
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
