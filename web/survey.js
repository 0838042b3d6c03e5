// The survey's header and summary, first in the panel: who surveyed which tank of which vessel
// with what, the tank's main dimensions from its hull planes, and what a class surveyor reads first
// (members found, spacings against the drawing, findings beyond their limit, what the close-up
// survey saw, what could not be verified). The header is what the share dialog holds (a bundle's:
// the sender's), remembered between visits where it names the ship and the inspector.

import { $, state, store } from './state.js';
import { spacingSummary } from './panel.js';
import { keyOf, noteOn } from './notes.js';

/// The header's fields: the share dialog's input, the bundle's `info` key, the label.
const FIELDS = [
  ['share-vessel', 'vessel', 'Vessel'], ['share-imo', 'imo', 'IMO number'], ['share-tank', 'tank', 'Tank'],
  ['share-date', 'date', 'Date'], ['share-inspector', 'inspector', 'Inspector'], ['share-class', 'class_society', 'Class society'],
  ['share-scanner', 'scanner', 'Scanner'],
];
/// Remembered between visits: the same ship and inspector survey tank after tank.
const REMEMBERED = ['share-vessel', 'share-imo', 'share-inspector', 'share-class', 'share-scanner'];

/// The header as typed (a bundle's, read-only: as the sender typed it), by `info` key.
export function surveyInfo() {
  return Object.fromEntries(FIELDS.map(([id, key]) => [key, $(id).value]));
}

const m = (v) => (v == null ? '—' : `${v.toFixed(2)} m`);

/// The tank's main dimensions from its hull planes as the datum measures them: length aft
/// bulkhead to fore bulkhead, breadth inner side to outer side shell, height bottom to deck.
function dimensions(r) {
  const at = (id, key) => (r.members ?? []).find((x) => x.id === id)?.[key] ?? null;
  return [at('fore_bulkhead', 'x_from_aft_m'), at('outer_side_shell', 'y_from_inner_m'), at('deck', 'z_from_bottom_m')];
}

export function renderSurvey() {
  if (!state.result) return;
  const r = state.result.report;
  const info = surveyInfo();
  const [length, breadth, height] = dimensions(r);
  const hull = Object.values(r.coverage);
  const covered = hull.length ? hull.reduce((s, c) => s + c.covered_fraction, 0) / hull.length : null;
  const rows = [
    ...FIELDS.map(([, key, label]) => [label, info[key] || '—']),
    ['Scan', `${state.result.name}: ${r.input.points_read.toLocaleString('en')} points${covered == null ? '' : `, hull plates ${(covered * 100).toFixed(0)} % covered on average`}`],
    ['Tank side', r.input.side],
    ['Tank (length × breadth × height)', `${m(length)} × ${m(breadth)} × ${m(height)}`],
    ['tankseg', r.tankseg_version],
  ];
  $('survey-header').replaceChildren(...rows.flatMap(([k, v]) => [
    Object.assign(document.createElement('dt'), { textContent: k }),
    Object.assign(document.createElement('dd'), { textContent: v }),
  ]));
  $('survey-summary').replaceChildren(...summary(r).map(({ text, bad }) => Object.assign(document.createElement('li'), { textContent: text, className: bad ? 'bad' : '' })));
}

/// What a surveyor reads first, a line each; `bad` where it needs their attention.
function summary(r) {
  const lines = [];
  const missing = state.hull.filter((h) => !r.hull[h.key]).map((h) => h.name.toLowerCase());
  lines.push({ text: `Hull surfaces: ${state.hull.length - missing.length} of ${state.hull.length} found${missing.length ? `; not found: ${missing.join(', ')}` : ''}.`, bad: missing.length > 0 });
  const plates = new Set((r.stiffeners ?? []).map((s) => s.plate)).size;
  lines.push({ text: `Members: ${r.webframes.length} webframes, ${r.stringer_decks.length} stringer decks, ${(r.stiffeners ?? []).length} stiffeners on ${plates} plates.` });
  for (const s of spacingSummary(r)) lines.push(s);
  // What the inspector has marked false is not counted, and said so.
  const marked = (d, status) => noteOn('deformation', keyOf(d))?.status === status;
  const defs = r.deformations.filter((d) => !marked(d, 'false'));
  const falses = r.deformations.length - defs.length;
  const beyond = defs.filter((d) => d.exceeds_limit).length;
  const unverified = defs.filter((d) => d.verifiable === false).length;
  const confirmed = defs.filter((d) => marked(d, 'confirmed')).length;
  const closeUp = defs.filter((d) => marked(d, 'needs_close_up')).length;
  const said = [confirmed ? `${confirmed} confirmed` : '', closeUp ? `${closeUp} to see close up` : '', falses ? `${falses} more marked false by the inspector, not counted` : ''].filter(Boolean);
  lines.push({ text: `Deformations: ${defs.length}${beyond ? `, ${beyond} beyond the permissible distortion` : ', none beyond the permissible distortion'}${unverified ? `, ${unverified} that cannot be verified against it` : ''}${said.length ? ` (${said.join('; ')})` : ''}.`, bad: beyond > 0 || unverified > 0 });
  const survey = r.close_up_survey;
  if (survey) {
    const kinds = survey.kinds.map((k) => `${k.name.toLowerCase()} ${k.seen} of ${k.of} (${k.covers})`);
    lines.push({ text: `Close-up survey, seen from ${(survey.seen_share * 100).toFixed(0)} %: ${kinds.join('; ')}.`, bad: survey.kinds.some((k) => k.covers !== 'all') });
  }
  for (const w of r.warnings.filter((w) => w.includes('cannot be verified'))) lines.push({ text: `Cannot be verified: ${w}`, bad: true });
  return lines;
}

/// The header's inputs: remembered, and the survey redrawn as they are typed, and as the drawing
/// values and the limits are (after the findings' own handlers have regraded: bound before).
export function bindSurvey() {
  const redraw = [...['cad-webframe', 'cad-stringers', 'cad-stiffener', 'cad-tolerance'].map($), ...document.querySelectorAll('#limit-inputs input')];
  for (const input of redraw) input.addEventListener('input', renderSurvey);
  for (const [id] of FIELDS) {
    const input = $(id);
    if (REMEMBERED.includes(id)) input.value = store.get(id, '');
    input.addEventListener('input', () => {
      if (REMEMBERED.includes(id) && !state.readOnly) store.set(id, input.value);
      renderSurvey();
    });
  }
}

/// A bundle's header, as the sender typed it, read-only.
export function showSenderInfo(info) {
  for (const [id, key] of FIELDS) {
    $(id).value = info?.[key] ?? '';
    $(id).readOnly = true;
  }
}
