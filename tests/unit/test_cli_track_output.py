"""`lookout track` output: CSV keeps the tracker's estimate marked 'held'; MOT keeps detector boxes only."""

from __future__ import annotations

import io

from lookout.cli.track import _write_csv, _write_mot
from lookout.observations import ActorObservation

ROWS = [
    (1, 1, ActorObservation("a", (10.0, 20.0, 30.0, 60.0), "tracked")),
    (2, 1, ActorObservation("a", (12.0, 20.0, 30.0, 60.0), "tracked", measured=False)),
    (3, 1, ActorObservation("a", None, "lost")),
]


def test_csv_marks_estimated_boxes_held() -> None:
    out = io.StringIO()
    _write_csv(out, ROWS)
    lines = out.getvalue().splitlines()
    assert lines == [
        "frame,actor,state,x,y,w,h",
        "1,a,tracked,11.0,21.0,30.0,60.0",
        "2,a,held,13.0,21.0,30.0,60.0",
        "3,a,lost,,,,",
    ]


def test_mot_has_detector_boxes_only() -> None:
    out = io.StringIO()
    _write_mot(out, ROWS)
    assert out.getvalue().splitlines() == ["1,1,11.00,21.00,30.00,60.00,1,-1,-1,-1"]
