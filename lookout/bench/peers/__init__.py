"""Benchmarked trackers by name: LookOut and its ablations, and the peers."""

from __future__ import annotations

from collections.abc import Callable

from lookout.bench.peers import deepsort, lookout, norfair, opencv, roboflow
from lookout.bench.peers.base import Answer, PeerTracker
from lookout.errors import PeerUnavailableError

Factory = Callable[[int], PeerTracker]
"""Builds a fresh tracker for one run, given the run's seed."""


def _peer_factories() -> dict[str, Factory]:
    factories: dict[str, Factory] = {}
    for name, ablation in lookout.NAMES.items():
        factories[name] = lambda seed, ablation=ablation: lookout.LookOutTracker(ablation, seed)
    for kind in roboflow.NAMES:
        factories[kind] = lambda seed, kind=kind: roboflow.RoboflowTracker(kind)
    factories["deepsort"] = lambda seed: deepsort.DeepSortTracker()
    factories["norfair"] = lambda seed: norfair.NorfairTracker()
    for kind in opencv.NAMES:
        factories[f"opencv-{kind}"] = lambda seed, kind=kind: opencv.OpenCvTracker(kind)
    return factories


TRACKERS: dict[str, Factory] = _peer_factories()
"""Every benchmarkable tracker; the LookOut ones are seeded, the peers ignore the seed."""
SEEDED = frozenset(lookout.NAMES)


def make(name: str, seed: int = 0) -> PeerTracker:
    """A fresh tracker called `name`; PeerUnavailableError when its package is missing."""
    factory = TRACKERS.get(name)
    if factory is None:
        raise PeerUnavailableError(f"unknown tracker {name!r}; known: {', '.join(TRACKERS)}")
    return factory(seed)


def unavailable(name: str) -> str | None:
    """Why tracker `name` cannot run here, or None when it can."""
    try:
        make(name)
    except PeerUnavailableError as exc:
        return str(exc)
    return None


__all__ = ["SEEDED", "TRACKERS", "Answer", "Factory", "PeerTracker", "make", "unavailable"]
