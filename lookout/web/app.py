"""The script editor's web app: the static page, Blockly from npm, and the script API.

API (JSON): GET /api/schema, POST /api/validate -> {"ok", "issues": [{"path", "message"}]},
GET /api/examples, GET /api/examples/{name}, GET /api/initial (the script given at start, or null),
POST /api/export (the validated file as a download; 422 with the issues when invalid).
"""

from __future__ import annotations

import json
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from aiohttp import web

from lookout.errors import ConfigError, ScriptError
from lookout.script.loader import parse_script
from lookout.script.model import ScriptFile
from lookout.script.schema import script_json_schema
from lookout.settings import REPO_ROOT

WEB_DIR = Path(__file__).resolve().parent
STATIC_DIR = WEB_DIR / "static"
DEFAULT_BLOCKLY_DIR = WEB_DIR / "node_modules" / "blockly"
DEFAULT_EXAMPLES_DIR = REPO_ROOT / "examples"
MAX_BODY_BYTES = 2 * 1024 * 1024
_EXAMPLE_NAME = re.compile(r"^[A-Za-z0-9_-]{1,64}$")


@dataclass(frozen=True, slots=True)
class GuiConfig:
    """Where the app finds Blockly and the examples, and the script to open first (raw JSON or None)."""

    blockly_dir: Path = DEFAULT_BLOCKLY_DIR
    examples_dir: Path = DEFAULT_EXAMPLES_DIR
    initial: Any = None
    initial_name: str | None = None


CONFIG_KEY = web.AppKey("config", GuiConfig)


def check_blockly(blockly_dir: Path) -> None:
    """Raise ConfigError unless `blockly_dir` holds the Blockly browser build."""
    if not (blockly_dir / "blockly.min.js").is_file() or not (blockly_dir / "media").is_dir():
        raise ConfigError(
            f"Blockly is not installed at {blockly_dir}: run scripts/bootstrap "
            "(it runs `npm ci --omit=peer` in lookout/web)"
        )


def read_initial_script(path: Path) -> Any:
    """The JSON data of the script file to open in the editor; it may be invalid as a script."""
    try:
        return json.loads(path.read_text(encoding="utf-8"))
    except OSError as exc:
        raise ScriptError([("$", f"cannot read file: {exc.strerror or exc}")], str(path)) from exc
    except (UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise ScriptError([("$", f"not JSON text: {exc}")], str(path)) from exc


def create_app(config: GuiConfig) -> web.Application:
    """The editor app; Blockly must be installed (ConfigError otherwise)."""
    check_blockly(config.blockly_dir)
    app = web.Application(client_max_size=MAX_BODY_BYTES)
    app[CONFIG_KEY] = config
    app.router.add_get("/", _index)
    app.router.add_static("/static/", STATIC_DIR)
    app.router.add_static("/blockly/", config.blockly_dir)
    app.router.add_get("/api/schema", _schema)
    app.router.add_post("/api/validate", _validate)
    app.router.add_get("/api/examples", _examples)
    app.router.add_get("/api/examples/{name}", _example)
    app.router.add_get("/api/initial", _initial)
    app.router.add_post("/api/export", _export)
    return app


def validate_data(data: Any) -> tuple[ScriptFile | None, list[dict[str, str]]]:
    """The script file model of `data` and no issues, or None and every issue as {path, message}."""
    try:
        return parse_script(data, name="<editor>"), []
    except ScriptError as exc:
        return None, [{"path": path, "message": message} for path, message in exc.issues]


async def _index(request: web.Request) -> web.FileResponse:
    return web.FileResponse(STATIC_DIR / "index.html")


async def _schema(request: web.Request) -> web.Response:
    return web.json_response(script_json_schema())


async def _body(request: web.Request) -> tuple[Any, list[dict[str, str]]]:
    try:
        return json.loads(await request.text()), []
    except (UnicodeDecodeError, json.JSONDecodeError) as exc:
        return None, [{"path": "$", "message": f"request body is not JSON: {exc}"}]


async def _validate(request: web.Request) -> web.Response:
    data, issues = await _body(request)
    if not issues:
        _, issues = validate_data(data)
    return web.json_response({"ok": not issues, "issues": issues})


def _examples_dir(request: web.Request) -> Path:
    return request.app[CONFIG_KEY].examples_dir


async def _examples(request: web.Request) -> web.Response:
    folder = _examples_dir(request)
    names = sorted(p.stem for p in folder.glob("*.json") if _EXAMPLE_NAME.match(p.stem))
    return web.json_response({"examples": names})


async def _example(request: web.Request) -> web.Response:
    name = request.match_info["name"].removesuffix(".json")
    path = _examples_dir(request) / f"{name}.json"
    if not _EXAMPLE_NAME.match(name) or not path.is_file():
        raise web.HTTPNotFound(text=f"no example named {name!r}")
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise web.HTTPInternalServerError(text=f"example {name!r} cannot be read: {exc}") from exc
    return web.json_response(data)


async def _initial(request: web.Request) -> web.Response:
    config = request.app[CONFIG_KEY]
    return web.json_response({"name": config.initial_name, "script": config.initial})


async def _export(request: web.Request) -> web.Response:
    data, issues = await _body(request)
    model = None
    if not issues:
        model, issues = validate_data(data)
    if model is None:
        return web.json_response({"ok": False, "issues": issues}, status=422)
    text = json.dumps(model.model_dump(mode="json", exclude_unset=True), indent=2) + "\n"
    filename = re.sub(r"[^A-Za-z0-9_.-]+", "-", model.name).strip("-.") or "script"
    return web.Response(
        text=text,
        content_type="application/json",
        headers={"Content-Disposition": f'attachment; filename="{filename}.json"'},
    )
