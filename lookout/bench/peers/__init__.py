"""Benchmarked trackers by name: LookOut and its ablations, and the peers."""

from __future__ import annotations

from collections.abc import Callable

from lookout.bench.peers import deepsort, lookout, norfair, opencv, roboflow
from lookout.bench.peers.base import Answer, PeerTracker
from lookout.errors import PeerUnavailableError

Factory = Callable[[int, str], PeerTracker]
"""Builds a fresh tracker for one run, given the run's seed and the embedder kind of the recording."""

DEFAULT_EMBEDDER = lookout.DEFAULT_EMBEDDER


def _lookout(variant: str) -> Factory:
    return lambda seed, embedder: lookout.LookOutTracker(variant, seed, embedder)


def _roboflow(kind: str) -> Factory:
    return lambda seed, embedder: roboflow.RoboflowTracker(kind)


def _opencv(kind: str) -> Factory:
    return lambda seed, embedder: opencv.OpenCvTracker(kind)


def _peer_factories() -> dict[str, Factory]:
    factories: dict[str, Factory] = {name: _lookout(a) for name, a in lookout.NAMES.items()}
    factories.update({kind: _roboflow(kind) for kind in roboflow.NAMES})
    factories["deepsort"] = lambda seed, embedder: deepsort.DeepSortTracker()
    factories["norfair"] = lambda seed, embedder: norfair.NorfairTracker()
    factories.update({f"opencv-{kind}": _opencv(kind) for kind in opencv.NAMES})
    return factories


TRACKERS: dict[str, Factory] = _peer_factories()
"""Every benchmarkable tracker; the LookOut ones are seeded, the peers ignore the seed."""
SEEDED = frozenset(lookout.NAMES)


def make(name: str, seed: int = 0, embedder: str = DEFAULT_EMBEDDER) -> PeerTracker:
    """A fresh tracker called `name` for encodings of `embedder`; PeerUnavailableError when its
    package is missing."""
    factory = TRACKERS.get(name)
    if factory is None:
        raise PeerUnavailableError(f"unknown tracker {name!r}; known: {', '.join(TRACKERS)}")
    return factory(seed, embedder)


def unavailable(name: str) -> str | None:
    """Why tracker `name` cannot run here, or None when it can."""
    try:
        make(name)
    except PeerUnavailableError as exc:
        return str(exc)
    return None


__all__ = ["SEEDED", "TRACKERS", "Answer", "Factory", "PeerTracker", "make", "unavailable"]
