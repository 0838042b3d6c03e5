// Every member of the tank (report.json's `members`) and the close-up survey's question: which of
// the web frame rings, deck and bottom transverses and transverse bulkheads the scan saw. The
// members table searches by name, id or frame; a click flies the camera to the member.

import { $, state } from './state.js';
import { baseName, confidenceCell, download } from './panel.js';
import { fill, fromDatum } from './findings.js';

/// Members listed at once (the search narrows them; the CSV has every one).
const MEMBERS_LISTED = 60;

const percent = (f) => (f == null ? '—' : `${(f * 100).toFixed(0)} %`);
const STATUS = { seen: 'seen', partly_seen: 'partly seen', not_seen: 'not seen' };

/// The camera's target for a member: its plate (a stiffener's is the plate it stiffens) and the
/// middle of its points.
function target(m) {
  const [kind, a, b] = m.id.split(':');
  if (m.kind === 'stiffener') return { surface: a, instance: 0, centre: m.centre, radius_m: 1 };
  if (m.kind === 'hull_surface') return { surface: m.id, instance: 0, centre: m.centre, radius_m: 5 };
  return { surface: kind, instance: Number(a ?? b), centre: m.centre, radius_m: 5 };
}

function matches(m, words) {
  const text = `${m.name} ${m.id} ${m.frame_number ?? ''}`.toLowerCase();
  return words.every((w) => text.includes(w));
}

const FROM = { bottom: 'above the bottom', inner_side: 'from the inner side', aft_bulkhead: 'from the aft bulkhead' };

/// Each plate's stiffeners in a row: how many, their numbers, where from the plate's datum, the
/// median spacing and, against the drawing's stiffener spacing, the worst deviation (a gap over
/// skipped numbers counts as that many spacings) and how many are beyond the tolerance.
function renderStiffeners(r) {
  const drawing = Number($('cad-stiffener').value);
  const hasDrawing = $('cad-stiffener').value.trim() !== '' && Number.isFinite(drawing) && drawing > 0;
  const tolerance = Number($('cad-tolerance').value) || 0.01;
  const all = r.stiffeners ?? [];
  const rows = state.hull.map((h) => all.filter((s) => s.plate === h.key)).filter((on) => on.length);
  $('stiffener-count').textContent = `(${all.length})`;
  fill($('stiffener-table'), rows, (on) => {
    const first = on[0];
    const last = on[on.length - 1];
    const spacings = on.filter((s) => s.spacing_to_next_m != null).map((s) => s.spacing_to_next_m).sort((a, b) => a - b);
    const median = spacings.length ? spacings[Math.floor(spacings.length / 2)].toFixed(3) : '—';
    let dev = '';
    if (hasDrawing) {
      // Between stiffeners placed reliably: a doubted one "may be centimetres off".
      const reliable = (x) => x.confidence.value >= 0.5;
      const devs = on.slice(0, -1).flatMap((s, i) => (reliable(s) && reliable(on[i + 1])
        ? [s.spacing_to_next_m / Math.max(1, on[i + 1].number - s.number) - drawing] : []));
      const worst = devs.reduce((w, d) => (Math.abs(d) > Math.abs(w) ? d : w), 0);
      const out = devs.filter((d) => Math.abs(d) > tolerance).length;
      dev = { text: `${worst >= 0 ? '+' : ''}${worst.toFixed(3)}${out ? ` (${out} beyond)` : ''}`, cls: out ? 'out' : 'ok' };
    }
    const from = FROM[first.measured_from] ?? 'from the first found';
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
      .map((m) => `${m.frame_number ? `${m.name} (${m.frame_number})` : m.name}: ${percent(m.seen_fraction)} ${STATUS[m.status]}`);
    return [k.name, `${k.seen} of ${k.of}`, { text: k.covers, cls: k.covers === 'all' ? 'ok' : 'out' }, short.join('; ') || '—'];
  }, () => null);
  $('closeup-note').textContent = survey
    ? 'The members the ESP Code’s close-up survey names for a cargo tank. A web frame ring is measured along the plating it stands on; its deck transverse along the deck, its bottom transverse along the bottom and the hopper. “30 %” means at least 30 % of them seen, as later surveys ask; a webframe the spacing expects and that was not found counts as not seen.'
    : 'This result was made before the close-up survey was assessed.';

  const words = $('member-search').value.toLowerCase().split(/\s+/).filter(Boolean);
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
    ? `${found.length - shown.length} more: narrow the search (the members CSV has every one).`
    : 'Seen: a plate’s covered share, a ring’s along its plating, a stiffener’s traced length against its plate’s best-traced one. Click one to see it.';
  $('save-members').disabled = !(r.members ?? []).length;
}

export function bindMembers() {
  $('member-search').oninput = renderMembers;
  // After the findings' own handler has numbered the frames (bound first).
  for (const id of ['cad-frames', 'cad-stiffener', 'cad-tolerance']) $(id).addEventListener('input', renderMembers);
  $('save-members').onclick = () => download(`${baseName()}-members.csv`, new Blob([state.viewer.members_csv()], { type: 'text/csv' }));
}
