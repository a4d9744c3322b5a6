// Custom Blockly fields edited on a 16:9 pad (the star camera's aspect ratio): a screen point with its
// leniency ellipse, a path of points, a landing-zone rectangle. Values are screen fractions, x right, y down.
'use strict';

(function () {
  const SVG_NS = 'http://www.w3.org/2000/svg';
  const PAD_W = 384;
  const PAD_H = 216;
  const GRID = 8;
  const MIN_RADIUS = 0.01;

  const clamp = (v, lo, hi) => Math.min(hi, Math.max(lo, v));
  const snap = (v) => Math.round(v * 100) / 100;
  const fmt = (v) => (Math.round(v * 1000) / 1000).toString();
  const isNum = (v) => typeof v === 'number' && Number.isFinite(v);
  const isPair = (p) => Array.isArray(p) && p.length === 2 && p.every(isNum);

  function svg(tag, attrs, parent) {
    const el = document.createElementNS(SVG_NS, tag);
    for (const [k, v] of Object.entries(attrs)) el.setAttribute(k, String(v));
    if (parent) parent.appendChild(el);
    return el;
  }

  function drawGrid(pad) {
    svg('rect', { x: 0, y: 0, width: PAD_W, height: PAD_H, class: 'lo-pad-bg' }, pad);
    for (let i = 1; i < GRID; i++) {
      const x = (i * PAD_W) / GRID;
      const y = (i * PAD_H) / GRID;
      const cls = i === GRID / 2 ? 'lo-pad-axis' : 'lo-pad-grid';
      svg('line', { x1: x, y1: 0, x2: x, y2: PAD_H, class: cls }, pad);
      svg('line', { x1: 0, y1: y, x2: PAD_W, y2: y, class: cls }, pad);
    }
  }

  /** A field whose editor is a pad in the drop-down div; subclasses draw and handle pointer drags. */
  class PadField extends Blockly.Field {
    constructor(value, validator) {
      super(value, validator);
      this.SERIALIZABLE = true;
      this.pad_ = null;
      this.drag_ = null;
    }

    static fromJson(options) {
      return new this(options.value);
    }

    saveState() {
      return structuredClone(this.getValue());
    }

    loadState(state) {
      this.setValue(state);
    }

    doClassValidation_(value) {
      return value === undefined || value === null ? null : this.normalise(value);
    }

    /** The pad's SVG element while the editor is open (tests drive it with real pointer events). */
    padElement() {
      return this.pad_;
    }

    showEditor_() {
      Blockly.DropDownDiv.clearContent();
      const box = document.createElement('div');
      box.className = 'lo-pad-box';
      const pad = svg('svg', { class: 'lo-pad', width: PAD_W, height: PAD_H, viewBox: `0 0 ${PAD_W} ${PAD_H}` });
      box.appendChild(pad);
      const help = document.createElement('div');
      help.className = 'lo-pad-help';
      help.textContent = this.helpText();
      box.appendChild(help);
      for (const [label, action] of this.buttons()) {
        const button = document.createElement('button');
        button.type = 'button';
        button.textContent = label;
        button.addEventListener('click', () => this.update_(action(this.getValue())));
        box.appendChild(button);
      }
      pad.addEventListener('pointerdown', (e) => this.onDown_(e));
      pad.addEventListener('pointermove', (e) => this.onMove_(e));
      pad.addEventListener('pointerup', (e) => this.onUp_(e));
      pad.addEventListener('pointercancel', (e) => this.onUp_(e));
      pad.addEventListener('dblclick', (e) => this.onDouble_(e));
      Blockly.DropDownDiv.getContentDiv().appendChild(box);
      this.pad_ = pad;
      this.redraw_();
      Blockly.DropDownDiv.setColour('#ffffff', '#9aa7b8');
      Blockly.DropDownDiv.showPositionedByField(this, () => {
        if (this.drag_) Blockly.Events.setGroup(false);
        this.pad_ = null;
        this.drag_ = null;
      });
    }

    frac_(e) {
      const r = this.pad_.getBoundingClientRect();
      return [clamp((e.clientX - r.left) / r.width, 0, 1), clamp((e.clientY - r.top) / r.height, 0, 1)];
    }

    onDown_(e) {
      e.preventDefault();
      e.stopPropagation();
      const role = e.target.dataset ? e.target.dataset.role || '' : '';
      const index = e.target.dataset && e.target.dataset.index !== undefined ? Number(e.target.dataset.index) : -1;
      Blockly.Events.setGroup(true);
      this.drag_ = this.press(this.frac_(e), role, index, this.getValue());
      this.pad_.setPointerCapture(e.pointerId);
      this.onMove_(e);
    }

    onMove_(e) {
      if (!this.drag_ || !this.pad_) return;
      const value = this.drag_(this.frac_(e).map(snap));
      if (value !== undefined) this.update_(value);
    }

    onUp_(e) {
      if (!this.drag_) return;
      this.drag_ = null;
      if (this.pad_ && this.pad_.hasPointerCapture(e.pointerId)) this.pad_.releasePointerCapture(e.pointerId);
      Blockly.Events.setGroup(false);
    }

    onDouble_(e) {
      const index = e.target.dataset && e.target.dataset.index !== undefined ? Number(e.target.dataset.index) : -1;
      const value = this.doubleClick(index, this.getValue());
      if (value !== undefined) this.update_(value);
    }

    update_(value) {
      this.setValue(value);
      this.redraw_();
    }

    redraw_() {
      if (!this.pad_) return;
      this.pad_.replaceChildren();
      drawGrid(this.pad_);
      this.draw(this.pad_, this.getValue());
    }

    buttons() {
      return [];
    }

    doubleClick() {
      return undefined;
    }
  }

  const px = ([x, y]) => [x * PAD_W, y * PAD_H];

  function dot(pad, p, role, extra) {
    const [cx, cy] = px(p);
    return svg('circle', { cx, cy, r: 6, class: 'lo-dot', 'data-role': role, ...extra }, pad);
  }

  function handle(pad, p, role) {
    const [cx, cy] = px(p);
    return svg('rect', { x: cx - 4, y: cy - 4, width: 8, height: 8, class: 'lo-handle', 'data-role': role }, pad);
  }

  /** An actor's required point (yellow dot) and its leniency ellipse (red): {at: [x, y], leniency: [rx, ry]}. */
  class FieldTargetPoint extends PadField {
    normalise(value) {
      if (!value || !isPair(value.at) || !isPair(value.leniency)) return null;
      return { at: [...value.at], leniency: [...value.leniency] };
    }

    getText_() {
      const { at, leniency } = this.getValue();
      return `(${fmt(at[0])}, ${fmt(at[1])}) ± ${fmt(leniency[0])}×${fmt(leniency[1])}`;
    }

    helpText() {
      return 'Drag the yellow dot to place the actor; drag the red handles to size the leniency ellipse.';
    }

    /** The other targets of the same frame behavior, drawn faintly so actors can be placed relative to them. */
    siblings() {
      const block = this.getSourceBlock();
      const frame = block && block.getSurroundParent();
      if (!frame) return [];
      const others = [];
      for (let b = frame.getInputTargetBlock('TARGETS'); b; b = b.getNextBlock()) {
        if (b !== block && b.type === block.type) others.push({ actor: b.getFieldValue('ACTOR'), ...b.getFieldValue(this.name) });
      }
      return others;
    }

    draw(pad, { at, leniency }) {
      for (const other of this.siblings()) {
        const [ox, oy] = px(other.at);
        svg('ellipse', { cx: ox, cy: oy, rx: other.leniency[0] * PAD_W, ry: other.leniency[1] * PAD_H, class: 'lo-ellipse lo-other' }, pad);
        svg('circle', { cx: ox, cy: oy, r: 5, class: 'lo-dot lo-other' }, pad);
        svg('text', { x: ox + 8, y: oy - 8, class: 'lo-label lo-other' }, pad).textContent = other.actor;
      }
      const block = this.getSourceBlock();
      const [cx, cy] = px(at);
      svg('ellipse', { cx, cy, rx: leniency[0] * PAD_W, ry: leniency[1] * PAD_H, class: 'lo-ellipse', 'data-role': 'move' }, pad);
      handle(pad, [at[0] + leniency[0], at[1]], 'rx');
      handle(pad, [at[0], at[1] + leniency[1]], 'ry');
      dot(pad, at, 'move');
      if (block) svg('text', { x: cx + 8, y: cy - 8, class: 'lo-label' }, pad).textContent = block.getFieldValue('ACTOR');
    }

    press(_p, role, _index, value) {
      const radius = (axis) => (p) => {
        const leniency = [...value.leniency];
        leniency[axis] = clamp(snap(Math.abs(p[axis] - value.at[axis])), MIN_RADIUS, 1);
        return { at: value.at, leniency };
      };
      if (role === 'rx') return radius(0);
      if (role === 'ry') return radius(1);
      return (p) => ({ at: p, leniency: this.getValue().leniency });
    }
  }

  /** A path of required points, first to last: [[x, y], ...]. */
  class FieldPath extends PadField {
    normalise(value) {
      if (!Array.isArray(value) || !value.every(isPair)) return null;
      return value.map((p) => [...p]);
    }

    getText_() {
      const n = this.getValue().length;
      return n ? `${n} point${n === 1 ? '' : 's'}: ${this.getValue().map((p) => `(${fmt(p[0])}, ${fmt(p[1])})`).join(' → ')}` : 'no points';
    }

    helpText() {
      return 'Click to add a point at the end; drag a point to move it; double-click a point to remove it.';
    }

    buttons() {
      return [
        ['Remove last', (points) => points.slice(0, -1)],
        ['Clear', () => []],
      ];
    }

    draw(pad, points) {
      if (points.length > 1) {
        svg('polyline', { points: points.map((p) => px(p).join(',')).join(' '), class: 'lo-path' }, pad);
      }
      points.forEach((p, i) => {
        dot(pad, p, 'point', { 'data-index': i });
        const [x, y] = px(p);
        svg('text', { x: x + 8, y: y - 8, class: 'lo-label' }, pad).textContent = String(i + 1);
      });
    }

    press(p, role, index, points) {
      const at = role === 'point' ? index : points.length;
      const base = role === 'point' ? points : [...points, p.map(snap)];
      return (q) => base.map((old, i) => (i === at ? q : old));
    }

    doubleClick(index, points) {
      return index >= 0 ? points.filter((_, i) => i !== index) : undefined;
    }
  }

  /** A landing-zone rectangle [x0, y0, x1, y1]. */
  class FieldZone extends PadField {
    normalise(value) {
      if (!Array.isArray(value) || value.length !== 4 || !value.every(isNum)) return null;
      return [...value];
    }

    getText_() {
      const [x0, y0, x1, y1] = this.getValue();
      return `(${fmt(x0)}, ${fmt(y0)}) – (${fmt(x1)}, ${fmt(y1)})`;
    }

    helpText() {
      return 'Drag on the frame to draw the landing zone; drag a corner to resize it, or its inside to move it.';
    }

    draw(pad, [x0, y0, x1, y1]) {
      svg('rect', { x: x0 * PAD_W, y: y0 * PAD_H, width: Math.max(0, x1 - x0) * PAD_W, height: Math.max(0, y1 - y0) * PAD_H, class: 'lo-zone', 'data-role': 'inside' }, pad);
      [[x0, y0], [x1, y0], [x0, y1], [x1, y1]].forEach((c, i) => {
        const [cx, cy] = px(c);
        svg('rect', { x: cx - 4, y: cy - 4, width: 8, height: 8, class: 'lo-handle', 'data-role': 'corner', 'data-index': i }, pad);
      });
    }

    press(p, role, index, zone) {
      const [x0, y0, x1, y1] = zone;
      const span = (a, b) => [Math.min(a[0], b[0]), Math.min(a[1], b[1]), Math.max(a[0], b[0]), Math.max(a[1], b[1])];
      if (role === 'corner') {
        const anchor = [index % 2 ? x0 : x1, index < 2 ? y1 : y0];
        return (q) => span(anchor, q);
      }
      if (role === 'inside') {
        const start = p;
        return (q) => {
          const dx = clamp(q[0] - start[0], -x0, 1 - x1);
          const dy = clamp(q[1] - start[1], -y0, 1 - y1);
          return [x0 + dx, y0 + dy, x1 + dx, y1 + dy].map(snap);
        };
      }
      const anchor = p.map(snap);
      return (q) => (q[0] === anchor[0] || q[1] === anchor[1] ? undefined : span(anchor, q));
    }
  }

  Blockly.fieldRegistry.register('lo_field_target', FieldTargetPoint);
  Blockly.fieldRegistry.register('lo_field_path', FieldPath);
  Blockly.fieldRegistry.register('lo_field_zone', FieldZone);
  window.LookOutFields = { FieldTargetPoint, FieldPath, FieldZone, PAD_W, PAD_H };
})();
