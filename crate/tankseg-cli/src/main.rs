//! `tankseg`: segment cargo-tank scans, generate synthetic ones, benchmark the pipeline.

mod bench;
mod summary;

use clap::{Args, Parser, Subcommand};
use indicatif::{ProgressBar, ProgressStyle};
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::Mutex;
use std::time::Instant;
use tankseg_core::{Config, Progress, Side, Stage};
use tankseg_synth::{Drift, ScanParams, TankLayout};

#[global_allocator]
static ALLOCATOR: bench::CountingAllocator = bench::CountingAllocator;

#[derive(Parser)]
#[command(
    name = "tankseg",
    version,
    about = "Semantic segmentation of LiDAR scans of ship cargo tanks"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Segment a scan: hull surfaces, webframes, stringer decks; print a summary, write report and labels.
    Segment {
        /// The scan: PLY, LAS/LAZ, E57, PCD or XYZ/CSV/TXT (detected from the content).
        scan: PathBuf,
        /// Which side of the ship the tank is on: port or starboard.
        #[arg(long)]
        side: Side,
        /// Write report.json (the output contract) here.
        #[arg(long)]
        report: Option<PathBuf>,
        /// Write the per-point labels here: `.ply` (the contract's labels PLY), or `.las` / `.laz`
        /// (classification 64 + label, instance in the point source ID, segment colours in RGB).
        #[arg(long)]
        labels: Option<PathBuf>,
        /// Pipeline parameters (JSON; missing fields keep the paper's defaults).
        #[arg(long)]
        config: Option<PathBuf>,
    },
    /// Generate a synthetic drone scan of a cargo tank, with its exact truth.
    Generate(GenerateArgs),
    /// Segment a scan and write a results bundle (.tankseg) a ship owner can open in the page.
    Share(ShareArgs),
    /// Convert a scan to another format (by the output's extension: ply, las, laz, pcd, xyz, csv, e57).
    Convert { input: PathBuf, output: PathBuf },
    /// Time every stage on a generated scan (default 10 M points): medians and peak memory.
    Bench {
        #[arg(long, default_value_t = 10_000_000)]
        points: usize,
        #[arg(long, default_value_t = 3)]
        runs: usize,
        /// Benchmark this scan instead of a generated one (needs --side).
        #[arg(long)]
        scan: Option<PathBuf>,
        #[arg(long, default_value = "starboard")]
        side: Side,
        /// Time reading the scan in every format instead (throughput and memory per format).
        #[arg(long)]
        formats: bool,
    },
    /// Generate the built-in demo tank, segment it and compare with its truth.
    Demo {
        #[arg(long, default_value_t = 2_000_000)]
        points: usize,
        #[arg(long, default_value = "starboard")]
        side: Side,
    },
}

#[derive(Args)]
struct ShareArgs {
    scan: PathBuf,
    #[arg(long)]
    side: Side,
    #[arg(long)]
    out: PathBuf,
    /// Points kept in the bundle (an even sample of the cloud).
    #[arg(long, default_value_t = 2_000_000)]
    points: usize,
    #[arg(long, default_value = "")]
    title: String,
    #[arg(long, default_value = "")]
    vessel: String,
    #[arg(long, default_value = "")]
    tank: String,
    #[arg(long, default_value = "")]
    date: String,
    /// Drawing values: the webframe spacing, and the stringer spacings top first (m).
    #[arg(long, default_value = "")]
    cad_webframe: String,
    #[arg(long, default_value = "")]
    cad_stringers: String,
    #[arg(long, default_value = "0.01")]
    tolerance: String,
    #[arg(long)]
    config: Option<PathBuf>,
}

#[derive(Args)]
struct GenerateArgs {
    #[arg(long)]
    side: Side,
    #[arg(long, default_value_t = 1_000_000)]
    points: usize,
    #[arg(long, default_value_t = 1)]
    seed: u64,
    #[arg(long, default_value_t = 5)]
    webframes: usize,
    #[arg(long, default_value_t = 4.85)]
    webframe_spacing: f32,
    /// Stringer deck heights above the bottom, m, top first (e.g. 19.5,13.97,8.44,5.24).
    #[arg(long, value_delimiter = ',')]
    stringers: Option<Vec<f32>>,
    /// Tank length, m (default: the webframes' span plus 2.8 m at each end).
    #[arg(long)]
    length: Option<f32>,
    /// Tank width (between the side shells) and height (bottom to deck), m.
    #[arg(long, default_value_t = 18.0)]
    width: f32,
    #[arg(long, default_value_t = 22.0)]
    height: f32,
    /// Walls the stringer decks run along: sides, bulkheads or all.
    #[arg(long, default_value = "sides")]
    stringer_walls: tankseg_synth::StringerWalls,
    /// Hopper: how far it rises up the outer side and reaches in along the bottom, m.
    #[arg(long, default_value_t = 3.5)]
    hopper_height: f32,
    #[arg(long, default_value_t = 3.5)]
    hopper_width: f32,
    /// Range noise σ, m.
    #[arg(long, default_value_t = 0.02)]
    noise: f32,
    /// Share of outlier points.
    #[arg(long, default_value_t = 0.02)]
    outliers: f32,
    /// Odometry drift at the end of the flight: translation in m and yaw in degrees, e.g. 0.25,0.5.
    #[arg(long, value_delimiter = ',')]
    drift: Option<Vec<f32>>,
    /// Waviness of the plates, m.
    #[arg(long, default_value_t = 0.0)]
    waviness: f32,
    /// Share of the top stringer deck's points kept (sparse coverage).
    #[arg(long, default_value_t = 1.0)]
    top_stringer_coverage: f32,
    #[arg(long)]
    out: PathBuf,
    #[arg(long)]
    truth: Option<PathBuf>,
    #[arg(long)]
    truth_labels: Option<PathBuf>,
}

/// The pipeline allocates and frees arrays of tens of megabytes stage after stage. glibc maps each
/// such block afresh and unmaps it when freed, so every stage pays the page faults again (measured:
/// 5 % of a 10 M-point run). Serving them from the heap, which keeps freed memory, reuses the pages.
fn keep_freed_memory() {
    #[cfg(all(target_os = "linux", target_env = "gnu"))]
    // SAFETY: mallopt only sets allocator parameters; called before any thread starts.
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
        } => segment(
            &scan,
            side,
            report.as_deref(),
            labels.as_deref(),
            config.as_deref(),
        )
        .map(|_| ()),
        Command::Generate(args) => generate(args),
        Command::Convert { input, output } => convert(&input, &output),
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
            eprintln!("error: {e}");
            ExitCode::from(2)
        }
    }
}

/// A progress bar on stderr naming the current stage (hidden when stderr is not a terminal).
pub struct Bar {
    bar: ProgressBar,
    stage: Mutex<Option<Stage>>,
}

impl Bar {
    pub fn new() -> Bar {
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

    pub fn finish(&self) {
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

pub struct Outcome {
    pub segmentation: tankseg_core::Segmentation,
    pub report: tankseg_core::Report,
}

pub fn segment(
    scan: &Path,
    side: Side,
    report_path: Option<&Path>,
    labels_path: Option<&Path>,
    config: Option<&Path>,
) -> Result<Outcome, String> {
    let cfg = load_config(config)?;
    let bar = Bar::new();
    let t0 = Instant::now();
    let cloud = read_scan(scan, &bar)?;
    let read_time = t0.elapsed();
    let start = Instant::now();
    let clock = move || start.elapsed();
    let seg = tankseg_core::segment(&cloud, side, &cfg, &bar, &clock).map_err(|e| {
        bar.finish();
        format!("{}: {e}", scan.display())
    })?;
    let name = scan
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let t_write = Instant::now();
    bar.update(Stage::Write, 0.0);
    if let Some(path) = labels_path {
        write_labels(path, &cloud, &seg)?;
    }
    let write_time = t_write.elapsed();
    let report = seg.report(
        &name,
        &[(Stage::Read, read_time), (Stage::Write, write_time)],
    );
    if let Some(path) = report_path {
        let json = serde_json::to_string_pretty(&report).expect("report serialises");
        std::fs::write(path, json + "\n")
            .map_err(|e| format!("cannot write {}: {e}", path.display()))?;
    }
    bar.finish();
    summary::print(&report);
    Ok(Outcome {
        segmentation: seg,
        report,
    })
}

/// Reads a scan in any format, with the read stage on the progress bar.
fn read_scan(scan: &Path, bar: &Bar) -> Result<tankseg_core::Cloud, String> {
    let len = std::fs::metadata(scan).map(|m| m.len()).unwrap_or(1).max(1);
    tankseg_formats::read_path(scan, &mut |bytes, _| {
        bar.update(Stage::Read, bytes as f32 / len as f32);
    })
    .map_err(|e| format!("{}: {e}", scan.display()))
}

fn share(a: ShareArgs) -> Result<(), String> {
    use tankseg_formats::bundle;
    let cloud = read_scan(&a.scan, &Bar::new())?;
    let cfg = load_config(a.config.as_deref())?;
    let bar = Bar::new();
    let start = Instant::now();
    let seg = tankseg_core::segment(&cloud, a.side, &cfg, &bar, &move || start.elapsed())
        .map_err(|e| format!("{}: {e}", a.scan.display()))?;
    bar.finish();
    let name = a
        .scan
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let report = serde_json::to_value(seg.report(&name, &[])).expect("report serialises");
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
    let mut out = Vec::new();
    bundle::write(
        &mut out,
        meta,
        cloud.offset,
        &cloud.points,
        &seg.labels.label,
        &seg.labels.instance,
        &keep,
    )
    .map_err(|e| e.to_string())?;
    std::fs::write(&a.out, &out).map_err(|e| format!("cannot write {}: {e}", a.out.display()))?;
    eprintln!(
        "wrote {} ({} of {} points, {:.1} MB)",
        a.out.display(),
        keep.len(),
        cloud.points.len(),
        out.len() as f64 / 1e6
    );
    Ok(())
}

fn convert(input: &Path, output: &Path) -> Result<(), String> {
    let bar = Bar::new();
    let cloud = read_scan(input, &bar)?;
    bar.finish();
    let points: Vec<glam::DVec3> = cloud
        .points
        .iter()
        .map(|p| cloud.offset + p.as_dvec3())
        .collect();
    tankseg_formats::write_path(output, &points)
        .map_err(|e| format!("{}: {e}", output.display()))?;
    eprintln!("wrote {} points to {}", points.len(), output.display());
    Ok(())
}

fn write_labels(
    path: &Path,
    cloud: &tankseg_core::Cloud,
    seg: &tankseg_core::Segmentation,
) -> Result<(), String> {
    let ext = path
        .extension()
        .map(|e| e.to_string_lossy().to_ascii_lowercase())
        .unwrap_or_default();
    let (labels, instances) = (&seg.labels.label, &seg.labels.instance);
    match ext.as_str() {
        "las" | "laz" => {
            let file = std::fs::File::create(path)
                .map_err(|e| format!("cannot create {}: {e}", path.display()))?;
            let w = std::io::BufWriter::with_capacity(1 << 20, file);
            tankseg_formats::las::write_labels(
                w,
                ext == "laz",
                cloud.offset,
                &cloud.points,
                labels,
                instances,
            )
            .and_then(|mut w| std::io::Write::flush(&mut w).map_err(Into::into))
            .map_err(|e| format!("cannot write {}: {e}", path.display()))
        }
        _ => write_with(path, |w| {
            tankseg_formats::ply::write_labels(w, cloud.offset, &cloud.points, labels, instances)
        }),
    }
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
    let drift = match a.drift.as_deref() {
        None => Drift::default(),
        Some([t, yaw]) => Drift {
            translation_m: *t,
            yaw_deg: *yaw,
        },
        Some(_) => {
            return Err(
                "--drift takes two numbers: translation in m and yaw in degrees, e.g. 0.25,0.5"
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
            )
        })?;
    }
    eprintln!(
        "wrote {} points of a {} tank ({} webframes, {} stringer decks) to {}",
        scan.points.len(),
        a.side.name(),
        layout.webframes,
        layout.stringer_heights_m.len(),
        a.out.display()
    );
    Ok(())
}

fn demo(points: usize, side: Side) -> Result<(), String> {
    let layout = TankLayout::default();
    let params = ScanParams {
        points,
        ..Default::default()
    };
    eprintln!(
        "generating the demo tank: {points} points, {} side…",
        side.name()
    );
    let scan = tankseg_synth::generate(&layout, &params, side)?;
    let cloud = tankseg_core::Cloud::new(Default::default(), scan.points);
    let bar = Bar::new();
    let start = Instant::now();
    let clock = move || start.elapsed();
    let seg = tankseg_core::segment(&cloud, side, &Config::default(), &bar, &clock)
        .map_err(|e| e.to_string())?;
    bar.finish();
    let report = seg.report("demo tank", &[]);
    summary::print(&report);
    let fmt = |v: &[f64]| {
        v.iter()
            .map(|x| format!("{x:.2}"))
            .collect::<Vec<_>>()
            .join(", ")
    };
    println!(
        "truth: webframe spacings {} m; stringer spacings {} m",
        fmt(&scan.truth.webframe_spacings),
        fmt(&scan.truth.stringer_spacings)
    );
    Ok(())
}
