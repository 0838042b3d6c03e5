// Survey against survey (issue 32 §2): *Compare with a previous survey…* on a result, the change
// table, and the Change colours; a bundle's previous survey (its `previous`) shown read-only.
// The comparison itself is the page module's (tankseg-core's compare, docs/change-format.md).

import { $, state, showError, showNotice } from './state.js';
import { applyColouring } from './view.js';

export function bindChange() {
  $('compare-open').onclick = () => $('compare-file').click();
  $('compare-file').onchange = async () => {
    const file = $('compare-file').files[0];
    $('compare-file').value = '';
    if (file) await compareWith(new Uint8Array(await file.arrayBuffer()), file.name);
  };
}

/// Compares the result shown with the previous survey in `bytes` (a .tankseg bundle): the change
/// table, and the view coloured by the change.
export async function compareWith(bytes, name) {
  if (!state.result) return;
  showNotice(`comparing with ${name}…`);
  // Let the notice paint before the comparison holds the page.
  await new Promise((r) => setTimeout(r, 30));
  let out;
  try {
    out = JSON.parse(state.viewer.compare_with(bytes, name));
  } catch (e) {
    showNotice('');
    showError(`cannot compare with ${name}: ${e.message || e}`);
    return;
  }
  state.previous = out.previous;
  renderChange();
  const option = [...$('colour-by').options].find((o) => o.value === 'change');
  option.disabled = !state.viewer.has_change();
  if (!option.disabled) $('colour-by').value = 'change';
  applyColouring();
  showNotice(`compared with ${name}: ${out.change.summary.text}`);
}

/// A new result: its bundle's previous survey, or none (a comparison is of the points shown).
export function resetChange(previous) {
  state.previous = previous ?? null;
  renderChange();
}

const mm = (v) => (v == null ? '—' : `${v >= 0 ? '+' : '−'}${Math.abs(v * 1000).toFixed(0)} mm`);
const m3 = (v) => (v == null ? '—' : v.toFixed(3));

/// The change table: what changed first (deformations by status, spacings beyond their
/// detection, members found in one survey only, coverage), then what did not.
export function renderChange() {
  const change = state.previous?.change;
  $('change-section').hidden = state.readOnly && !change;
  $('change-summary').textContent = change
    ? `Against ${change.previous}: ${change.summary.text}.`
    : 'No previous survey compared.';
  $('change-align').textContent = change
    ? `Aligned by ${change.alignment.method}: ${change.alignment.iterations} iterations, residual ${(change.alignment.residual_rms_m * 1000).toFixed(1)} mm rms over ${change.alignment.inliers.toLocaleString('en')} plate points.`
      + (change.warnings.length ? ` ${change.warnings.join(' ')}` : '')
    : '';
  const body = $('change-table').tBodies[0];
  body.replaceChildren();
  $('change-table').hidden = !change;
  if (!change) return;
  const order = ['new', 'grown', 'shrunk', 'gone', 'not seen before', 'not seen now', 'unchanged'];
  const rows = [];
  for (const d of [...change.deformations].sort((a, b) => order.indexOf(a.status) - order.indexOf(b.status))) {
    const pm = d.change_uncertainty_m == null ? '' : ` ± ${(d.change_uncertainty_m * 1000).toFixed(0)} mm`;
    const read = (v, r) => `${mm(v)}${r ? ' (read)' : ''}`;
    const what = d.reported ? `Deformation: ${d.location}` : `Changed, not reported: ${d.location}`;
    rows.push([d.status, what, read(d.previous_depth_m, d.previous_read), read(d.current_depth_m, d.current_read), `${mm(d.change_m)}${pm}`, d.status !== 'unchanged']);
  }
  for (const [kind, list] of [['Webframe spacing', change.webframe_spacings], ['Stringer spacing', change.stringer_spacings]]) {
    for (const s of list) {
      rows.push([s.detectable ? 'changed' : 'unchanged', `${kind} ${s.between.join(' – ')}`, m3(s.previous_m), m3(s.current_m), `${s.change_m >= 0 ? '+' : '−'}${Math.abs(s.change_m).toFixed(3)} m`, s.detectable]);
    }
  }
  for (const w of [...change.webframes, ...change.stringer_decks]) {
    if (w.status !== 'same') rows.push([w.status, w.previous_id ?? w.current_id, m3(w.previous_m), m3(w.current_m), '', true]);
  }
  for (const c of change.coverage) {
    const lost = c.holes_lost.length ? `, ${c.holes_lost.length} holes now unseen` : '';
    const gained = c.holes_gained.length ? `, ${c.holes_gained.length} holes now seen` : '';
    rows.push(['coverage', `${c.surface.replaceAll('_', ' ')}${lost}${gained}`, `${(c.previous_fraction * 100).toFixed(0)} %`, `${(c.current_fraction * 100).toFixed(0)} %`, `${c.change >= 0 ? '+' : '−'}${Math.abs(c.change * 100).toFixed(1)} %`, false]);
  }
  for (const [status, what, before, now, diff, changed] of rows) {
    const tr = body.insertRow();
    tr.className = changed ? 'changed' : '';
    for (const text of [status, what, before, now, diff]) tr.insertCell().textContent = text; // text: a bundle is someone else's file
  }
}
