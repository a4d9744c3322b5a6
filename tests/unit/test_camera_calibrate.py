"""`lookout camera calibrate` recovers a known focal length from rendered chessboard views."""

from __future__ import annotations

import math
from pathlib import Path

import cv2
import numpy as np
import pytest

from lookout.camera.calibrate import calibrate
from lookout.cli import main
from lookout.errors import DataError

SIZE = (640, 360)
FOCAL = 420.0  # 74.6 deg horizontal


def _views(n: int = 8) -> list[np.ndarray]:
    """A 10x7-square board (9x6 inner corners) seen through a pinhole camera from several poses."""
    square = 40
    board = np.full((7 * square + 2 * square, 10 * square + 2 * square), 255, np.uint8)
    for r in range(7):
        for c in range(10):
            if (r + c) % 2 == 0:
                y, x = square + r * square, square + c * square
                board[y : y + square, x : x + square] = 0
    k = np.array([[FOCAL, 0, SIZE[0] / 2], [0, FOCAL, SIZE[1] / 2], [0, 0, 1]])
    centre = np.array([[1, 0, -board.shape[1] / 2], [0, 1, -board.shape[0] / 2], [0, 0, 1]])
    rng = np.random.default_rng(3)
    views = []
    for _ in range(n):
        rvec = rng.uniform(-0.35, 0.35, 3)
        rvec[2] = rng.uniform(-0.2, 0.2)
        rot, _ = cv2.Rodrigues(rvec)
        depth = rng.uniform(700, 900)
        # board plane z = 0 in board pixels, placed at `depth` in front of the camera
        homography = k @ np.column_stack([rot[:, 0], rot[:, 1], rot @ [0, 0, 0] + [0, 0, depth]]) @ centre
        views.append(cv2.warpPerspective(board, homography, SIZE, borderValue=(255,)))
    return views


def test_calibration_recovers_the_focal_length() -> None:
    result = calibrate(_views(), (9, 6))
    assert result.views == 8
    assert result.fx == pytest.approx(FOCAL, rel=0.02)
    assert result.hfov_deg == pytest.approx(math.degrees(2 * math.atan(SIZE[0] / 2 / FOCAL)), rel=0.02)
    assert "focal_width = 640" in result.toml()


def test_too_few_views_is_a_clear_error() -> None:
    with pytest.raises(DataError, match="found whole in 2 of 2"):
        calibrate(_views(2), (9, 6))


def test_the_command_prints_the_settings(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    for i, view in enumerate(_views()):
        cv2.imwrite(str(tmp_path / f"{i}.png"), view)
    assert main(["camera", "calibrate", str(tmp_path), "--board", "9x6"]) == 0
    out = capsys.readouterr().out
    assert "focal_px = " in out
    focal = float(next(line for line in out.splitlines() if line.startswith("focal_px")).split("=")[1])
    assert focal == pytest.approx(FOCAL, rel=0.02)
