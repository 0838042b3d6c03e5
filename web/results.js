// The one way a result enters the page: from the compute worker, or from a bundle. A result
// replaces the one on screen only when it is complete; errors, cancels and crashes leave the
// previous one in place.

import { $, state, setResult, setStatus, showError, showNotice } from './state.js';
import { applyColouring, isolate, renderLabels, requestRender } from './view.js';
import { drawingValuesFor, renderLegend, renderPanel } from './panel.js';
import { applyFrames, renderFindings } from './findings.js';
import { renderMembers } from './members.js';
import { renderSurvey } from './survey.js';
import { loadNotes, renderNotes } from './notes.js';
import { clearPicks } from './measure.js';
import { renderSnapshots } from './report.js';
import { resetChange } from './change.js';

/// The worker's result message: the viewer takes the cloud and the report, the page shows it.
export function onResult(m) {
  const elapsed = state.job ? performance.now() - state.job.started : 0;
  const { name, kind } = state.job ?? { name: '', kind: 'demo' };
  state.job = null;
  try {
    state.viewer.set_result(m.positions, m.labels, m.instances, m.deviation ?? undefined, m.offset, m.report);
    show({
      name, kind, offset: m.offset,
      truth: m.truth ? JSON.parse(m.truth) : null, elapsed, memoryBytes: m.memoryBytes,
      intensity: m.intensity, colour: m.colour,
    });
  } catch (e) {
    setStatus('idle');
    showError(`cannot show the result: ${e.message || e}`);
  }
}

/// The header's line for the result shown (its name and points), as it was before a scan that
/// was refused or cancelled.
export function showSource() {
  const r = state.result;
  if (!r) {
    $('source').textContent = '';
    return;
  }
  const { points_read: read, sampled, points_segmented: segmented } = r.report.input;
  $('source').textContent = `${r.name}: ${read.toLocaleString('en')} points`
    + (r.shownPoints && r.shownPoints < read ? ` (${r.shownPoints.toLocaleString('en')} shown)` : '')
    + (sampled ? `; above the point budget: an even sample of ${segmented.toLocaleString('en')} segmented, every point labelled` : '')
    + ` · ${r.report.input.side} tank`;
}

/// Shows a result whose cloud the viewer already holds; `view` is a camera to restore (input
/// coordinates, as a bundle carries it).
export function show(r) {
  const { viewer } = state;
  const counts = new Array(state.classes.length).fill(0);
  viewer.label_counts().forEach((n, code) => { if (n) counts[state.slotOfCode[code]] += n; });
  const previous = state.result;
  setResult({ ...r, counts, view: undefined, notes: undefined });
  loadNotes(r.kind === 'bundle' ? (r.notes ?? []) : null);
  resetChange(r.kind === 'bundle' ? r.previous : null);
  clearPicks();
  if (!state.readOnly) drawingValuesFor(state.result, previous);
  if (r.view) viewer.set_camera_state(new Float64Array(r.view.flat()));
  state.dimensions = JSON.parse(viewer.dimension_labels());
  state.member = null;
  isolate('');
  showSource();
  $('outlines').disabled = !viewer.has_outlines();
  $('stiffener-spacings').disabled = !viewer.has_stiffener_spacings();
  for (const o of $('colour-by').options) {
    if (o.value === 'intensity') o.disabled = !r.intensity;
    if (o.value === 'rgb') o.disabled = !r.colour;
    if (o.value === 'deviation') o.disabled = !viewer.has_deviation();
    if (o.value === 'change') o.disabled = !viewer.has_change();
  }
  if ($('colour-by').selectedOptions[0].disabled) $('colour-by').value = 'segment';
  applyColouring();
  showNotice('');
  setStatus('done');
  applyFrames();
  renderLabels();
  renderPanel();
  renderFindings();
  renderMembers();
  renderSurvey();
  renderNotes();
  renderSnapshots();
  renderLegend();
  requestRender();
}
