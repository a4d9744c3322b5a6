// Block definitions and the toolbox. Defaults, ranges and choices come from the script JSON Schema
// (GET /api/schema), so the blocks start at the values the loader assumes when a field is absent.
'use strict';

(function () {
  const COLOURS = { file: '#607d8b', script: '#5b9bd5', step: '#7fb3e0', behavior: '#8d6e63', target: '#a1887f', cue: '#5ba55b' };

  /** Properties of schema definition `def`. */
  function props(schema, def) {
    return schema.$defs[def].properties;
  }

  /** The schema of one property with `anyOf [X, null]` unwrapped. */
  function prop(schema, def, key) {
    const p = props(schema, def)[key];
    const inner = p.anyOf ? p.anyOf.find((s) => s.type !== 'null') : p;
    return { ...inner, default: p.default };
  }

  function numberArg(schema, def, key, name, fallback) {
    const p = prop(schema, def, key);
    const arg = { type: 'field_number', name, value: p.default ?? fallback };
    const min = p.minimum ?? p.exclusiveMinimum;
    const max = p.maximum ?? p.exclusiveMaximum;
    if (min !== undefined) arg.min = min;
    if (max !== undefined) arg.max = max;
    return arg;
  }

  const text = (name, value) => ({ type: 'field_input', name, text: value });
  const choice = (name, values, labels) => ({
    type: 'field_dropdown',
    name,
    options: values.map((v) => [labels ? labels(v) : String(v), String(v)]),
  });

  /** The zoom levels, then 'auto' (zoom by the framed actors' size) when the schema allows it. */
  function zoomChoices(schema, def) {
    const p = props(schema, def).zoom;
    const auto = (p.anyOf || []).some((s) => s.const === 'auto');
    return [...prop(schema, def, 'zoom').enum, ...(auto ? ['auto'] : [])];
  }

  /** zoom / shake / transition, shared by every behavior. */
  function common(schema, def) {
    return {
      message: 'zoom %1 shake %2 transition %3 s',
      args: [
        choice('ZOOM', zoomChoices(schema, def), (v) => (v === 'auto' ? 'auto' : `${v}×`)),
        numberArg(schema, def, 'shake', 'SHAKE', 0),
        numberArg(schema, def, 'transition_s', 'TRANSITION', 1),
      ],
    };
  }

  function rows(type, colour, shape, list, extra) {
    const block = { type, colour, tooltip: extra.tooltip || '', ...shape };
    list.forEach((row, i) => {
      block[`message${i}`] = row.message;
      block[`args${i}`] = row.args || [];
    });
    return block;
  }

  const behavior = { output: 'Behavior' };
  const cue = { output: 'Cue' };

  function definitions(schema) {
    const d = (def) => ((schema.$defs[def] || schema).description || '').split('\n')[0];
    const target = props(schema, 'FrameTarget').leniency.default;
    return [
      rows('lo_file', COLOURS.file, {}, [
        { message: 'script file %1', args: [text('NAME', 'untitled')] },
        { message: 'actors %1', args: [{ type: 'input_statement', name: 'ACTORS', check: 'Actor' }] },
        { message: 'commands %1', args: [{ type: 'input_value', name: 'COMMANDS', check: 'Commands' }] },
      ], { tooltip: d('ScriptFile') }),
      rows('lo_actor', COLOURS.file, { previousStatement: 'Actor', nextStatement: 'Actor' }, [
        { message: 'actor %1 %2', args: [text('ID', 'actor'), choice('KIND', prop(schema, 'Actor', 'kind').enum)] },
      ], { tooltip: d('Actor') }),
      rows('lo_commands', COLOURS.file, { output: 'Commands' }, ['automatic', 'manual', 'next', 'restart'].map((k) => ({
        message: `say “%1” for ${k}`,
        args: [text(k.toUpperCase(), props(schema, 'Commands')[k].default)],
      })), { tooltip: d('Commands') }),
      rows('lo_script', COLOURS.script, {}, [
        { message: 'script %1 call phrase %2', args: [text('ID', 'main'), text('CALL', '')] },
        { message: '%1', args: [{ type: 'input_statement', name: 'STEPS', check: 'Step' }] },
      ], { tooltip: d('Script') }),
      rows('lo_step', COLOURS.step, { previousStatement: 'Step', nextStatement: 'Step' }, [
        { message: 'do %1', args: [{ type: 'input_value', name: 'BEHAVIOR', check: 'Behavior' }] },
        { message: 'until %1', args: [{ type: 'input_value', name: 'UNTIL', check: 'Cue' }] },
      ], { tooltip: d('Step') }),
      rows('lo_frame', COLOURS.behavior, behavior, [
        { message: 'frame %1', args: [{ type: 'input_statement', name: 'TARGETS', check: 'Target' }] },
        common(schema, 'FrameBehavior'),
      ], { tooltip: d('FrameBehavior') }),
      rows('lo_target', COLOURS.target, { previousStatement: 'Target', nextStatement: 'Target' }, [
        {
          message: 'actor %1 at %2',
          args: [text('ACTOR', 'actor'), { type: 'lo_field_target', name: 'POINT', value: { at: [0.5, 0.4], leniency: target } }],
        },
      ], { tooltip: d('FrameTarget') }),
      rows('lo_path', COLOURS.behavior, behavior, [
        { message: 'path of %1 over %2 s', args: [text('ACTOR', 'actor'), numberArg(schema, 'PathBehavior', 'duration_s', 'DURATION', 5)] },
        { message: 'points %1', args: [{ type: 'lo_field_path', name: 'POINTS', value: [[0.3, 0.4], [0.7, 0.4]] }] },
        {
          message: 'leniency %1 r_x %2 r_y %3',
          args: [{ type: 'field_checkbox', name: 'LENIENT', checked: false }, { type: 'field_number', name: 'RX', value: target[0], min: 0.01, max: 1 }, { type: 'field_number', name: 'RY', value: target[1], min: 0.01, max: 1 }],
        },
        common(schema, 'PathBehavior'),
      ], { tooltip: d('PathBehavior') }),
      rows('lo_pan', COLOURS.behavior, behavior, [
        {
          message: 'pan yaw %1° pitch %2° at %3 °/s',
          args: [numberArg(schema, 'PanBehavior', 'yaw_deg', 'YAW', 0), numberArg(schema, 'PanBehavior', 'pitch_deg', 'PITCH', 0), numberArg(schema, 'PanBehavior', 'speed_dps', 'SPEED', 30)],
        },
        common(schema, 'PanBehavior'),
      ], { tooltip: d('PanBehavior') }),
      rows('lo_bank', COLOURS.behavior, behavior, [
        { message: 'bank gain %1', args: [numberArg(schema, 'BankBehavior', 'gain', 'GAIN', 1)] },
        common(schema, 'BankBehavior'),
      ], { tooltip: d('BankBehavior') }),
      rows('lo_hold', COLOURS.behavior, behavior, [{ message: 'hold' }, common(schema, 'HoldBehavior')], { tooltip: d('HoldBehavior') }),
      rows('lo_speech', COLOURS.cue, cue, [{ message: 'heard “%1”', args: [text('PHRASE', 'action')] }], { tooltip: d('SpeechCue') }),
      rows('lo_elapsed', COLOURS.cue, cue, [
        { message: 'after %1 s', args: [numberArg(schema, 'ElapsedCue', 'seconds', 'SECONDS', 5)] },
      ], { tooltip: d('ElapsedCue') }),
      rows('lo_actor_appears', COLOURS.cue, cue, [
        { message: '%1 appears for %2 s', args: [text('ACTOR', 'actor'), numberArg(schema, 'ActorAppearsCue', 'after_s', 'AFTER', 0)] },
      ], { tooltip: d('ActorAppearsCue') }),
      rows('lo_actor_disappears', COLOURS.cue, cue, [
        { message: '%1 disappears for %2 s', args: [text('ACTOR', 'actor'), numberArg(schema, 'ActorDisappearsCue', 'after_s', 'AFTER', 0)] },
      ], { tooltip: d('ActorDisappearsCue') }),
      rows('lo_landing_zone', COLOURS.cue, cue, [
        { message: '%1 in zone %2', args: [text('ACTOR', 'actor'), { type: 'lo_field_zone', name: 'ZONE', value: [0.35, 0.25, 0.65, 0.75] }] },
        { message: 'for %1 s', args: [numberArg(schema, 'LandingZoneCue', 'after_s', 'AFTER', 0)] },
      ], { tooltip: d('LandingZoneCue') }),
      rows('lo_actor_size', COLOURS.cue, cue, [
        { message: '%1 height', args: [text('ACTOR', 'actor')] },
        { message: 'at least %1 %2', args: [{ type: 'field_checkbox', name: 'HAS_MIN', checked: true }, numberArg(schema, 'ActorSizeCue', 'min_height', 'MIN', 0.5)] },
        { message: 'at most %1 %2', args: [{ type: 'field_checkbox', name: 'HAS_MAX', checked: false }, numberArg(schema, 'ActorSizeCue', 'max_height', 'MAX', 0.25)] },
        { message: 'for %1 s', args: [numberArg(schema, 'ActorSizeCue', 'after_s', 'AFTER', 0)] },
      ], { tooltip: d('ActorSizeCue') }),
    ];
  }

  const blocks = (types) => types.map((type) => ({ kind: 'block', type }));

  const TOOLBOX = {
    kind: 'categoryToolbox',
    contents: [
      { kind: 'category', name: 'Scripts', colour: COLOURS.script, contents: blocks(['lo_script', 'lo_step', 'lo_file', 'lo_actor', 'lo_commands']) },
      { kind: 'category', name: 'Behaviors', colour: COLOURS.behavior, contents: blocks(['lo_frame', 'lo_target', 'lo_path', 'lo_pan', 'lo_bank', 'lo_hold']) },
      { kind: 'category', name: 'Cues', colour: COLOURS.cue, contents: blocks(['lo_speech', 'lo_elapsed', 'lo_actor_appears', 'lo_actor_disappears', 'lo_landing_zone', 'lo_actor_size']) },
    ],
  };

  /** Define every LookOut block from the schema. */
  function defineBlocks(schema) {
    Blockly.common.defineBlocksWithJsonArray(definitions(schema));
  }

  window.LookOutBlocks = { defineBlocks, TOOLBOX, prop };
})();
