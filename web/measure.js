// Measuring in the view. With *Measure* on, a click (not a drag) picks the point drawn nearest the
// eye under the cursor (the page module's Viewer.pick): its place from the datum, its frame, its
// member, its deviation from the plate and its coordinates; a second click gives the distance to
// it and its components along, across and up the tank. Either can be kept as a note (a point
// note, a measurement), and the points stay marked in the view.

import { $, state } from './state.js';
import { requestRender } from './view.js';
import { editNote, keepPoints, pointWords } from './notes.js';

/// How far from the cursor a point may be and still be picked, CSS pixels.
const PICK_RADIUS_PX = 6;
/// Movement between press and release below which it is a click, not a drag, CSS pixels.
const CLICK_PX = 4;

const m3 = (v) => (v == null ? '—' : v.toFixed(3));

/// A point picked in words: "webframe 3 (Fr. 72): 12.345 from the aft bulkhead · …".
export function pickWords(p) {
  const where = [
    p.x_from_aft_m != null ? `${m3(p.x_from_aft_m)} m from the aft bulkhead` : null,
    p.y_from_inner_m != null ? `${m3(p.y_from_inner_m)} m from the inner side` : null,
    p.z_from_bottom_m != null ? `${m3(p.z_from_bottom_m)} m above the bottom` : null,
  ].filter(Boolean);
  const on = p.member_name ?? 'no member';
  return `${on}${p.frame_number ? ` (${p.frame_number})` : ''}: ${where.join(' · ') || 'no datum plate found'}`
    + `${p.deviation_m != null ? ` · deviation ${p.deviation_m >= 0 ? '+' : '−'}${Math.abs(p.deviation_m * 1000).toFixed(0)} mm` : ''}`;
}

/// Picks the point under (x, y), CSS pixels from the canvas's top left: a third pick starts
/// again.
export function pickAt(x, y) {
  const p = JSON.parse(state.viewer.pick(x, y, window.devicePixelRatio || 1, PICK_RADIUS_PX));
  if (!p) {
    $('pick-said').textContent = 'No point drawn there: click on the cloud.';
    return null;
  }
  if (state.picks.length >= 2) state.picks = [];
  state.picks.push(p);
  renderPicks();
  requestRender();
  return p;
}

function measurement() {
  if (state.picks.length < 2) return null;
  const [a, b] = state.picks;
  return JSON.parse(state.viewer.measure(a.index, b.index));
}

function renderPicks() {
  const picks = state.picks;
  const box = $('pick-box');
  box.hidden = !state.measuring;
  const lines = picks.map((p, i) => `${'AB'[i]}: ${pickWords(p)}`);
  const d = measurement();
  if (d) lines.push(`A–B ${m3(d.distance_m)} m: along ${m3(d.along_m)} · across ${m3(d.across_m)} · up ${m3(d.up_m)} m`);
  $('pick-lines').replaceChildren(...lines.map((t) => Object.assign(document.createElement('li'), { textContent: t })));
  $('pick-said').textContent = picks.length ? '' : 'Click a point; click a second for the distance.';
  $('pick-keep').disabled = !picks.length || state.readOnly;
  $('pick-clear').disabled = !picks.length;
}

/// What the view marks: the points picked (A, B and the line between) and the notes at points.
function placeMarks() {
  const ratio = window.devicePixelRatio || 1;
  const at = (p) => {
    const xy = state.viewer.project(p[0], p[1], p[2], ratio);
    return xy.length && xy[2] > 0 ? [xy[0], xy[1]] : null;
  };
  const marks = [
    ...state.picks.map((p, i) => ({ p: p.input, text: 'AB'[i], cls: 'pick' })),
    // Numbered as the Notes list numbers them.
    ...state.notes.flatMap((n, k) => n.points.map((p, i) => ({ p, text: `✎${k + 1}${n.points.length > 1 ? 'AB'[i] : ''}`, cls: 'pin' }))),
  ];
  const layer = $('marks');
  if (layer.children.length !== marks.length) {
    layer.replaceChildren(...marks.map(() => document.createElement('div')));
  }
  marks.forEach((m, i) => {
    const el = layer.children[i];
    const xy = at(m.p);
    el.className = `mark ${m.cls}`;
    el.textContent = m.text;
    el.hidden = !xy;
    if (xy) el.style.transform = `translate(${xy[0].toFixed(1)}px, ${xy[1].toFixed(1)}px)`;
  });
  const line = $('pick-line');
  const [a, b] = state.picks.length === 2 ? state.picks.map((p) => at(p.input)) : [null, null];
  // An SVG element has no `hidden` property: the attribute itself.
  line.toggleAttribute('hidden', !(a && b));
  if (a && b) {
    line.setAttribute('x1', a[0]);
    line.setAttribute('y1', a[1]);
    line.setAttribute('x2', b[0]);
    line.setAttribute('y2', b[1]);
  }
}

/// Keeps the points picked as a note: one, a point note; two, a measurement with its distance.
function keep() {
  const picks = state.picks;
  if (!picks.length) return;
  const d = measurement();
  const about = d
    ? `measurement ${m3(d.distance_m)} m (along ${m3(d.along_m)}, across ${m3(d.across_m)}, up ${m3(d.up_m)}) from ${pickWords(picks[0])} to ${pickWords(picks[1])}`
    : `point on ${pickWords(picks[0])} (${pointWords(picks[0].input)})`;
  const on = d ? 'measurement' : 'point';
  const key = keepPoints(on, picks.map((p) => p.input), about, '');
  state.picks = [];
  renderPicks();
  editNote({ on, key, about }, $('notes'));
  $('note-text').focus();
  requestRender();
}

export function bindMeasure() {
  state.picks = [];
  state.measuring = false;
  const c = $('canvas');
  let down = null;
  c.addEventListener('pointerdown', (e) => { down = { x: e.clientX, y: e.clientY }; });
  c.addEventListener('pointerup', (e) => {
    const click = down && Math.hypot(e.clientX - down.x, e.clientY - down.y) < CLICK_PX;
    down = null;
    if (!click || !state.measuring || e.button !== 0) return;
    const rect = c.getBoundingClientRect();
    pickAt(e.clientX - rect.left, e.clientY - rect.top);
  });
  $('measure').onchange = (e) => {
    state.measuring = e.target.checked;
    c.classList.toggle('measuring', state.measuring);
    if (!state.measuring) state.picks = [];
    renderPicks();
    requestRender();
  };
  $('pick-keep').onclick = keep;
  $('pick-clear').onclick = () => {
    state.picks = [];
    renderPicks();
    requestRender();
  };
  state.render.overlays.push(placeMarks);
}

/// A new result: the points picked on the last one mean nothing on it.
export function clearPicks() {
  state.picks = [];
  renderPicks();
}
