"""One OpenCV single-object tracker in a process of its own, whose cv2 is the contrib build.

OpenCvTracker starts it as `python -m lookout.bench.opencv_worker KIND` with the contrib folder first on
PYTHONPATH (the contrib build is a superset of opencv-python-headless and would replace its cv2 in the
benchmark's own process). Requests and replies are pickled over stdin and stdout, one per line of the
protocol: ("init", frame, (x, y, w, h)) -> ("ok", None); ("update", frame) -> ("ok", (found, box));
an error -> ("error", message). The worker ends at the end of its input.
"""

from __future__ import annotations

import pickle
import sys
from typing import Any, BinaryIO

import cv2

FACTORIES: dict[str, tuple[str, ...]] = {
    "mil": ("TrackerMIL_create", "legacy.TrackerMIL_create"),
    "kcf": ("TrackerKCF_create", "legacy.TrackerKCF_create"),
    "csrt": ("TrackerCSRT_create", "legacy.TrackerCSRT_create"),
    "tld": ("legacy.TrackerTLD_create", "TrackerTLD_create"),
    "medianflow": ("legacy.TrackerMedianFlow_create", "TrackerMedianFlow_create"),
}
"""Where each tracker's constructor lives in cv2, in the order tried."""


def factory(kind: str) -> Any | None:
    """This cv2's constructor of tracker `kind`, or None when it has none."""
    for dotted in FACTORIES[kind]:
        owner: Any = cv2
        for part in dotted.split("."):
            owner = getattr(owner, part, None)
            if owner is None:
                break
        if owner is not None:
            return owner
    return None


def serve(kind: str, requests: BinaryIO, replies: BinaryIO) -> None:
    """Answer requests for one tracker of `kind` until `requests` ends."""
    create = factory(kind)
    tracker: Any = None
    while True:
        try:
            request = pickle.load(requests)
        except EOFError:
            return
        try:
            if create is None:
                raise RuntimeError(f"OpenCV {cv2.__version__} here has no {kind.upper()} tracker")
            if request[0] == "init":
                tracker = create()
                tracker.init(request[1], request[2])
                reply: tuple[str, object] = ("ok", None)
            else:
                found, rect = tracker.update(request[1])
                reply = ("ok", (bool(found), tuple(float(v) for v in rect)))
        except Exception as exc:  # reported to the benchmark, which names the peer
            reply = ("error", f"{type(exc).__name__}: {exc}")
        pickle.dump(reply, replies, protocol=pickle.HIGHEST_PROTOCOL)
        replies.flush()


if __name__ == "__main__":
    serve(sys.argv[1], sys.stdin.buffer, sys.stdout.buffer)
