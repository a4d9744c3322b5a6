"""The script editor's web app: the static page, Blockly from npm, and the script API.

API (JSON): GET /api/schema, POST /api/validate -> {"ok", "issues": [{"path", "message"}]},
GET /api/examples, GET /api/examples/{name}, GET /api/initial (the script given at start, or null),
POST /api/export (the validated file as a download; 422 with the issues when invalid).

Every request passes lookout.web.guard (Host, Origin, token). A body that is not JSON (bad charset,
syntax, nested too deep) is a 400 and one over MAX_BODY_BYTES a 413, both with the {"ok", "issues"}
answer. Validation runs on worker threads, at most MAX_VALIDATIONS at a time and MAX_QUEUED waiting
(503 past that), so a slow one never stalls the event loop.
"""

from __future__ import annotations

import asyncio
import codecs
import json
import re
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from aiohttp import web

from lookout.errors import ConfigError, ScriptError
from lookout.script.limits import MAX_SCRIPT_BYTES, parse_json, read_script_text
from lookout.script.loader import validate_json
from lookout.script.model import ScriptFile
from lookout.script.schema import script_json_schema
from lookout.settings import REPO_ROOT
from lookout.web.guard import AccessPolicy, protect

WEB_DIR = Path(__file__).resolve().parent
STATIC_DIR = WEB_DIR / "static"
DEFAULT_BLOCKLY_DIR = WEB_DIR / "node_modules" / "blockly"
DEFAULT_EXAMPLES_DIR = REPO_ROOT / "examples"
MAX_BODY_BYTES = MAX_SCRIPT_BYTES
MAX_VALIDATIONS = 2
"""Validations running at once, each on its own worker thread."""
MAX_QUEUED = 8
"""Validations waiting for a worker; a request past that is answered 503 at once."""
_EXAMPLE_NAME = re.compile(r"^[A-Za-z0-9_-]{1,64}$")


@dataclass(frozen=True, slots=True)
class GuiConfig:
    """Where the app finds Blockly and the examples, and the script to open first (raw JSON or None)."""

    blockly_dir: Path = DEFAULT_BLOCKLY_DIR
    examples_dir: Path = DEFAULT_EXAMPLES_DIR
    initial: Any = None
    initial_name: str | None = None


CONFIG_KEY = web.AppKey("config", GuiConfig)

Issues = list[dict[str, str]]


class Validations:
    """Runs validations on worker threads, at most MAX_VALIDATIONS at once and MAX_QUEUED waiting."""

    def __init__(self) -> None:
        self._pool = ThreadPoolExecutor(MAX_VALIDATIONS, thread_name_prefix="lookout-validate")
        self.pending = 0

    async def check(self, text: str) -> tuple[int, ScriptFile | None, Issues]:
        """(HTTP status, model, issues) of the request body `text`, validated off the event loop."""
        if self.pending >= MAX_VALIDATIONS + MAX_QUEUED:
            return 503, None, [{"path": "$", "message": "the server is busy validating; try again"}]
        self.pending += 1
        try:
            return await asyncio.get_running_loop().run_in_executor(self._pool, check_text, text)
        finally:
            self.pending -= 1

    async def close(self, app: web.Application) -> None:
        """Stop the workers (app cleanup)."""
        self._pool.shutdown(wait=False, cancel_futures=True)


VALIDATIONS_KEY = web.AppKey("validations", Validations)


def check_blockly(blockly_dir: Path) -> None:
    """Raise ConfigError unless `blockly_dir` holds the Blockly browser build."""
    if not (blockly_dir / "blockly.min.js").is_file() or not (blockly_dir / "media").is_dir():
        raise ConfigError(
            f"Blockly is not installed at {blockly_dir}: run scripts/bootstrap "
            "(it runs `npm ci --omit=peer` in lookout/web)"
        )


def read_initial_script(path: Path) -> Any:
    """The JSON data of the script file to open in the editor; it may be invalid as a script.

    ScriptError when the file cannot be read or is not JSON within the limits (size, depth).
    """
    data, _ = parse_json(read_script_text(path, str(path)), str(path))
    return data


def create_app(config: GuiConfig, policy: AccessPolicy | None = None) -> web.Application:
    """The editor app, guarded by `policy` (default: served on 127.0.0.1); Blockly must be installed."""
    check_blockly(config.blockly_dir)
    app = web.Application(client_max_size=MAX_BODY_BYTES)
    protect(app, policy or AccessPolicy.for_address("127.0.0.1"))
    app[CONFIG_KEY] = config
    app[VALIDATIONS_KEY] = validations = Validations()
    app.on_cleanup.append(validations.close)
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


def check_text(text: str) -> tuple[int, ScriptFile | None, Issues]:
    """(200, the script file model, no issues), (200, None, issues) or (400, None, issues): not JSON."""
    try:
        data, issues = parse_json(text, "<editor>")
    except ScriptError as exc:
        return 400, None, _issues(exc, "request body is not acceptable JSON: ")
    try:
        return 200, validate_json(text, data, "<editor>", issues), []
    except ScriptError as exc:
        return 200, None, _issues(exc)


def _issues(exc: ScriptError, prefix: str = "") -> Issues:
    return [{"path": path, "message": prefix + message} for path, message in exc.issues]


async def _index(request: web.Request) -> web.FileResponse:
    return web.FileResponse(STATIC_DIR / "index.html")


async def _schema(request: web.Request) -> web.Response:
    return web.json_response(script_json_schema())


def _refusal(status: int, message: str) -> tuple[int, None, Issues]:
    return status, None, [{"path": "$", "message": message}]


async def _checked_body(request: web.Request) -> tuple[int, ScriptFile | None, Issues]:
    """The request body validated as a script file: (HTTP status, model or None, issues)."""
    too_big = f"request body is over {MAX_BODY_BYTES:,} bytes, the size limit of a script file"
    if (request.content_length or 0) > MAX_BODY_BYTES:
        return _refusal(413, too_big)
    charset = request.charset or "utf-8"
    try:
        codecs.lookup(charset)
    except LookupError:
        return _refusal(400, f"unknown charset {charset!r}; send UTF-8 JSON")
    try:
        raw = await request.read()
    except web.HTTPRequestEntityTooLarge:
        return _refusal(413, too_big)
    try:
        text = raw.decode(charset)
    except (UnicodeDecodeError, LookupError) as exc:
        return _refusal(400, f"request body is not {charset} text: {exc}")
    return await request.app[VALIDATIONS_KEY].check(text)


async def _validate(request: web.Request) -> web.Response:
    status, _, issues = await _checked_body(request)
    return web.json_response({"ok": not issues, "issues": issues}, status=status)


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
    status, model, issues = await _checked_body(request)
    if model is None:
        return web.json_response({"ok": False, "issues": issues}, status=422 if status == 200 else status)
    text = json.dumps(model.model_dump(mode="json", exclude_unset=True), indent=2) + "\n"
    filename = re.sub(r"[^A-Za-z0-9_.-]+", "-", model.name).strip("-.") or "script"
    return web.Response(
        text=text,
        content_type="application/json",
        headers={"Content-Disposition": f'attachment; filename="{filename}.json"'},
    )
