//! `tankseg`: segment cargo-tank scans, generate synthetic ones, benchmark the pipeline.

mod args;
mod bench;
mod summary;
mod text;

use args::{Cli, Command, GenerateArgs, ShareArgs};
use clap::Parser;
use indicatif::{ProgressBar, ProgressStyle};
use std::path::Path;
use std::process::ExitCode;
use std::sync::Mutex;
use std::time::Instant;
use tankseg_core::{Cloud, Config, Outcome, Progress, Scan, Side, Stage};
use tankseg_formats::Budget;
use tankseg_synth::{Drift, ScanParams, TankLayout};

/// The pipeline allocates and frees arrays of tens of megabytes stage after stage. glibc maps each
/// such block afresh and unmaps it when freed, so every stage pays the page faults again (measured:
/// 5 % of a 10 M-point run). Serving them from the heap, which keeps freed memory, reuses the pages.
/// Every command does this, not only the bench: the bench measures what `segment` does.
fn keep_freed_memory() {
    #[cfg(all(target_os = "linux", target_env = "gnu"))]
    // SAFETY: mallopt only sets allocator parameters; called before any thread starts.
    #[allow(unsafe_code)]
    unsafe {
        libc::mallopt(libc::M_MMAP_THRESHOLD, 1 << 30);
        libc::mallopt(libc::M_TRIM_THRESHOLD, 1 << 30);
    }
}

fn main() -> ExitCode {
    keep_freed_memory();
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Segment {
            scan,
            side,
            report,
            labels,
            config,
            max_points,
        } => segment(
            &scan,
            side,
            report.as_deref(),
            labels.as_deref(),
            config.as_deref(),
            &budget(max_points),
        )
        .map(|_| ()),
        Command::Generate(args) => generate(args),
        Command::Convert {
            input,
            output,
            max_points,
        } => convert(&input, &output, &budget(max_points)),
        Command::Share(args) => share(args),
        Command::Bench {
            points,
            runs,
            scan,
            side,
            formats: false,
        } => bench::run(points, runs, scan.as_deref(), side),
        Command::Bench {
            points,
            runs,
            formats: true,
            ..
        } => bench::formats(points, runs),
        Command::Demo { points, side } => demo(points, side),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {}", text::printable(&e));
            ExitCode::from(2)
        }
    }
}

/// A progress bar on stderr naming the current stage (hidden when stderr is not a terminal).
struct Bar {
    bar: ProgressBar,
    stage: Mutex<Option<Stage>>,
}

impl Bar {
    fn new() -> Bar {
        let bar = ProgressBar::new(1000);
        bar.set_style(
            ProgressStyle::with_template("{spinner} {msg:>20} [{bar:40}] {percent:>3}% {elapsed}")
                .unwrap()
                .progress_chars("=> "),
        );
        Bar {
            bar,
            stage: Mutex::new(None),
        }
    }

    fn finish(&self) {
        self.bar.finish_and_clear();
    }
}

impl Progress for Bar {
    fn update(&self, stage: Stage, fraction: f32) -> bool {
        let mut current = self.stage.lock().unwrap();
        if *current != Some(stage) {
            *current = Some(stage);
            self.bar.set_message(stage.name());
        }
        self.bar
            .set_position((fraction.clamp(0.0, 1.0) * 1000.0) as u64);
        true
    }
}

pub fn load_config(path: Option<&Path>) -> Result<Config, String> {
    let Some(path) = path else {
        return Ok(Config::default());
    };
    let text = std::fs::read_to_string(path)
        .map_err(|e| format!("cannot read the config {}: {e}", path.display()))?;
    let cfg: Config =
        serde_json::from_str(&text).map_err(|e| format!("bad config {}: {e}", path.display()))?;
    cfg.validate()
        .map_err(|e| format!("bad config {}: {e}", path.display()))?;
    Ok(cfg)
}

/// How many points a run may take on: `--max-points`, else what this machine's memory allows
/// (scans above the default `sampling.max_points` are segmented on a sample of that many).
pub fn budget(max_points: Option<u64>) -> Budget {
    let max_segmented = Budget::default().max_segmented;
    match max_points {
        Some(max_points) => Budget {
            max_points,
            max_segmented,
            hint: "raise --max-points if the machine has the memory, or thin the scan",
        },
        None => Budget {
            max_points: machine_points(max_segmented),
            max_segmented,
            hint: "the default is what this machine's memory allows; --max-points N overrides it",
        },
    }
}

/// The points four fifths of this machine's memory take on.
fn machine_points(max_segmented: u64) -> u64 {
    let total_kib = std::fs::read_to_string("/proc/meminfo").ok().and_then(|m| {
        let line = m.lines().find(|l| l.starts_with("MemTotal:"))?;
        line.split_whitespace().nth(1)?.parse::<u64>().ok()
    });
    match total_kib {
        Some(kib) => tankseg_core::points_within(kib * 1024 / 5 * 4, max_segmented),
        None => Budget::default().max_points,
    }
}

/// The name a scan's report gives it: its file name.
fn display_name(path: &Path) -> String {
    path.file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default()
}

/// Reads a scan and runs the pipeline on it: the frame `segment`, `share` and `bench` share.
fn read_and_run(
    path: &Path,
    side: Side,
    cfg: &Config,
    budget: &Budget,
    bar: &Bar,
) -> Result<(Cloud, Outcome), String> {
    let t0 = Instant::now();
    let cloud = read_scan(path, budget, bar)?;
    let name = display_name(path);
    let scan = Scan {
        name: &name,
        cloud: &cloud,
        read_time: Some(t0.elapsed()),
    };
    let outcome = run_pipeline(&scan, side, cfg, bar).map_err(|e| {
        bar.finish();
        format!("{}: {e}", path.display())
    })?;
    Ok((cloud, outcome))
}

/// The pipeline on a scan in memory, timed by this process's clock.
fn run_pipeline(scan: &Scan, side: Side, cfg: &Config, bar: &Bar) -> tankseg_core::Result<Outcome> {
    let start = Instant::now();
    let clock = move || start.elapsed();
    tankseg_core::run(scan, side, cfg, bar, &clock)
}

/// Segments a scan, writing report.json and the labels where asked.
pub fn segment(
    scan: &Path,
    side: Side,
    report_path: Option<&Path>,
    labels_path: Option<&Path>,
    config: Option<&Path>,
    budget: &Budget,
) -> Result<Outcome, String> {
    let cfg = load_config(config)?;
    if let Some(path) = labels_path {
        // Before the work, not after it.
        tankseg_formats::LabelsFormat::of(&path.to_string_lossy())
            .map_err(|e| format!("{}: {e}", path.display()))?;
    }
    let bar = Bar::new();
    let (cloud, mut outcome) = read_and_run(scan, side, &cfg, budget, &bar)?;
    let t_write = Instant::now();
    bar.update(Stage::Write, 0.0);
    if let Some(path) = labels_path {
        let s = &outcome.segmentation;
        let per_point = tankseg_formats::PointLabels {
            labels: &s.labels.label,
            instances: &s.labels.instance,
            deviation: Some(&s.findings.deviation),
        };
        tankseg_formats::write_labels_path(path, cloud.offset, &cloud.points, per_point)
            .map_err(|e| format!("cannot write {}: {e}", path.display()))?;
    }
    outcome.report.set_time(Stage::Write, t_write.elapsed());
    if let Some(path) = report_path {
        let json = serde_json::to_string_pretty(&outcome.report).expect("report serialises");
        std::fs::write(path, json + "\n")
            .map_err(|e| format!("cannot write {}: {e}", path.display()))?;
    }
    bar.finish();
    summary::print(&outcome.report);
    Ok(outcome)
}

/// Reads a scan in any format, with the read stage on the progress bar.
fn read_scan(scan: &Path, budget: &Budget, bar: &Bar) -> Result<Cloud, String> {
    let len = std::fs::metadata(scan).map(|m| m.len()).unwrap_or(1).max(1);
    tankseg_formats::read_path(scan, budget, &mut |bytes, _| {
        bar.update(Stage::Read, bytes as f32 / len as f32);
    })
    .map_err(|e| format!("{}: {e}", scan.display()))
}

fn share(a: ShareArgs) -> Result<(), String> {
    use tankseg_formats::bundle;
    let cfg = load_config(a.config.as_deref())?;
    let bar = Bar::new();
    let (cloud, outcome) = read_and_run(&a.scan, a.side, &cfg, &budget(a.max_points), &bar)?;
    bar.finish();
    let report = serde_json::to_value(&outcome.report).expect("report serialises");
    let meta = bundle::Meta {
        report,
        info: bundle::Info {
            title: a.title,
            vessel: a.vessel,
            tank: a.tank,
            date: a.date,
        },
        cad: bundle::Cad {
            webframe_spacing_m: a.cad_webframe,
            stringer_spacings_m: a.cad_stringers,
            tolerance_m: a.tolerance,
        },
        ..Default::default()
    };
    let keep = bundle::decimate(cloud.points.len(), a.points);
    let labels = &outcome.segmentation.labels;
    let mut out = Vec::new();
    bundle::write(
        &mut out,
        meta,
        cloud.offset,
        &cloud.points,
        &labels.label,
        &labels.instance,
        Some(&outcome.segmentation.findings.deviation),
        &keep,
    )
    .map_err(|e| e.to_string())?;
    std::fs::write(&a.out, &out).map_err(|e| format!("cannot write {}: {e}", a.out.display()))?;
    eprintln!(
        "wrote {} ({} of {} points, {:.1} MB)",
        text::printable(&a.out.display().to_string()),
        keep.len(),
        cloud.points.len(),
        out.len() as f64 / 1e6
    );
    Ok(())
}

fn convert(input: &Path, output: &Path, budget: &Budget) -> Result<(), String> {
    let bar = Bar::new();
    let cloud = read_scan(input, budget, &bar)?;
    bar.finish();
    let points: Vec<glam::DVec3> = cloud
        .points
        .iter()
        .map(|p| cloud.offset + p.as_dvec3())
        .collect();
    tankseg_formats::write_path(output, &points)
        .map_err(|e| format!("{}: {e}", output.display()))?;
    eprintln!(
        "wrote {} points to {}",
        points.len(),
        text::printable(&output.display().to_string())
    );
    Ok(())
}

pub fn write_with(
    path: &Path,
    f: impl FnOnce(&mut dyn std::io::Write) -> std::io::Result<()>,
) -> Result<(), String> {
    let file = std::fs::File::create(path)
        .map_err(|e| format!("cannot create {}: {e}", path.display()))?;
    let mut w = std::io::BufWriter::with_capacity(1 << 20, file);
    f(&mut w)
        .and_then(|_| std::io::Write::flush(&mut w))
        .map_err(|e| format!("cannot write {}: {e}", path.display()))
}

fn generate(a: GenerateArgs) -> Result<(), String> {
    let mut layout = TankLayout {
        webframes: a.webframes,
        webframe_spacing_m: a.webframe_spacing,
        length_m: a.length,
        width_m: a.width,
        height_m: a.height,
        hopper_height_m: a.hopper_height,
        hopper_width_m: a.hopper_width,
        stringer_walls: a.stringer_walls,
        ..Default::default()
    };
    if let Some(z) = a.stringers {
        layout.stringer_heights_m = z;
    }
    layout.inner_stringer_heights_m = a.inner_stringers;
    for (value, field) in [
        (a.stringer_width, &mut layout.stringer_width_m),
        (a.ring_depth, &mut layout.ring_depth_m),
        (a.face_plate, &mut layout.face_plate_width_m),
        (a.stiffener_spacing, &mut layout.stiffener_spacing_m),
        (a.stiffener_depth, &mut layout.stiffener_depth_m),
    ] {
        if let Some(v) = value {
            *field = v;
        }
    }
    let drift = match a.drift.as_deref() {
        None => Drift::default(),
        Some([t, yaw]) => Drift {
            translation_m: *t,
            yaw_deg: *yaw,
            step_m: 0.0,
        },
        Some([t, yaw, step]) => Drift {
            translation_m: *t,
            yaw_deg: *yaw,
            step_m: *step,
        },
        Some(_) => {
            return Err(
                "--drift takes two or three numbers: translation in m, yaw in degrees and a jump half-way in m, e.g. 0.25,0.5 or 0,0,0.25"
                    .into(),
            )
        }
    };
    let params = ScanParams {
        points: a.points,
        seed: a.seed,
        range_noise_m: a.noise,
        outlier_fraction: a.outliers,
        waviness_m: a.waviness,
        drift,
        top_stringer_coverage: a.top_stringer_coverage,
        random_pose: true,
        unscanned: a.unscanned,
        dents: a
            .dent
            .into_iter()
            .chain(if a.demo_dents {
                tankseg_synth::Dent::demo(a.side)
            } else {
                Vec::new()
            })
            .collect(),
    };
    let scan = tankseg_synth::generate(&layout, &params, a.side)?;
    write_with(&a.out, |w| {
        tankseg_formats::ply::write_points(w, Default::default(), &scan.points)
    })?;
    if let Some(p) = &a.truth {
        let json = serde_json::to_string_pretty(&scan.truth).expect("truth serialises");
        std::fs::write(p, json + "\n").map_err(|e| format!("cannot write {}: {e}", p.display()))?;
    }
    if let Some(p) = &a.truth_labels {
        write_with(p, |w| {
            tankseg_formats::ply::write_labels(
                w,
                Default::default(),
                &scan.points,
                &scan.labels,
                &scan.instances,
                None,
            )
        })?;
    }
    eprintln!(
        "wrote {} points of a {} tank ({} webframes, {} stringer decks) to {}",
        scan.points.len(),
        a.side.name(),
        layout.webframes,
        layout.stringer_levels().len(),
        text::printable(&a.out.display().to_string())
    );
    Ok(())
}

fn demo(points: usize, side: Side) -> Result<(), String> {
    let layout = TankLayout::default();
    let params = ScanParams {
        points,
        dents: tankseg_synth::Dent::demo(side),
        ..Default::default()
    };
    eprintln!(
        "generating the demo tank: {points} points, {} side…",
        side.name()
    );
    let generated = tankseg_synth::generate(&layout, &params, side)?;
    let cloud = Cloud::new(Default::default(), generated.points);
    let scan = Scan {
        name: "demo tank",
        cloud: &cloud,
        read_time: None,
    };
    let bar = Bar::new();
    let outcome = run_pipeline(&scan, side, &Config::default(), &bar).map_err(|e| e.to_string())?;
    bar.finish();
    summary::print(&outcome.report);
    let fmt = |v: &[f64]| {
        v.iter()
            .map(|x| format!("{x:.2}"))
            .collect::<Vec<_>>()
            .join(", ")
    };
    println!(
        "truth: webframe spacings {} m; stringer spacings {} m",
        fmt(&generated.truth.webframe_spacings),
        fmt(&generated.truth.stringer_spacings)
    );
    for d in &generated.truth.scan.dents {
        println!(
            "truth: {} {:+.0} mm, radius {:.1} m, at ({:.1}, {:.1}, {:.1}) m in the tank frame",
            d.class,
            d.depth_m * 1000.0,
            d.radius_m,
            d.centre_m[0],
            d.centre_m[1],
            d.centre_m[2]
        );
    }
    Ok(())
}
