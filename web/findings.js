// The inspection findings: deformations graded against the permissible distortion limits (editable,
// remembered, carried by bundles), coverage and its holes, scan-quality warnings; clicking one
// flies the camera to it and marks it; the findings CSV. The viewer's report is regraded whenever
// the limits change, so the table, report.json, the CSV and a bundle agree.

import { $, state, store } from './state.js';
import { isolate, requestRender, showMember } from './view.js';
import { baseName, csvText, download, fillRows, renderPanel } from './panel.js';
import { editNote, keyOf, noteOn, otherNotes, statusCell } from './notes.js';
import { renderSurvey } from './survey.js';

export function loadLimits(page) {
  state.limits = JSON.parse(page.limit_table());
}

const mm = (m) => (m * 1000).toFixed(0);
const signedMm = (m) => `${m >= 0 ? '+' : '−'}${Math.abs(m * 1000).toFixed(0)}`;

/// The limit input's value for each limit key, m: the default where the input is not a positive
/// number (the input shows it is not, and the note says which value grades).
function limits() {
  const bad = [];
  const values = Object.fromEntries(state.limits.map((l) => {
    const input = $(`limit-${l.key}`);
    const v = Number(input.value);
    const ok = input.value.trim() !== '' && Number.isFinite(v) && v > 0;
    input.classList.toggle('invalid', !ok);
    if (!ok) bad.push(`${l.name}: not a positive number of mm, ${mm(l.limit_m)} mm is used`);
    return [l.key, ok ? v / 1000 : l.limit_m];
  }));
  $('limit-error').textContent = bad.join('; ');
  return values;
}

/// Grades the report's deformations against the limits as typed: the viewer grades its report by
/// the pipeline's own rule (a cut-off deformation, which may be deeper, never "within"), in its
/// order (beyond the limit first, then the deepest).
function regrade() {
  state.viewer.regrade(JSON.stringify(limits()));
}

/// The limits as typed (mm, text), for a bundle.
export function typedLimits() {
  return Object.fromEntries(state.limits.map((l) => [l.key, $(`limit-${l.key}`).value]));
}

/// A bundle's limits: shown, read-only.
export function showSenderLimits(sent) {
  for (const l of state.limits) {
    const input = $(`limit-${l.key}`);
    input.value = sent && sent[l.key] ? sent[l.key] : mm(l.limit_m);
    input.readOnly = true;
  }
  $('limit-note').textContent = 'Limits as the sender graded the findings.';
}

function surfaceName(key) {
  return state.classes.find((c) => c.key === key)?.name ?? key;
}

/// Every hole of every surface, largest first, with its surface.
function holes(report) {
  return Object.entries(report.coverage)
    .flatMap(([surface, c]) => c.holes.map((h) => ({ ...h, surface })))
    .sort((a, b) => b.area_m2 - a.area_m2);
}

/// A findings table: each row whose finding has a place (`focusOf`) flies the camera to it on a
/// click or Enter.
export function fill(table, items, cells, focusOf) {
  fillRows(table, items.map(cells));
  [...table.tBodies[0].rows].forEach((tr, i) => {
    const target = focusOf(items[i], i);
    if (!target) return;
    tr.dataset.focus = '';
    if (target.note) Object.assign(tr.dataset, { noteOn: target.note.on, noteKey: target.note.key });
    tr.tabIndex = 0;
    tr.title = 'Show it in the view';
    tr.setAttribute('aria-selected', 'false');
    const go = () => focus(tr, target);
    tr.onclick = go;
    tr.onkeydown = (e) => {
      if (e.key === 'Enter' || e.key === ' ') {
        e.preventDefault();
        go();
      }
    };
  });
}

/// Flies the camera to a finding ({surface, instance, centre, radius_m}) and marks it, every
/// point shown again unless the finding is on the member shown alone (`member`); or (`whole`: a
/// member's id) shows that member alone, all of it in view. `then` runs after.
function focus(row, t) {
  let ok;
  if (t.whole) ok = showMember(t.whole);
  else {
    const alone = state.viewer.isolated();
    if (alone && alone !== t.member) isolate('');
    // The members panel's detail is of the member clicked there; a finding elsewhere ends it.
    if (state.member && state.member !== t.member) {
      state.member = null;
      $('member-detail').hidden = true;
    }
    ok = state.viewer.focus(t.surface, t.instance || 0, t.centre[0], t.centre[1], t.centre[2], t.radius_m);
  }
  t.then?.();
  for (const r of document.querySelectorAll('.findings tr[aria-selected="true"]')) r.setAttribute('aria-selected', 'false');
  if (ok) row.setAttribute('aria-selected', 'true');
  if (t.note) editNote(t.note, t.noteAnchor ?? row.closest('table'));
  requestRender();
}

export function renderFindings() {
  if (!state.result) return;
  regrade();
  const r = state.result.report;
  const rule = state.detectionRule;
  const defs = r.deformations;
  const beyond = defs.filter((d) => d.exceeds_limit).length;
  const unverified = defs.filter((d) => d.verifiable === false).length;
  $('deformation-count').textContent = `(${defs.length}${beyond ? `, ${beyond} beyond the limit` : ''}`
    + `${unverified ? `, ${unverified} cannot be verified` : ''})`;
  const grade = (d) => (d.exceeds_limit ? 'out' : d.verifiable === false ? 'doubt' : 'ok');
  // Grouped by member, the members in the order of their worst finding; numbered as graded.
  const groups = groupByMember(r, defs);
  fill($('deformation-table'), groups.flatMap((g) => g.items), ({ d, i }) => [
    String(i + 1),
    { text: withFrame(d), cls: 'where' },
    fromDatum(d),
    { text: signedMm(d.depth_m), cls: grade(d) },
    d.depth_uncertainty_m ? mm(d.depth_uncertainty_m) : '—',
    d.area_m2.toFixed(2),
    { text: `${mm(d.limit_m)}${d.exceeds_limit ? ' exceeded' : d.verifiable === false ? ' cannot be verified' : ''}`, cls: grade(d) },
    statusCell('deformation', keyOf(d)),
  ], ({ d, i }) => ({
    surface: d.surface, instance: d.instance, member: d.member, centre: d.centre, radius_m: 0.5 * Math.max(...d.extent_m) + 0.15,
    note: { on: 'deformation', key: keyOf(d), about: withFrame(d) },
  }));
  groupHeaders($('deformation-table'), groups, (g) => {
    const out = g.items.filter(({ d }) => d.exceeds_limit).length;
    return `${g.name}: ${g.items.length} deformation${g.items.length > 1 ? 's' : ''}${out ? `, ${out} beyond the limit` : ''}`;
  });
  $('deformation-note').textContent = (defs.length
    ? 'Depth: + into the tank (webframes: towards the bow, stringer decks: up). '
    : 'No deformation found on any plate. ')
    + `A deformation is where a plate deviates from its undeformed shape beyond its detection threshold (${rule.detection_sigmas}σ of the scan’s noise on that plate, at least ${mm(rule.min_detection_m)} mm) and its depth clears the 95 % level of detection there. `
    + '± is the depth’s 95 % uncertainty; “exceeded” holds with it, “cannot be verified” where the limit lies within it.';

  const all = holes(r);
  $('hole-count').textContent = `(${all.length} holes)`;
  fill($('coverage-table'), state.hull.filter((h) => r.coverage[h.key]), (h) => {
    const c = r.coverage[h.key];
    return [h.name, `${(c.covered_fraction * 100).toFixed(0)} %`, String(c.holes.length), c.holes.length ? c.holes[0].area_m2.toFixed(1) : '—'];
  }, (h) => {
    const biggest = r.coverage[h.key].holes[0];
    return biggest ? { surface: h.key, centre: biggest.centre, radius_m: Math.sqrt(biggest.area_m2 / Math.PI) } : null;
  });
  const shown = all.slice(0, HOLES_LISTED);
  $('hole-note').textContent = all.length > shown.length
    ? `The ${shown.length} largest of ${all.length} holes; the findings CSV lists every one.`
    : '';
  fill($('hole-table'), shown, (h, i) => [String(i + 1), { text: withFrame(h), cls: 'where' }, fromDatum(h), h.area_m2.toFixed(1), statusCell('hole', keyOf(h))],
    (h, i) => ({
      surface: h.surface, member: h.member, centre: h.centre, radius_m: Math.sqrt(h.area_m2 / Math.PI),
      note: { on: 'hole', key: keyOf(h), about: `${withFrame(h)}, ${h.area_m2.toFixed(1)} m²` },
    }));
  renderLimitsRead();
  const q = r.scan_quality;
  $('quality-count').textContent = `(${q.length})`;
  $('quality-list').replaceChildren(...(q.length ? q : [null]).map((w) => {
    const li = document.createElement('li');
    li.textContent = w
      ? `${w.location}: the plate is scanned as two layers ${mm(w.separation_m)} mm apart over ${w.area_m2.toFixed(1)} m² (registration drift?); no deformation is read there.`
      : 'No double surfaces: the scan’s registration holds.';
    li.className = w ? '' : 'hint';
    return li;
  }));
  $('save-findings').disabled = false;
}

/// The status cells of the deformation and hole rows, after a note changed.
function refreshStatuses() {
  for (const tr of document.querySelectorAll('#deformation-table tr[data-note-key], #hole-table tr[data-note-key]')) {
    const c = statusCell(tr.dataset.noteOn, tr.dataset.noteKey);
    const td = tr.cells[tr.cells.length - 1];
    Object.assign(td, { textContent: c.text, className: c.cls, title: c.title });
  }
}

/// The limits that grade the findings, as text (they print, and a shared result shows them
/// without their inputs).
function renderLimitsRead() {
  const applied = limits();
  $('limits-read').replaceChildren(Object.assign(document.createElement('li'), {
    textContent: `Permissible distortion applied: ${state.limits.map((l) => `${l.name} ${mm(applied[l.key])} mm`).join(', ')}.`,
  }));
}

/// Findings by the member they are on ({id, name, items: [{d, i}]}, `i` the finding's index in
/// `list`), in the order of each member's first finding in it.
function groupByMember(r, list) {
  const names = Object.fromEntries((r.members ?? []).map((m) => [m.id, m.name]));
  const groups = new Map();
  list.forEach((d, i) => {
    const id = d.member ?? (d.instance ? `${d.surface}:${d.instance}` : d.surface);
    if (!groups.has(id)) groups.set(id, { id, name: names[id] ?? surfaceName(d.surface), items: [] });
    groups.get(id).items.push({ d, i });
  });
  return [...groups.values()];
}

/// A header row before each group's first row of a table `fill` filled with the groups' items.
function groupHeaders(table, groups, text) {
  const rows = [...table.tBodies[0].rows];
  let at = 0;
  for (const g of groups) {
    const tr = document.createElement('tr');
    tr.className = 'group';
    const th = document.createElement('th');
    th.colSpan = table.tHead.rows[0].cells.length;
    th.scope = 'rowgroup';
    th.textContent = text(g);
    tr.append(th);
    table.tBodies[0].insertBefore(tr, rows[at]);
    at += g.items.length;
  }
}

/// A finding's place in words, with its frame where the drawing's numbering is given.
function withFrame(f) {
  return f.frame_number ? `${f.location} (${f.frame_number})` : f.location;
}

/// Where a finding lies from the structure: "12.35 · 1.20 · 5.40" (— where a datum plate was not
/// found; report.json's warnings say which).
export function fromDatum(f) {
  return [f.x_from_aft_m, f.y_from_inner_m, f.z_from_bottom_m].map((v) => (v == null ? '—' : v.toFixed(2))).join(' · ');
}

/// Holes listed by name (the coverage table counts them all; the CSV has every one).
const HOLES_LISTED = 12;

function findingsCsv() {
  const r = state.result.report;
  const rows = [['kind', 'surface', 'instance', 'location', 'depth_mm', 'area_m2', 'extent_m', 'limit_mm', 'exceeds_limit',
    'separation_mm', 'depth_uncertainty_mm', 'level_of_detection_mm', 'verifiable', 'member', 'covered_percent', 'x', 'y', 'z', 'tank_x_m', 'tank_y_m', 'tank_z_m',
    'x_from_aft_m', 'y_from_inner_m', 'z_from_bottom_m', 'status', 'note']];
  const noted = (on, f) => {
    const n = noteOn(on, keyOf(f));
    return n ? [n.status, n.text] : ['', ''];
  };
  const datum = (f) => [f.x_from_aft_m, f.y_from_inner_m, f.z_from_bottom_m].map((v) => (v == null ? '' : v.toFixed(3)));
  const at = (f) => [...f.centre.map((v) => v.toFixed(3)), f.tank_position.x_m.toFixed(3), f.tank_position.y_m.toFixed(3), f.tank_position.z_m.toFixed(3), ...datum(f)];
  for (const d of r.deformations) {
    rows.push(['deformation', d.surface, d.instance ?? '', d.location, (d.depth_m * 1000).toFixed(1), d.area_m2.toFixed(3),
      d.extent_m.map((v) => v.toFixed(2)).join(' x '), (d.limit_m * 1000).toFixed(1), d.exceeds_limit, '',
      ...[d.depth_uncertainty_m, d.level_of_detection_m].map((v) => (v ? (v * 1000).toFixed(1) : '')), d.verifiable ?? '', d.member ?? '',
      '', ...at(d), ...noted('deformation', d)]);
  }
  for (const [surface, c] of Object.entries(r.coverage)) {
    rows.push(['coverage', surface, '', surfaceName(surface), '', '', '', '', '', '', '', '', '', '', (c.covered_fraction * 100).toFixed(1), '', '', '', '', '', '', '', '', '', '', '']);
  }
  for (const h of holes(r)) {
    rows.push(['hole', h.surface, '', h.location, '', h.area_m2.toFixed(2), '', '', '', '', '', '', '', h.member ?? '', '', ...at(h), ...noted('hole', h)]);
  }
  for (const w of r.scan_quality) {
    rows.push([w.kind, w.surface, w.instance ?? '', w.location, '', w.area_m2.toFixed(2), '', '', '', (w.separation_m * 1000).toFixed(1), '', '', '', '', '', ...at(w), '', '']);
  }
  // Notes on members, at points, and measurements (between points A and B: the distance in
  // depth's place is not a depth; it is in the note's words).
  for (const n of otherNotes()) {
    const p = n.points[0];
    rows.push([`note_${n.on}`, '', '', n.about, '', '', '', '', '', '', '', '', '', n.on === 'member' ? n.key : '', '',
      ...(p ? p.map((v) => v.toFixed(3)) : ['', '', '']), '', '', '', '', '', '', n.status, n.text]);
  }
  return csvText(rows);
}

/// The limits' inputs (remembered between visits) and the deviation legend's scale.
export function bindFindings() {
  state.onNotesChanged = () => {
    refreshStatuses();
    renderSurvey();
  };
  // The drawing's frame numbering names the result's webframes and places its findings.
  const frames = $('cad-frames');
  frames.value = store.get('cad-frames', '');
  frames.oninput = () => {
    store.set('cad-frames', frames.value);
    applyFrames();
    renderPanel();
    renderFindings();
  };
  $('limit-inputs').replaceChildren(...state.limits.map((l) => {
    const label = document.createElement('label');
    label.textContent = l.name;
    const input = document.createElement('input');
    input.id = `limit-${l.key}`;
    input.inputMode = 'decimal';
    input.value = store.get(`limit.${l.key}`, mm(l.limit_m));
    input.oninput = () => {
      store.set(`limit.${l.key}`, input.value);
      renderFindings();
    };
    label.append(input);
    return label;
  }));
  $('save-findings').onclick = () => {
    download(`${baseName()}-findings.csv`, new Blob([findingsCsv()], { type: 'text/csv' }));
  };
  const scale = $('deviation-scale');
  scale.value = store.get('deviationScale', scale.value);
  scale.oninput = () => {
    store.set('deviationScale', scale.value);
    applyDeviationScale();
  };
  applyDeviationScale();
}

function applyDeviationScale() {
  const v = Number($('deviation-scale').value);
  const scale = Number.isFinite(v) && v > 0 ? v : 30;
  $('deviation-lo').textContent = `−${scale} mm`;
  $('deviation-hi').textContent = `+${scale} mm`;
  state.viewer.set_deviation_scale_mm(scale);
  requestRender();
}

/// The drawing's frame numbering onto the result shown; what cannot be meant is said beside it.
export function applyFrames() {
  if (!state.result || state.readOnly) return;
  const error = $('frames-error');
  try {
    state.viewer.number_frames($('cad-frames').value);
    error.hidden = true;
  } catch (e) {
    state.viewer.number_frames('');
    error.textContent = e.message;
    error.hidden = false;
  }
}

