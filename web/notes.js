// The inspector's notes: a status (open, confirmed, false, needs close-up) and words on a
// deformation, a hole or a member, a note at a point of the view, a measurement kept. They go into
// bundles (docs/bundle-format.md, `notes`), the report and the findings CSV, and come back when a
// bundle opens (read-only there). A scan's own notes are remembered in this browser by the scan's
// name and size: running it again, or opening it another day, brings them back.

import { $, state, store } from './state.js';

/// The statuses, as bundles write them and as the page says them.
export const STATUSES = [
  ['open', 'open'],
  ['confirmed', 'confirmed'],
  ['false', 'false (not a finding)'],
  ['needs_close_up', 'needs close-up'],
];
const STATUS_WORDS = Object.fromEntries(STATUSES);

/// A deformation's or hole's key: its plate and centre, which regrading (that reorders them)
/// leaves alone.
export function keyOf(f) {
  return `${f.surface} ${f.instance ?? 0} ${f.centre.map((v) => v.toFixed(3)).join(' ')}`;
}

export function noteOn(on, key) {
  return state.notes.find((n) => n.on === on && n.key === key) ?? null;
}

/// A finding's key as parts: its plate, instance and centre.
function parts(key) {
  const [surface, instance, ...c] = key.split(' ');
  return { surface, instance, centre: c.map(Number) };
}

/// How far a finding may move between two runs of one scan and still be the one a note is on, m:
/// a run again (another side, other settings) places a dent's deepest point some centimetres
/// apart, never half a metre.
const REATTACH_M = 0.5;

/// The notes on deformations and holes onto the result's findings: one whose finding is not there
/// to the millimetre goes to the nearest on the same plate within REATTACH_M, if any; else it is
/// kept, said in the Notes list as not found in this result.
function reattach() {
  const r = state.result?.report;
  if (!r) return;
  const found = {
    deformation: r.deformations.map(keyOf),
    hole: Object.entries(r.coverage).flatMap(([surface, c]) => c.holes.map((h) => keyOf({ ...h, surface }))),
  };
  for (const n of state.notes) {
    const keys = found[n.on];
    if (!keys || keys.includes(n.key)) continue;
    const want = parts(n.key);
    let best = null;
    for (const k of keys) {
      const p = parts(k);
      if (p.surface !== want.surface || p.instance !== want.instance || noteOn(n.on, k)) continue;
      const d = Math.hypot(...p.centre.map((v, i) => v - want.centre[i]));
      if (d <= REATTACH_M && (!best || d < best.d)) best = { k, d };
    }
    if (best) n.key = best.k;
  }
}

/// Where a deformation's or hole's note is in the result shown: its number there (1-based, as
/// the tables number them), or 0 where its finding is not in it; null for other notes.
function numberOf(n) {
  const r = state.result?.report;
  if (!r || !['deformation', 'hole'].includes(n.on)) return null;
  const list = n.on === 'deformation' ? r.deformations
    : Object.entries(r.coverage).flatMap(([surface, c]) => c.holes.map((h) => ({ ...h, surface }))).sort((a, b) => b.area_m2 - a.area_m2);
  return list.findIndex((f) => keyOf(f) === n.key) + 1;
}

/// What a note is on, numbered as the result shown numbers it now ("deformation 3: inner side,
/// …"; regrading renumbers), or that its finding is not in this result.
export function aboutNow(n) {
  const k = numberOf(n);
  const what = n.on === 'hole' ? 'unscanned hole' : 'deformation';
  if (k === null) return n.about;
  return k ? `${what} ${k}: ${n.about}` : `${what} not found in this result: ${n.about}`;
}

/// A note's status in words, with a mark where it has words too ("confirmed ✎").
export function statusText(n) {
  return n ? `${STATUS_WORDS[n.status] ?? n.status}${n.text ? ' ✎' : ''}` : '';
}

/// A status cell of a findings table: empty until the inspector says something.
export function statusCell(on, key) {
  const n = noteOn(on, key);
  return { text: statusText(n), cls: n ? `status ${n.status}` : 'status', title: n?.text ?? '' };
}

/// Where this result's notes are remembered (none for a shared result: its notes are the
/// sender's).
function storeKey() {
  const r = state.result;
  if (!r || state.readOnly || r.kind === 'bundle') return null;
  return `notes:${r.name}:${r.report.input.points_read}`;
}

function save() {
  const k = storeKey();
  if (!k) return;
  try {
    store.set(k, JSON.stringify(state.notes));
  } catch {
    // Storage full or refused: the notes stay in the page, and go into a bundle.
  }
}

/// The notes of the result now shown: a bundle's (`sent`), else those remembered for this scan.
export function loadNotes(sent) {
  if (sent) state.notes = sent.map((n) => ({ ...n }));
  else {
    const k = storeKey();
    try {
      state.notes = k ? JSON.parse(store.get(k, '[]')) : [];
    } catch {
      state.notes = [];
    }
  }
  state.noteTarget = null;
  $('note-editor').hidden = true;
  reattach();
  save();
}

/// Opens the editor on `target` ({on, key, about, points?}) below `anchor` (an element of the
/// panel or the view's pick box); read-only where the result is someone else's.
export function editNote(target, anchor) {
  state.noteTarget = target;
  const box = $('note-editor');
  anchor.after(box);
  box.hidden = false;
  const n = noteOn(target.on, target.key);
  $('note-about').textContent = `Note on ${n ? aboutNow(n) : target.about}`;
  $('note-status').value = n?.status ?? 'open';
  $('note-text').value = n?.text ?? '';
  for (const id of ['note-status', 'note-text']) $(id).disabled = state.readOnly;
  $('note-delete').hidden = state.readOnly || !n;
}

/// A note at a point of the view, or a measurement (two points), made from the pick box.
export function keepPoints(on, points, about, text) {
  const key = `${on} ${Date.now().toString(36)}`;
  // To a tenth of a millimetre: what a scan can say, and numbers that read back exactly.
  const kept = points.map((p) => p.map((v) => Number(v.toFixed(4))));
  state.notes.push({ on, key, about, status: 'open', text, points: kept, time: new Date().toISOString() });
  save();
  renderNotes();
  return key;
}

/// The editor's status and text onto the note it is open on: a note that says nothing (open,
/// no words, no points) is none.
function fromEditor() {
  const t = state.noteTarget;
  if (!t || state.readOnly) return;
  const status = $('note-status').value;
  const text = $('note-text').value;
  let n = noteOn(t.on, t.key);
  if (!n) {
    if (status === 'open' && !text) return;
    n = { on: t.on, key: t.key, about: t.about, status, text, points: [], time: '' };
    state.notes.push(n);
  }
  Object.assign(n, { status, text, time: new Date().toISOString() });
  if (status === 'open' && !text && !n.points.length) state.notes.splice(state.notes.indexOf(n), 1);
  $('note-delete').hidden = !noteOn(t.on, t.key);
  save();
  state.onNotesChanged?.();
  renderNotes();
}

function deleteNote() {
  const t = state.noteTarget;
  const n = t && noteOn(t.on, t.key);
  if (!n) return;
  state.notes.splice(state.notes.indexOf(n), 1);
  $('note-editor').hidden = true;
  state.noteTarget = null;
  save();
  state.onNotesChanged?.();
  renderNotes();
}

/// A point's coordinates as a note lists them.
export function pointWords(p) {
  return p.map((v) => v.toFixed(3)).join(', ');
}

/// The Notes section: every note, in the order written; a point note or measurement flies the
/// camera to its first point on a click.
export function renderNotes() {
  const list = state.notes;
  $('note-count').textContent = `(${list.length})`;
  $('notes').replaceChildren(...(list.length ? list : [null]).map((n) => {
    const li = document.createElement('li');
    if (!n) {
      li.className = 'hint';
      li.textContent = state.readOnly ? 'The sender wrote no notes.' : 'No notes yet.';
      return li;
    }
    const k = list.indexOf(n) + 1;
    const head = Object.assign(document.createElement('strong'), { textContent: `✎${k} ${STATUS_WORDS[n.status] ?? n.status}: ` });
    const about = document.createTextNode(aboutNow(n));
    li.append(head, about);
    if (n.text) li.append(Object.assign(document.createElement('div'), { className: 'note-text', textContent: n.text }));
    if (n.points.length) {
      li.append(Object.assign(document.createElement('div'), {
        className: 'hint',
        textContent: n.points.map((p, i) => `${n.points.length > 1 ? `${'AB'[i]}: ` : ''}${pointWords(p)}`).join(' · '),
      }));
    }
    li.dataset.on = n.on;
    return li;
  }));
  state.onNotesRendered?.();
}

/// The notes not on a finding's row (on members, points, measurements, findings not in this
/// result): the findings CSV's own rows.
export function otherNotes() {
  // A finding's note whose finding is not in this result has no row: it is its own.
  return state.notes.filter((n) => numberOf(n) === null || numberOf(n) === 0);
}

export function bindNotes() {
  state.notes = [];
  $('note-status').replaceChildren(...STATUSES.map(([value, text]) => Object.assign(document.createElement('option'), { value, textContent: text })));
  $('note-status').onchange = fromEditor;
  $('note-text').oninput = fromEditor;
  $('note-delete').onclick = deleteNote;
  renderNotes();
}
