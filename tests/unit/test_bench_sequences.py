"""Loading single-target and MOTChallenge sequences, with 1-based boxes made 0-based."""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np
import pytest

from lookout.bench.sequences import SINGLE_ACTOR, discover, load, load_all
from lookout.errors import DataError

HEADER = "frame,file,x,y,w,h,present,clipped\n"


def _single(root: Path, rows: list[str], frames: int = 3) -> Path:
    folder = root / "otb" / "Walk"
    (folder / "img").mkdir(parents=True)
    for i in range(1, frames + 1):
        cv2.imwrite(str(folder / "img" / f"{i:04d}.jpg"), np.zeros((24, 32, 3), np.uint8))
    (folder / "annotations.csv").write_text(HEADER + "".join(rows))
    return folder


def _mot(root: Path) -> Path:
    folder = root / "mot" / "MOT17-XX"
    (folder / "img1").mkdir(parents=True)
    (folder / "gt").mkdir()
    for i in range(1, 3):
        cv2.imwrite(str(folder / "img1" / f"{i:06d}.jpg"), np.zeros((24, 32, 3), np.uint8))
    (folder / "seqinfo.ini").write_text(
        "[Sequence]\nname=MOT17-XX\nimDir=img1\nframeRate=30\nseqLength=2\nimWidth=32\nimHeight=24\nimExt=.jpg\n"
    )
    (folder / "gt" / "gt.txt").write_text(
        "1,1,1,1,5,10,1,1,1.0\n2,1,2,1,5,10,1,1,1.0\n"  # pedestrian 1 in both frames
        "2,2,5,5,5,10,1,1,1.0\n"  # pedestrian 2 appears later: not enrolled
        "1,3,9,9,4,4,0,1,1.0\n"  # ignored (consider = 0)
        "1,4,9,9,4,4,1,3,1.0\n"  # ignored (a car)
        "3,1,2,1,5,10,1,1,1.0\n"  # beyond the frames present
    )
    return folder


def test_single_target_boxes_become_zero_based_and_hidden_frames_none(tmp_path: Path) -> None:
    folder = _single(
        tmp_path,
        ["1,img/0001.jpg,1,1,5,10,1,0\n", "2,img/0002.jpg,,,,,0,0\n", "3,img/0003.jpg,3.5,2,5,10,1,1\n"],
    )
    seq = load(folder, tmp_path)
    assert seq.name == "otb/Walk"
    assert seq.kind == "single"
    assert seq.frame_size == (32, 24)
    assert seq.actors[SINGLE_ACTOR] == ((0.0, 0.0, 5.0, 10.0), None, (2.5, 1.0, 5.0, 10.0))
    assert seq.scored_frames() == 2


def test_bad_header_names_the_file(tmp_path: Path) -> None:
    folder = _single(tmp_path, ["1,img/0001.jpg,1,1,5,10,1,0\n"], frames=1)
    (folder / "annotations.csv").write_text("frame,x,y\n1,2,3\n")
    with pytest.raises(DataError, match=r"annotations.csv:1: expected header"):
        load(folder)


def test_missing_frame_file_and_bad_number_are_reported(tmp_path: Path) -> None:
    folder = _single(tmp_path, ["1,img/0001.jpg,1,1,5,10,1,0\n", "2,img/0009.jpg,1,1,5,10,1,0\n"], frames=1)
    with pytest.raises(DataError, match=r"0009\.jpg is missing"):
        load(folder)
    (folder / "annotations.csv").write_text(HEADER + "1,img/0001.jpg,one,1,5,10,1,0\n")
    with pytest.raises(DataError, match=r"annotations.csv:2:"):
        load(folder)


def test_target_hidden_in_enrollment_frame_is_rejected(tmp_path: Path) -> None:
    folder = _single(tmp_path, ["1,img/0001.jpg,,,,,0,0\n"], frames=1)
    with pytest.raises(DataError, match="first"):
        load(folder)


def test_mot_enrolls_pedestrians_visible_in_the_first_frame(tmp_path: Path) -> None:
    seq = load(_mot(tmp_path), tmp_path)
    assert seq.kind == "mot"
    assert seq.frame_size == (32, 24)
    assert seq.actors == {"1": ((0.0, 0.0, 5.0, 10.0), (1.0, 0.0, 5.0, 10.0))}


def test_discover_finds_both_layouts_in_name_order(tmp_path: Path) -> None:
    _single(tmp_path, ["1,img/0001.jpg,1,1,5,10,1,0\n"], frames=1)
    _mot(tmp_path)
    assert [p.relative_to(tmp_path).as_posix() for p in discover(tmp_path)] == ["mot/MOT17-XX", "otb/Walk"]
    assert [s.name for s in load_all(tmp_path)] == ["mot/MOT17-XX", "otb/Walk"]
    with pytest.raises(DataError, match="no such folder"):
        discover(tmp_path / "absent")
    (tmp_path / "empty").mkdir()
    with pytest.raises(DataError, match="no sequence found"):
        discover(tmp_path / "empty")


def test_discover_follows_links_to_sequence_folders(tmp_path: Path) -> None:
    _single(tmp_path, ["1,img/0001.jpg,1,1,5,10,1,0\n"], frames=1)
    picked = tmp_path / "picked"
    picked.mkdir()
    (picked / "Walk").symlink_to(tmp_path / "otb" / "Walk")
    assert [s.name for s in load_all(picked)] == ["Walk"]
