"""The script editor in a real headless Chromium: round trip of an example, building a script,
placing a point with the mouse on the custom field, live phrase errors on the right block."""

from __future__ import annotations

import asyncio
import json
import os
from collections.abc import AsyncIterator
from pathlib import Path
from typing import Any

import pytest
import pytest_asyncio
from aiohttp import web

from lookout.script.loader import parse_script
from lookout.web.app import DEFAULT_BLOCKLY_DIR, DEFAULT_EXAMPLES_DIR, GuiConfig, create_app
from tests.integration.browser_support import Chromium, Page, find_chromium

pytestmark = [pytest.mark.slow, pytest.mark.asyncio(loop_scope="module")]

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"

SCREENSHOT_ENV = "LOOKOUT_GUI_SCREENSHOT"
"""Also save the screenshot here (e.g. docs/img/gui.png) when set."""


def _need(ok: bool, message: str) -> None:
    if not ok:
        if os.environ.get("CI"):
            pytest.fail(message)
        pytest.skip(message)


@pytest_asyncio.fixture(scope="module", loop_scope="module")
async def page() -> AsyncIterator[Page]:
    """The editor page, loaded and ready, served on 127.0.0.1; one browser for the module's tests."""
    chromium = find_chromium()
    _need(chromium is not None, "chromium is not installed (scripts/bootstrap installs it)")
    installed = (DEFAULT_BLOCKLY_DIR / "blockly.min.js").is_file()
    _need(installed, "Blockly is not installed (run scripts/bootstrap)")
    assert chromium is not None
    runner = web.AppRunner(create_app(GuiConfig()), access_log=None)
    await runner.setup()
    site = web.TCPSite(runner, "127.0.0.1", 0)
    await site.start()
    port = runner.addresses[0][1]
    try:
        async with Chromium(chromium) as browser:
            tab = await browser.new_page(f"http://127.0.0.1:{port}/")
            await tab.wait_for("window.LOOKOUT_READY || window.LOOKOUT_ERROR", 30.0)
            assert await tab.js("window.LOOKOUT_ERROR || null") is None
            assert await tab.js("window.lookout.result") == {"ok": True, "issues": []}, "starting template"
            yield tab
            assert tab.errors == []
    finally:
        await runner.cleanup()


async def load(page: Page, data: dict[str, Any]) -> dict[str, Any]:
    result: dict[str, Any] = await page.js(f"window.lookout.loadScript({json.dumps(data)})")
    return result


async def export(page: Page) -> dict[str, Any]:
    result = await page.js("window.lookout.exportScript()")
    assert result["ok"], result
    assert result["filename"].endswith(".json")
    exported: dict[str, Any] = json.loads(result["text"])
    return exported


async def drag(page: Page, start: tuple[float, float], end: tuple[float, float]) -> None:
    await page.mouse("mouseMoved", *start)
    await page.mouse("mousePressed", *start)
    await page.mouse("mouseMoved", (start[0] + end[0]) / 2, (start[1] + end[1]) / 2)
    await page.mouse("mouseMoved", *end)
    await page.mouse("mouseReleased", *end)


async def open_pad(page: Page, field_js: str) -> dict[str, float]:
    """Close any open editor, click the field on its block with the mouse; the pad's settled rectangle."""
    await page.js("Blockly.DropDownDiv.hideWithoutAnimation()")
    rect = await page.js(
        f"(() => {{ const r = {field_js}.getSvgRoot().getBoundingClientRect(); "
        "return {x: r.x, y: r.y, w: r.width, h: r.height}; })()"
    )
    await page.click(rect["x"] + rect["w"] / 2, rect["y"] + rect["h"] / 2)
    await page.wait_for(f"{field_js}.padElement() !== null")
    # The drop-down slides and fades in: wait until the pad stops moving and is opaque.
    return dict(
        await page.js(f"""new Promise((resolve) => {{
        let last = '';
        const tick = () => {{
            const r = {field_js}.padElement().getBoundingClientRect();
            const now = JSON.stringify([r.x, r.y, r.width, r.height]);
            const shown = getComputedStyle(document.querySelector('.blocklyDropDownDiv')).opacity === '1';
            if (now === last && shown) resolve({{x: r.x, y: r.y, w: r.width, h: r.height}});
            else {{ last = now; setTimeout(tick, 100); }}
        }};
        tick();
    }})""")
    )


def at(pad: dict[str, float], fx: float, fy: float) -> tuple[float, float]:
    return pad["x"] + fx * pad["w"], pad["y"] + fy * pad["h"]


async def test_every_example_round_trips_through_blocks(page: Page) -> None:
    for path in sorted(DEFAULT_EXAMPLES_DIR.glob("*.json")):
        original = json.loads(path.read_text(encoding="utf-8"))
        result = await load(page, original)
        assert result == {"ok": True, "issues": []}, path.name
        exported = await export(page)
        assert parse_script(exported) == parse_script(original), path.name
        if path.stem == "user-study-park":
            # Every field of this file is shown by a block, and defaults are left out as in the file.
            assert await page.js("window.lookout.toScript()") == original
            counts = await page.js(
                "window.lookout.workspace.getAllBlocks(false).reduce((n, b) => "
                "(n[b.type] = (n[b.type] || 0) + 1, n), {})"
            )
            assert counts["lo_script"] == 2
            assert counts["lo_step"] == 7
            assert counts["lo_target"] == 7
            assert counts["lo_path"] == 2
            assert counts["lo_landing_zone"] == 1


async def test_what_blocks_cannot_show_is_reported_not_lost_silently(page: Page) -> None:
    data = json.loads((DEFAULT_EXAMPLES_DIR / "demo-walker.json").read_text(encoding="utf-8"))
    data["scripts"][0]["steps"][0]["behavior"] = {"type": "dolly", "speed": 2}
    result = await load(page, data)
    paths = [issue["path"] for issue in result["issues"]]
    assert paths == ["scripts[0].steps[0].behavior"]
    notes = await page.js("[...document.querySelectorAll('#issues li.note')].map((li) => li.textContent)")
    assert any('unknown behavior type "dolly"' in note for note in notes)
    step = await page.js("document.querySelector('#issues li.error').dataset.block")
    assert await page.js(f"window.lookout.workspace.getBlockById('{step}').type") == "lo_step"
    # A block left unconnected is marked and kept out of the file.
    before = await page.js("window.lookout.toScript()")
    await page.js(
        "(() => { const b = window.lookout.workspace.newBlock('lo_elapsed'); b.initSvg(); b.render(); "
        "return window.lookout.validate(); })()"
    )
    assert await page.js("window.lookout.toScript()") == before
    notes = await page.js("[...document.querySelectorAll('#issues li.note')].map((li) => li.textContent)")
    assert any("elapsed block is not connected" in note for note in notes)


BUILD = """(() => {
  const ws = window.lookout.workspace;
  ws.clear();
  const make = (type, fields) => {
    const b = ws.newBlock(type);
    for (const [k, v] of Object.entries(fields || {})) b.setFieldValue(v, k);
    b.initSvg(); b.render();
    return b;
  };
  const file = make('lo_file', {NAME: 'built'});
  const actor = make('lo_actor', {ID: 'ana'});
  file.getInput('ACTORS').connection.connect(actor.previousConnection);
  const script = make('lo_script', {ID: 'scene', CALL: 'lookout scene'});
  script.moveBy(320, 0);
  const step = make('lo_step');
  script.getInput('STEPS').connection.connect(step.previousConnection);
  const frame = make('lo_frame');
  step.getInput('BEHAVIOR').connection.connect(frame.outputConnection);
  const target = make('lo_target', {ACTOR: 'ana'});
  frame.getInput('TARGETS').connection.connect(target.previousConnection);
  const cue = make('lo_speech', {PHRASE: 'cut to the chase'});
  step.getInput('UNTIL').connection.connect(cue.outputConnection);
  const step2 = make('lo_step');
  step.nextConnection.connect(step2.previousConnection);
  const path = make('lo_path', {ACTOR: 'ana'});
  step2.getInput('BEHAVIOR').connection.connect(path.outputConnection);
  const zone = make('lo_landing_zone', {ACTOR: 'ana'});
  step2.getInput('UNTIL').connection.connect(zone.outputConnection);
  window.built = {script, target, path, zone};
  return window.lookout.validate();
})()"""


async def test_build_a_script_place_a_point_and_see_phrase_errors(page: Page) -> None:
    result = await page.js(BUILD)
    assert result == {"ok": True, "issues": []}
    built = await page.js("window.lookout.toScript()")
    assert built["actors"] == [{"id": "ana", "kind": "person"}]
    assert [s["behavior"]["type"] for s in built["scripts"][0]["steps"]] == ["frame", "path"]

    # Place the actor with the mouse: press on the pad, drag the dot, then widen the ellipse.
    field = "window.built.target.getField('POINT')"
    pad = await open_pad(page, field)
    await drag(page, at(pad, 0.5, 0.4), at(pad, 0.25, 0.3))
    value = await page.js(f"{field}.getValue()")
    assert value["at"] == pytest.approx([0.25, 0.3], abs=0.011)
    rx, ry = value["leniency"]
    handle = (value["at"][0] + rx, value["at"][1])
    await drag(page, at(pad, *handle), at(pad, value["at"][0] + 0.2, value["at"][1]))
    value = await page.js(f"{field}.getValue()")
    assert value["leniency"] == pytest.approx([0.2, ry], abs=0.011)

    # Add a third path point with a click on the path field's pad.
    field = "window.built.path.getField('POINTS')"
    pad = await open_pad(page, field)
    await page.click(*at(pad, 0.8, 0.7))
    points = await page.js(f"{field}.getValue()")
    assert len(points) == 3
    assert points[2] == pytest.approx([0.8, 0.7], abs=0.011)

    # Draw a landing zone by dragging on the zone field's pad.
    field = "window.built.zone.getField('ZONE')"
    pad = await open_pad(page, field)
    await drag(page, at(pad, 0.6, 0.2), at(pad, 0.9, 0.8))
    zone = await page.js(f"{field}.getValue()")
    assert zone == pytest.approx([0.6, 0.2, 0.9, 0.8], abs=0.011)

    exported = await export(page)
    steps = exported["scripts"][0]["steps"]
    assert steps[0]["behavior"]["targets"][0]["at"] == pytest.approx([0.25, 0.3], abs=0.011)
    assert steps[1]["until"]["zone"] == zone

    # A disabled step is left out of the file.
    await page.js("window.built.path.getSurroundParent().setDisabledReason(true, 'test')")
    assert len((await page.js("window.lookout.toScript()"))["scripts"][0]["steps"]) == 1
    await page.js("window.built.path.getSurroundParent().setDisabledReason(false, 'test')")

    # A call phrase that sounds like the manual command: live validation marks the script block.
    await page.js("window.built.script.setFieldValue('lookout start', 'CALL')")
    await page.wait_for("!window.lookout.result.ok")
    issues = (await page.js("window.lookout.result"))["issues"]
    assert [i["path"] for i in issues] == ["scripts[0].call_phrase"]
    assert "lookout stop" in issues[0]["message"]
    warning = await page.js("window.built.script.getIcon(Blockly.icons.IconType.WARNING)?.getText() ?? null")
    assert warning is not None
    assert "lookout stop" in warning
    assert await page.js("document.querySelector('#issues li').dataset.block") == await page.js(
        "window.built.script.id"
    )
    assert await page.js(
        "window.built.script.getField('CALL').getSvgRoot().classList.contains('lo-field-issue')"
    )
    assert await page.js("document.getElementById('export').disabled") is True
    assert (await page.screenshot()).startswith(PNG_MAGIC)


async def test_screenshot_of_the_park_example_with_the_point_editor(page: Page, tmp_path: Path) -> None:
    await page.js("window.lookout.loadExample('user-study-park')")
    assert await page.js("document.getElementById('status').textContent") == "valid"
    first = "window.lookout.workspace.getAllBlocks(true).find((b) => b.type === 'lo_target')"
    field = f"{first}.getField('POINT')"
    await open_pad(page, field)
    png = await page.screenshot()
    assert png.startswith(PNG_MAGIC)
    await asyncio.to_thread((tmp_path / "gui.png").write_bytes, png)
    target = os.environ.get(SCREENSHOT_ENV)
    if target:
        await asyncio.to_thread(Path(target).write_bytes, png)
