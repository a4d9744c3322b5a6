"""`lookout run` stops at once on SIGINT or SIGTERM while a startup prompt waits for the operator, and leaves
the gimbal safe: the real CLI in a subprocess, its stdin a terminal, the SimpleBGC emulator on a pty here."""

from __future__ import annotations

import json
import os
import pty
import signal
import subprocess
import sys
import time
from pathlib import Path

import cv2
import numpy as np
import pytest

from lookout.gimbal import commands as c
from lookout.gimbal.commands import Mode
from lookout.gimbal.emulator import Emulator
from lookout.gimbal.pty_server import PtyServer
from lookout.settings import REPO_ROOT
from tests.integration.test_daemon_live import RIGHT_OF_THE_WALKER

pytestmark = pytest.mark.slow

PROMPT = "press Enter to enroll"


def _footage(folder: Path, n: int = 300) -> Path:
    """n frames of one synthetic image (a long replay: the footage must not end during the test)."""
    folder.mkdir()
    image = np.full((360, 640, 3), 90, np.uint8)
    image[100:220, 300:340] = (40, 40, 200)
    first = folder / "f00000.jpg"
    cv2.imwrite(str(first), image)
    for i in range(1, n):
        (folder / f"f{i:05d}.jpg").symlink_to(first.name)
    return folder


def _read_until(fd: int, text: str, proc: subprocess.Popen[bytes], timeout_s: float) -> str:
    seen = b""
    end = time.monotonic() + timeout_s
    while text.encode() not in seen and time.monotonic() < end and proc.poll() is None:
        try:
            chunk = os.read(fd, 4096)
        except BlockingIOError:
            time.sleep(0.05)
            continue
        seen += chunk
    return seen.decode(errors="replace")


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM])
def test_a_signal_during_a_startup_prompt_stops_lookout_run_and_releases_the_gimbal(
    sig: signal.Signals, tmp_path: Path
) -> None:
    script = tmp_path / "script.json"
    script.write_text(json.dumps(RIGHT_OF_THE_WALKER))
    frames = _footage(tmp_path / "frames")
    server = PtyServer(Emulator())
    port = server.start()
    terminal, operator_side = pty.openpty()  # stdin must be a terminal for the prompts to be asked
    proc = subprocess.Popen(
        [sys.executable, "-m", "lookout", "run", "--script", str(script), "--frames", str(frames),
         "--fps", "2", "--port", port, "--no-speech"],
        stdin=operator_side, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, cwd=tmp_path,
        env=dict(os.environ, PYTHONPATH=str(REPO_ROOT)),
    )  # fmt: skip
    os.close(operator_side)
    try:
        assert proc.stdout is not None
        os.set_blocking(proc.stdout.fileno(), False)
        out = _read_until(proc.stdout.fileno(), PROMPT, proc, 180.0)
        assert PROMPT in out, out
        with server.lock:
            controls_before = len(server.emulator.controls())
        proc.send_signal(sig)
        try:
            code = proc.wait(timeout=30.0)  # unanswered, the prompt used to wait for ever
        except subprocess.TimeoutExpired:
            pytest.fail(f"lookout run still waiting on its prompt 30 s after {sig.name}")
        os.set_blocking(proc.stdout.fileno(), True)
        out += proc.stdout.read().decode(errors="replace")
        assert code == 0, out
        assert f"signal {sig.name}" in out
        time.sleep(0.3)  # the emulator's latency, then the board's state is final
        with server.lock:
            controls = server.emulator.controls()
            axes = list(server.emulator.axes)
            speeds = server.emulator.joint_speeds
        last = controls[-1]
        assert len(controls) > controls_before
        assert all(a.mode == Mode.NO_CONTROL for a in last.axes), "the last CONTROL releases the gimbal"
        assert all(a.mode == Mode.NO_CONTROL for a in axes)
        assert all(abs(s) < 1e-6 for s in speeds)
        assert c.Control.release() == last
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
        os.close(terminal)
        server.stop()
