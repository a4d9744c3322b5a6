// Workspace <-> script JSON. One table says which block field holds which JSON property; both
// directions read it. toScript also records, for every JSON path, the block (and field) it came from,
// so the loader's issues can be shown on the right blocks.
'use strict';

(function () {
  const COMMON = [
    { key: 'zoom', field: 'ZOOM', kind: 'choice' },
    { key: 'shake', field: 'SHAKE', kind: 'number' },
    { key: 'transition_s', field: 'TRANSITION', kind: 'number' },
  ];
  const ACTOR = { key: 'actor', field: 'ACTOR', kind: 'text' };
  const AFTER = { key: 'after_s', field: 'AFTER', kind: 'number' };

  const BEHAVIORS = {
    frame: { block: 'lo_frame', def: 'FrameBehavior', props: COMMON, targets: true },
    path: {
      block: 'lo_path',
      def: 'PathBehavior',
      props: [
        ACTOR,
        { key: 'points', field: 'POINTS', kind: 'value' },
        { key: 'duration_s', field: 'DURATION', kind: 'number' },
        { key: 'leniency', field: 'RX', kind: 'pair', check: 'LENIENT', second: 'RY' },
        ...COMMON,
      ],
    },
    pan: {
      block: 'lo_pan',
      def: 'PanBehavior',
      props: [
        { key: 'yaw_deg', field: 'YAW', kind: 'number' },
        { key: 'pitch_deg', field: 'PITCH', kind: 'number' },
        { key: 'speed_dps', field: 'SPEED', kind: 'number' },
        ...COMMON,
      ],
    },
    bank: { block: 'lo_bank', def: 'BankBehavior', props: [{ key: 'gain', field: 'GAIN', kind: 'number' }, ...COMMON] },
    hold: { block: 'lo_hold', def: 'HoldBehavior', props: COMMON },
  };

  const CUES = {
    speech: { block: 'lo_speech', def: 'SpeechCue', props: [{ key: 'phrase', field: 'PHRASE', kind: 'text' }] },
    elapsed: { block: 'lo_elapsed', def: 'ElapsedCue', props: [{ key: 'seconds', field: 'SECONDS', kind: 'number' }] },
    actor_appears: { block: 'lo_actor_appears', def: 'ActorAppearsCue', props: [ACTOR, AFTER] },
    actor_disappears: { block: 'lo_actor_disappears', def: 'ActorDisappearsCue', props: [ACTOR, AFTER] },
    landing_zone: { block: 'lo_landing_zone', def: 'LandingZoneCue', props: [ACTOR, { key: 'zone', field: 'ZONE', kind: 'value' }, AFTER] },
    actor_size: {
      block: 'lo_actor_size',
      def: 'ActorSizeCue',
      props: [
        ACTOR,
        { key: 'min_height', field: 'MIN', kind: 'optional', check: 'HAS_MIN' },
        { key: 'max_height', field: 'MAX', kind: 'optional', check: 'HAS_MAX' },
        AFTER,
      ],
    },
  };

  const COMMAND_KEYS = ['automatic', 'manual', 'next', 'restart'];
  const byBlock = (table) => Object.fromEntries(Object.entries(table).map(([type, spec]) => [spec.block, { type, ...spec }]));
  const BEHAVIOR_BLOCKS = byBlock(BEHAVIORS);
  const CUE_BLOCKS = byBlock(CUES);
  const isNum = (v) => typeof v === 'number' && Number.isFinite(v);

  /** The enabled blocks of a stack, first to last (a disabled block is left out of the file). */
  function chainOf(first) {
    const out = [];
    for (let b = first; b; b = b.getNextBlock()) if (b.isEnabled()) out.push(b);
    return out;
  }

  const child = (block, name) => {
    const b = block.getInputTargetBlock(name);
    return b && b.isEnabled() ? b : null;
  };

  /** Script JSON from the workspace: {data, paths (json path -> {id, field}), orphans (block ids)}. */
  function toScript(ws, schema) {
    const paths = new Map();
    const mark = (path, block, field) => paths.set(path, { id: block.id, field });
    const top = ws.getTopBlocks(true).filter((b) => b.isEnabled());
    const files = top.filter((b) => b.type === 'lo_file');
    const scripts = top.filter((b) => b.type === 'lo_script');
    const orphans = top.filter((b) => b !== files[0] && b.type !== 'lo_script').map((b) => b.id);
    const file = files[0];
    const data = { lookout_script_version: 1 };
    if (file) {
      data.name = file.getFieldValue('NAME');
      mark('name', file, 'NAME');
      mark('actors', file);
      data.actors = chainOf(child(file, 'ACTORS')).map((b, i) => {
        mark(`actors[${i}]`, b);
        mark(`actors[${i}].id`, b, 'ID');
        mark(`actors[${i}].kind`, b, 'KIND');
        return { id: b.getFieldValue('ID'), kind: b.getFieldValue('KIND') };
      });
      const commands = child(file, 'COMMANDS');
      mark('commands', commands || file);
      if (commands) {
        data.commands = {};
        for (const key of COMMAND_KEYS) {
          data.commands[key] = commands.getFieldValue(key.toUpperCase());
          mark(`commands.${key}`, commands, key.toUpperCase());
        }
      }
    }
    data.scripts = scripts.map((s, i) => {
      const path = `scripts[${i}]`;
      mark(path, s);
      mark(`${path}.id`, s, 'ID');
      mark(`${path}.call_phrase`, s, 'CALL');
      const out = { id: s.getFieldValue('ID') };
      if (s.getFieldValue('CALL').trim()) out.call_phrase = s.getFieldValue('CALL');
      out.steps = chainOf(child(s, 'STEPS')).map((step, j) => stepJson(step, `${path}.steps[${j}]`, mark, schema));
      return out;
    });
    return { data, paths, orphans };
  }

  function stepJson(step, path, mark, schema) {
    mark(path, step);
    const out = {};
    const behavior = child(step, 'BEHAVIOR');
    if (behavior) out.behavior = partJson(behavior, BEHAVIOR_BLOCKS[behavior.type], `${path}.behavior`, mark, schema);
    const cue = child(step, 'UNTIL');
    if (cue) out.until = partJson(cue, CUE_BLOCKS[cue.type], `${path}.until`, mark, schema);
    return out;
  }

  function partJson(block, spec, path, mark, schema) {
    mark(path, block);
    const out = { type: spec.type };
    for (const p of spec.props) {
      mark(`${path}.${p.key}`, block, p.field);
      const value = readProp(block, p);
      const fallback = LookOutBlocks.prop(schema, spec.def, p.key).default;
      const required = schema.$defs[spec.def].required.includes(p.key);
      if (value !== undefined && (required || JSON.stringify(value) !== JSON.stringify(fallback))) out[p.key] = value;
    }
    if (spec.targets) {
      out.targets = chainOf(child(block, 'TARGETS')).map((t, i) => {
        const tp = `${path}.targets[${i}]`;
        mark(tp, t);
        mark(`${tp}.actor`, t, 'ACTOR');
        mark(`${tp}.at`, t, 'POINT');
        mark(`${tp}.leniency`, t, 'POINT');
        const point = t.getFieldValue('POINT');
        return { actor: t.getFieldValue('ACTOR'), at: point.at, leniency: point.leniency };
      });
    }
    return out;
  }

  function readProp(block, p) {
    const v = block.getFieldValue(p.field);
    switch (p.kind) {
      case 'text':
        return v;
      case 'number':
        return Number(v);
      case 'choice':
        return v === 'auto' ? v : Number(v);
      case 'value':
        return structuredClone(v);
      case 'pair':
        return block.getFieldValue(p.check) === 'TRUE' ? [Number(v), Number(block.getFieldValue(p.second))] : undefined;
      case 'optional':
        return block.getFieldValue(p.check) === 'TRUE' ? Number(v) : undefined;
    }
    throw new Error(`unknown property kind ${p.kind}`);
  }

  /** Blockly fields for one JSON object by the table; values that cannot be shown go to `notes`. */
  function writeProps(json, spec, schema, path, notes) {
    const fields = {};
    for (const p of spec.props) {
      const v = json[p.key] ?? LookOutBlocks.prop(schema, spec.def, p.key).default;
      if (v === undefined || v === null) {
        if (p.check) fields[p.check] = 'FALSE';
        else if (p.kind === 'text') fields[p.field] = '';
        continue;
      }
      if (p.kind === 'text') fields[p.field] = String(v);
      else if (p.kind === 'value') fields[p.field] = v;
      else if (p.kind === 'choice') fields[p.field] = String(v);
      else if (p.kind === 'pair' && Array.isArray(v) && v.length === 2 && v.every(isNum)) {
        Object.assign(fields, { [p.check]: 'TRUE', [p.field]: v[0], [p.second]: v[1] });
      } else if (p.kind === 'optional' && isNum(v)) Object.assign(fields, { [p.check]: 'TRUE', [p.field]: v });
      else if (p.kind === 'number' && isNum(v)) fields[p.field] = v;
      else notes.push(`${path}.${p.key}: ${JSON.stringify(v)} cannot be shown in a block; left at its default`);
    }
    return fields;
  }

  function linked(states) {
    return states.reduceRight((next, s) => (next ? { ...s, next: { block: next } } : s), null);
  }

  const input = (state) => (state ? { block: state } : undefined);
  const list = (v) => (Array.isArray(v) ? v : []);
  const obj = (v) => (v && typeof v === 'object' && !Array.isArray(v) ? v : {});

  function partState(json, table, schema, path, notes, kind) {
    const spec = table[json.type];
    if (!spec) {
      notes.push(`${path}: unknown ${kind} type ${JSON.stringify(json.type)}; left out`);
      return undefined;
    }
    const state = { type: spec.block, fields: writeProps(json, spec, schema, path, notes) };
    if (spec.targets) {
      const leniency = schema.$defs.FrameTarget.properties.leniency.default;
      const targets = list(json.targets).map((t) => ({
        type: 'lo_target',
        fields: { ACTOR: String(obj(t).actor ?? ''), POINT: { at: obj(t).at, leniency: obj(t).leniency ?? leniency } },
      }));
      state.inputs = { TARGETS: input(linked(targets)) };
    }
    return state;
  }

  /** Blockly workspace state for script JSON `data`: {state, order (top block ids), notes}. */
  function toState(data, schema) {
    const notes = [];
    const d = obj(data);
    const commands = d.commands === undefined ? undefined : obj(d.commands);
    const file = {
      type: 'lo_file',
      id: 'lo-file',
      fields: { NAME: String(d.name ?? '') },
      inputs: {
        ACTORS: input(linked(list(d.actors).map((a) => ({ type: 'lo_actor', fields: { ID: String(obj(a).id ?? ''), KIND: obj(a).kind ?? 'person' } })))),
        COMMANDS: commands && input({ type: 'lo_commands', fields: Object.fromEntries(COMMAND_KEYS.filter((k) => commands[k] !== undefined).map((k) => [k.toUpperCase(), String(commands[k])])) }),
      },
    };
    const scripts = list(d.scripts).map((s, i) => {
      const path = `scripts[${i}]`;
      const steps = list(obj(s).steps).map((step, j) => {
        const sp = `${path}.steps[${j}]`;
        const st = obj(step);
        const behavior = st.behavior && partState(obj(st.behavior), BEHAVIORS, schema, `${sp}.behavior`, notes, 'behavior');
        const cue = st.until && partState(obj(st.until), CUES, schema, `${sp}.until`, notes, 'cue');
        return { type: 'lo_step', inputs: { BEHAVIOR: input(behavior), UNTIL: input(cue) } };
      });
      return {
        type: 'lo_script',
        id: `lo-script-${i}`,
        fields: { ID: String(obj(s).id ?? ''), CALL: String(obj(s).call_phrase ?? '') },
        inputs: { STEPS: input(linked(steps)) },
      };
    });
    const strip = (state) => JSON.parse(JSON.stringify(state));
    const blocks = [file, ...scripts].map(strip);
    return { state: { blocks: { languageVersion: 0, blocks } }, order: blocks.map((b) => b.id), notes };
  }

  /** Lay top blocks `order` out left to right, in that order (scripts are read in that order). */
  function layout(ws, order) {
    let x = 20;
    for (const id of order) {
      const block = ws.getBlockById(id);
      if (!block) continue;
      block.moveTo(new Blockly.utils.Coordinate(x, 20));
      x += block.getHeightWidth().width + 40;
    }
  }

  window.LookOutConvert = { toScript, toState, layout };
})();
