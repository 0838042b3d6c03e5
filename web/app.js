// The page: owns the 3D view (tankseg-viewer on the main thread) and talks to the compute worker.
// A result replaces the one on screen only when it is complete; errors, cancels and crashes leave
// the previous result in place.

import initViewer, { Viewer, class_table, stage_table } from '../pkg/viewer/tankseg_viewer.js';
import { dimensions, outlineLines, parseOutlines } from './overlays.js';
import { isBundle, standaloneReport, fromBase64 } from './share.js';

/// The demo tank: the generator's default layout, scanned with this many points (seed 1).
export const DEMO = { points: 1_000_000, seed: 1 };

const $ = (id) => document.getElementById(id);

// The contract's classes and the run's stages, from the viewer module (tankseg-core's tables),
// once it is loaded.
let CLASSES = [];
let HULL = [];
let STAGES = [];
let slotOfCode = [];

function loadTables() {
  CLASSES = JSON.parse(class_table());
  HULL = CLASSES.filter((c) => c.hull);
  STAGES = JSON.parse(stage_table());
  const noise = CLASSES.find((c) => c.key === 'noise').slot;
  slotOfCode = Array.from({ length: 256 }, (_, code) => CLASSES.find((c) => c.code === code)?.slot ?? noise);
}

function rgb(hex) {
  return [1, 3, 5].map((i) => parseInt(hex.slice(i, i + 2), 16));
}
const store = {
  get: (k, d) => localStorage.getItem(`tankseg.${k}`) ?? d,
  set: (k, v) => localStorage.setItem(`tankseg.${k}`, v),
};

let viewer = null;
let worker = null;
let workerInfo = null;
let job = null; // {kind, name, started}
let pendingFile = null;
let result = null; // {report, outlines, truth, counts, name, offset, ...}
let readOnly = false;
let hiddenMask = 0; // noise hidden once the class table is loaded
let dims = { lines: [], labels: [] };

// ---- state and messages -------------------------------------------------------------------

function setState(s) {
  document.body.dataset.state = s;
  const running = s === 'running';
  $('run').disabled = running || !workerInfo;
  $('cancel').disabled = !running;
  $('progress-box').hidden = !running;
}

function showError(message) {
  $('error-text').textContent = message;
  $('error').hidden = false;
}

function showNotice(message) {
  $('notice').textContent = message;
  $('notice').hidden = !message;
}

// ---- the worker ---------------------------------------------------------------------------

function startWorker() {
  workerInfo = null;
  worker = new Worker(new URL('./worker.js', import.meta.url), { type: 'module' });
  worker.onmessage = (e) => onWorkerMessage(e.data);
  worker.onerror = (e) => {
    e.preventDefault();
    restartAfterCrash(`the compute worker failed: ${e.message || 'unknown error'}`);
  };
}

function restartAfterCrash(message) {
  showError(`${message}. The worker was restarted; the previous result is kept.`);
  worker.terminate();
  job = null;
  startWorker();
  setState('idle');
}

function onWorkerMessage(m) {
  switch (m.type) {
    case 'ready': {
      workerInfo = m;
      const badge = $('threads');
      badge.textContent = m.threaded ? `${m.threads} threads` : '1 thread';
      badge.dataset.threads = m.threads;
      badge.title = m.threaded ? 'The pipeline runs on rayon threads in Web Workers' : `One thread: ${m.why}`;
      $('thread-note').textContent = m.threaded ? '' : `Running on one thread: ${m.why}. Segmentation is slower; results are the same.`;
      $('thread-note').hidden = m.threaded;
      setState(document.body.dataset.state === 'running' ? 'running' : 'idle');
      if (!result && !job) runDemo();
      else if (job && job.retry) post(job.retry);
      break;
    }
    case 'progress':
      onProgress(m.stage, m.fraction);
      break;
    case 'result':
      onResult(m);
      break;
    case 'error':
      job = null;
      setState('idle');
      showError(m.message);
      break;
    case 'crash':
      restartAfterCrash(m.message);
      break;
  }
}

function post(message) {
  worker.postMessage(message);
}

function runDemo() {
  const side = $('side').value;
  begin({ kind: 'demo', name: 'demo tank' }, { type: 'demo', side, points: DEMO.points, seed: DEMO.seed });
}

function runFile(file) {
  begin({ kind: 'file', name: file.name }, { type: 'segment', file, side: $('side').value });
}

function begin(info, message) {
  $('error').hidden = true;
  job = { ...info, started: performance.now() };
  onProgress(message.type === 'demo' ? 'generating the demo tank' : 'reading', 0);
  setState('running');
  if (workerInfo) post(message);
  else job.retry = message; // sent once the worker is ready
}

function cancel() {
  if (!job) return;
  // The pipeline runs inside the worker: stopping the worker is the one cancel that works at
  // any moment, in both builds. The result on screen lives here and stays.
  worker.terminate();
  job = null;
  startWorker();
  setState('idle');
  showNotice('Cancelled. The previous result is still shown.');
}

function onProgress(stage, fraction) {
  $('progress-stage').textContent = stage;
  $('progress-pct').textContent = `${Math.round(Math.min(Math.max(fraction, 0), 1) * 100)} %`;
  $('progress-bar').value = fraction;
  if (job) $('progress-time').textContent = `${((performance.now() - job.started) / 1000).toFixed(1)} s`;
}

// ---- results ------------------------------------------------------------------------------

function onResult(m) {
  const elapsed = job ? performance.now() - job.started : 0;
  const name = job ? job.name : '';
  job = null;
  try {
    const report = JSON.parse(m.report);
    viewer.set_cloud(m.positions, m.labels, m.instances, m.offset);
    show({
      report, name, offset: m.offset, labels: m.labels, outlines: parseOutlines(m.outlines),
      truth: m.truth ? JSON.parse(m.truth) : null, elapsed, memoryBytes: m.memoryBytes,
      intensity: m.intensity, colour: m.colour,
    });
  } catch (e) {
    setState('idle');
    showError(`cannot show the result: ${e.message || e}`);
  }
}

/// Shows a result whose cloud the viewer already holds.
function show(r) {
  const counts = new Array(CLASSES.length).fill(0);
  for (const l of r.labels) counts[slotOfCode[l]]++;
  result = { ...r, counts, labels: undefined };
  const { report, offset } = r;
  const local = (p) => p.map((v, i) => v - offset[i]);
  viewer.set_tank_frame(local(report.frame.origin), report.frame.x_axis, report.frame.y_axis);
  viewer.set_hull_planes(cutawayPlanes(report, offset));
  viewer.view('reset');
  if (r.view) viewer.set_camera_state(new Float32Array(r.view.flatMap((p, k) => (k < 2 ? local(p) : p))));
  dims = dimensions(report, offset, r.outlines, CLASSES.find((c) => c.key === 'stringer_deck').code);
  if (r.truth) prefillCadFromTruth(r.truth);
  $('source').textContent = `${r.name}: ${report.input.points_read.toLocaleString('en')} points`
    + (r.shownPoints && r.shownPoints < report.input.points_read ? ` (${r.shownPoints.toLocaleString('en')} shown)` : '');
  $('outlines').disabled = !r.outlines.length;
  for (const o of $('colour-by').options) {
    if (o.value === 'intensity') o.disabled = !r.intensity;
    if (o.value === 'rgb') o.disabled = !r.colour;
  }
  if ($('colour-by').selectedOptions[0].disabled) $('colour-by').value = 'segment';
  applyColouring();
  showNotice('');
  setState('done');
  updateLines();
  renderLabels();
  renderPanel();
  renderLegend();
  requestRender();
}

/// Segment colours, height, or the scan's own intensity (as grey) or RGB.
function applyColouring() {
  const mode = $('colour-by').value;
  try {
    if (mode === 'intensity' && result && result.intensity) {
      const v = result.intensity;
      const grey = new Uint8Array(v.length * 3);
      for (let i = 0; i < v.length; i++) grey[3 * i] = grey[3 * i + 1] = grey[3 * i + 2] = Math.round(v[i] * 255);
      viewer.set_file_colours(grey);
    } else if (mode === 'rgb' && result && result.colour) {
      viewer.set_file_colours(result.colour);
    }
    viewer.set_colour_mode({ segment: 0, height: 1, intensity: 2, rgb: 2 }[mode] ?? 0);
  } catch (e) {
    showError(`cannot colour the points this way: ${e.message || e}`);
    viewer.set_colour_mode(0);
  }
  requestRender();
}

// ---- sharing ------------------------------------------------------------------------------

function bundleMeta() {
  const cam = viewer.camera_state();
  const o = result.offset;
  const world = (k) => [0, 1, 2].map((i) => cam[3 * k + i] + (k < 2 ? o[i] : 0));
  return {
    report: result.report,
    info: { title: $('share-name').value, vessel: $('share-vessel').value, tank: $('share-tank').value, date: $('share-date').value },
    cad: { webframe_spacing_m: $('cad-webframe').value, stringer_spacings_m: $('cad-stringers').value, tolerance_m: $('cad-tolerance').value },
    view: [world(0), world(1), world(2)],
  };
}

function writeBundle() {
  const budget = Math.max(10_000, Math.round(Number($('share-budget').value) || 2_000_000));
  return viewer.write_bundle(JSON.stringify(bundleMeta()), budget);
}

function shareName() {
  const t = [$('share-vessel').value, $('share-tank').value, $('share-name').value].filter(Boolean).join('-');
  return (t || baseName()).replace(/[^\w.-]+/g, '_');
}

/// Opens a bundle read-only: no Run, no editing; the sender's text shown as text.
function openBundle(bytes, name) {
  let meta;
  let offset;
  try {
    const [json, o] = viewer.open_bundle(bytes);
    meta = JSON.parse(json);
    offset = Array.from(o);
  } catch (e) {
    showError(`${name}: ${e.message || e}`);
    return false;
  }
  enterReadOnly(meta);
  const labels = viewer.labels();
  show({ report: meta.report, name, offset, labels, outlines: [], truth: null, elapsed: 0, view: meta.view, shownPoints: meta.cloud.points });
  return true;
}

function enterReadOnly(meta) {
  readOnly = true;
  document.body.dataset.readonly = 'true';
  $('readonly').hidden = false;
  const info = meta.info || {};
  const line = [info.title, info.vessel, info.tank, info.date].filter(Boolean).join(' · ');
  $('info').textContent = line; // text, never markup: a bundle is someone else's file
  $('info').hidden = !line;
  if (line) document.title = `${line} — tankseg`;
  const cad = meta.cad || {};
  $('cad-webframe').value = cad.webframe_spacing_m || '';
  $('cad-stringers').value = cad.stringer_spacings_m || '';
  $('cad-tolerance').value = cad.tolerance_m || '0.01';
  for (const id of ['cad-webframe', 'cad-stringers', 'cad-tolerance']) $(id).readOnly = true;
  $('cad-note').textContent = 'Drawing values as the sender entered them.';
  if (worker) {
    worker.terminate();
    worker = null;
  }
}

/// The hull planes in label order (1–7), local coordinates, normals toward the tank's inside
/// (the frame origin, at the cloud's centre); a plate not found never hides anything.
function cutawayPlanes(report, offset) {
  const inside = report.frame.origin.map((v, i) => v - offset[i]);
  return new Float32Array(HULL.flatMap(({ key }) => {
    const s = report.hull[key];
    if (!s) return [0, 0, 0, 1];
    const [a, b, c, d] = s.plane;
    const dl = d + a * offset[0] + b * offset[1] + c * offset[2];
    const sign = a * inside[0] + b * inside[1] + c * inside[2] + dl < 0 ? -1 : 1;
    return [a * sign, b * sign, c * sign, dl * sign];
  }));
}

/// The demo's drawing values are the generator's exact truth (a user's own values stay).
function prefillCadFromTruth(truth) {
  const w = truth.webframe_spacings;
  if (!$('cad-webframe').value && w.length) $('cad-webframe').value = w[0].toFixed(2);
  if (!$('cad-stringers').value && truth.stringer_spacings.length) {
    $('cad-stringers').value = truth.stringer_spacings.map((s) => s.toFixed(2)).join(', ');
  }
  $('cad-note').textContent = 'Demo tank: the drawing values are the generator’s exact truth.';
}

function numbers(text) {
  return text.split(/[,;\s]+/).filter(Boolean).map(Number).filter((v) => Number.isFinite(v));
}

/// The drawing value for spacing i: one value applies to all, a list gives one per spacing.
function cadValue(list, i) {
  if (!list.length) return null;
  return list.length === 1 ? list[0] : list[i] ?? null;
}

function renderPanel() {
  if (!result) return;
  const r = result.report;
  const tol = Number($('cad-tolerance').value) || 0.01;
  const found = Object.values(r.hull).filter(Boolean).length;
  $('hull-count').textContent = `${found}/7`;
  fillRows($('hull-table'), HULL.map(({ key, name: label }) => {
    const s = r.hull[key];
    return s ? [label, s.plane.map((v) => v.toFixed(3)).join(', '), s.inliers.toLocaleString('en')]
      : [label, { text: 'not found', cls: 'missing' }, '—'];
  }));
  const warnings = $('warnings');
  warnings.replaceChildren(...r.warnings.map((w) => Object.assign(document.createElement('li'), { textContent: w })));

  const cadW = numbers($('cad-webframe').value);
  const cadS = numbers($('cad-stringers').value);
  const devCell = (spacing, cad) => {
    if (spacing == null || cad == null) return '';
    const d = spacing - cad;
    return { text: `${d >= 0 ? '+' : ''}${d.toFixed(3)}`, cls: Math.abs(d) > tol ? 'out' : 'ok' };
  };
  $('webframe-count').textContent = `(${r.webframes.length})`;
  fillRows($('webframe-table'), r.webframes.map((w, i) => {
    const s = r.webframe_spacings[i - 1];
    return [String(i + 1), w.x.toFixed(3), i ? `Δx${i} ${s.toFixed(3)}` : '', i ? devCell(s, cadValue(cadW, i - 1)) : '', w.inliers.toLocaleString('en')];
  }));
  $('stringer-count').textContent = `(${r.stringer_decks.length})`;
  fillRows($('stringer-table'), r.stringer_decks.map((d, i) => {
    const s = r.stringer_spacings[i - 1];
    return [String(i + 1), d.z.toFixed(3), i ? `Δz${i} ${s.toFixed(3)}` : '', i ? devCell(s, cadValue(cadS, i - 1)) : '', d.inliers.toLocaleString('en')];
  }));
  const rows = STAGES.filter(({ key }) => key in r.timings_ms).map(({ key }) => [key, `${(r.timings_ms[key] / 1000).toFixed(2)} s`]);
  rows.push(['total (in the page)', `${(result.elapsed / 1000).toFixed(2)} s`]);
  if (result.memoryBytes) rows.push(['compute memory', `${(result.memoryBytes / 2 ** 20).toFixed(0)} MiB`]);
  fillRows($('timing-table'), rows);
  for (const id of ['copy-csv', 'save-report', 'save-labels', 'save-laz', 'share']) $(id).disabled = false;
  // Dimension labels take the same colours as the deviation cells.
  for (const l of dims.labels) {
    const cad = l.kind === 'webframe' ? cadValue(cadW, l.index) : cadValue(cadS, l.index);
    const spacing = l.kind === 'webframe' ? r.webframe_spacings[l.index] : r.stringer_spacings[l.index];
    l.out = cad != null && Math.abs(spacing - cad) > tol;
  }
  renderLabels();
}

function fillRows(table, rows) {
  table.tBodies[0].replaceChildren(...rows.map((cells) => {
    const tr = document.createElement('tr');
    for (const c of cells) {
      const td = document.createElement('td');
      if (typeof c === 'object' && c) {
        td.textContent = c.text;
        td.className = c.cls;
      } else td.textContent = c;
      tr.append(td);
    }
    return tr;
  }));
}

function renderLegend() {
  const counts = result ? result.counts : new Array(CLASSES.length).fill(0);
  $('legend').replaceChildren(...CLASSES.map((c) => {
    const li = document.createElement('li');
    const b = document.createElement('button');
    b.type = 'button';
    b.dataset.slot = c.slot;
    b.dataset.colour = c.colour;
    const hidden = (hiddenMask >> c.slot) & 1;
    b.setAttribute('aria-pressed', hidden ? 'false' : 'true');
    b.title = hidden ? `Show ${c.name}` : `Hide ${c.name}`;
    b.innerHTML = '<span class="swatch"></span><span class="name"></span><span class="count"></span>';
    b.querySelector('.swatch').style.background = c.colour;
    b.querySelector('.name').textContent = c.name;
    b.querySelector('.count').textContent = counts[c.slot].toLocaleString('en');
    b.onclick = () => {
      hiddenMask ^= 1 << c.slot;
      viewer.set_hidden_mask(hiddenMask);
      renderLegend();
      requestRender();
    };
    li.append(b);
    return li;
  }));
}

function csv() {
  const r = result.report;
  const rows = [['kind', 'index', 'position_m', 'spacing_m', 'cad_m', 'deviation_m', 'inliers']];
  const cadW = numbers($('cad-webframe').value);
  const cadS = numbers($('cad-stringers').value);
  const add = (kind, items, key, spacings, cad) => items.forEach((it, i) => {
    const s = i ? spacings[i - 1] : null;
    const c = i ? cadValue(cad, i - 1) : null;
    rows.push([kind, i + 1, it[key].toFixed(4), s == null ? '' : s.toFixed(4), c == null ? '' : c, s != null && c != null ? (s - c).toFixed(4) : '', it.inliers]);
  });
  add('webframe', r.webframes, 'x', r.webframe_spacings, cadW);
  add('stringer_deck', r.stringer_decks, 'z', r.stringer_spacings, cadS);
  for (const [k, s] of Object.entries(r.hull)) rows.push(['hull', k, '', '', '', '', s ? s.inliers : 'not found']);
  return rows.map((r) => r.join(',')).join('\n') + '\n';
}

function download(name, blob) {
  const a = document.createElement('a');
  a.href = URL.createObjectURL(blob);
  a.download = name;
  document.body.append(a);
  a.click();
  a.remove();
  setTimeout(() => URL.revokeObjectURL(a.href), 10_000);
}

function baseName() {
  return (result.name || 'scan').replace(/\.[^.]+$/, '').replace(/[^\w.-]+/g, '_');
}

// ---- the view -----------------------------------------------------------------------------

let frameRequested = false;
let moving = false;
let movingTimer = 0;

function requestRender() {
  if (frameRequested) return;
  frameRequested = true;
  requestAnimationFrame(() => {
    frameRequested = false;
    resizeCanvas();
    viewer.render(moving);
    positionLabels();
  });
}

/// Marks the camera as moving (decimated drawing) until it rests for a moment.
function motion() {
  moving = true;
  clearTimeout(movingTimer);
  movingTimer = setTimeout(() => {
    moving = false;
    requestRender();
  }, 200);
  requestRender();
}

function resizeCanvas() {
  const c = $('canvas');
  const ratio = window.devicePixelRatio || 1;
  const w = Math.max(1, Math.round(c.clientWidth * ratio));
  const h = Math.max(1, Math.round(c.clientHeight * ratio));
  if (c.width !== w || c.height !== h) {
    c.width = w;
    c.height = h;
    viewer.resize(w, h);
  }
}

function updateLines() {
  const colours = { webframe: [255, 255, 255], stringer: [255, 240, 120] };
  const segs = [];
  const cols = [];
  const add = (a, b, c) => {
    segs.push(...a, ...b);
    cols.push(...c);
  };
  for (const l of dims.lines) add(l.a, l.b, colours[l.kind]);
  if ($('outlines').checked && result) {
    for (const l of outlineLines(result.outlines)) add(l.a, l.b, rgb(CLASSES[slotOfCode[l.label]].colour));
  }
  viewer.set_lines(new Float32Array(segs), new Uint8Array(cols));
}

function renderLabels() {
  $('labels').replaceChildren(...dims.labels.map((l) => {
    const d = document.createElement('div');
    d.className = `dim ${l.kind}${l.out ? ' out' : ''}`;
    d.textContent = l.text;
    return d;
  }));
  positionLabels();
}

function positionLabels() {
  if (!dims.labels.length) return;
  const ratio = window.devicePixelRatio || 1;
  const xy = viewer.project(new Float32Array(dims.labels.flatMap((l) => l.anchor)), ratio);
  const nodes = $('labels').children;
  for (let i = 0; i < nodes.length; i++) {
    const [x, y, visible] = [xy[3 * i], xy[3 * i + 1], xy[3 * i + 2]];
    nodes[i].style.transform = `translate(${x.toFixed(1)}px, ${y.toFixed(1)}px) translate(-50%, -50%)`;
    nodes[i].hidden = !visible;
  }
}

function bindView() {
  const c = $('canvas');
  let drag = null;
  c.addEventListener('pointerdown', (e) => {
    drag = { x: e.clientX, y: e.clientY, pan: e.button === 2 || e.shiftKey || e.button === 1 };
    c.setPointerCapture(e.pointerId);
  });
  c.addEventListener('pointermove', (e) => {
    if (!drag) return;
    const ratio = window.devicePixelRatio || 1;
    const dx = (e.clientX - drag.x) * ratio;
    const dy = (e.clientY - drag.y) * ratio;
    drag.x = e.clientX;
    drag.y = e.clientY;
    if (drag.pan) viewer.pan(dx, dy);
    else viewer.orbit(dx, dy);
    motion();
  });
  const end = () => { drag = null; };
  c.addEventListener('pointerup', end);
  c.addEventListener('pointercancel', end);
  c.addEventListener('contextmenu', (e) => e.preventDefault());
  c.addEventListener('wheel', (e) => {
    e.preventDefault();
    viewer.zoom(-Math.sign(e.deltaY) * Math.min(3, Math.abs(e.deltaY) / 100 || 1));
    motion();
  }, { passive: false });
  c.addEventListener('keydown', (e) => {
    const step = 40;
    const keys = {
      ArrowLeft: () => viewer.orbit(-step, 0), ArrowRight: () => viewer.orbit(step, 0),
      ArrowUp: () => viewer.orbit(0, -step), ArrowDown: () => viewer.orbit(0, step),
      '+': () => viewer.zoom(1), '=': () => viewer.zoom(1), '-': () => viewer.zoom(-1),
    };
    if (keys[e.key]) {
      e.preventDefault();
      keys[e.key]();
      motion();
    }
  });
  for (const b of document.querySelectorAll('[data-view]')) {
    b.onclick = () => {
      viewer.view(b.dataset.view);
      requestRender();
    };
  }
  const size = $('point-size');
  size.value = store.get('pointSize', '2');
  const applySize = () => {
    viewer.set_point_size(Number(size.value), window.devicePixelRatio || 1);
    store.set('pointSize', size.value);
    requestRender();
  };
  size.oninput = applySize;
  applySize();
  $('colour-by').onchange = applyColouring;
  $('cutaway').onchange = (e) => {
    viewer.set_cutaway(e.target.checked);
    requestRender();
  };
  $('outlines').onchange = () => {
    updateLines();
    requestRender();
  };
  new ResizeObserver(() => requestRender()).observe(c);
}

// ---- files --------------------------------------------------------------------------------

async function chooseFile(file) {
  if (!file) return;
  if (await isBundle(file)) {
    openBundle(new Uint8Array(await file.arrayBuffer()), file.name);
    return;
  }
  if (readOnly) {
    showError('This page shows a shared result (read-only): open tankseg itself to segment a scan.');
    return;
  }
  pendingFile = file;
  $('source').textContent = `${file.name} (${(file.size / 1e6).toFixed(1)} MB)`;
  runFile(file);
}

function bindFiles() {
  $('file-input').onchange = (e) => {
    chooseFile(e.target.files[0]);
    e.target.value = '';
  };
  $('open-label').onkeydown = (e) => {
    if (e.key === 'Enter' || e.key === ' ') {
      e.preventDefault();
      $('file-input').click();
    }
  };
  let depth = 0;
  window.addEventListener('dragenter', (e) => {
    e.preventDefault();
    depth++;
    $('drop-hint').hidden = false;
  });
  window.addEventListener('dragleave', () => {
    if (--depth <= 0) {
      depth = 0;
      $('drop-hint').hidden = true;
    }
  });
  window.addEventListener('dragover', (e) => e.preventDefault());
  window.addEventListener('drop', (e) => {
    e.preventDefault();
    depth = 0;
    $('drop-hint').hidden = true;
    chooseFile(e.dataTransfer.files[0]);
  });
}

function bindPanel() {
  const side = $('side');
  side.value = store.get('side', 'starboard');
  side.onchange = () => store.set('side', side.value);
  $('run').onclick = () => (pendingFile ? runFile(pendingFile) : runDemo());
  $('cancel').onclick = cancel;
  $('error-close').onclick = () => { $('error').hidden = true; };
  for (const id of ['cad-webframe', 'cad-stringers', 'cad-tolerance']) {
    const input = $(id);
    input.value = store.get(id, input.value);
    input.oninput = () => {
      store.set(id, input.value);
      renderPanel();
    };
  }
  $('share').onclick = () => $('share-dialog').showModal();
  $('share-bundle').onclick = () => {
    try {
      download(`${shareName()}.tankseg`, new Blob([writeBundle()], { type: 'application/octet-stream' }));
    } catch (e) {
      showError(`cannot write the bundle: ${e.message || e}`);
    }
  };
  $('share-html').onclick = async () => {
    try {
      const html = await standaloneReport(writeBundle(), $('info').textContent || [$('share-name').value, $('share-vessel').value, $('share-tank').value].filter(Boolean).join(' · '));
      download(`${shareName()}.html`, html);
    } catch (e) {
      showError(`cannot export the report: ${e.message || e}`);
    }
  };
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
    download(`${baseName()}-report.json`, new Blob([JSON.stringify(result.report, null, 2) + '\n'], { type: 'application/json' }));
  };
  const saveLabels = (ext, write) => () => {
    try {
      download(`${baseName()}-labels.${ext}`, new Blob([write()], { type: 'application/octet-stream' }));
    } catch (e) {
      showError(`cannot write the labels ${ext.toUpperCase()}: ${e.message || e}`);
    }
  };
  $('save-labels').onclick = saveLabels('ply', () => viewer.labels_ply());
  $('save-laz').onclick = saveLabels('laz', () => viewer.labels_laz());
}

/// The service worker (sw.js) makes the app work offline and isolated on any host. A new version
/// waits until the user reloads for it (one version's files at a time, never a mix).
async function registerServiceWorker() {
  if (!('serviceWorker' in navigator) || !/^https?:$/.test(location.protocol)) return;
  let updating = false;
  const offer = (waiting) => {
    const note = $('update-note');
    note.textContent = 'A new version of tankseg is ready. ';
    note.hidden = false;
    const b = document.createElement('button');
    b.type = 'button';
    b.textContent = 'Reload to update';
    b.onclick = () => {
      updating = true;
      waiting.postMessage('activate-new-version');
    };
    note.append(b);
  };
  try {
    const reg = await navigator.serviceWorker.register('sw.js');
    navigator.serviceWorker.addEventListener('controllerchange', () => { if (updating) location.reload(); });
    const track = (w) => w && w.addEventListener('statechange', () => {
      if (w.state === 'installed' && navigator.serviceWorker.controller) offer(w);
    });
    // The browser may have found the new version before this ran: waiting, or still installing.
    if (reg.waiting && navigator.serviceWorker.controller) offer(reg.waiting);
    track(reg.installing);
    reg.addEventListener('updatefound', () => track(reg.installing));
    // A host without the isolation headers: once the worker adds them, one reload gives threads.
    if (!crossOriginIsolated && !navigator.serviceWorker.controller && !sessionStorage.getItem('tankseg.isolation-reload')) {
      await navigator.serviceWorker.ready;
      sessionStorage.setItem('tankseg.isolation-reload', '1');
      location.reload();
    }
  } catch (e) {
    console.warn('no service worker (the app will not work offline):', e);
  }
}

/// The standalone report carries the viewer and the bundle inline (see share.js).
function embedded() {
  const wasm = document.getElementById('tankseg-viewer-wasm');
  const bundle = document.getElementById('tankseg-bundle');
  return wasm && bundle ? { wasm: fromBase64(wasm.textContent), bundle: fromBase64(bundle.textContent) } : null;
}

async function main() {
  setState('starting');
  const inline = embedded();
  window.addEventListener('error', (e) => showError(`unexpected error: ${e.message}`));
  window.addEventListener('unhandledrejection', (e) => showError(`unexpected error: ${e.reason && e.reason.message ? e.reason.message : e.reason}`));
  try {
    await initViewer(inline ? { module_or_path: inline.wasm } : undefined);
    viewer = new Viewer($('canvas'));
    loadTables();
  } catch (e) {
    showError(`the 3D view cannot start: ${e.message || e}. tankseg needs a current browser (WebGL2 and WebAssembly SIMD: Chrome/Edge 91, Firefox 89, Safari 16.4 or later).`);
    return;
  }
  hiddenMask = 1 << CLASSES.find((c) => c.key === 'noise').slot;
  viewer.set_hidden_mask(hiddenMask);
  bindView();
  bindFiles();
  bindPanel();
  renderLegend();
  // For tests and scripting: the page's own state, read-only.
  window.tankseg = { classes: CLASSES, get result() { return result; }, get worker() { return workerInfo; }, get readOnly() { return readOnly; }, panic: () => post({ type: 'panic' }), outOfMemory: () => post({ type: 'oom' }) };
  if (inline) {
    openBundle(inline.bundle, document.title);
    return;
  }
  registerServiceWorker();
  const url = new URLSearchParams(location.search).get('bundle');
  if (url) {
    try {
      const r = await fetch(url);
      if (!r.ok) throw new Error(`the server answered ${r.status}`);
      if (openBundle(new Uint8Array(await r.arrayBuffer()), url.split('/').pop())) return;
    } catch (e) {
      showError(`cannot load the bundle ${url}: ${e.message || e}`);
    }
  }
  if (!readOnly) startWorker();
}

main();
