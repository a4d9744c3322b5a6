"""`lookout camera calibrate`: the guide camera's focal length from chessboard views (images or a video)."""

from __future__ import annotations

import argparse
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import cv2
import numpy as np

from lookout.camera.calibrate import calibrate
from lookout.errors import DataError
from lookout.vision.base import Frame

IMAGE_SUFFIXES = (".png", ".jpg", ".jpeg", ".bmp")


def _frames(source: Path, every: int) -> Iterator[Frame]:
    if source.is_dir():
        files = sorted(p for p in source.iterdir() if p.suffix.lower() in IMAGE_SUFFIXES)
        if not files:
            raise DataError(f"{source}: no images ({', '.join(IMAGE_SUFFIXES)})")
        for path in files[::every]:
            image = cv2.imread(str(path))
            if image is None:
                raise DataError(f"{path}: not a readable image")
            yield np.asarray(image, dtype=np.uint8)
        return
    capture = cv2.VideoCapture(str(source))
    if not capture.isOpened():
        raise DataError(f"{source}: not a readable video or image folder")
    try:
        index = 0
        while True:
            ok, image = capture.read()
            if not ok:
                return
            if index % every == 0:
                yield np.asarray(image, dtype=np.uint8)
            index += 1
    finally:
        capture.release()


def _board(text: str) -> tuple[int, int]:
    try:
        cols, rows = (int(v) for v in text.lower().split("x"))
    except ValueError as exc:
        raise argparse.ArgumentTypeError(f"board must look like 9x6 (inner corners), got {text!r}") from exc
    if cols < 2 or rows < 2:
        raise argparse.ArgumentTypeError(f"board needs at least 2x2 inner corners, got {text!r}")
    return cols, rows


def _calibrate(args: argparse.Namespace) -> int:
    result = calibrate(_frames(args.source, args.every), args.board)
    w, h = result.frame_size
    print(
        f"{result.views} views, {w}x{h}: fx {result.fx:.1f} px, fy {result.fy:.1f} px, "
        f"hfov {result.hfov_deg:.1f} deg, vfov {result.vfov_deg:.1f} deg, reprojection {result.rms_px:.2f} px"
    )
    print("# add to the settings file (lookout.toml):")
    print(result.toml(), end="")
    return 0


def register(subparsers: Any) -> None:
    """Add the `camera` command group."""
    parser = subparsers.add_parser("camera", help="guide camera tools")
    sub = parser.add_subparsers(dest="camera_command", metavar="SUBCOMMAND", required=True)
    cal = sub.add_parser("calibrate", help="focal length and field of view from chessboard views")
    cal.add_argument("source", type=Path, help="a folder of images or a video of a chessboard")
    cal.add_argument("--board", type=_board, default=(9, 6), help="inner corners COLSxROWS (9x6)")
    cal.add_argument("--every", type=int, default=1, help="use every Nth frame (videos: 10-20 views)")
    cal.set_defaults(func=_calibrate)
