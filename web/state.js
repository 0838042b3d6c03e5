// The page's one state object, and the page-wide status (busy/idle, errors, notices). The page's
// modules keep their state here, no module variables beside it; the results themselves (the
// report, its grading) live in the page module's Viewer, and the state asks it for them. The
// DOM's data attributes only mirror this state for the style sheet and the tests.

export const $ = (id) => document.getElementById(id);

/// Settings remembered between visits.
export const store = {
  get: (k, d) => localStorage.getItem(`tankseg.${k}`) ?? d,
  set: (k, v) => localStorage.setItem(`tankseg.${k}`, v),
};

export const state = {
  /// The page module (tankseg-page): its enums (View, ColourMode) and tables.
  page: null,
  /// Its Viewer: the result on screen and the 3D view of it.
  viewer: null,
  /// The contract's classes and the run's stages (from the page module), a class slot per label
  /// code, and the demo tank ({points, seed}).
  classes: [],
  hull: [],
  stages: [],
  slotOfCode: [],
  demo: null,
  /// The spacings' symbols by kind ({webframe: 'Δx', stringer: 'Δz'}) and the rule deformations
  /// are found by ({detection_sigmas, min_detection_m}), from the page module.
  spacingSymbols: {},
  detectionRule: null,
  /// The compute worker, what it said when ready ({threaded, threads, why}), and the run under
  /// way ({kind, name, started, retry}).
  worker: null,
  workerInfo: null,
  job: null,
  /// The scan last opened, for Run.
  pendingFile: null,
  /// The page's status: 'starting', 'idle', 'running' or 'done' (see setStatus).
  status: 'starting',
  /// The permissible distortion limits (from the page module): [{key, name, surfaces, limit_m}].
  limits: [],
  /// Where each drawing value shown comes from, by input id: 'truth' (the demo's generator),
  /// 'user' (typed) or absent.
  drawingSource: {},
  /// What is on screen: {name, kind ('demo', 'file' or 'bundle'), offset, counts, truth, elapsed,
  /// memoryBytes, intensity, colour, shownPoints}, and its `report`, read from the viewer each
  /// time (see setResult); it changes only when a new result is complete.
  result: null,
  /// The previous survey this result was compared with ({report, info, change}: a bundle's
  /// `previous`), or null.
  previous: null,
  /// A shared result is shown: no Run, no editing, no worker.
  readOnly: false,
  /// The message of a panic in the page module: the call under way aborted and left the module as
  /// it stood, so nothing the page does from then on can be trusted (see showError).
  pagePanic: null,
  /// Classes hidden in the view (bit = class slot).
  hiddenMask: 0,
  /// The member the members panel details (its id; the view may show it alone: the viewer
  /// says which member it isolates).
  member: null,
  /// The inspector's notes (docs/bundle-format.md `notes`), what the note editor is open on
  /// ({on, key, about}), and hooks run when they change (the tables' status cells).
  notes: [],
  noteTarget: null,
  onNotesChanged: null,
  /// The points picked in the view (Viewer.pick's, at most two) and whether Measure is on.
  picks: [],
  measuring: false,
  /// The view's dimension labels ({kind, index, text}) and whether each is out of tolerance, and
  /// their sizes in CSS pixels ([width, height]).
  dimensions: [],
  labelSizes: [],
  /// The render loop: a frame requested, the camera moving (a sample is drawn), and who waits
  /// for the next frame drawn at rest.
  /// `overlays`: what else places itself over the canvas after each frame (the marks).
  /// `movingDrawnAt`: when the last frame drawn moving started (its rAF time), for pacing the
  /// moving budget; `movingFrames`: what the last ones took, ms.
  render: { requested: false, moving: false, timer: 0, atRest: [], overlays: [], movingDrawnAt: 0, movingFrames: [] },
};

/// Loads the tables from the page module.
export function loadTables(page) {
  state.page = page;
  state.classes = JSON.parse(page.class_table());
  state.hull = state.classes.filter((c) => c.hull);
  state.stages = JSON.parse(page.stage_table());
  state.demo = JSON.parse(page.demo_tank());
  state.spacingSymbols = JSON.parse(page.spacing_symbols());
  state.detectionRule = JSON.parse(page.detection_rule());
  const noise = classByKey('noise').slot;
  state.slotOfCode = Array.from({ length: 256 }, (_, code) => state.classes.find((c) => c.code === code)?.slot ?? noise);
}

/// Puts `r` on screen as the result; its `report` is the viewer's, as graded last: the page keeps
/// no copy of it.
export function setResult(r) {
  state.result = r;
  Object.defineProperty(r, 'report', { get: () => JSON.parse(state.viewer.report_json()), enumerable: true });
}

export function classByKey(key) {
  return state.classes.find((c) => c.key === key);
}

/// The page's status: 'starting', 'idle', 'running' or 'done'.
export function setStatus(s) {
  state.status = s;
  document.body.dataset.state = s;
  const running = s === 'running';
  $('run').disabled = running || !state.workerInfo;
  $('cancel').disabled = !running;
  $('progress-box').hidden = !running;
}

/// The progress line: what runs, how far, for how long (since `started`, a performance.now()).
export function showProgress(stage, fraction, started) {
  $('progress-stage').textContent = stage;
  $('progress-pct').textContent = `${Math.round(Math.min(Math.max(fraction, 0), 1) * 100)} %`;
  $('progress-bar').value = fraction;
  if (started != null) $('progress-time').textContent = `${((performance.now() - started) / 1000).toFixed(1)} s`;
}

/// The error banner. Whatever failed, a panic in the page module is what it says from then on:
/// the failures after it follow from it.
export function showError(message) {
  state.pagePanic ??= state.page?.take_panic_message() ?? null;
  $('error-text').textContent = state.pagePanic
    ? `internal error in the page: ${state.pagePanic}. The view and the downloads cannot go on: reload the page.`
    : message;
  $('error').hidden = false;
}

export function showNotice(message) {
  $('notice').textContent = message;
  $('notice').hidden = !message;
}
