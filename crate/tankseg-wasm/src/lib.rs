//! tankseg's compute module for the browser. It runs in a dedicated Web Worker (`web/worker.js`):
//! reads a scan from a `File` in slices, generates the built-in demo tank, and runs
//! `tankseg-core`'s pipeline, on rayon threads in the threaded build (`--features threads`,
//! wasm-bindgen-rayon) or on the worker's own thread otherwise.
//!
//! The threaded build starts a segmentation on the rayon pool and returns at once: the worker's
//! event loop stays free and polls [`Job::status`]. Pool threads cannot call the worker's JS, so
//! progress travels through atomics. The one-thread build runs it to the end inside
//! [`start_segment`] and reports progress through the JS callback as it goes.

mod reader;

use glam::DVec3;
use js_sys::{Float32Array, Function, Uint16Array, Uint8Array};
use std::sync::atomic::{AtomicU32, Ordering};
use std::sync::{Arc, Mutex};
use std::time::Duration;
use tankseg_core::{Cloud, Config, Outcome, Progress, Side, Stage};
use wasm_bindgen::prelude::*;

#[cfg(feature = "threads")]
pub use wasm_bindgen_rayon::init_thread_pool;

pub use tankseg_panic::{panic_for_test, take_panic_message};

/// Installs the hooks that keep a panic's message, or a failed allocation's size, for the page
/// (see `tankseg_panic`).
#[wasm_bindgen(start)]
pub fn start() {
    tankseg_panic::install();
}

/// Tests the out-of-memory path from the page: an allocation failure on a pool thread (threaded
/// build) or on the worker's own thread.
#[wasm_bindgen]
pub fn out_of_memory_for_test() {
    let fail =
        || std::alloc::handle_alloc_error(std::alloc::Layout::from_size_align(3 << 29, 8).unwrap());
    #[cfg(feature = "threads")]
    rayon::spawn(fail);
    #[cfg(not(feature = "threads"))]
    fail();
}

/// Whether this is the threaded build.
#[wasm_bindgen]
pub fn threaded() -> bool {
    cfg!(feature = "threads")
}

/// Threads the pipeline runs on.
#[wasm_bindgen]
pub fn thread_count() -> usize {
    rayon::current_num_threads()
}

/// The scan as loaded: the cloud and what the page shows about it.
#[wasm_bindgen]
pub struct Scan {
    name: String,
    cloud: Cloud,
    read_ms: f64,
    truth: Option<String>,
}

#[wasm_bindgen]
impl Scan {
    pub fn name(&self) -> String {
        self.name.clone()
    }
    pub fn point_count(&self) -> usize {
        self.cloud.points.len()
    }
    /// The demo tank's exact truth (JSON, `tankseg-synth`'s `Truth`), absent for a user's scan.
    pub fn truth_json(&self) -> Option<String> {
        self.truth.clone()
    }
}

fn side_from(side: &str) -> Result<Side, JsError> {
    side.parse::<Side>().map_err(|e| JsError::new(&e))
}

fn now_ms() -> f64 {
    js_sys::Date::now()
}

/// Calls `progress(stage, fraction)` in JS.
fn report_progress(progress: &Function, stage: Stage, fraction: f32) {
    // A failing progress callback must not stop the work: the page only misses one update.
    let _ = progress.call2(
        &JsValue::NULL,
        &JsValue::from_str(stage.name()),
        &JsValue::from_f64(fraction as f64),
    );
}

/// The built-in demo tank: the default layout (5 webframes 4.85 m apart, 4 stringer decks) with
/// the demo's three dents (`Dent::demo`), scanned by `tankseg-synth` with `points` points.
#[wasm_bindgen]
pub fn demo_scan(side: &str, points: usize, seed: u32) -> Result<Scan, JsError> {
    let side = side_from(side)?;
    let t0 = now_ms();
    let layout = tankseg_synth::TankLayout::default();
    let params = tankseg_synth::demo_params(side, points, seed as u64);
    let scan = tankseg_synth::generate(&layout, &params, side).map_err(|e| JsError::new(&e))?;
    let truth = serde_json::to_string(&scan.truth).expect("truth serialises");
    Ok(Scan {
        name: "demo tank".into(),
        cloud: Cloud::new(DVec3::ZERO, scan.points),
        read_ms: now_ms() - t0,
        truth: Some(truth),
    })
}

/// The sample the page's largest scan (~100 M points) is segmented on, in its memory budget
/// (measured: 840 MiB at the peak for 10 M points whole). A smaller scan is segmented on as many
/// points as the budget allows ([`tankseg_core::max_segmented_within`]): a 10 M scan whole.
const PAGE_MAX_SEGMENTED: usize = 8_000_000;

/// The memory the page's compute module may fill: 3 GiB of its 4 GiB, the rest for the reader's
/// buffers and what a file carries besides positions and colours.
const PAGE_MEMORY_BYTES: u64 = 3 << 30;

/// The most points the page takes on (about 100 M).
fn page_budget() -> tankseg_formats::Budget {
    let max_segmented = PAGE_MAX_SEGMENTED as u64;
    tankseg_formats::Budget {
        max_points: tankseg_core::points_within(PAGE_MEMORY_BYTES, max_segmented),
        max_segmented,
        hint: "the page's compute module holds at most 4 GiB: segment bigger scans with the \
               tankseg command line, or thin the scan",
    }
}

/// Reads a scan (any format `tankseg-formats` reads) of `size` bytes through
/// `read_slice(offset, length) -> Uint8Array` (the worker answers with `FileReaderSync` on a slice
/// of the `File`: the file is never held whole).
/// `progress("reading", fraction)` follows the bytes read.
#[wasm_bindgen]
pub fn read_scan(
    name: &str,
    size: f64,
    read_slice: Function,
    progress: &Function,
) -> Result<Scan, JsError> {
    let t0 = now_ms();
    let size = size as u64;
    let file = reader::WorkerFile(reader::js_file(read_slice, size));
    let mut on_bytes = |bytes: u64, _points: u64| {
        report_progress(progress, Stage::Read, bytes as f32 / size.max(1) as f32)
    };
    let cloud = tankseg_formats::read(file, size, name, &page_budget(), &mut on_bytes)
        .map_err(|e| JsError::new(&format!("{name}: {e}")))?;
    Ok(Scan {
        name: name.to_string(),
        cloud,
        read_ms: now_ms() - t0,
        truth: None,
    })
}

/// Progress shared between the pipeline's threads and the worker: stage index and fraction, as
/// atomics (pool threads cannot call into the worker's JS).
#[derive(Default)]
struct SharedProgress {
    stage: AtomicU32,
    fraction_bits: AtomicU32,
}

impl Progress for SharedProgress {
    fn update(&self, stage: Stage, fraction: f32) -> bool {
        self.stage.store(stage.index() as u32, Ordering::Relaxed);
        self.fraction_bits
            .store(fraction.to_bits(), Ordering::Relaxed);
        true
    }
}

/// A segmentation under way (threaded build) or finished (one-thread build).
#[wasm_bindgen]
pub struct Job {
    progress: Arc<SharedProgress>,
    outcome: Arc<Mutex<Option<Result<SegmentResult, String>>>>,
}

#[wasm_bindgen]
impl Job {
    /// `[stage name, fraction, done]`.
    pub fn status(&self) -> js_sys::Array {
        let stage = Stage::ALL[self.progress.stage.load(Ordering::Relaxed) as usize];
        let fraction = f32::from_bits(self.progress.fraction_bits.load(Ordering::Relaxed));
        let done = self.outcome.lock().map(|o| o.is_some()).unwrap_or(true);
        js_sys::Array::of3(
            &stage.name().into(),
            &(fraction as f64).into(),
            &done.into(),
        )
    }

    /// The result, once `status` says done; an error says why the segmentation failed.
    pub fn take_result(&self) -> Result<SegmentResult, JsError> {
        let outcome = self
            .outcome
            .lock()
            .map_err(|_| JsError::new("the segmentation thread failed"))?
            .take();
        match outcome {
            Some(Ok(r)) => Ok(r),
            Some(Err(e)) => Err(JsError::new(&e)),
            None => Err(JsError::new("the segmentation has not finished")),
        }
    }
}

/// Segments `scan` (consumed: the cloud moves to the pipeline). `config_json` holds pipeline
/// parameters (empty: the paper's defaults). In the one-thread build `progress(stage, fraction)`
/// is called as the work goes; the threaded build reports through [`Job::status`].
#[wasm_bindgen]
pub fn start_segment(
    scan: Scan,
    side: &str,
    config_json: &str,
    progress: Function,
) -> Result<Job, JsError> {
    let side = side_from(side)?;
    let mut cfg: Config = if config_json.trim().is_empty() {
        Config::default()
    } else {
        serde_json::from_str(config_json)
            .map_err(|e| JsError::new(&format!("bad configuration: {e}")))?
    };
    let points = scan.cloud.points.len() as u64;
    let within = tankseg_core::max_segmented_within(PAGE_MEMORY_BYTES, points);
    cfg.sampling.max_points = cfg
        .sampling
        .max_points
        .min(within.max(PAGE_MAX_SEGMENTED as u64) as usize);
    let job = Job {
        progress: Arc::default(),
        outcome: Arc::default(),
    };
    let (shared, outcome) = (job.progress.clone(), job.outcome.clone());
    let work = move |progress: &dyn Progress| {
        let result = run(scan, side, &cfg, progress);
        *outcome
            .lock()
            .expect("no thread panics while holding the outcome") = Some(result);
    };
    #[cfg(feature = "threads")]
    {
        drop(progress);
        rayon::spawn(move || work(&*shared));
    }
    #[cfg(not(feature = "threads"))]
    work(&OneThreadProgress {
        shared,
        js: progress,
    });
    Ok(job)
}

/// Progress of the one-thread build: straight to the worker's JS callback.
#[cfg(not(feature = "threads"))]
struct OneThreadProgress {
    shared: Arc<SharedProgress>,
    js: Function,
}

// SAFETY: without the `threads` feature the module is built without atomics: there is one thread,
// so the JS function is never touched from another.
#[cfg(not(feature = "threads"))]
#[allow(unsafe_code)]
unsafe impl Sync for OneThreadProgress {}

#[cfg(not(feature = "threads"))]
impl Progress for OneThreadProgress {
    fn update(&self, stage: Stage, fraction: f32) -> bool {
        self.shared.update(stage, fraction);
        report_progress(&self.js, stage, fraction);
        true
    }
}

fn run(
    scan: Scan,
    side: Side,
    cfg: &Config,
    progress: &dyn Progress,
) -> Result<SegmentResult, String> {
    let t0 = now_ms();
    let clock = move || Duration::from_secs_f64((now_ms() - t0).max(0.0) / 1000.0);
    let input = tankseg_core::Scan {
        name: &scan.name,
        cloud: &scan.cloud,
        read_time: Some(Duration::from_secs_f64(scan.read_ms.max(0.0) / 1000.0)),
    };
    let outcome =
        tankseg_core::run(&input, side, cfg, progress, &clock).map_err(|e| e.to_string())?;
    Ok(SegmentResult::new(scan, outcome))
}

/// What the page gets back: the cloud with its labels (as arrays for the viewer) and the
/// contract's report (the viewer derives everything it draws from these).
#[wasm_bindgen]
pub struct SegmentResult {
    /// The scan's cloud, moved here from the job (points and attributes are not copied).
    cloud: Cloud,
    labels: Vec<u8>,
    instances: Vec<u16>,
    /// The findings' deviation map (m, NaN off plates), input order.
    deviation: Vec<f32>,
    report: String,
    truth: Option<String>,
}

impl SegmentResult {
    fn new(scan: Scan, outcome: Outcome) -> SegmentResult {
        let (seg, report) = (outcome.segmentation, outcome.report);
        SegmentResult {
            cloud: scan.cloud,
            labels: seg.labels.label,
            instances: seg.labels.instance,
            deviation: seg.findings.deviation,
            report: serde_json::to_string(&report).expect("report serialises"),
            truth: scan.truth,
        }
    }
}

#[wasm_bindgen]
impl SegmentResult {
    /// x, y, z per point, f32, relative to [`SegmentResult::offset`] (input order).
    pub fn positions(&self) -> Float32Array {
        // Copied once, into JS: no flat copy in the module's memory (1.2 GB at 100 M points).
        Float32Array::from(bytemuck::cast_slice::<_, f32>(&self.cloud.points))
    }
    pub fn labels(&self) -> Uint8Array {
        Uint8Array::from(&self.labels[..])
    }
    pub fn instances(&self) -> Uint16Array {
        Uint16Array::from(&self.instances[..])
    }

    /// Per point, the signed deviation from its plate, m (NaN off plates), input order.
    pub fn deviation(&self) -> Float32Array {
        Float32Array::from(&self.deviation[..])
    }
    /// The input coordinates of local (0, 0, 0).
    pub fn offset(&self) -> Vec<f64> {
        self.cloud.offset.to_array().to_vec()
    }
    /// report.json (the output contract).
    pub fn report_json(&self) -> String {
        self.report.clone()
    }
    pub fn truth_json(&self) -> Option<String> {
        self.truth.clone()
    }
    /// The scan's intensity per point (0–1), when the file had it.
    pub fn intensity(&self) -> Option<Float32Array> {
        self.cloud
            .attributes
            .intensity
            .as_deref()
            .map(Float32Array::from)
    }
    /// The scan's RGB per point (3 bytes), when the file had it.
    pub fn colour(&self) -> Option<Uint8Array> {
        let colour = self.cloud.attributes.colour.as_ref()?;
        Some(Uint8Array::from(bytemuck::cast_slice::<_, u8>(colour)))
    }
}
