"""The script editor's HTTP API over the real loader: schema, validate, examples, initial, export."""

from __future__ import annotations

import asyncio
import copy
import json
import socket
from collections.abc import AsyncIterator
from pathlib import Path
from typing import Any

import aiohttp
import pytest
from aiohttp.test_utils import TestClient, TestServer

from lookout.cli import main
from lookout.errors import ConfigError, ScriptError
from lookout.script.loader import parse_script
from lookout.script.schema import script_json_schema
from lookout.web.app import DEFAULT_EXAMPLES_DIR, GuiConfig, create_app, read_initial_script
from lookout.web.server import serve

PARK = DEFAULT_EXAMPLES_DIR / "user-study-park.json"


def park() -> dict[str, Any]:
    data: dict[str, Any] = json.loads(PARK.read_text(encoding="utf-8"))
    return data


@pytest.fixture
def blockly_dir(tmp_path: Path) -> Path:
    """A stand-in for the npm Blockly package: the two paths the app serves."""
    folder = tmp_path / "blockly"
    (folder / "media").mkdir(parents=True)
    (folder / "blockly.min.js").write_text("window.Blockly = {};\n")
    (folder / "media" / "sprites.svg").write_text("<svg/>")
    return folder


def make_client(config: GuiConfig) -> TestClient[Any, Any]:
    return TestClient(TestServer(create_app(config), host="127.0.0.1"))


@pytest.fixture
async def client(blockly_dir: Path) -> AsyncIterator[TestClient[Any, Any]]:
    async with make_client(GuiConfig(blockly_dir=blockly_dir)) as test_client:
        yield test_client


async def test_schema_is_the_published_schema(client: TestClient[Any, Any]) -> None:
    response = await client.get("/api/schema")
    assert response.status == 200
    assert await response.json() == script_json_schema()


async def test_validate_accepts_every_example(client: TestClient[Any, Any]) -> None:
    for path in sorted(DEFAULT_EXAMPLES_DIR.glob("*.json")):
        response = await client.post("/api/validate", json=json.loads(path.read_text()))
        assert await response.json() == {"ok": True, "issues": []}, path.name


async def test_validate_reports_confusable_phrases_at_their_paths(client: TestClient[Any, Any]) -> None:
    data = park()
    data["scripts"][1]["call_phrase"] = "lookout start"
    data["scripts"][0]["steps"][1]["until"]["phrase"] = "where is the mat"
    result = await (await client.post("/api/validate", json=data)).json()
    assert result["ok"] is False
    by_path = {issue["path"]: issue["message"] for issue in result["issues"]}
    assert set(by_path) == {"scripts[0].steps[1].until.phrase", "scripts[1].call_phrase"}
    assert "'lookout stop'" in by_path["scripts[1].call_phrase"]
    assert "'where is the map'" in by_path["scripts[0].steps[1].until.phrase"]


async def test_validate_reports_structure_errors_with_json_paths(client: TestClient[Any, Any]) -> None:
    data = park()
    data["scripts"][0]["steps"][0]["behavior"]["targets"][0]["at"] = [1.4, 0.4]
    data["scripts"][0]["steps"][2]["behavior"]["actor"] = "green"
    del data["name"]
    result = await (await client.post("/api/validate", json=data)).json()
    paths = [issue["path"] for issue in result["issues"]]
    assert result["ok"] is False
    assert "scripts[0].steps[0].behavior.targets[0].at" in paths
    assert "scripts[0].steps[2].behavior.actor" in paths
    assert "name" in paths


async def test_validate_answers_a_body_that_is_not_json(client: TestClient[Any, Any]) -> None:
    response = await client.post("/api/validate", data=b"{not json")
    result = await response.json()
    assert response.status == 400
    assert result["ok"] is False
    assert result["issues"][0]["path"] == "$"
    assert "JSON syntax error at line 1, column 2" in result["issues"][0]["message"]


async def test_examples_are_listed_and_served_unchanged(client: TestClient[Any, Any]) -> None:
    names = (await (await client.get("/api/examples")).json())["examples"]
    assert names == sorted(p.stem for p in DEFAULT_EXAMPLES_DIR.glob("*.json"))
    assert "user-study-park" in names
    for name in names:
        response = await client.get(f"/api/examples/{name}")
        expected = json.loads((DEFAULT_EXAMPLES_DIR / f"{name}.json").read_text())
        assert await response.json() == expected


@pytest.mark.parametrize("name", ["nope", "..%2Fpyproject", "a.b"])
async def test_unknown_or_unsafe_example_names_are_not_found(client: TestClient[Any, Any], name: str) -> None:
    assert (await client.get(f"/api/examples/{name}")).status == 404


async def test_export_downloads_the_validated_normalised_file(client: TestClient[Any, Any]) -> None:
    data = park()
    data["scripts"][0]["steps"][0]["until"]["phrase"] = "Where is the MAP?"
    response = await client.post("/api/export", json=data)
    assert response.status == 200
    assert response.headers["Content-Disposition"] == 'attachment; filename="user-study-park.json"'
    exported = json.loads(await response.text())
    assert exported["scripts"][0]["steps"][0]["until"]["phrase"] == "where is the map"
    assert parse_script(exported) == parse_script(park())
    assert "zoom" not in exported["scripts"][0]["steps"][0]["behavior"]


async def test_export_refuses_an_invalid_file_with_its_issues(client: TestClient[Any, Any]) -> None:
    data = park()
    data["scripts"][0]["steps"] = []
    response = await client.post("/api/export", json=data)
    assert response.status == 422
    result = await response.json()
    assert result["ok"] is False
    assert [issue["path"] for issue in result["issues"]] == ["scripts[0].steps"]


async def test_export_names_the_file_safely(client: TestClient[Any, Any]) -> None:
    data = park()
    data["name"] = "../My take: 1"
    response = await client.post("/api/export", json=data)
    assert response.headers["Content-Disposition"] == 'attachment; filename="My-take-1.json"'


async def test_initial_script_is_served_even_when_invalid(blockly_dir: Path) -> None:
    broken = copy.deepcopy(park())
    broken["scripts"] = []
    async with make_client(GuiConfig(blockly_dir=blockly_dir, initial=broken, initial_name="take.json")) as c:
        assert await (await c.get("/api/initial")).json() == {"name": "take.json", "script": broken}


async def test_no_initial_script_by_default(client: TestClient[Any, Any]) -> None:
    assert await (await client.get("/api/initial")).json() == {"name": None, "script": None}


async def test_page_static_files_and_blockly_are_served(client: TestClient[Any, Any]) -> None:
    page = await (await client.get("/")).text()
    assert '<script src="/blockly/blockly.min.js">' in page
    for path in ("/static/app.js", "/static/fields.js", "/static/blocks.js", "/static/convert.js"):
        assert (await client.get(path)).status == 200, path
    assert await (await client.get("/blockly/blockly.min.js")).text() == "window.Blockly = {};\n"
    assert (await client.get("/blockly/media/sprites.svg")).status == 200
    assert (await client.get("/static/../app.py")).status == 404


def test_missing_blockly_is_a_config_error_naming_bootstrap(tmp_path: Path) -> None:
    with pytest.raises(ConfigError, match="scripts/bootstrap"):
        create_app(GuiConfig(blockly_dir=tmp_path / "absent"))


def test_initial_script_must_be_json(tmp_path: Path) -> None:
    bad = tmp_path / "bad.json"
    bad.write_text("{oops")
    with pytest.raises(ScriptError, match="JSON syntax error"):
        read_initial_script(bad)
    with pytest.raises(ScriptError, match="cannot read"):
        read_initial_script(tmp_path / "absent.json")


def test_cli_reports_an_unreadable_script(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["gui", "--script", str(tmp_path / "absent.json")]) == 1
    assert "absent.json" in capsys.readouterr().err


def test_cli_reports_missing_blockly(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["gui", "--port", "0", "--blockly", str(tmp_path)]) == 1
    assert "Blockly is not installed" in capsys.readouterr().err


async def test_serve_listens_on_loopback_until_cancelled(blockly_dir: Path) -> None:
    ready: asyncio.Future[str] = asyncio.get_running_loop().create_future()
    task = asyncio.create_task(serve(GuiConfig(blockly_dir=blockly_dir), "127.0.0.1", 0, ready.set_result))
    try:
        url = await asyncio.wait_for(ready, 10.0)
        assert url.startswith("http://127.0.0.1:")
        async with aiohttp.ClientSession() as session, session.get(url + "api/examples") as response:
            assert "user-study-park" in (await response.json())["examples"]
    finally:
        task.cancel()
        with pytest.raises(asyncio.CancelledError):
            await task


async def test_serve_reports_a_port_in_use(blockly_dir: Path) -> None:
    with socket.socket() as busy:
        busy.bind(("127.0.0.1", 0))
        busy.listen()
        port = busy.getsockname()[1]
        with pytest.raises(ConfigError, match=f"cannot listen on 127.0.0.1:{port}"):
            await serve(GuiConfig(blockly_dir=blockly_dir), "127.0.0.1", port)
