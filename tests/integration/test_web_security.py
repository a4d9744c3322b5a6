"""The editor's web server refuses what a hostile page or network could send: cross-origin requests,
DNS-rebinding Host names, token-less requests when open to the network, bad charsets, huge bodies."""

from __future__ import annotations

import asyncio
import json
import os
import sys
from collections.abc import AsyncIterator
from pathlib import Path
from typing import Any

import aiohttp
import pytest
from aiohttp.test_utils import TestClient, TestServer

from lookout.web.app import DEFAULT_EXAMPLES_DIR, MAX_BODY_BYTES, GuiConfig, create_app
from lookout.web.guard import TOKEN_HEADER, AccessPolicy, is_loopback
from lookout.web.server import serve

ROOT = Path(__file__).resolve().parents[2]
PARK = json.loads((DEFAULT_EXAMPLES_DIR / "user-study-park.json").read_text(encoding="utf-8"))


@pytest.fixture
def blockly_dir(tmp_path: Path) -> Path:
    """A stand-in for the npm Blockly package: the two paths the app serves."""
    folder = tmp_path / "blockly"
    (folder / "media").mkdir(parents=True)
    (folder / "blockly.min.js").write_text("window.Blockly = {};\n")
    return folder


@pytest.fixture
async def client(blockly_dir: Path) -> AsyncIterator[TestClient[Any, Any]]:
    config = GuiConfig(blockly_dir=blockly_dir, initial=PARK, initial_name="park.json")
    async with TestClient(TestServer(create_app(config), host="127.0.0.1")) as test_client:
        yield test_client


def _origin(client: TestClient[Any, Any]) -> str:
    return f"http://127.0.0.1:{client.port}"


async def test_cross_origin_text_plain_post_is_refused(client: TestClient[Any, Any]) -> None:
    headers = {"Origin": "http://attacker.example", "Content-Type": "text/plain"}
    response = await client.post("/api/validate", data=json.dumps(PARK), headers=headers)
    assert response.status == 403
    assert "cross-origin" in await response.text()


async def test_same_origin_post_is_answered(client: TestClient[Any, Any]) -> None:
    headers = {"Origin": _origin(client), "Content-Type": "application/json"}
    response = await client.post("/api/validate", data=json.dumps(PARK), headers=headers)
    assert response.status == 200
    assert await response.json() == {"ok": True, "issues": []}


@pytest.mark.parametrize("origin", ["null", "http://127.0.0.1:1", "https://127.0.0.1", "not a url"])
async def test_other_origins_are_refused_even_for_reads(client: TestClient[Any, Any], origin: str) -> None:
    response = await client.get("/api/initial", headers={"Origin": origin})
    assert response.status == 403


async def test_rebinding_host_cannot_read_the_opened_script(client: TestClient[Any, Any]) -> None:
    response = await client.get("/api/initial", headers={"Host": f"attacker.example:{client.port}"})
    assert response.status == 403
    body = await response.text()
    assert "attacker.example" in body
    assert "user-study-park" not in body
    assert (await client.get("/", headers={"Host": "attacker.example"})).status == 403


@pytest.mark.parametrize("host", ["localhost", "127.0.0.1", "[::1]", "LOCALHOST"])
async def test_loopback_host_names_are_answered(client: TestClient[Any, Any], host: str) -> None:
    response = await client.get("/api/initial", headers={"Host": f"{host}:{client.port}"})
    assert response.status == 200
    assert (await response.json())["name"] == "park.json"


async def test_unknown_charset_is_a_400_with_the_issue(client: TestClient[Any, Any]) -> None:
    headers = {"Content-Type": "application/json; charset=klingon"}
    response = await client.post("/api/validate", data=json.dumps(PARK), headers=headers)
    assert response.status == 400
    result = await response.json()
    assert result["ok"] is False
    assert "unknown charset 'klingon'" in result["issues"][0]["message"]


async def test_bytes_not_in_the_charset_are_a_400(client: TestClient[Any, Any]) -> None:
    headers = {"Content-Type": "application/json; charset=utf-8"}
    response = await client.post("/api/export", data=b'{"name": "\xff"}', headers=headers)
    assert response.status == 400
    assert "not utf-8 text" in (await response.json())["issues"][0]["message"]


async def test_a_36_mb_script_is_refused_by_the_size_limit(
    client: TestClient[Any, Any], monkeypatch: pytest.MonkeyPatch
) -> None:
    def never(text: str) -> None:
        raise AssertionError("a body over the size limit was validated")

    monkeypatch.setattr("lookout.web.app.check_text", never)
    fields = ",".join(f'"f{i}":{i}' for i in range(2_500_000))
    body = f'{{"lookout_script_version":1,{fields}}}'.encode()
    assert len(body) > 36_000_000
    response = await client.post("/api/validate", data=body, headers={"Content-Type": "application/json"})
    assert response.status == 413
    result = await response.json()
    assert f"over {MAX_BODY_BYTES:,} bytes" in result["issues"][0]["message"]


def test_policy_for_each_kind_of_address() -> None:
    local = AccessPolicy.for_address("127.0.0.1")
    assert not local.token_required
    assert local.allows_host("localhost")
    assert not local.allows_host("attacker.example")
    assert local.url("http://127.0.0.1:8765/") == "http://127.0.0.1:8765/"
    assert local.warning() is None
    lan = AccessPolicy.for_address("192.168.1.20", token="t0k", names=["pi.local"])
    assert lan.token_required
    assert lan.allows_host("192.168.1.20")
    assert lan.allows_host("pi.local")
    assert not lan.allows_host("attacker.example")
    assert lan.url("http://192.168.1.20:8765/") == "http://192.168.1.20:8765/?token=t0k"
    everywhere = AccessPolicy.for_address("0.0.0.0")
    assert everywhere.token_required
    assert everywhere.allows_host("anything.example")
    assert "all network interfaces" in (everywhere.warning() or "")
    assert AccessPolicy.for_address("::").token_required
    assert AccessPolicy.for_address("0.0.0.0").token != everywhere.token
    assert is_loopback("::1")
    assert is_loopback("127.0.0.2")
    assert not is_loopback("10.0.0.1")


async def test_bound_to_all_interfaces_every_request_needs_the_token(blockly_dir: Path) -> None:
    ready: asyncio.Future[str] = asyncio.get_running_loop().create_future()
    policy = AccessPolicy.for_address("0.0.0.0")
    task = asyncio.create_task(
        serve(GuiConfig(blockly_dir=blockly_dir), "0.0.0.0", 0, ready.set_result, policy)
    )
    try:
        url = await asyncio.wait_for(ready, 10.0)
        assert url.endswith(f"/?token={policy.token}")
        base = url.split("?")[0].replace("0.0.0.0", "127.0.0.1")
        # unsafe: accept cookies from an IP address, as browsers do.
        async with aiohttp.ClientSession(cookie_jar=aiohttp.CookieJar(unsafe=True)) as session:
            async with session.get(base + "api/examples") as response:
                assert response.status == 401
                assert "token" in await response.text()
            async with session.get(base + "api/examples?token=wrong") as response:
                assert response.status == 401
            headers = {TOKEN_HEADER: policy.token}
            async with session.get(base + "api/examples", headers=headers) as response:
                assert response.status == 200
            async with session.get(base + f"?token={policy.token}") as response:
                assert response.status == 200  # the page, and a cookie for what it loads next
            async with session.get(base + "api/examples") as response:
                assert response.status == 200
                assert "user-study-park" in (await response.json())["examples"]
            headers = {"Origin": "http://attacker.example"}
            async with session.post(base + "api/validate", data="{}", headers=headers) as response:
                assert response.status == 403
    finally:
        task.cancel()
        with pytest.raises(asyncio.CancelledError):
            await task


async def test_cli_on_all_interfaces_warns_and_prints_the_token(blockly_dir: Path) -> None:
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    argv = ["-m", "lookout", "gui", "--host", "0.0.0.0", "--port", "0", "--blockly", str(blockly_dir)]
    process = await asyncio.create_subprocess_exec(
        sys.executable, *argv, stdout=asyncio.subprocess.PIPE, stderr=asyncio.subprocess.PIPE, env=env
    )
    try:
        assert process.stdout is not None
        assert process.stderr is not None
        line = (await asyncio.wait_for(process.stdout.readline(), 60.0)).decode()
        assert "?token=" in line
        url = line.split()[3].replace("0.0.0.0", "127.0.0.1")
        async with aiohttp.ClientSession() as session:
            async with session.get(url.split("?")[0] + "api/schema") as response:
                assert response.status == 401
            async with session.get(url) as response:
                assert response.status == 200
    finally:
        process.terminate()
        _, err = await process.communicate()
    assert "lookout: warning: serving on all network interfaces" in err.decode()
