//! `tankseg`: segment cargo-tank scans, generate synthetic ones, benchmark the pipeline.

mod args;
mod bar;
mod batch;
mod bench;
mod budget;
mod compare;
mod config;
mod failure;
mod fleet;
mod generate;
mod output;
mod summary;
mod text;

use args::{Cli, Command, RunArgs, ShareArgs};
use bar::Bar;
use budget::budget;
use clap::Parser;
use config::{load_config, print_config};
use failure::Failure;
use generate::{demo, generate};
use output::Output;
use std::path::Path;
use std::process::ExitCode;
use std::sync::Mutex;
use std::time::Instant;
use tankseg_core::{Cloud, Config, Outcome, Progress, Scan, Side, Stage};
use tankseg_formats::Budget;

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
    match guarded(|| run(cli)) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {}", text::printable(e.message()));
            ExitCode::from(e.code())
        }
    }
}

/// Runs a command (or a batch's row); a panic in it is a bug, reported as one (exit 70), not
/// with Rust's default message and exit 101.
pub fn guarded(
    command: impl FnOnce() -> Result<(), Failure> + std::panic::UnwindSafe,
) -> Result<(), Failure> {
    let last_panic = catch_panics();
    std::panic::catch_unwind(command).unwrap_or_else(|_| {
        let what = last_panic.lock().map(|p| p.clone()).unwrap_or_default();
        Err(Failure::Internal(format!(
            "internal error: {what}. This is a bug in tankseg {}: please report it, with the \
             input that caused it if you can",
            env!("CARGO_PKG_VERSION")
        )))
    })
}

/// The panic hook: it keeps the message and place for [`guarded`]'s report (the default hook
/// runs too when RUST_BACKTRACE asks for a backtrace).
fn catch_panics() -> &'static Mutex<String> {
    static LAST: Mutex<String> = Mutex::new(String::new());
    static HOOKED: std::sync::Once = std::sync::Once::new();
    HOOKED.call_once(hook_panics);
    &LAST
}

fn hook_panics() {
    let default = std::panic::take_hook();
    let backtrace = std::env::var_os("RUST_BACKTRACE").is_some_and(|v| v != "0");
    std::panic::set_hook(Box::new(move |info| {
        let message = info
            .payload()
            .downcast_ref::<&str>()
            .map(|s| s.to_string())
            .or_else(|| info.payload().downcast_ref::<String>().cloned())
            .unwrap_or_else(|| "a panic".into());
        let at = info
            .location()
            .map(|l| format!(" at {}:{}", l.file(), l.line()))
            .unwrap_or_default();
        if let Ok(mut last) = catch_panics().lock() {
            *last = format!("{message}{at}");
        }
        if backtrace {
            default(info);
        }
    }));
}

fn run(cli: Cli) -> Result<(), Failure> {
    match cli.command {
        Command::Segment {
            scan,
            side,
            report,
            labels,
            members,
            run,
        } => {
            let outputs = Outputs {
                report: report.as_deref(),
                labels: labels.as_deref(),
                members: members.as_deref(),
            };
            segment(&scan, side, &outputs, &run).map(|_| ())
        }
        Command::Generate(args) => generate(args),
        Command::Convert {
            input,
            output,
            max_points,
        } => convert(&input, &output, &budget(max_points, &Config::default())),
        Command::Share(args) => share(args),
        Command::Batch(args) => batch::batch(&args),
        Command::Compare(args) => compare::compare(&args),
        Command::Config { json } => {
            print_config(json);
            Ok(())
        }
        Command::Bench {
            points,
            runs,
            scan,
            side,
            formats: false,
            max_seconds,
            max_rss_gb,
        } => bench::run(points, runs, scan.as_deref(), side)
            .and_then(|m| m.within(max_seconds, max_rss_gb)),
        Command::Bench {
            points,
            runs,
            formats: true,
            ..
        } => bench::formats(points, runs),
        Command::Demo { points, side } => demo(points, side),
        Command::Table {
            inputs,
            drawing,
            csv,
            markdown,
            html,
        } => fleet::table(
            &inputs,
            drawing.as_deref(),
            &fleet::TableOutputs {
                csv,
                markdown,
                html,
            },
        ),
    }
}

/// The name a scan's report gives it: its file name.
fn display_name(path: &Path) -> String {
    path.file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default()
}

/// Reads a scan and runs the pipeline on it: the frame `segment`, `share`, `batch` and `bench`
/// share.
pub fn read_and_run(
    path: &Path,
    side: Side,
    run: &RunArgs,
    cfg: &Config,
    budget: &Budget,
    bar: &Bar,
) -> Result<(Cloud, Outcome), Failure> {
    let t0 = Instant::now();
    let cloud = read_scan(path, budget, bar)?;
    let name = display_name(path);
    let scan = Scan {
        name: &name,
        cloud: &cloud,
        read_time: Some(t0.elapsed()),
    };
    let mut outcome = run_pipeline(&scan, side, cfg, bar).map_err(|e| {
        bar.finish();
        Failure::segmenting(path, e)
    })?;
    outcome.report.number_frames(run.frames.as_ref());
    Ok((cloud, outcome))
}

/// The pipeline on a scan in memory, timed by this process's clock.
fn run_pipeline(scan: &Scan, side: Side, cfg: &Config, bar: &Bar) -> tankseg_core::Result<Outcome> {
    let start = Instant::now();
    let clock = move || start.elapsed();
    tankseg_core::run(scan, side, cfg, bar, &clock)
}

/// Where `segment` writes its outputs (none: only the summary).
pub struct Outputs<'a> {
    pub report: Option<&'a Path>,
    pub labels: Option<&'a Path>,
    pub members: Option<&'a Path>,
}

/// Segments a scan, writing report.json, the labels and the members CSV where asked.
pub fn segment(
    scan: &Path,
    side: Side,
    outputs: &Outputs,
    run: &RunArgs,
) -> Result<Outcome, Failure> {
    let (report_path, labels_path) = (outputs.report, outputs.labels);
    let cfg = load_config(run)?;
    let budget = &budget(run.max_points, &cfg);
    // Every output checked and opened before the work, not after it.
    let labels_out = match labels_path {
        Some(path) => {
            tankseg_formats::LabelsFormat::of(&path.to_string_lossy())
                .map_err(|e| Failure::Output(format!("{}: {e}", path.display())))?;
            Some(Output::create(path, &[scan], &[])?)
        }
        None => None,
    };
    let report_out = match report_path {
        Some(path) => Some(Output::create(path, &[scan], labels_path.as_slice())?),
        None => None,
    };
    let others: Vec<&Path> = report_path.into_iter().chain(labels_path).collect();
    let members_out = match outputs.members {
        Some(path) => Some(Output::create(path, &[scan], &others)?),
        None => None,
    };
    let bar = Bar::new();
    let (cloud, mut outcome) = read_and_run(scan, side, run, &cfg, budget, &bar)?;
    write_outputs(
        &cloud,
        &mut outcome,
        labels_out,
        report_out,
        members_out,
        &bar,
    )?;
    bar.finish();
    summary::print(&outcome.report);
    Ok(outcome)
}

/// Writes a segmentation's labels, report.json and members CSV to the outputs opened for them
/// (the labels first: a point moved to reach LAS's coordinates is a warning in the report).
pub fn write_outputs(
    cloud: &Cloud,
    outcome: &mut Outcome,
    labels_out: Option<Output>,
    report_out: Option<Output>,
    members_out: Option<Output>,
    bar: &Bar,
) -> Result<(), Failure> {
    let t_write = Instant::now();
    bar.update(Stage::Write, 0.0);
    if let Some(out) = labels_out {
        let s = &outcome.segmentation;
        let per_point = tankseg_formats::PointLabels {
            labels: &s.labels.label,
            instances: &s.labels.instance,
            deviation: Some(&s.findings.deviation),
        };
        let name = out.path().to_string_lossy().into_owned();
        let written = out.write(|file| {
            tankseg_formats::write_labels_to(file, &name, cloud.offset, &cloud.points, per_point)
        })?;
        if written.moved_to_reach > 0 {
            outcome.report.warnings.push(format!(
                "{} points lie too far from the scan for LAS's coordinates: in the labels file \
                 they are stored at the edge of its reach, classified noise",
                written.moved_to_reach
            ));
        }
    }
    outcome.report.set_time(Stage::Write, t_write.elapsed());
    if let Some(out) = report_out {
        let json = serde_json::to_string_pretty(&outcome.report).expect("report serialises");
        out.write_bytes((json + "\n").as_bytes())?;
    }
    if let Some(out) = members_out {
        out.write_bytes(tankseg_core::members::csv(&outcome.report).as_bytes())?;
    }
    Ok(())
}

/// Reads a scan in any format, with the read stage on the progress bar.
fn read_scan(scan: &Path, budget: &Budget, bar: &Bar) -> Result<Cloud, Failure> {
    let len = std::fs::metadata(scan).map(|m| m.len()).unwrap_or(1).max(1);
    tankseg_formats::read_path(scan, budget, &mut |bytes, _| {
        bar.update(Stage::Read, bytes as f32 / len as f32);
    })
    .map_err(|e| Failure::reading(scan, e))
}

/// Reads and segments a scan with its run's config and budget, the progress bar on stderr.
pub fn segment_scan(path: &Path, side: Side, run: &RunArgs) -> Result<(Cloud, Outcome), Failure> {
    let cfg = load_config(run)?;
    let bar = Bar::new();
    let done = read_and_run(path, side, run, &cfg, &budget(run.max_points, &cfg), &bar);
    bar.finish();
    done
}

fn share(a: ShareArgs) -> Result<(), Failure> {
    use tankseg_formats::bundle;
    // A bad config is said before the output is checked, as segment says it.
    load_config(&a.run)?;
    let out = Output::create(&a.out, &[&a.scan], &[])?;
    let (cloud, outcome) = segment_scan(&a.scan, a.side, &a.run)?;
    let info = bundle::Info {
        title: a.title,
        vessel: a.vessel,
        tank: a.tank,
        date: a.date,
        imo: a.imo,
        inspector: a.inspector,
        class_society: a.class_society,
        scanner: a.scanner,
    };
    let cad = bundle::Cad {
        webframe_spacing_m: a.cad_webframe,
        stringer_spacings_m: a.cad_stringers,
        stiffener_spacing_m: a.cad_stiffener,
        tolerance_m: a.tolerance,
    };
    let (bytes, kept) = bundle_bytes(&cloud, &outcome, info, cad, a.points, None)
        .map_err(|e| Failure::writing(&a.out, e))?;
    out.write_bytes(&bytes)?;
    eprintln!(
        "wrote {} ({} of {} points, {:.1} MB)",
        text::printable(&a.out.display().to_string()),
        kept,
        cloud.points.len(),
        bytes.len() as f64 / 1e6
    );
    Ok(())
}

/// A results bundle of a segmentation, an even sample of `points` of its cloud, with what the
/// sender says of it (and the previous survey it was compared with); and how many points it
/// kept.
pub fn bundle_bytes(
    cloud: &Cloud,
    outcome: &Outcome,
    info: tankseg_formats::bundle::Info,
    cad: tankseg_formats::bundle::Cad,
    points: usize,
    previous: Option<tankseg_formats::bundle::Previous>,
) -> Result<(Vec<u8>, usize), tankseg_formats::FormatError> {
    use tankseg_formats::bundle;
    let meta = bundle::Meta {
        report: serde_json::to_value(&outcome.report).expect("report serialises"),
        info,
        cad,
        previous,
        ..Default::default()
    };
    let keep = bundle::decimate(cloud.points.len(), points);
    let labels = &outcome.segmentation.labels;
    let mut bytes = Vec::new();
    let labelled = tankseg_formats::Labelled {
        offset: cloud.offset,
        points: &cloud.points,
        per_point: tankseg_formats::PointLabels {
            labels: &labels.label,
            instances: &labels.instance,
            deviation: Some(&outcome.segmentation.findings.deviation),
        },
    };
    bundle::write(&mut bytes, meta, labelled, &keep)?;
    Ok((bytes, keep.len()))
}

fn convert(input: &Path, output: &Path, budget: &Budget) -> Result<(), Failure> {
    let name = output.to_string_lossy().into_owned();
    tankseg_formats::point_format_of(&name)
        .map_err(|e| Failure::Output(format!("{}: {e}", output.display())))?;
    let out = Output::create(output, &[input], &[])?;
    let bar = Bar::new();
    let cloud = read_scan(input, budget, &bar)?;
    bar.finish();
    for note in &cloud.notes {
        eprintln!("warning: {}", text::printable(note));
    }
    let points: Vec<glam::DVec3> = cloud
        .points
        .iter()
        .map(|p| cloud.offset + p.as_dvec3())
        .collect();
    let written = out.write(|file| tankseg_formats::write_points_to(file, &name, &points))?;
    eprintln!(
        "wrote {} points to {}{}",
        written.points,
        text::printable(&output.display().to_string()),
        written.left_out()
    );
    Ok(())
}

/// Writes a file whole through a buffer (see [`Output`]).
pub fn write_with(
    path: &Path,
    f: impl FnOnce(&mut dyn std::io::Write) -> std::io::Result<()>,
) -> Result<(), Failure> {
    Output::create(path, &[], &[])?.write_buffered(f)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_panic_is_reported_as_an_internal_error() {
        let e = guarded(|| panic!("min > max")).err().unwrap();
        assert_eq!(e.code(), 70);
        assert!(
            e.message().starts_with("internal error: min > max at "),
            "{}",
            e.message()
        );
        assert!(e.message().contains("please report it"), "{}", e.message());
        assert!(guarded(|| Ok(())).is_ok());
    }
}
