// Every member of the tank (report.json's `members`) and the close-up survey's question: which of
// the web frame rings, deck and bottom transverses and transverse bulkheads the scan saw. The
// members table searches by name, id or frame; a click shows the member alone in the view, flies
// the camera to it and details its findings and coverage.

import { $, state } from './state.js';
import { baseName, confidenceCell, download, drawingValues, signed } from './panel.js';
import { fill, fromDatum } from './findings.js';
import { renderLabels } from './view.js';

/// Members listed at once (the search narrows them; the CSV has every one).
const MEMBERS_LISTED = 60;

const percent = (f) => (f == null ? '—' : `${(f * 100).toFixed(0)} %`);
const STATUS = { seen: 'seen', partly_seen: 'partly seen', not_seen: 'not seen' };

/// A member row's click: the member shown alone, all of it in view, and detailed.
function target(m) {
  return {
    whole: m.id,
    note: { on: 'member', key: m.id, about: m.frame_number ? `${m.name} (${m.frame_number})` : m.name },
    noteAnchor: $('member-detail'),
    then: () => {
      state.member = m.id;
      renderDetail();
    },
  };
}

const item = (text) => Object.assign(document.createElement('li'), { textContent: text });
const m2 = (v) => `${v.toFixed(1)} m²`;
const PLATE = (key) => state.hull.find((h) => h.key === key)?.name.toLowerCase() ?? key.replace(/_/g, ' ');

/// What the members panel says of the member clicked: where it is, how much was seen and where
/// not, its findings, its doubts and the warnings about it.
function renderDetail() {
  const box = $('member-detail');
  const r = state.result?.report;
  const m = r && state.member && (r.members ?? []).find((x) => x.id === state.member);
  box.hidden = !m;
  if (!m) return;
  const heading = Object.assign(document.createElement('h3'), { textContent: `${m.name} (${m.id})` });
  const facts = [
    `From the datum (aft · inner · bottom): ${fromDatum(m)} m${m.frame_number ? `; ${m.frame_number}` : ''}`,
    `Seen: ${percent(m.seen_fraction)}; confidence ${m.confidence.value.toFixed(2)}${m.confidence.doubts.length ? ` (${m.confidence.doubts.join('; ')})` : ''}`,
    ...(m.parts ?? []).map((p) => `Along the ${PLATE(p.along)}: ${p.length_m.toFixed(1)} m, ${percent(p.seen_fraction)} seen`),
  ];
  const sections = [heading, listOf('', facts)];
  const holes = Object.entries(r.coverage).flatMap(([, c]) => c.holes).filter((h) => h.member === m.id);
  const unseen = [...(m.unseen ?? []).map((u) => `${u.location}${u.length_m != null ? `: ${u.length_m.toFixed(1)} m` : ''}${u.area_m2 != null ? `: ${m2(u.area_m2)}` : ''}`),
    ...holes.map((h) => `${h.location}: ${m2(h.area_m2)}`)];
  sections.push(listOf(`Not seen (${unseen.length})`, unseen, 'No unscanned hole or gap.'));
  const defs = r.deformations.filter((d) => d.member === m.id);
  sections.push(listOf(`Deformations (${defs.length})`, defs.map((d) => `${d.location}: ${d.depth_m >= 0 ? '+' : '−'}${Math.abs(d.depth_m * 1000).toFixed(0)} mm, ${d.area_m2.toFixed(2)} m²${d.exceeds_limit ? ', beyond the limit' : ''}`), 'None found.'));
  const warned = (r.member_warnings ?? []).filter((w) => w.member === m.id).map((w) => r.warnings[w.warning]).filter(Boolean);
  if (warned.length) sections.push(listOf('Warnings', warned));
  box.replaceChildren(...sections);
}

function listOf(title, lines, none) {
  const div = document.createElement('div');
  if (title) div.append(Object.assign(document.createElement('strong'), { textContent: title }));
  const ul = document.createElement('ul');
  ul.replaceChildren(...(lines.length ? lines : [none]).map(item));
  div.append(ul);
  return div;
}

/// Search words as typed and the text searched alike: lower case, "Fr. 72", "fr72" and "Fr.72"
/// one word.
const searchable = (text) => text.toLowerCase().replace(/\bfr\.?\s*(?=[+-]?\d)/g, 'fr');

function matches(m, words) {
  const text = searchable(`${m.name} ${m.id} ${m.frame_number ?? ''}`);
  return words.every((w) => text.includes(w));
}

const FROM = { bottom: 'above the bottom', inner_side: 'from the inner side', aft_bulkhead: 'from the aft bulkhead' };

/// The drawing's stiffener spacing, if one is given, and the tolerance.
function stiffenerDrawing() {
  const drawn = drawingValues();
  return { drawing: drawn.stiffener[0] ?? null, tolerance: drawn.tolerance };
}

/// The deviation from the drawing's spacing between stiffener `i` of `all` and the next on its
/// plate, per spacing (a gap over skipped numbers counts as that many), where both are placed
/// reliably (a doubted one "may be centimetres off") and the drawing gives one; else null.
function stiffenerDeviation(all, i, drawing) {
  const [s, next] = [all[i], all[i + 1]];
  const reliable = (x) => x.confidence.value >= 0.5;
  if (drawing == null || !next || next.plate !== s.plate || s.spacing_to_next_m == null || !reliable(s) || !reliable(next)) return null;
  return s.spacing_to_next_m / Math.max(1, next.number - s.number) - drawing;
}

/// Each plate's stiffeners in a row: how many, their numbers, where from the plate's datum, the
/// median spacing and, against the drawing's stiffener spacing, the worst deviation and how many
/// are beyond the tolerance. The view's stiffener spacings beyond it are marked too.
function renderStiffeners(r) {
  const { drawing, tolerance } = stiffenerDrawing();
  const hasDrawing = drawing != null;
  const all = r.stiffeners ?? [];
  for (const l of state.dimensions) {
    if (l.kind !== 'stiffener') continue;
    const dev = stiffenerDeviation(all, l.index, drawing);
    l.out = dev != null && Math.abs(dev) > tolerance;
  }
  renderLabels();
  const rows = state.hull.map((h) => all.filter((s) => s.plate === h.key)).filter((on) => on.length);
  $('stiffener-count').textContent = `(${all.length})`;
  fill($('stiffener-table'), rows, (on) => {
    const first = on[0];
    const last = on[on.length - 1];
    const spacings = on.filter((s) => s.spacing_to_next_m != null).map((s) => s.spacing_to_next_m).sort((a, b) => a - b);
    const median = spacings.length ? spacings[Math.floor(spacings.length / 2)].toFixed(3) : '—';
    let dev = '';
    if (hasDrawing) {
      const from = all.indexOf(first);
      const devs = on.slice(0, -1).map((_, i) => stiffenerDeviation(all, from + i, drawing)).filter((d) => d != null);
      const worst = devs.reduce((w, d) => (Math.abs(d) > Math.abs(w) ? d : w), 0);
      const out = devs.filter((d) => Math.abs(d) > tolerance).length;
      dev = { text: `${signed(worst)}${out ? ` (${out} beyond)` : ''}`, cls: out ? 'out' : 'ok' };
    }
    // The hopper's stiffeners are placed along its slope (the CLI says so too).
    const from = first.plate === 'hopper' && first.measured_from === 'bottom' ? 'along the slope from the bottom'
      : FROM[first.measured_from] ?? 'from the first found';
    const doubtful = on.filter((s) => s.confidence.value < 0.5).length;
    return [state.hull.find((h) => h.key === first.plate).name, String(on.length), `${first.number}–${last.number}`,
      `${first.position_m.toFixed(2)}–${last.position_m.toFixed(2)} ${from}`, median, dev, doubtful ? { text: String(doubtful), cls: 'out' } : '0'];
  }, () => null);
  $('stiffener-note').textContent = 'Numbered per plate as drawings number them: walls, hopper and bulkhead horizontals from the bottom up; deck, bottom and bulkhead verticals from the inner side outward. A number is skipped where the spacing says a stiffener was not seen. '
    + (hasDrawing ? `CAD dev.: each spacing between two stiffeners not doubted against the drawing’s ${drawing} m (over skipped numbers, per spacing), the worst shown, beyond ±${tolerance} m in red.` : 'Enter the drawing’s stiffener spacing to check them.');
}

export function renderMembers() {
  if (!state.result) return;
  const r = state.result.report;
  renderStiffeners(r);
  const survey = r.close_up_survey;
  $('closeup-count').textContent = survey ? `(seen from ${(survey.seen_share * 100).toFixed(0)} %)` : '';
  fill($('closeup-table'), survey ? survey.kinds : [], (k) => {
    const short = k.members.filter((m) => m.status !== 'seen')
      .map((m) => `${m.frame_number ? `${m.name} (${m.frame_number})` : m.name}: ${percent(m.seen_fraction)} ${STATUS[m.status]}`
        + (m.least_seen_part ? ` (${percent(m.least_seen_part.seen_fraction)} along the ${PLATE(m.least_seen_part.along)})` : ''));
    return [k.name, `${k.seen} of ${k.of}`, { text: k.covers, cls: k.covers === 'all' ? 'ok' : 'out' }, short.join('; ') || '—'];
  }, () => null);
  $('closeup-note').textContent = survey
    ? 'The members the ESP Code’s close-up survey names for a cargo tank. A web frame ring is measured along the plating it stands on; its deck transverse along the deck, its bottom transverse along the bottom and the hopper. “30 %” means at least 30 % of them seen, as later surveys ask; a webframe the spacing expects and that was not found counts as not seen.'
    : 'This result was made before the close-up survey was assessed.';

  const words = searchable($('member-search').value).split(/\s+/).filter(Boolean);
  const found = (r.members ?? []).filter((m) => matches(m, words));
  const shown = found.slice(0, MEMBERS_LISTED);
  $('member-count').textContent = `(${found.length === (r.members ?? []).length ? found.length : `${found.length} of ${r.members.length}`})`;
  fill($('member-table'), shown, (m) => [
    { text: m.name, cls: 'where' },
    fromDatum(m),
    m.frame_number ?? '—',
    percent(m.seen_fraction),
    String(m.holes),
    String(m.deformations),
    confidenceCell(m.confidence),
  ], target);
  $('member-note').textContent = found.length > shown.length
    ? `${found.length - shown.length} more (the members CSV has every one; a search narrows the list).`
    : 'Seen: a plate’s covered share, a ring’s along its plating, a stiffener’s traced length against its plate’s best-traced one. Click one to see it.';
  $('save-members').disabled = !(r.members ?? []).length;
  renderDetail();
}

export function bindMembers() {
  $('member-search').oninput = renderMembers;
  // After the findings' own handler has numbered the frames (bound first).
  for (const id of ['cad-frames', 'cad-stiffener', 'cad-tolerance']) $(id).addEventListener('input', renderMembers);
  $('save-members').onclick = () => download(`${baseName()}-members.csv`, new Blob([state.viewer.members_csv()], { type: 'text/csv' }));
}
