// The page's entry: loads the page module (the 3D view, the tables, the files; tankseg-page), wires
// the page's parts to it and starts the compute worker. Each part is its own module:
//   state.js    the one state object and the page's status
//   view.js     the render loop, camera input, colouring, the dimension labels
//   findings.js the deformations, coverage and scan quality, the limits
//   members.js  the members table and the close-up survey
//   panel.js    the results tables, the legend, CSV and downloads
//   results.js  how a result enters the page (from the worker or a bundle)
//   compute.js  the compute worker's protocol (worker.js runs the pipeline)
//   notes.js    the inspector's notes and statuses on findings, members and points
//   measure.js  picking points in the view: coordinates, distances, point notes
//   change.js   survey against survey: the comparison, its table, the Change colours
//   fleet.js    Open several…: sister tanks' spacings side by side (the fleet table)
//   report.js   pictures of the view: Save view as image, the report's snapshots
//   share.js    bundles, the read-only view, the standalone report
//   input.js    the file picker, drag and drop, Run and Cancel
//   offline.js  the service worker

import initPage, * as page from '../pkg/page/tankseg_page.js';
import { $, state, loadTables, classByKey, setStatus, showError } from './state.js';
import { bindView, frameAtRest, requestRender } from './view.js';
import { bindFindings, loadLimits } from './findings.js';
import { bindMembers } from './members.js';
import { bindSurvey } from './survey.js';
import { bindNotes } from './notes.js';
import { bindChange } from './change.js';
import { bindFleet } from './fleet.js';
import { bindMeasure } from './measure.js';
import { saveViewImage } from './report.js';
import { bindPanel, renderLegend } from './panel.js';
import { post, startWorker } from './compute.js';
import { bindShare, embedded, fetchBundle, openBundle } from './share.js';
import { bindInput } from './input.js';
import { registerServiceWorker } from './offline.js';

async function main() {
  setStatus('starting');
  const inline = embedded();
  window.addEventListener('error', (e) => showError(`unexpected error: ${e.message}`));
  window.addEventListener('unhandledrejection', (e) => showError(`unexpected error: ${e.reason && e.reason.message ? e.reason.message : e.reason}`));
  if (inline) document.body.dataset.report = 'true';
  try {
    await initPage(inline ? { module_or_path: inline.wasm } : undefined);
    loadTables(page);
  } catch (e) {
    showError(`tankseg cannot start: ${e.message || e}. It needs a current browser (WebAssembly SIMD: Chrome/Edge 91, Firefox 89, Safari 16.4 or later).`);
    return;
  }
  try {
    state.viewer = new page.Viewer($('canvas'));
    // `?gpu-points=N`: hold at most N points on the GPU (the default comes from the device).
    const gpuPoints = Number(new URLSearchParams(location.search).get('gpu-points'));
    if (Number.isInteger(gpuPoints) && gpuPoints > 0) state.viewer.set_point_budget(gpuPoints);
  } catch (e) {
    // No WebGL2 (an office PC, a remote desktop): the results, tables and files without the view.
    state.viewer = page.Viewer.withoutView();
    document.body.dataset.webgl = 'none';
    $('no-view').textContent = `The 3D view cannot start here (${e.message || e}): it needs WebGL2 (Chrome/Edge 91, Firefox 89, Safari 16.4 or later, with graphics acceleration allowed). `
      + (inline ? 'The report’s tables and pictures are all here.' : 'The tables, the findings and the downloads still work.');
    $('no-view').hidden = false;
  }
  loadLimits(page);
  state.hiddenMask = 1 << classByKey('noise').slot; // noise hidden by default
  state.viewer.set_hidden_mask(state.hiddenMask);
  bindView();
  bindInput();
  bindFindings();
  bindMembers();
  bindSurvey();
  bindNotes();
  bindChange();
  bindFleet();
  bindMeasure();
  bindPanel();
  bindShare();
  renderLegend();
  $('help-version').textContent = page.version();
  $('help-open').onclick = () => $('help').showModal();
  $('save-view').onclick = () => saveViewImage().catch((e) => showError(`cannot save the view: ${e.message || e}`));
  // For tests and scripting: the page's own state, read-only.
  window.tankseg = {
    classes: state.classes,
    get result() { return state.result; },
    get worker() { return state.workerInfo; },
    get readOnly() { return state.readOnly; },
    /// The member shown alone in the view (its id), or null.
    get isolated() { return state.viewer.isolated() ?? null; },
    /// The inspector's notes, and the points picked in the view (Measure).
    get notes() { return state.notes; },
    /// The previous survey compared with ({report, info, change}), or null.
    get previous() { return state.previous; },
    get picks() { return state.picks; },
    /// The demo tank's points and seed (the page module's).
    get demo() { return state.demo; },
    /// Camera position, target and up, input coordinates (9 numbers).
    camera: () => Array.from(state.viewer.camera_state()),
    /// The points on the GPU now, and whether the level of detail chose them.
    drawn: () => ({ points: state.viewer.drawn_points(), lod: state.viewer.level_of_detail() }),
    /// A promise of the next whole frame drawn with the camera at rest.
    frameAtRest,
    /// Holds at most `n` points on the GPU from now on (the result shown is uploaded again).
    pointBudget: (n) => { state.viewer.set_point_budget(n); requestRender(); },
    /// The points drawn while the camera moves (paced by the frame time).
    movingBudget: () => state.viewer.moving_budget(),
    /// The last moving frames' intervals, ms.
    movingFrames: () => state.render.movingFrames ?? [],
    panic: () => post({ type: 'panic' }),
    pagePanic: () => page.panic_for_test(),
    outOfMemory: () => post({ type: 'oom' }),
  };
  if (inline) {
    // Named as what it is: its title is the header's line already.
    openBundle(inline.bundle, 'the shared result');
    return;
  }
  registerServiceWorker();
  const url = new URLSearchParams(location.search).get('bundle');
  if (url) {
    try {
      if (await openBundle(await fetchBundle(url), url.split('/').pop())) return;
    } catch (e) {
      showError(`cannot load the bundle ${url}: ${e.message || e}`);
    }
  }
  if (!state.readOnly) startWorker();
}

main();
