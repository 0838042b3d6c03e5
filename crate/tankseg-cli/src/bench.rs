//! `tankseg bench`: end-to-end timing (read, all stages, write report and labels), medians over runs,
//! and peak resident memory per run.

use crate::segment;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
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

pub fn run(points: usize, runs: usize, scan: Option<&Path>, side: Side) -> Result<(), String> {
    let dir = std::env::temp_dir().join("tankseg-bench");
    std::fs::create_dir_all(&dir).map_err(|e| e.to_string())?;
    let path: PathBuf = match scan {
        Some(p) => p.to_path_buf(),
        None => {
            let p = dir.join(format!("tank-{points}.ply"));
            if !p.exists() {
                eprintln!("generating a {points}-point scan into {} …", p.display());
                let s = tankseg_synth::generate(
                    &TankLayout::default(),
                    &ScanParams {
                        points,
                        ..Default::default()
                    },
                    side,
                )?;
                crate::write_with(&p, |w| {
                    tankseg_formats::ply::write_points(w, Default::default(), &s.points)
                })?;
            }
            p
        }
    };
    let threads = rayon::current_num_threads();
    let mut stage_ms: BTreeMap<String, Vec<f64>> = BTreeMap::new();
    let (mut totals, mut peaks) = (Vec::new(), Vec::new());
    for r in 0..runs.max(1) {
        reset_peak_rss();
        let t0 = Instant::now();
        let out = segment(
            &path,
            side,
            Some(&dir.join("report.json")),
            Some(&dir.join("labels.ply")),
            None,
        )?;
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
    for k in [
        "read",
        "preprocess",
        "frame",
        "hull",
        "hopper",
        "webframes",
        "stringers",
        "labels",
        "write",
    ] {
        if let Some(v) = stage_ms.get(k) {
            println!("  {k:<11} median {:>8.0} ms", median(v.clone()));
        }
    }
    println!(
        "  {:<11} median {:>8.0} ms (end to end: read, all stages, write report and labels)",
        "total",
        median(totals)
    );
    println!(
        "  peak RSS    median {:.2} GB, max {:.2} GB",
        median(peaks.clone()),
        peaks.iter().cloned().fold(0.0, f64::max)
    );
    Ok(())
}
