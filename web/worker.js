// The compute worker: loads tankseg's compute module (threaded when the page is cross-origin
// isolated, else the one-thread build), then generates the demo tank or reads and segments a scan.
//
// page → worker: {type: 'demo', side, points, seed, config} | {type: 'segment', file, side, config}
//                | {type: 'panic'} | {type: 'oom'} (the tests' failure drills)
// worker → page: {type: 'ready', threaded, threads, why} | {type: 'progress', stage, fraction}
//                | {type: 'result', ...arrays, report, truth} (arrays transferred)
//                | {type: 'error', message} | {type: 'crash', message}

let wasm = null;
let memory = null; // the module's WebAssembly.Memory (it only grows: its size is the peak)
let busy = false;

async function load() {
  if (self.crossOriginIsolated) {
    try {
      const mod = await import('../pkg/threads/tankseg_wasm.js');
      memory = (await mod.default()).memory;
      await mod.initThreadPool(navigator.hardwareConcurrency || 2);
      return { mod, why: '' };
    } catch (e) {
      const mod = await import('../pkg/single/tankseg_wasm.js');
      memory = (await mod.default()).memory;
      return { mod, why: `the threaded module failed to start (${e && e.message ? e.message : e})` };
    }
  }
  const mod = await import('../pkg/single/tankseg_wasm.js');
  memory = (await mod.default()).memory;
  return {
    mod,
    why: 'the page is not cross-origin isolated (the server sends no COOP/COEP headers), so the browser allows no shared memory between threads',
  };
}

const ready = load().then(({ mod, why }) => {
  wasm = mod;
  postMessage({ type: 'ready', threaded: mod.threaded(), threads: mod.thread_count(), why });
}).catch((e) => {
  postMessage({ type: 'crash', message: `the compute module could not be loaded: ${e && e.message ? e.message : e} (it needs WebAssembly SIMD: Chrome/Edge 91, Firefox 89, Safari 16.4 or later)` });
});

// Every progress message repaints the page, and where WebGL runs in software (no GPU, a virtual
// machine, a remote desktop) each repaint composites the whole view on the CPU: at 10 per second
// that took an eighth of a 2-core machine from the pipeline. So a stage's start and end are
// posted at once, anything else at most twice a second.
const PROGRESS_INTERVAL_MS = 500;
let shown = { stage: '', fraction: 0, at: -Infinity };
function progress(stage, fraction) {
  const now = performance.now();
  const news = stage !== shown.stage || (fraction >= 1 && shown.fraction < 1);
  if (!news && now - shown.at < PROGRESS_INTERVAL_MS) return;
  shown = { stage, fraction, at: now };
  postMessage({ type: 'progress', stage, fraction });
}

/// A trap (panic, out of memory) leaves the module unusable: the page restarts this worker.
function failure(e) {
  const panic = wasm && wasm.take_panic_message();
  if (panic) return { type: 'crash', message: `internal error: ${panic}` };
  if (e instanceof WebAssembly.RuntimeError) {
    return {
      type: 'crash',
      message: `the computation stopped (${e.message}); this usually means the browser ran out of memory for this scan`,
    };
  }
  if (e instanceof RangeError) return { type: 'crash', message: `out of memory: ${e.message}` };
  return { type: 'error', message: e && e.message ? e.message : String(e) };
}

function sleep(ms) {
  return new Promise((r) => setTimeout(r, ms));
}

async function segment(scan, side, config) {
  const job = wasm.start_segment(scan, side, config || '', progress);
  // Threaded: the pipeline runs on the pool; poll its progress (the one-thread build is done here).
  for (;;) {
    const [stage, fraction, done] = job.status();
    if (done) break;
    const panic = wasm.take_panic_message();
    if (panic) {
      postMessage({ type: 'crash', message: `internal error: ${panic}` });
      return;
    }
    progress(stage, fraction);
    await sleep(100);
  }
  const r = job.take_result();
  job.free();
  const msg = {
    type: 'result',
    positions: r.positions(),
    labels: r.labels(),
    instances: r.instances(),
    deviation: r.deviation(),
    offset: r.offset(),
    report: r.report_json(),
    truth: r.truth_json() ?? null,
    intensity: r.intensity() ?? null,
    colour: r.colour() ?? null,
    memoryBytes: memory ? memory.buffer.byteLength : 0,
  };
  r.free();
  const buffers = [msg.positions, msg.labels, msg.instances, msg.deviation, msg.intensity, msg.colour];
  postMessage(msg, buffers.filter(Boolean).map((a) => a.buffer));
}

function readFile(file) {
  const reader = new FileReaderSync();
  const slice = (offset, length) => new Uint8Array(reader.readAsArrayBuffer(file.slice(offset, offset + length)));
  progress('reading', 0);
  return wasm.read_scan(file.name, file.size, slice, progress);
}

onmessage = async (event) => {
  await ready;
  const m = event.data;
  if (!wasm) return;
  if (busy) {
    postMessage({ type: 'error', message: 'a segmentation is already running' });
    return;
  }
  busy = true;
  try {
    if (m.type === 'demo') {
      progress('generating the demo tank', 0);
      await segment(wasm.demo_scan(m.side, m.points, m.seed), m.side, m.config);
    } else if (m.type === 'segment') {
      await segment(readFile(m.file), m.side, m.config);
    } else if (m.type === 'panic') {
      wasm.panic_for_test();
    } else if (m.type === 'oom') {
      wasm.out_of_memory_for_test();
      // Threaded: the failure happens on a pool thread; it is seen the way a job sees it.
      for (let t = 0; t < 100; t++) {
        const message = wasm.take_panic_message();
        if (message) {
          postMessage({ type: 'crash', message: `internal error: ${message}` });
          break;
        }
        await sleep(50);
      }
    }
  } catch (e) {
    postMessage(failure(e));
  } finally {
    busy = false;
  }
};
