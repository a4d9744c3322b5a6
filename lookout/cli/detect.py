"""`lookout detect PATH [--json]`: run the detector over an image or a folder of images."""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Any

import cv2
import numpy as np

from lookout.cli.config import settings_from_args
from lookout.errors import DataError
from lookout.vision.factory import load_detector

IMAGE_SUFFIXES = {".jpg", ".jpeg", ".png", ".bmp", ".webp", ".tif", ".tiff"}


def image_files(path: Path) -> list[Path]:
    """`path` itself, or the images in folder `path` sorted by name; DataError when there are none."""
    if path.is_dir():
        files = sorted(p for p in path.iterdir() if p.suffix.lower() in IMAGE_SUFFIXES)
        if not files:
            raise DataError(f"{path}: no images in folder")
        return files
    if not path.is_file():
        raise DataError(f"{path}: no such image or folder")
    return [path]


def _detect(args: argparse.Namespace) -> int:
    overrides: dict[str, Any] = {}
    if args.input:
        overrides["vision"] = {"detector_input": args.input}
    settings = settings_from_args(args, **overrides)
    files = image_files(Path(args.path))
    detector = load_detector(settings)
    for file in files:
        frame = cv2.imread(str(file), cv2.IMREAD_COLOR)
        if frame is None:
            raise DataError(f"{file}: not a readable image")
        found = detector.detect(np.asarray(frame, np.uint8))
        if args.json:
            record = {
                "file": str(file),
                "detections": [
                    {"box": [round(v, 1) for v in d.box], "class": d.label, "score": round(d.score, 4)}
                    for d in found
                ],
            }
            print(json.dumps(record), flush=True)
        else:
            print(f"{file}: {len(found)} detections")
            for d in found:
                x, y, w, h = d.box
                print(f"  {d.label:8s} {d.score:.2f}  x={x:.0f} y={y:.0f} w={w:.0f} h={h:.0f}")
    return 0


def register(subparsers: Any) -> None:
    """Add the `detect` command."""
    parser = subparsers.add_parser("detect", help="detect people, bicycles and cars in images")
    parser.add_argument("path", help="an image or a folder of images")
    parser.add_argument("--json", action="store_true", help="one JSON object per line and image")
    parser.add_argument("--input", type=int, default=None, help="detector input size (multiple of 32)")
    parser.set_defaults(func=_detect)
