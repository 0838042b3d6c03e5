// The results panel: hull surfaces, webframe and stringer tables with their deviations from the
// drawing values, timings, the legend, and the downloads (CSV, report.json, labels).

import { $, state, store, showError, showNotice } from './state.js';
import { renderLabels, requestRender } from './view.js';

/// The tolerance where none that can be meant is typed, m.
const DEFAULT_TOLERANCE_M = 0.01;

const DRAWN = [
  ['cad-webframe', 'webframe', 'Webframe spacing'], ['cad-stringers', 'stringers', 'Stringer spacings'],
  ['cad-stiffener', 'stiffener', 'Stiffener spacing'], ['cad-tolerance', 'tolerance', 'Tolerance'],
];

/// The drawing values as typed, read as people write them (a decimal comma, a unit, millimetres
/// without one) by the page module: {webframe, stringers, stiffener: [m], tolerance: m, read:
/// [{name, said} | {name, error}]}. An input that cannot be meant is marked and compares nothing.
export function drawingValues() {
  const out = { read: [] };
  for (const [id, kind, name] of DRAWN) {
    const input = $(id);
    let values = [];
    try {
      const r = JSON.parse(state.page.read_drawing_value(kind, input.value));
      if (r) {
        values = r.values_m;
        out.read.push({ name, said: r.said });
      }
      input.classList.remove('invalid');
    } catch (e) {
      input.classList.add('invalid');
      out.read.push({ name, error: e.message || String(e) });
    }
    out[kind] = values;
  }
  out.tolerance = out.tolerance[0] ?? DEFAULT_TOLERANCE_M;
  return out;
}

/// Where the drawing's list of spacings and the members found differ in number: which member the
/// drawing has and the scan does not, or the other way round, by its place from the datum.
function countNote(kind, r, list) {
  const found = kind === 'webframe' ? r.webframes : r.stringer_decks;
  if (list.length <= 1 || list.length === found.length - 1 || !found.length) return null;
  const name = kind === 'webframe' ? 'webframe' : 'stringer deck';
  const member = (id) => (r.members ?? []).find((m) => m.id === id);
  let pos;
  let ends = [undefined, undefined];
  let where;
  if (kind === 'webframe') {
    const datum = found.every((w) => w.x_from_aft_m != null);
    pos = found.map((w) => (datum ? w.x_from_aft_m : w.x));
    const fore = member('fore_bulkhead')?.x_from_aft_m;
    if (datum && fore != null) ends = [0, fore];
    where = (p) => (datum ? `${p.toFixed(2)} m from the aft bulkhead` : `at x ${p.toFixed(2)} m`);
  } else {
    // Listed top first: increasing downward.
    const datum = found.every((d) => d.z_from_bottom_m != null);
    pos = found.map((d) => -(datum ? d.z_from_bottom_m : d.z));
    const deck = member('deck')?.z_from_bottom_m;
    if (datum && deck != null) ends = [-deck, 0];
    where = (p) => (datum ? `${(-p).toFixed(2)} m above the bottom` : `at z ${(-p).toFixed(2)} m`);
  }
  // Each way the drawing lays on the members, where the scan cannot tell which.
  const ways = JSON.parse(state.page.drawing_count_mismatch(new Float64Array(pos), new Float64Array(list), ends[0], ends[1]));
  const said = ways.map((m) => [...m.not_found.map((p) => `a ${name} the drawing places ${where(p)} was not found`),
    ...m.not_drawn.map((i) => `${name} ${i + 1} (${where(pos[i])}) is not on the drawing`)].join('; '));
  return `The drawing gives ${list.length} ${name} spacings, the scan ${found.length - 1}${said.length ? `: ${said.join(', or ')}` : ''}. `
    + 'They are not compared until the counts agree.';
}

/// Every webframe and stringer deck of the report with its spacing to the one before, the drawing
/// value and the deviation from it (null where there is none), and whether that is out of
/// tolerance: the one place the tables, the CSV and the view's labels take them from. One value
/// applies to every spacing, a list gives one per spacing (none where its count differs).
function spacingRows(report) {
  const drawn = drawingValues();
  const tolerance = drawn.tolerance;
  const cadValue = (list, n, i) => (list.length === 1 ? list[0] : list.length === n ? list[i] : null);
  // Where each stands from the structure: a webframe from the aft bulkhead, a stringer deck
  // above the bottom (the tank frame's own coordinate where that plate was not found).
  const DATUM = { x: 'x_from_aft_m', z: 'z_from_bottom_m' };
  const rows = (kind, items, key, spacings, cad) => items.map((it, i) => {
    const spacing = i ? spacings[i - 1] : null;
    const drawing = i ? cadValue(cad, spacings.length, i - 1) : null;
    const deviation = spacing != null && drawing != null ? spacing - drawing : null;
    return { kind, index: i, position: it[key], fromDatum: it[DATUM[key]] ?? null, spacing, drawing, deviation, out: deviation != null && Math.abs(deviation) > tolerance, inliers: it.inliers, confidence: it.confidence };
  });
  return {
    webframe: rows('webframe', report.webframes, 'x', report.webframe_spacings, drawn.webframe),
    stringer: rows('stringer', report.stringer_decks, 'z', report.stringer_spacings, drawn.stringers),
    notes: [countNote('webframe', report, drawn.webframe), countNote('stringer', report, drawn.stringers)].filter(Boolean),
    read: drawn.read,
    tolerance,
  };
}

/// The spacings against the drawing, a line per kind ({text, bad}), for the survey's summary.
export function spacingSummary(report) {
  const rows = spacingRows(report);
  const line = (kind, name) => {
    const compared = rows[kind].filter((x) => x.deviation != null);
    const found = Math.max(0, rows[kind].length - 1);
    if (!compared.length) return { text: `${name} spacings: ${found} found, not compared (no drawing value that applies).` };
    const out = compared.filter((x) => x.out).length;
    return { text: `${name} spacings: ${compared.length - out} of ${compared.length} within ±${rows.tolerance.toFixed(3)} m of the drawing${out ? `, ${out} beyond` : ''}.`, bad: out > 0 };
  };
  return [line('webframe', 'Webframe'), line('stringer', 'Stringer deck'), ...rows.notes.map((text) => ({ text, bad: true }))];
}

/// What was read of the drawing values, what cannot be meant, and counts that differ.
function renderDrawingRead(rows) {
  const lines = [
    ...rows.read.map((r) => (r.error ? { text: `${r.name}: ${r.error}`, bad: true } : { text: `${r.name}: ${r.said}` })),
    ...rows.notes.map((text) => ({ text, bad: true })),
  ];
  $('cad-read').replaceChildren(...lines.map((l) => Object.assign(document.createElement('li'), { textContent: l.text, className: l.bad ? 'bad' : '' })));
}

export function renderPanel() {
  if (!state.result) return;
  const r = state.result.report;
  const found = Object.values(r.hull).filter(Boolean).length;
  $('hull-count').textContent = `${found}/${state.hull.length}`;
  fillRows($('hull-table'), state.hull.map(({ key, name }) => {
    const s = r.hull[key];
    const covered = r.coverage[key]?.covered_fraction;
    return s ? [name, 'found', covered == null ? '—' : `${(covered * 100).toFixed(0)} %`, confidenceCell(s.confidence)]
      : [name, { text: 'not found', cls: 'missing' }, '—', ''];
  }));
  $('warnings').replaceChildren(...r.warnings.map((w) => Object.assign(document.createElement('li'), { textContent: w })));
  $('doubts').replaceChildren(...doubts(r).map((d) => Object.assign(document.createElement('li'), { textContent: d })));
  $('reading-note').textContent = readingNote(r.input);
  $('side-note').textContent = `Segmented as a ${r.input.side} tank. The side decides which long wall is the outer side shell and where the hopper is, and so which end is fore: a wrong side swaps fore and aft, and the two sides.`;

  const rows = spacingRows(r);
  renderDrawingRead(rows);
  const frames = { webframe: r.webframes.map((w) => w.frame_number), stringer: [] };
  const tableRow = (row) => [
    frames[row.kind][row.index] ? `${row.index + 1} · ${frames[row.kind][row.index]}` : String(row.index + 1),
    (row.fromDatum ?? row.position).toFixed(3),
    row.index ? `${state.spacingSymbols[row.kind]}${row.index} ${row.spacing.toFixed(3)}` : '',
    row.deviation == null ? '' : { text: signed(row.deviation), cls: row.out ? 'out' : 'ok' },
    confidenceCell(row.confidence),
  ];
  $('webframe-count').textContent = `(${r.webframes.length})`;
  fillRows($('webframe-table'), rows.webframe.map(tableRow));
  $('stringer-count').textContent = `(${r.stringer_decks.length})`;
  fillRows($('stringer-table'), rows.stringer.map(tableRow));

  renderAppendix(r);
  const timings = state.stages.filter(({ key }) => key in r.timings_ms).map(({ key }) => [key, `${(r.timings_ms[key] / 1000).toFixed(2)} s`]);
  // A shared result's run was the sender's: only its stages' times are known.
  if (state.result.elapsed) timings.push(['total (in the page)', `${(state.result.elapsed / 1000).toFixed(2)} s`]);
  if (state.result.memoryBytes) timings.push(['compute memory', `${(state.result.memoryBytes / 2 ** 20).toFixed(0)} MiB`]);
  fillRows($('timing-table'), timings);
  for (const id of ['copy-csv', 'save-report', 'save-labels', 'save-laz', 'share']) $(id).disabled = false;
  // The view's dimension labels take the same colours as the deviation cells (label i is spacing
  // i, i.e. row i + 1); the stiffeners' are the members panel's.
  for (const l of state.dimensions) if (rows[l.kind]) l.out = rows[l.kind][l.index + 1]?.out ?? false;
  renderLabels();
}

/// The appendix: every plane found (hull surfaces, webframes, stringer decks), its equation in
/// input coordinates and its RANSAC inliers.
function renderAppendix(r) {
  // 0.0000, never -0.0000.
  const coefficient = (v) => (Math.abs(v) < 5e-5 ? 0 : v).toFixed(4);
  const plane = (name, s) => [name, s.plane.map(coefficient).join(', '), s.inliers.toLocaleString('en')];
  fillRows($('plane-table'), [
    ...state.hull.filter(({ key }) => r.hull[key]).map(({ key, name }) => plane(name, r.hull[key])),
    ...r.webframes.map((w, i) => plane(`webframe ${i + 1}${w.frame_number ? ` (${w.frame_number})` : ''}`, w)),
    ...r.stringer_decks.map((d, i) => plane(`stringer deck ${i + 1}`, d)),
  ]);
}

/// A deviation, m, to the millimetre with its sign: one that rounds to zero is 0.000, not
/// "-0.000".
export function signed(v, digits = 3) {
  const text = Math.abs(v).toFixed(digits);
  return Number(text) === 0 ? text : `${v > 0 ? '+' : '-'}${text}`;
}

/// Below this a member is not to be relied on without looking (report.json's `confidence`).
const RELIABLE = 0.5;

/// A member's confidence as a cell: its value, "doubtful" below 0.5, its doubts on hover.
export function confidenceCell(c) {
  if (!c) return '';
  const doubtful = c.value < RELIABLE;
  return { text: `${c.value.toFixed(2)}${doubtful ? ' doubtful' : ''}`, cls: doubtful ? 'out' : '', title: c.doubts.join('; ') };
}

/// Every member with a doubt (the doubtful ones first), then what was considered and not
/// confirmed, as lines of the panel.
function doubts(r) {
  const names = Object.fromEntries(state.hull.map(({ key, name }) => [key, name]));
  const members = [
    ...state.hull.filter(({ key }) => r.hull[key]).map(({ key }) => [names[key], r.hull[key].confidence]),
    ...r.webframes.map((w, i) => [`webframe ${i + 1}`, w.confidence]),
    ...r.stringer_decks.map((d, i) => [`stringer deck ${i + 1}`, d.confidence]),
  ].filter(([, c]) => c && c.doubts.length);
  members.sort((a, b) => a[1].value - b[1].value);
  const lines = members.map(([name, c]) => `${c.value < RELIABLE ? 'Doubtful: ' : ''}${name} (confidence ${c.value.toFixed(2)}): ${c.doubts.join('; ')}`);
  for (const u of r.unconfirmed ?? []) {
    const at = u.x_from_aft_m != null ? `${u.x_from_aft_m.toFixed(2)} m from the aft bulkhead`
      : u.z_from_bottom_m != null ? `${u.z_from_bottom_m.toFixed(2)} m above the bottom`
        : u.x != null ? `x ${u.x.toFixed(2)} m` : `z ${u.z.toFixed(2)} m`;
    lines.push(`Not confirmed: a ${u.kind.replace('_', ' ')} at ${at}: ${u.why}`);
  }
  return lines;
}

/// A table's body from rows of cells: text, or {text, cls, title}.
export function fillRows(table, rows) {
  table.tBodies[0].replaceChildren(...rows.map((cells) => {
    const tr = document.createElement('tr');
    for (const c of cells) {
      const td = document.createElement('td');
      if (typeof c === 'object' && c) {
        td.textContent = c.text;
        td.className = c.cls;
        if (c.title) td.title = c.title;
      } else td.textContent = c;
      tr.append(td);
    }
    return tr;
  }));
}

export function renderLegend() {
  const counts = state.result ? state.result.counts : new Array(state.classes.length).fill(0);
  $('legend').replaceChildren(...state.classes.map((c) => {
    const li = document.createElement('li');
    const b = document.createElement('button');
    b.type = 'button';
    b.dataset.slot = c.slot;
    b.dataset.colour = c.colour;
    const hidden = (state.hiddenMask >> c.slot) & 1;
    b.setAttribute('aria-pressed', hidden ? 'false' : 'true');
    b.title = hidden ? `Show ${c.name}` : `Hide ${c.name}`;
    b.innerHTML = '<span class="swatch"></span><span class="name"></span><span class="count"></span>';
    b.querySelector('.swatch').style.background = c.colour;
    b.querySelector('.name').textContent = c.name;
    b.querySelector('.count').textContent = counts[c.slot].toLocaleString('en');
    b.onclick = () => {
      state.hiddenMask ^= 1 << c.slot;
      state.viewer.set_hidden_mask(state.hiddenMask);
      renderLegend();
      requestRender();
    };
    li.append(b);
    return li;
  }));
}

function csv() {
  const r = state.result.report;
  const rows = [['kind', 'index', 'position_m', 'from_datum_m', 'spacing_m', 'cad_m', 'deviation_m', 'inliers', 'confidence', 'doubts']];
  const kinds = { webframe: 'webframe', stringer: 'stringer_deck' };
  const spacings = spacingRows(r);
  for (const kind of ['webframe', 'stringer']) {
    for (const row of spacings[kind]) {
      rows.push([kinds[kind], row.index + 1, row.position.toFixed(4), row.fromDatum == null ? '' : row.fromDatum.toFixed(4), row.spacing == null ? '' : row.spacing.toFixed(4),
        row.drawing == null ? '' : row.drawing, row.deviation == null ? '' : row.deviation.toFixed(4), row.inliers,
        ...confidenceCsv(row.confidence)]);
    }
  }
  for (const [k, s] of Object.entries(r.hull)) rows.push(['hull', k, '', '', '', '', '', s ? s.inliers : 'not found', ...confidenceCsv(s?.confidence)]);
  return csvText(rows);
}

/// A member's confidence and its doubts, as two CSV cells.
function confidenceCsv(c) {
  return c ? [c.value, c.doubts.join('; ')] : ['', ''];
}

/// Rows of cells as CSV text, every cell quoted (see csvCell).
export function csvText(rows) {
  return rows.map((row) => row.map(csvCell).join(',')).join('\n') + '\n';
}

/// One CSV cell, quoted; text that a spreadsheet would run as a formula (=, +, -, @, or a tab or
/// carriage return first) starts with an apostrophe instead. A report's keys may come from someone
/// else's bundle.
function csvCell(value) {
  let text = String(value);
  const number = text.trim() !== '' && Number.isFinite(Number(text));
  if (!number && /^[=+\-@\t\r]/.test(text)) text = `'${text}`;
  return `"${text.replaceAll('"', '""')}"`;
}

export function download(name, blob) {
  const a = document.createElement('a');
  a.href = URL.createObjectURL(blob);
  a.download = name;
  document.body.append(a);
  a.click();
  a.remove();
  setTimeout(() => URL.revokeObjectURL(a.href), 10_000);
}

export function baseName() {
  return (state.result.name || 'scan').replace(/\.[^.]+$/, '').replace(/[^\w.-]+/g, '_');
}

const DRAWING = ['cad-webframe', 'cad-stringers', 'cad-stiffener'];

/// The drawing values a new result starts with: the demo's are the generator's exact truth (and
/// say so); a user's scan starts with none, unless it is the same scan run again with values the
/// user typed. Values the user did not type are never shared.
export function drawingValuesFor(result, previous) {
  const typed = drawingValuesTyped();
  if (result.truth) {
    const { webframe_spacings: w, stringer_spacings: st } = result.truth;
    $('cad-webframe').value = w.length ? w[0].toFixed(2) : '';
    $('cad-stringers').value = st.map((v) => v.toFixed(2)).join(', ');
    $('cad-stiffener').value = result.truth.layout?.stiffener_spacing_m?.toFixed(2) ?? '';
    for (const id of DRAWING) state.drawingSource[id] = 'truth';
    $('cad-note').textContent = 'Demo tank: the drawing values are the generator’s exact truth.';
  } else if (!(typed && previous && previous.name === result.name)) {
    for (const id of DRAWING) {
      $(id).value = '';
      delete state.drawingSource[id];
    }
    $('cad-note').textContent = '';
  }
}

/// Whether the drawing values shown are the user's own, typed.
export function drawingValuesTyped() {
  return DRAWING.some((id) => state.drawingSource[id] === 'user');
}

/// The drawing values the user typed (the bundle's), empty for any they did not.
export function typedDrawingValues() {
  const typed = (id) => (state.drawingSource[id] === 'user' ? $(id).value : '');
  return { webframe_spacing_m: typed('cad-webframe'), stringer_spacings_m: typed('cad-stringers'), stiffener_spacing_m: typed('cad-stiffener'), tolerance_m: $('cad-tolerance').value };
}

/// The drawing values' inputs (the tolerance remembered) and the downloads.
export function bindPanel() {
  const tolerance = $('cad-tolerance');
  tolerance.value = store.get('cad-tolerance', tolerance.value);
  tolerance.oninput = () => {
    store.set('cad-tolerance', tolerance.value);
    renderPanel();
  };
  for (const id of DRAWING) {
    $(id).oninput = () => {
      state.drawingSource[id] = 'user';
      $('cad-note').textContent = '';
      renderPanel();
    };
  }
  $('copy-csv').onclick = async () => {
    try {
      await navigator.clipboard.writeText(csv());
      showNotice('The tables were copied as CSV.');
    } catch {
      download(`${baseName()}-spacings.csv`, new Blob([csv()], { type: 'text/csv' }));
      showNotice('The clipboard is not available here: the CSV was downloaded instead.');
    }
  };
  $('save-report').onclick = () => {
    download(`${baseName()}-report.json`, new Blob([JSON.stringify(state.result.report, null, 2) + '\n'], { type: 'application/json' }));
  };
  const saveLabels = (ext, write) => () => {
    try {
      download(`${baseName()}-labels.${ext}`, new Blob([write()], { type: 'application/octet-stream' }));
    } catch (e) {
      showError(`cannot write the labels ${ext.toUpperCase()}: ${e.message || e}`);
    }
  };
  $('save-labels').onclick = saveLabels('ply', () => state.viewer.labels_ply());
  $('save-laz').onclick = saveLabels('laz', () => state.viewer.labels_laz());
}

/// How the scan was read: which axis was up, its unit and levelling (the report's `input`).
function readingNote({ up = 'z', units = 'm', levelled_deg: tilt = 0 }) {
  const names = { m: 'metres', ft: 'feet', mm: 'millimetres', in: 'inches', cm: 'centimetres' };
  const axis = up.startsWith('-') ? `−${up.slice(1)}` : `+${up}`;
  const unit = units === 'm' ? 'in metres' : `in ${names[units] || units}, converted to metres`;
  const level = tilt > 0 ? `, levelled by ${tilt.toFixed(1)}°` : '';
  return `Read with its ${axis} axis up, ${unit}${level}. Up and Units in the toolbar set them where the scan says otherwise.`;
}
