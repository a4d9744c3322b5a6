"""Shared fixtures: the footage root, and a check that no test leaks an asyncio task."""

from __future__ import annotations

import asyncio
import os
from collections.abc import Iterator
from pathlib import Path

import pytest

from lookout.settings import load_settings


def _data_root() -> Path:
    return Path(os.environ.get("LOOKOUT_DATA") or load_settings().data)


@pytest.fixture(scope="session")
def data_root() -> Path:
    """The shared footage root; fails under CI and skips elsewhere when it is missing."""
    root = _data_root()
    if not (root / "tracking").is_dir():
        message = f"shared footage not found at {root} (set LOOKOUT_DATA)"
        if os.environ.get("CI"):
            pytest.fail(message)
        pytest.skip(message)
    return root


@pytest.fixture(scope="session")
def tracking_root(data_root: Path) -> Path:
    """The real tracking footage: ../shared/data/tracking."""
    return data_root / "tracking"


@pytest.fixture(autouse=True)
def _no_leaked_tasks() -> Iterator[None]:
    """Fail a test that leaves asyncio tasks running on its loop."""
    yield
    try:
        loop = asyncio.get_running_loop()
    except RuntimeError:
        return
    pending = [t for t in asyncio.all_tasks(loop) if t is not asyncio.current_task(loop)]
    assert not pending, f"test leaked tasks: {pending}"
