//! `tankseg bench`: end-to-end timing (read, all stages, write report and labels), medians over runs,
//! and peak resident memory per run.

use crate::failure::Failure;
use crate::segment;
use std::alloc::{GlobalAlloc, Layout, System};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicIsize, Ordering};
use std::time::Instant;
use tankseg_core::Side;
use tankseg_synth::{ScanParams, TankLayout};

/// Peak resident set size of this process since the last reset, bytes (Linux; `None` elsewhere).
fn peak_rss() -> Option<u64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    line.split_whitespace()
        .nth(1)?
        .parse::<u64>()
        .ok()
        .map(|kb| kb * 1024)
}

/// Resets the peak RSS counter so each run is measured alone (Linux ≥ 4.0).
fn reset_peak_rss() {
    let _ = std::fs::write("/proc/self/clear_refs", "5");
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

fn bench_dir() -> Result<PathBuf, Failure> {
    let dir = std::env::temp_dir().join("tankseg-bench");
    std::fs::create_dir_all(&dir).map_err(|e| Failure::writing(&dir, e))?;
    Ok(dir)
}

/// The generated demo-tank scan of `points` points (cached in the temp folder).
fn generated_scan(points: usize, side: Side) -> Result<PathBuf, Failure> {
    let p = bench_dir()?.join(format!("tank-{points}-{}.ply", side.name()));
    if !p.exists() {
        eprintln!("generating a {points}-point scan into {} …", p.display());
        let params = ScanParams {
            points,
            ..Default::default()
        };
        let s = tankseg_synth::generate(&TankLayout::default(), &params, side)?;
        crate::write_with(&p, |w| {
            tankseg_formats::ply::write_points(w, Default::default(), &s.points)
        })?;
    }
    Ok(p)
}

/// Counts heap bytes in use and their peak, so a reader's own memory is measured exactly (RSS
/// cannot tell: the allocator keeps pages that earlier runs freed). It has to be the process's
/// allocator, but it counts only while `bench --formats` measures a read.
struct CountingAllocator;

#[global_allocator]
static ALLOCATOR: CountingAllocator = CountingAllocator;

static COUNTING: AtomicBool = AtomicBool::new(false);
static HEAP_NOW: AtomicIsize = AtomicIsize::new(0);
static HEAP_PEAK: AtomicIsize = AtomicIsize::new(0);

fn count(grown: isize) {
    if COUNTING.load(Ordering::Relaxed) {
        let now = HEAP_NOW.fetch_add(grown, Ordering::Relaxed) + grown;
        HEAP_PEAK.fetch_max(now, Ordering::Relaxed);
    }
}

// SAFETY: every call goes to the system allocator with the caller's own arguments; the counting
// beside it touches only atomics.
#[allow(unsafe_code)]
unsafe impl GlobalAlloc for CountingAllocator {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        // SAFETY: as the trait's contract, passed on.
        let p = unsafe { System.alloc(layout) };
        if !p.is_null() {
            count(layout.size() as isize);
        }
        p
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: as the trait's contract, passed on.
        unsafe { System.dealloc(ptr, layout) };
        count(-(layout.size() as isize));
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        // SAFETY: as the trait's contract, passed on.
        let p = unsafe { System.realloc(ptr, layout, new_size) };
        if !p.is_null() {
            // Count the moment both blocks may exist, as a copying realloc has them.
            count(new_size as isize);
            count(-(layout.size() as isize));
        }
        p
    }
}

/// Reading throughput per format: the generated scan converted to each, read `runs` times; median
/// MB/s, and the peak heap of the read over the decoded cloud's own size (12 bytes a point, plus
/// the attributes the file carried).
pub fn formats(points: usize, runs: usize) -> Result<(), Failure> {
    let ply = generated_scan(points, Side::Starboard)?;
    let dir = bench_dir()?;
    let budget = crate::budget::budget(None, &tankseg_core::Config::default());
    let cloud = tankseg_formats::read_path(&ply, &budget, &mut |_, _| {})
        .map_err(|e| Failure::Internal(e.to_string()))?;
    let world: Vec<glam::DVec3> = cloud
        .points
        .iter()
        .map(|p| cloud.offset + p.as_dvec3())
        .collect();
    drop(cloud);
    println!("\nreading {points} points, median of {} runs", runs.max(1));
    println!("  format        MB         ms      MB/s  peak heap / decoded cloud");
    for ext in ["ply", "las", "laz", "e57", "pcd", "xyz"] {
        let path = if ext == "ply" {
            ply.clone()
        } else {
            dir.join(format!("tank-{points}.{ext}"))
        };
        if !path.exists() {
            eprintln!("writing {} …", path.display());
            tankseg_formats::write_path(&path, &world)
                .map_err(|e| Failure::Internal(e.to_string()))?;
        }
        let mb = std::fs::metadata(&path)
            .map_err(|e| Failure::Internal(e.to_string()))?
            .len() as f64
            / 1e6;
        let (mut times, mut ratios) = (Vec::new(), Vec::new());
        for _ in 0..runs.max(1) {
            // Counted from zero: what the read allocates, less what it frees.
            HEAP_NOW.store(0, Ordering::Relaxed);
            HEAP_PEAK.store(0, Ordering::Relaxed);
            COUNTING.store(true, Ordering::Relaxed);
            let t0 = Instant::now();
            let read = tankseg_formats::read_path(&path, &budget, &mut |_, _| {});
            times.push(t0.elapsed().as_secs_f64() * 1000.0);
            COUNTING.store(false, Ordering::Relaxed);
            let cloud = read.map_err(|e| Failure::Internal(e.to_string()))?;
            let a = &cloud.attributes;
            let decoded = (cloud.points.len() * 12
                + a.intensity.as_ref().map_or(0, |v| v.len() * 4)
                + a.colour.as_ref().map_or(0, |v| v.len() * 3)
                + a.normals.as_ref().map_or(0, |v| v.len() * 12)) as f64;
            ratios.push(HEAP_PEAK.load(Ordering::Relaxed) as f64 / decoded);
        }
        let ms = median(times);
        println!(
            "  {ext:<6} {mb:>9.0} {ms:>10.0} {:>9.0}  {:.2}",
            mb / (ms / 1000.0),
            median(ratios)
        );
    }
    Ok(())
}

/// What a benchmark measured: medians over its runs.
pub struct Medians {
    pub total_s: f64,
    pub peak_rss_gb: f64,
}

impl Medians {
    /// The gates `--max-seconds` and `--max-rss-gb`: over either is a failure (exit 4, a budget).
    pub fn within(&self, max_seconds: Option<f64>, max_rss_gb: Option<f64>) -> Result<(), Failure> {
        let mut over = Vec::new();
        if let Some(max) = max_seconds.filter(|&max| self.total_s > max) {
            over.push(format!(
                "the median end-to-end time {:.2} s is over --max-seconds {max}",
                self.total_s
            ));
        }
        if let Some(max) = max_rss_gb.filter(|&max| self.peak_rss_gb > max) {
            over.push(format!(
                "the median peak RSS {:.2} GB is over --max-rss-gb {max}",
                self.peak_rss_gb
            ));
        }
        if over.is_empty() {
            Ok(())
        } else {
            Err(Failure::Budget(format!(
                "benchmark gate: {}",
                over.join("; ")
            )))
        }
    }
}

pub fn run(
    points: usize,
    runs: usize,
    scan: Option<&Path>,
    side: Side,
) -> Result<Medians, Failure> {
    let dir = bench_dir()?;
    let path: PathBuf = match scan {
        Some(p) => p.to_path_buf(),
        None => generated_scan(points, side)?,
    };
    let threads = rayon::current_num_threads();
    let mut stage_ms: BTreeMap<String, Vec<f64>> = BTreeMap::new();
    let (mut totals, mut peaks) = (Vec::new(), Vec::new());
    for r in 0..runs.max(1) {
        reset_peak_rss();
        let t0 = Instant::now();
        let (report, labels) = (dir.join("report.json"), dir.join("labels.ply"));
        let outputs = crate::Outputs {
            report: Some(&report),
            labels: Some(&labels),
            members: None,
        };
        let out = segment(&path, side, &outputs, &crate::args::RunArgs::default())?;
        let total = t0.elapsed().as_secs_f64() * 1000.0;
        for (k, v) in &out.report.timings_ms {
            stage_ms.entry(k.clone()).or_default().push(*v);
        }
        drop(out);
        totals.push(total);
        let peak = peak_rss().unwrap_or(0);
        peaks.push(peak as f64 / 1e9);
        eprintln!(
            "run {}: {total:.0} ms, peak RSS {:.2} GB",
            r + 1,
            peak as f64 / 1e9
        );
    }
    println!(
        "\nbenchmark: {} ({} runs, {threads} threads)",
        path.display(),
        runs.max(1)
    );
    for k in tankseg_core::Stage::ALL.map(tankseg_core::Stage::key) {
        if let Some(v) = stage_ms.get(k) {
            println!("  {k:<11} median {:>8.0} ms", median(v.clone()));
        }
    }
    let medians = Medians {
        total_s: median(totals) / 1000.0,
        peak_rss_gb: median(peaks.clone()),
    };
    println!(
        "  {:<11} median {:>8.0} ms (end to end: read, all stages, write report and labels)",
        "total",
        medians.total_s * 1000.0
    );
    println!(
        "  peak RSS    median {:.2} GB, max {:.2} GB",
        medians.peak_rss_gb,
        peaks.iter().cloned().fold(0.0, f64::max)
    );
    Ok(medians)
}
