"""The fault table: which faults exist for which loop, and bad fault requests refused."""

from __future__ import annotations

import pytest

from lookout.bench.failsafe import ROWS
from lookout.gimbal.faults import inject


def test_every_fault_row_of_both_loops_is_measured() -> None:
    assert len(ROWS) == 8
    assert {fault for loop, fault in ROWS if loop == "thread"} == {"host_kill", "host_stop"}


def test_a_control_process_fault_needs_the_process_loop() -> None:
    with pytest.raises(ValueError, match="needs a control process"):
        inject("control_stop", 1, None)
    with pytest.raises(ValueError, match="unknown fault"):
        inject("unplug", 1, 2)
