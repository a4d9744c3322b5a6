// The editor page: Blockly workspace, live validation through /api/validate, loading and export.
'use strict';

(function () {
  const VALIDATE_DELAY_MS = 300;
  const $ = (id) => document.getElementById(id);

  const TEMPLATE = {
    lookout_script_version: 1,
    name: 'untitled',
    actors: [{ id: 'actor', kind: 'person' }],
    scripts: [
      {
        id: 'main',
        call_phrase: 'lookout main',
        steps: [
          { behavior: { type: 'frame', targets: [{ actor: 'actor', at: [0.5, 0.4], leniency: [0.1, 0.06] }] }, until: { type: 'speech', phrase: 'cut' } },
          { behavior: { type: 'hold' } },
        ],
      },
    ],
  };

  let ws = null;
  let schema = null;
  let lastSent = null;
  let sequence = 0;
  let timer = null;
  let lastResult = { ok: false, issues: [] };
  let notes = [];

  async function api(path, options) {
    const response = await fetch(path, options);
    if (!response.ok && response.status !== 422 && response.status !== 400) throw new Error(`${path}: HTTP ${response.status} ${await response.text()}`);
    return response;
  }

  const post = (path, data) => api(path, { method: 'POST', headers: { 'Content-Type': 'application/json' }, body: JSON.stringify(data) });

  function current() {
    return LookOutConvert.toScript(ws, schema);
  }

  /** Validate the workspace now; resolves to {ok, issues} once shown on the blocks. */
  async function validate() {
    clearTimeout(timer);
    const { data, paths, orphans } = current();
    const body = JSON.stringify(data, null, 2);
    $('json').textContent = body;
    lastSent = body;
    const mine = ++sequence;
    let result;
    try {
      result = await (await post('/api/validate', data)).json();
    } catch (err) {
      lastSent = null;
      $('status').textContent = 'cannot reach the LookOut server';
      $('status').className = 'bad';
      return lastResult;
    }
    if (mine !== sequence) return lastResult;
    lastResult = result;
    show(result, paths, orphans);
    return result;
  }

  function schedule() {
    clearTimeout(timer);
    timer = setTimeout(() => {
      const body = JSON.stringify(current().data, null, 2);
      if (body !== lastSent) validate();
    }, VALIDATE_DELAY_MS);
  }

  /** The block (and field) an issue's JSON path belongs to: the longest recorded prefix. */
  function locate(path, paths) {
    for (let p = path; p; ) {
      if (paths.has(p)) return paths.get(p);
      const shorter = p.replace(/(\.[^.[\]]+|\[\d+\])$/, '');
      if (shorter === p) return null;
      p = shorter;
    }
    return null;
  }

  /** Text broken into lines of at most `width` characters, for Blockly's warning bubbles. */
  function wrap(text, width = 64) {
    const lines = [];
    for (const word of text.split(' ')) {
      const last = lines.length - 1;
      if (last >= 0 && lines[last].length + word.length < width) lines[last] += ` ${word}`;
      else lines.push(word);
    }
    return lines.join('\n');
  }

  function show(result, paths, orphans) {
    const byBlock = new Map();
    const add = (id, text) => byBlock.set(id, [...(byBlock.get(id) || []), text]);
    for (const el of document.querySelectorAll('.lo-field-issue')) el.classList.remove('lo-field-issue');
    const list = $('issues');
    list.replaceChildren();
    for (const issue of result.issues) {
      const where = locate(issue.path, paths);
      if (where) add(where.id, `${issue.path}: ${issue.message}`);
      const field = where && where.field && ws.getBlockById(where.id).getField(where.field);
      if (field && field.getSvgRoot()) field.getSvgRoot().classList.add('lo-field-issue');
      list.appendChild(item(issue.path, issue.message, where && where.id, 'error'));
    }
    for (const id of orphans) {
      add(id, 'Not part of a script or the script file block: left out of the export.');
      list.appendChild(item('(workspace)', `${ws.getBlockById(id).type.replace('lo_', '')} block is not connected; left out`, id, 'note'));
    }
    for (const note of notes) list.appendChild(item('(loaded file)', note, null, 'note'));
    for (const block of ws.getAllBlocks(false)) {
      const texts = byBlock.get(block.id);
      block.setWarningText(texts ? texts.map((t) => wrap(t)).join('\n\n') : null);
      block.getSvgRoot().classList.toggle('lo-has-issue', Boolean(texts));
    }
    const status = $('status');
    status.textContent = result.ok ? 'valid' : `${result.issues.length} problem${result.issues.length === 1 ? '' : 's'}`;
    status.className = result.ok ? 'ok' : 'bad';
    $('export').disabled = !result.ok;
  }

  function item(path, message, blockId, kind) {
    const li = document.createElement('li');
    li.className = kind;
    const code = document.createElement('code');
    code.textContent = path;
    li.append(code, ' ', message);
    if (blockId) {
      li.dataset.block = blockId;
      li.addEventListener('click', () => {
        const block = ws.getBlockById(blockId);
        if (!block) return;
        ws.centerOnBlock(blockId);
        block.select();
      });
    }
    return li;
  }

  /** Replace the workspace with script JSON `data`; resolves to the validation result. */
  function loadScript(data) {
    const { state, order, notes: loadNotes } = LookOutConvert.toState(data, schema);
    notes = loadNotes;
    Blockly.Events.disable();
    try {
      ws.clear();
      Blockly.serialization.workspaces.load(state, ws, { recordUndo: false });
      LookOutConvert.layout(ws, order);
    } finally {
      Blockly.Events.enable();
    }
    ws.clearUndo();
    ws.scroll(0, 0);
    return validate();
  }

  /** POST the workspace to /api/export: {ok, text, filename} or {ok: false, issues}. */
  async function exportScript() {
    const response = await post('/api/export', current().data);
    if (response.status === 422) return response.json();
    const disposition = response.headers.get('Content-Disposition') || '';
    const filename = (disposition.match(/filename="([^"]+)"/) || [null, 'script.json'])[1];
    return { ok: true, text: await response.text(), filename };
  }

  async function download() {
    const result = await exportScript();
    if (!result.ok) {
      lastResult = result;
      show(result, current().paths, current().orphans);
      return;
    }
    const url = URL.createObjectURL(new Blob([result.text], { type: 'application/json' }));
    const a = Object.assign(document.createElement('a'), { href: url, download: result.filename });
    document.body.appendChild(a);
    a.click();
    a.remove();
    URL.revokeObjectURL(url);
  }

  async function loadExample(name) {
    return loadScript(await (await api(`/api/examples/${encodeURIComponent(name)}`)).json());
  }

  function openFile(file) {
    const reader = new FileReader();
    reader.onload = () => {
      try {
        loadScript(JSON.parse(reader.result));
      } catch (err) {
        notes = [`${file.name} is not JSON: ${err.message}`];
        show(lastResult, current().paths, current().orphans);
      }
    };
    reader.readAsText(file);
  }

  async function init() {
    schema = await (await api('/api/schema')).json();
    LookOutBlocks.defineBlocks(schema);
    ws = Blockly.inject('workspace', {
      toolbox: LookOutBlocks.TOOLBOX,
      media: '/blockly/media/',
      grid: { spacing: 24, length: 3, colour: '#dde3ea', snap: true },
      zoom: { controls: true, wheel: true, startScale: 0.85 },
      trashcan: true,
      renderer: 'thrasos',
    });
    ws.addChangeListener((e) => {
      if (!e.isUiEvent) schedule();
    });
    const examples = (await (await api('/api/examples')).json()).examples;
    const select = $('examples');
    for (const name of examples) select.appendChild(Object.assign(document.createElement('option'), { value: name, textContent: name }));
    select.addEventListener('change', () => {
      const name = select.value;
      select.value = '';
      if (name) loadExample(name);
    });
    $('new').addEventListener('click', () => loadScript(TEMPLATE));
    $('open').addEventListener('change', (e) => e.target.files[0] && openFile(e.target.files[0]));
    $('export').addEventListener('click', download);
    const initial = await (await api('/api/initial')).json();
    $('source').textContent = initial.name || '';
    await loadScript(initial.script ?? TEMPLATE);
    window.LOOKOUT_READY = true;
  }

  window.lookout = {
    get workspace() {
      return ws;
    },
    get result() {
      return lastResult;
    },
    toScript: () => current().data,
    loadScript,
    loadExample,
    validate,
    exportScript,
  };

  init().catch((err) => {
    $('status').textContent = `failed to start: ${err.message}`;
    $('status').className = 'bad';
    window.LOOKOUT_ERROR = String(err && err.stack ? err.stack : err);
  });
})();
