"""The editor's validation never stalls its server: it runs on worker threads, a bounded number at a
time, and refuses deep or pathological scripts with a clear issue (real aiohttp server on loopback)."""

from __future__ import annotations

import asyncio
import json
import threading
from collections.abc import AsyncIterator
from pathlib import Path
from typing import Any

import pytest
from aiohttp.test_utils import TestClient, TestServer

from lookout.cli import main
from lookout.errors import ScriptError
from lookout.script import loader, phrases
from lookout.script.limits import MAX_NESTING_DEPTH, MAX_PHRASE_WORDS
from lookout.script.phrases import PhraseUse
from lookout.web.app import (
    DEFAULT_EXAMPLES_DIR,
    MAX_QUEUED,
    MAX_VALIDATIONS,
    VALIDATIONS_KEY,
    GuiConfig,
    create_app,
    read_initial_script,
)

PARK = json.loads((DEFAULT_EXAMPLES_DIR / "user-study-park.json").read_text(encoding="utf-8"))
WAIT_S = 30.0
"""How long a held validation waits to be released: only a guard against a hang, never measured."""


@pytest.fixture
def blockly_dir(tmp_path: Path) -> Path:
    folder = tmp_path / "blockly"
    (folder / "media").mkdir(parents=True)
    (folder / "blockly.min.js").write_text("window.Blockly = {};\n")
    return folder


@pytest.fixture
async def client(blockly_dir: Path) -> AsyncIterator[TestClient[Any, Any]]:
    async with TestClient(TestServer(create_app(GuiConfig(blockly_dir=blockly_dir)), host="127.0.0.1")) as c:
        yield c


class HeldPhraseCheck:
    """Replaces the phrase check with one that waits until released, counting how many run at once."""

    def __init__(self, monkeypatch: pytest.MonkeyPatch) -> None:
        self.started = threading.Event()
        self.release = threading.Event()
        self.order: list[str] = []
        self.running = 0
        self.peak = 0
        self._lock = threading.Lock()
        self._real = loader.phrase_issues
        monkeypatch.setattr(loader, "phrase_issues", self)

    def __call__(self, uses: list[PhraseUse]) -> list[tuple[str, str]]:
        with self._lock:
            self.running += 1
            self.peak = max(self.peak, self.running)
        self.started.set()
        self.release.wait(WAIT_S)
        with self._lock:
            self.running -= 1
        self.order.append("validated")
        return self._real(uses)


async def test_the_server_answers_while_a_validation_runs(
    client: TestClient[Any, Any], monkeypatch: pytest.MonkeyPatch
) -> None:
    held = HeldPhraseCheck(monkeypatch)
    post = asyncio.create_task(client.post("/api/validate", json=PARK))
    assert await asyncio.to_thread(held.started.wait, WAIT_S)
    schema = await client.get("/api/schema")
    assert schema.status == 200
    held.order.append("answered")
    held.release.set()
    response = await post
    assert await response.json() == {"ok": True, "issues": []}
    # On the event loop, the schema request would have waited for the validation to finish.
    assert held.order == ["answered", "validated"]


async def test_validations_at_once_are_bounded_and_the_excess_is_refused(
    client: TestClient[Any, Any], monkeypatch: pytest.MonkeyPatch
) -> None:
    held = HeldPhraseCheck(monkeypatch)
    validations = client.server.app[VALIDATIONS_KEY]
    posts = [
        asyncio.create_task(client.post("/api/validate", json=PARK))
        for _ in range(MAX_VALIDATIONS + MAX_QUEUED)
    ]
    # Wait until every request is inside the server (the app's own counter; no event to await).
    while validations.pending < MAX_VALIDATIONS + MAX_QUEUED:  # noqa: ASYNC110
        await asyncio.sleep(0.01)
    busy = await client.post("/api/validate", json=PARK)
    assert busy.status == 503
    assert "busy" in (await busy.json())["issues"][0]["message"]
    assert (await client.get("/api/examples")).status == 200
    held.release.set()
    for response in await asyncio.gather(*posts):
        assert response.status == 200
        assert (await response.json())["ok"] is True
    assert held.peak == MAX_VALIDATIONS
    assert validations.pending == 0


async def test_two_100_word_phrases_are_answered_with_the_limit_uncompared(
    client: TestClient[Any, Any], monkeypatch: pytest.MonkeyPatch
) -> None:
    def bounded(earlier: PhraseUse, later: PhraseUse) -> str | None:
        assert max(len(earlier.phrase.split()), len(later.phrase.split())) <= MAX_PHRASE_WORDS
        return None

    monkeypatch.setattr(phrases, "_clash", bounded)
    data = json.loads(json.dumps(PARK))
    data["commands"]["next"] = " ".join(["read the record to lead a minute"] * 15)
    data["scripts"][0]["call_phrase"] = " ".join(["live the present to close a row"] * 15)
    response = await client.post("/api/validate", json=data)
    result = await response.json()
    assert response.status == 200
    assert {issue["path"] for issue in result["issues"]} == {"commands.next", "scripts[0].call_phrase"}
    assert all("a phrase may have at most 10" in issue["message"] for issue in result["issues"])


async def test_deep_json_is_a_400_not_a_crash(client: TestClient[Any, Any]) -> None:
    body = "[" * 100_000 + "]" * 100_000
    for path in ("/api/validate", "/api/export"):
        response = await client.post(path, data=body, headers={"Content-Type": "application/json"})
        assert response.status == 400, path
        message = (await response.json())["issues"][0]["message"]
        assert f"nested deeper than {MAX_NESTING_DEPTH} levels" in message


def test_gui_refuses_a_deep_script_file(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    deep = tmp_path / "deep.json"
    deep.write_text("[" * 100_000 + "]" * 100_000, encoding="utf-8")
    with pytest.raises(ScriptError, match="nested deeper"):
        read_initial_script(deep)
    assert main(["gui", "--port", "0", "--script", str(deep)]) == 1
    assert f"{deep}: $: nested deeper than {MAX_NESTING_DEPTH} levels" in capsys.readouterr().err
