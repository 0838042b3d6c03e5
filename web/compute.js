// The compute worker (web/worker.js) and its protocol: starting it, runs (the demo tank or a
// scan), progress, Cancel, and crashes (a panic or running out of memory restarts it).

import { $, state, setStatus, showError, showNotice, showProgress } from './state.js';
import { onResult, showSource } from './results.js';

/// The demo tank: the generator's default layout, scanned with this many points (seed 1).

export function startWorker() {
  const worker = new Worker(new URL('./worker.js', import.meta.url), { type: 'module' });
  // A stopped worker's last messages may still come in: only the current worker's count.
  worker.onmessage = (e) => {
    if (state.worker === worker) onWorkerMessage(e.data);
  };
  worker.onerror = (e) => {
    e.preventDefault();
    if (state.worker === worker) restartAfterCrash(`the compute worker failed: ${e.message || 'unknown error'}`);
  };
  state.worker = worker;
}

/// The worker, if any, goes, and the run under way with it (the read-only viewer needs none).
export function stopWorker() {
  if (state.worker) state.worker.terminate();
  state.worker = null;
  state.workerInfo = null;
  state.job = null;
}

/// The pipeline runs inside the worker: a fresh worker is the one way to stop a run at any
/// moment, in both builds. The result on screen lives here and stays.
function restartWorker() {
  stopWorker();
  startWorker();
}

function restartAfterCrash(message) {
  showError(`${message}. The worker was restarted; the previous result is kept.`);
  showSource();
  restartWorker();
  setStatus('idle');
}

function onWorkerMessage(m) {
  switch (m.type) {
    case 'ready': {
      state.workerInfo = m;
      const badge = $('threads');
      badge.textContent = m.threaded ? `${m.threads} threads` : '1 thread';
      badge.dataset.threads = m.threads;
      badge.title = m.threaded ? 'The pipeline runs on rayon threads in Web Workers' : `One thread: ${m.why}`;
      $('thread-note').textContent = m.threaded ? '' : `Running on one thread: ${m.why}. Segmentation is slower; results are the same.`;
      $('thread-note').hidden = m.threaded;
      setStatus(state.status === 'running' ? 'running' : 'idle');
      if (!state.result && !state.job) runDemo();
      else if (state.job && state.job.retry) post(state.job.retry);
      break;
    }
    case 'progress':
      onProgress(m.stage, m.fraction);
      break;
    case 'result':
      onResult(m);
      break;
    case 'error':
      state.job = null;
      setStatus('idle');
      showError(m.message);
      // The header names what is shown, not the scan refused.
      showSource();
      break;
    case 'crash':
      restartAfterCrash(m.message);
      break;
  }
}

/// A message to the worker (the tests' failure drills use it too).
export function post(message) {
  state.worker.postMessage(message);
}

export function runDemo() {
  const side = $('side').value;
  begin({ kind: 'demo', name: 'demo tank' }, { type: 'demo', side, points: state.demo.points, seed: state.demo.seed });
}

export function runFile(file) {
  begin({ kind: 'file', name: file.name }, { type: 'segment', file, side: $('side').value });
}

/// The pipeline's configuration: the toolbar's way up and unit where not auto, and from the
/// address `?segment-points=N`, which segments at most N points whole (bigger scans are segmented
/// on an even sample of N, then every point labelled); the page caps it at what its memory holds.
function configJson() {
  const config = {};
  const n = Number(new URLSearchParams(location.search).get('segment-points'));
  if (Number.isInteger(n) && n > 0) config.sampling = { max_points: n };
  const frame = {};
  for (const key of ['up', 'units']) if ($(key).value !== 'auto') frame[key] = $(key).value;
  if (Object.keys(frame).length) config.frame = frame;
  return Object.keys(config).length ? JSON.stringify(config) : '';
}

function begin(info, message) {
  message.config = configJson();
  $('error').hidden = true;
  // One run at a time: the one under way stops, or its result would come in under this one's name.
  if (state.job) restartWorker();
  state.job = { ...info, started: performance.now() };
  onProgress(message.type === 'demo' ? 'generating the demo tank' : 'reading', 0);
  setStatus('running');
  if (state.workerInfo) post(message);
  else state.job.retry = message; // sent once the worker is ready
}

export function cancel() {
  if (!state.job) return;
  restartWorker();
  setStatus('idle');
  showSource();
  showNotice('Cancelled. The previous result is still shown.');
}

function onProgress(stage, fraction) {
  showProgress(stage, fraction, state.job ? state.job.started : null);
}
