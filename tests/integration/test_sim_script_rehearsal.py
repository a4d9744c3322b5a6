"""`lookout sim` rehearses a whole two-actor, speech-cued script: examples/user-study-park.json over the
group3_2 footage, red from the ground truth, blue from --enroll, every step reached by --say speech that
goes through the real recogniser (espeak-ng audio into PocketSphinx)."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from lookout.cli import main
from lookout.settings import REPO_ROOT

SCRIPT = REPO_ROOT / "examples" / "user-study-park.json"
SAID = [
    (0.5, "where is the map"),  # step 1 -> 2 (its speech cue)
    (2.5, "follow me"),  # 2 -> 3
    (4.5, "lookout next"),  # 3 -> 4 (the landing-zone step, pushed on by the next command)
    (6.5, "lookout next"),  # 4 -> 5 (the actor-size step)
    (8.5, "that is a wrap"),  # 5 -> 6
]


@pytest.mark.slow
@pytest.mark.data
def test_two_actor_speech_cued_script_reaches_every_step(
    tracking_root: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    # PocketSphinx does not hear espeak-ng's en-us "lookout next" (it hears nothing, or "lookout again"
    # at 130 wpm); its plain "en" voice is heard, every phrase here.
    monkeypatch.setenv("LOOKOUT_AUDIO__VOICE", "en")
    out = tmp_path / "out"
    args = ["sim", "--sequence", str(tracking_root / "uav123_10fps" / "group3_2"), "--script", str(SCRIPT)]
    args += ["--out", str(out), "--limit", "110", "--no-video", "--enroll", "blue=561,318,25,51"]
    for t, phrase in SAID:
        args += ["--say", f"{t}={phrase}"]
    assert main(args) == 0
    frames = [json.loads(line) for line in (out / "frames.jsonl").read_text().splitlines()]
    assert {"red", "blue"} <= set(frames[0]["actors"])  # both enrolled on the first frame
    steps = [int(f["behavior"].split()[1].split("/")[0]) for f in frames]
    assert steps[0] == 1
    assert steps[-1] == 6
    assert sorted(set(steps)) == [1, 2, 3, 4, 5, 6]
    assert steps == sorted(steps)  # in order, never back
    heard = json.loads((out / "metrics.json").read_text())["heard"]
    assert [h["phrase"] for h in heard] == [phrase for _, phrase in SAID]
    for (said_at, _), h in zip(SAID, heard, strict=True):
        assert said_at < h["t"] < said_at + 2.0  # heard as the utterance ends
    first_at = {
        s: next(f["t"] for f in frames if int(f["behavior"].split()[1].split("/")[0]) == s)
        for s in range(2, 7)
    }
    for step, (said_at, _) in zip(range(2, 7), SAID, strict=True):
        assert said_at < first_at[step] < said_at + 2.1
