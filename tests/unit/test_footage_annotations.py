"""The one reader of annotations.csv and gt.txt, and the three footage readers built on it."""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np
import pytest

from lookout.annotations import MotBox, read_mot_gt, read_single
from lookout.errors import DataError
from lookout.sim.footage import SequenceFootage
from lookout.tracking.footage import Footage

HEADER = "frame,file,x,y,w,h,present,clipped\n"


def _single(folder: Path, rows: list[str], frames: int = 3) -> Path:
    (folder / "img").mkdir(parents=True)
    for i in range(1, frames + 1):
        cv2.imwrite(str(folder / "img" / f"{i:04d}.png"), np.zeros((24, 32, 3), np.uint8))
    (folder / "annotations.csv").write_text(HEADER + "".join(rows))
    return folder


def _mot(folder: Path, gt: str) -> Path:
    (folder / "img1").mkdir(parents=True)
    (folder / "gt").mkdir()
    for i in range(1, 3):
        cv2.imwrite(str(folder / "img1" / f"{i:06d}.jpg"), np.zeros((24, 32, 3), np.uint8))
    (folder / "gt" / "gt.txt").write_text(gt)
    return folder


ROWS = ["1,img/0001.png,1,1,5,10,1,0\n", "2,img/0002.png,,,,,0,0\n", "3,img/0003.png,3.5,2,5,10,1,1\n"]


def test_single_target_boxes_are_zero_based_with_hidden_frames_none(tmp_path: Path) -> None:
    single = read_single(_single(tmp_path / "Walk", ROWS))
    assert [f.relative_to(tmp_path).as_posix() for f in single.files] == [
        "Walk/img/0001.png",
        "Walk/img/0002.png",
        "Walk/img/0003.png",
    ]
    assert single.boxes == ((0.0, 0.0, 5.0, 10.0), None, (2.5, 1.0, 5.0, 10.0))


@pytest.mark.parametrize(
    ("row", "message"),
    [
        ("2,img/0002.png,1,1,5,10,1\n", r"annotations.csv:3: expected 8 columns, got 7"),
        ("3,img/0002.png,1,1,5,10,1,0\n", r"annotations.csv:3: frame 3 out of order \(expected 2\)"),
        ("2,img/0002.png,1,1,5,10,2,0\n", r"annotations.csv:3: present must be 0 or 1"),
        ("2,img/0002.png,1,1,0,10,1,0\n", r"annotations.csv:3: box of a present target must have positive"),
        ("2,img/0002.png,1,one,5,10,1,0\n", r"annotations.csv:3: could not convert"),
        ("2,img/0009.png,1,1,5,10,1,0\n", r"0009\.png is missing"),
    ],
)
def test_bad_single_rows_name_file_and_line(tmp_path: Path, row: str, message: str) -> None:
    folder = _single(tmp_path / "Walk", [ROWS[0], row])
    with pytest.raises(DataError, match=message):
        read_single(folder)


def test_missing_or_empty_annotations_are_data_errors(tmp_path: Path) -> None:
    with pytest.raises(DataError, match=r"annotations\.csv: cannot read"):
        read_single(tmp_path)
    with pytest.raises(DataError, match="no annotated frames"):
        read_single(_single(tmp_path / "Empty", []))


def test_mot_rows_keep_every_row_in_file_order(tmp_path: Path) -> None:
    gt = tmp_path / "gt.txt"
    gt.write_text("2,7,11,21,5,10,0,1,1.0\n\n1,3,1,1,4,4,1,3,0.5\n1,4,2,2,4,4\n")
    assert read_mot_gt(gt) == [
        MotBox(2, 7, (10.0, 20.0, 5.0, 10.0), False, 1, 1.0),
        MotBox(1, 3, (0.0, 0.0, 4.0, 4.0), True, 3, 0.5),
        MotBox(1, 4, (1.0, 1.0, 4.0, 4.0), True, 1, 1.0),
    ]
    gt.write_text("1,3,1,1,4,4,1,1,1.0\n1,x,1,1,4,4,1,1,1.0\n")
    with pytest.raises(DataError, match=r"gt.txt:2:"):
        read_mot_gt(gt)


def test_tracking_footage_reads_both_layouts(tmp_path: Path) -> None:
    single = Footage.open(_single(tmp_path / "Walk", ROWS))
    assert single.layout == "single"
    assert single.truth == [(0.0, 0.0, 5.0, 10.0), None, (2.5, 1.0, 5.0, 10.0)]
    # identity 5 is listed first but appears later; identity 2 is the first listed in the earliest frame
    gt = "2,5,3,3,5,10,1,1,1.0\n1,2,1,1,5,10,1,1,1.0\n2,2,2,1,5,10,1,1,1.0\n"
    mot = Footage.open(_mot(tmp_path / "MOT", gt))
    assert mot.layout == "mot"
    assert mot.truth == [(0.0, 0.0, 5.0, 10.0), (1.0, 0.0, 5.0, 10.0)]


def test_sim_footage_uses_the_strict_reader(tmp_path: Path) -> None:
    footage = SequenceFootage(_single(tmp_path / "Walk", ROWS), fps=10.0)
    assert (footage.size, footage.count, footage.first_truth()) == ((32, 24), 3, (0, (0.0, 0.0, 5.0, 10.0)))
    assert [w.truth for w in footage.frames(limit=2)] == [(0.0, 0.0, 5.0, 10.0), None]
    with pytest.raises(DataError, match=r"annotations\.csv:2: present must be 0 or 1"):
        SequenceFootage(_single(tmp_path / "Bad", ["1,img/0001.png,1,1,5,10,yes,0\n"], frames=1))
    with pytest.raises(DataError, match="not a sequence folder"):
        SequenceFootage(tmp_path)
