//! `tankseg batch`: a manifest of scans segmented into one folder, a good citizen of the array-job
//! engines that already run fleets (Kubernetes Indexed Jobs, Slurm arrays, AWS Batch arrays).
//! It schedules nothing: each process takes its shard of the rows (every N-th), and many may
//! share the output folder, each row writing only its own subfolder.
//!
//! A row is done when its `status.json` says so for the same input: the scan's content hash and
//! a hash of everything else that decides its outputs (side, names, drawing, frames, config,
//! tankseg's version). Such a row is skipped on a rerun, so a retried or restarted shard does
//! only what is left. Every file is written under a temporary name and renamed; `status.json`
//! last. A scan that cannot be used is recorded as failed with its error and exit code 2, and
//! not retried while it is the same file: exit 2 is the code a Job's `podFailurePolicy` maps to
//! `FailIndex`. Outputs that could not be written (3), a budget (4) or a bug (70) are retried on
//! the next run.

use crate::args::{BatchArgs, RunArgs};
use crate::bar::Bar;
use crate::budget::budget;
use crate::config::load_config;
use crate::failure::Failure;
use crate::output::Output;
use crate::text::printable;
use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};
use std::io::Read;
use std::path::{Path, PathBuf};
use std::time::Instant;
use tankseg_core::fleet::{Drawing, DrawingText};
use tankseg_core::report::FrameNumbering;
use tankseg_core::Side;
use tankseg_formats::bundle;

/// The files a done row holds, besides its status.
const OUTPUTS: [&str; 3] = ["report.json", "labels.laz", "bundle.tankseg"];
const STATUS: &str = "status.json";

/// The manifest's columns; `scan` and `side` are needed, the others may be left out or empty.
const COLUMNS: [&str; 6] = ["scan", "side", "vessel", "tank", "drawing", "frames"];

/// One row of the manifest, its paths taken from the manifest's folder.
#[derive(Clone, Debug)]
struct Row {
    /// 0-based among the manifest's rows.
    index: usize,
    /// The row's folder in the output: the scan's path as the manifest writes it, and a hash
    /// of where the file is (two manifests' `scans/cot.ply` are two rows).
    folder: String,
    /// Absolute.
    scan: PathBuf,
    /// Meaningless where `problem` says the row cannot run.
    side: Side,
    vessel: String,
    tank: String,
    drawing: Option<PathBuf>,
    frames: Option<FrameNumbering>,
    /// What makes the row unusable (a side or frames that do not read): it fails alone, with
    /// exit 2, and the others run.
    problem: Option<String>,
}

/// What `status.json` records of a row.
#[derive(Debug, Default, Serialize, Deserialize)]
#[serde(default)]
pub struct Status {
    pub row: usize,
    pub scan: String,
    /// SHA-256 of the scan's bytes.
    pub sha256: String,
    /// SHA-256 of everything else its outputs depend on.
    pub settings_sha256: String,
    pub side: String,
    pub vessel: String,
    pub tank: String,
    /// `done` or `failed`.
    pub state: String,
    /// The exit code `tankseg segment` would have given (the contract's "Exit codes").
    pub exit_code: u8,
    pub error: String,
    pub outputs: Vec<String>,
    pub tankseg_version: String,
    pub seconds: f64,
}

/// Which rows this process takes: shard `index` of `count`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Shard {
    pub index: usize,
    pub count: usize,
}

impl std::str::FromStr for Shard {
    type Err = String;
    fn from_str(s: &str) -> Result<Shard, String> {
        let bad = || format!("'{s}' is no shard: write I/N, I from 0 to N-1 (e.g. 0/3)");
        let (i, n) = s.split_once('/').ok_or_else(bad)?;
        let (index, count) = (
            i.trim().parse::<usize>().map_err(|_| bad())?,
            n.trim().parse::<usize>().map_err(|_| bad())?,
        );
        if count == 0 || index >= count {
            return Err(bad());
        }
        Ok(Shard { index, count })
    }
}

/// The shard: `--shard`, else the array-job engine's index (and count, from `--shards` or the
/// engine), else the whole manifest.
fn shard_of(
    given: Option<Shard>,
    shards: Option<usize>,
    env: &dyn Fn(&str) -> Option<String>,
) -> Result<Shard, Failure> {
    if let Some(s) = given {
        return match shards {
            Some(n) if n != s.count => Err(Failure::Input(format!(
                "--shard {}/{} and --shards {n} disagree on how many shards there are",
                s.index, s.count
            ))),
            _ => Ok(s),
        };
    }
    let number = |key: &str| -> Result<Option<usize>, Failure> {
        match env(key).filter(|v| !v.trim().is_empty()) {
            None => Ok(None),
            Some(v) => v
                .trim()
                .parse::<usize>()
                .map(Some)
                .map_err(|_| Failure::Input(format!("{key}={v:?} is not a whole number"))),
        }
    };
    let (engine, index, count) = if let Some(i) = number("JOB_COMPLETION_INDEX")? {
        ("JOB_COMPLETION_INDEX (a Kubernetes Indexed Job)", i, None)
    } else if let Some(id) = number("SLURM_ARRAY_TASK_ID")? {
        let min = number("SLURM_ARRAY_TASK_MIN")?.unwrap_or(0);
        let step = number("SLURM_ARRAY_TASK_STEP")?.unwrap_or(1).max(1);
        let i = id.checked_sub(min).map(|d| d / step).ok_or_else(|| {
            Failure::Input(format!(
                "SLURM_ARRAY_TASK_ID {id} is below SLURM_ARRAY_TASK_MIN {min}"
            ))
        })?;
        let count = number("SLURM_ARRAY_TASK_COUNT")?;
        ("SLURM_ARRAY_TASK_ID (a Slurm array)", i, count)
    } else if let Some(i) = number("AWS_BATCH_JOB_ARRAY_INDEX")? {
        let count = number("AWS_BATCH_JOB_ARRAY_SIZE")?;
        ("AWS_BATCH_JOB_ARRAY_INDEX (an AWS Batch array)", i, count)
    } else if let Some(n) = shards {
        return Err(Failure::Input(format!(
            "--shards {n} says how many shards there are, but not which this is: give --shard \
             I/{n}, or run under an array-job engine that sets its index"
        )));
    } else {
        return Ok(Shard { index: 0, count: 1 });
    };
    if let (Some(n), Some(c)) = (shards, count) {
        if n != c {
            return Err(Failure::Input(format!(
                "--shards {n} disagrees with {engine}'s count of {c}"
            )));
        }
    }
    let count = shards.or(count).ok_or_else(|| {
        Failure::Input(format!(
            "the shard's index comes from {engine}, but not how many shards there are: give \
             --shards N (the Job's completions, the array's size)"
        ))
    })?;
    if index >= count {
        return Err(Failure::Input(format!(
            "shard index {index} from {engine} is not below the {count} shards"
        )));
    }
    Ok(Shard { index, count })
}

/// `tankseg batch`.
pub fn batch(a: &BatchArgs) -> Result<(), Failure> {
    let shard = shard_of(a.shard, a.shards, &|k| std::env::var(k).ok())?;
    let rows = read_manifest(&a.manifest)?;
    std::fs::create_dir_all(&a.out).map_err(|e| Failure::writing(&a.out, e))?;
    let mine: Vec<&Row> = (rows.iter())
        .filter(|r| r.index % shard.count == shard.index)
        .collect();
    eprintln!(
        "batch: shard {}/{}: {} of the manifest's {} rows, into {}",
        shard.index,
        shard.count,
        mine.len(),
        rows.len(),
        printable(&a.out.display().to_string())
    );
    let (mut done, mut skipped, mut failed) = (0, 0, Vec::new());
    for (k, row) in mine.iter().enumerate() {
        let folder = a.out.join(&row.folder);
        let said = format!(
            "[{}/{}] row {} {}",
            k + 1,
            mine.len(),
            row.index + 1,
            printable(&row.scan.display().to_string())
        );
        let status = match one_row(row, &folder, a) {
            Ok(Some(s)) => s,
            Ok(None) => {
                eprintln!("{said}: unchanged since its last run, skipped");
                skipped += 1;
                continue;
            }
            Err(Skipped(s)) => {
                eprintln!(
                    "{said}: the same file failed before (exit {}), not retried: {}",
                    s.exit_code,
                    printable(&s.error)
                );
                failed.push(*s);
                continue;
            }
            // The row's status could not be written: nothing says it is done, so it runs again.
            Err(Failed(e)) => Status {
                state: "failed".into(),
                exit_code: e.code(),
                error: e.message().to_string(),
                ..Status::default()
            },
        };
        if status.state == "done" {
            eprintln!("{said}: done in {:.1} s", status.seconds);
            done += 1;
        } else {
            eprintln!(
                "{said}: failed (exit {}): {}",
                status.exit_code,
                printable(&status.error)
            );
            failed.push(status);
        }
    }
    eprintln!(
        "batch: {done} done, {skipped} skipped (unchanged), {} failed",
        failed.len()
    );
    // The code a retry policy acts on: a failure worth retrying outranks a bad scan's 2.
    match failed.iter().map(|s| s.exit_code).max_by_key(|&c| rank(c)) {
        None => Ok(()),
        Some(code) => Err(Failure::of_code(
            code,
            format!(
                "{} of shard {}/{}'s rows failed; each row's status.json under {} says why",
                failed.len(),
                shard.index,
                shard.count,
                a.out.display()
            ),
        )),
    }
}

/// Which failure a batch's exit code says when rows failed differently: those a retry may mend
/// (an output not written, a bug, a budget) before a bad scan, which no retry mends.
fn rank(code: u8) -> u8 {
    match code {
        3 => 4,
        70 => 3,
        4 => 2,
        _ => 1,
    }
}

/// A row's folder in the output: its scan's path as the manifest writes it, made a file name,
/// and the first hex digits of a hash of the file's absolute path; the same in every shard and
/// every run, however the rows are ordered or renamed, and another for another file of the same
/// name.
fn folder_name(scan: &str, absolute: &Path) -> String {
    let hash = hex(&Sha256::digest(absolute.to_string_lossy().as_bytes()));
    format!("{}-{}", slug(scan), &hash[..8])
}

fn slug(scan: &str) -> String {
    let mut slug = String::new();
    for c in scan.chars() {
        if c.is_ascii_alphanumeric() || c == '_' {
            slug.push(c.to_ascii_lowercase());
        } else if !slug.ends_with('-') {
            slug.push('-');
        }
    }
    slug.trim_matches('-').to_string()
}

/// Why a row has no new status.
enum NotRun {
    /// It failed before for good, for the same input: its status then.
    Skipped(Box<Status>),
    /// Its status could not be written.
    Failed(Failure),
}
use NotRun::{Failed, Skipped};

impl From<Failure> for NotRun {
    fn from(e: Failure) -> NotRun {
        Failed(e)
    }
}

/// Runs one row unless its status says it is done (`None`) or failed for good (`Skipped`) for
/// the same input.
fn one_row(row: &Row, folder: &Path, a: &BatchArgs) -> Result<Option<Status>, NotRun> {
    let t0 = Instant::now();
    let mut status = Status {
        row: row.index + 1,
        scan: row.scan.display().to_string(),
        side: row.side.name().into(),
        vessel: row.vessel.clone(),
        tank: row.tank.clone(),
        tankseg_version: env!("CARGO_PKG_VERSION").into(),
        ..Status::default()
    };
    // What decides the outputs; a file that cannot be read fails the row, as segment would.
    let hashed = match &row.problem {
        Some(p) => Err(Failure::Input(p.clone())),
        None => sha256_of(&row.scan).and_then(|sha| Ok((sha, settings_hash(row, a)?))),
    };
    let (sha, settings) = match hashed {
        Ok(h) => h,
        Err(e) => {
            // Still missing or unreadable, as the last run found it.
            if let Some(before) = read_status(folder) {
                if permanent(&before) && before.sha256.is_empty() && before.error == e.message() {
                    return Err(Skipped(Box::new(before)));
                }
            }
            return Ok(Some(finish(folder, status, Err(e), t0)?));
        }
    };
    status.sha256 = sha;
    status.settings_sha256 = settings;
    if let Some(before) = read_status(folder) {
        let same = before.sha256 == status.sha256
            && before.settings_sha256 == status.settings_sha256
            && before.tankseg_version == status.tankseg_version;
        let complete = OUTPUTS.iter().all(|o| folder.join(o).is_file());
        if same && before.state == "done" && complete {
            return Ok(None);
        }
        if same && permanent(&before) {
            return Err(Skipped(Box::new(before)));
        }
    }
    std::fs::create_dir_all(folder).map_err(|e| Failure::writing(folder, e))?;
    let result = crate::guarded(std::panic::AssertUnwindSafe(|| segment_row(row, folder, a)));
    Ok(Some(finish(folder, status, result, t0)?))
}

/// A failure no rerun of the same file mends.
fn permanent(s: &Status) -> bool {
    s.state == "failed" && s.exit_code == 2
}

/// Records a row's end in its status file (last, so a row whose status says done has all its
/// outputs); a failed row's earlier outputs, of another input, are removed.
fn finish(
    folder: &Path,
    mut status: Status,
    result: Result<(), Failure>,
    t0: Instant,
) -> Result<Status, Failure> {
    status.seconds = (t0.elapsed().as_secs_f64() * 10.0).round() / 10.0;
    match result {
        Ok(()) => {
            status.state = "done".into();
            status.outputs = OUTPUTS.iter().map(|s| s.to_string()).collect();
        }
        Err(e) => {
            status.state = "failed".into();
            status.exit_code = e.code();
            status.error = e.message().to_string();
            for o in OUTPUTS {
                let _ = std::fs::remove_file(folder.join(o));
            }
        }
    }
    std::fs::create_dir_all(folder).map_err(|e| Failure::writing(folder, e))?;
    let json = serde_json::to_string_pretty(&status).expect("status serialises") + "\n";
    Output::create(&folder.join(STATUS), &[], &[])?.write_bytes(json.as_bytes())?;
    Ok(status)
}

fn read_status(folder: &Path) -> Option<Status> {
    let text = std::fs::read_to_string(folder.join(STATUS)).ok()?;
    serde_json::from_str(&text).ok()
}

/// Segments a row's scan and writes its report, labels and bundle into its folder.
fn segment_row(row: &Row, folder: &Path, a: &BatchArgs) -> Result<(), Failure> {
    let run = RunArgs {
        frames: row.frames.or(a.run.frames),
        ..a.run.clone()
    };
    let cfg = load_config(&run)?;
    let cad = match &row.drawing {
        Some(path) => read_drawing(path)?,
        None => bundle::Cad::default(),
    };
    let [report, labels, bundled] = OUTPUTS.map(|o| folder.join(o));
    let labels_out = Output::create(&labels, &[&row.scan], &[])?;
    let report_out = Output::create(&report, &[&row.scan], &[])?;
    let bundle_out = Output::create(&bundled, &[&row.scan], &[])?;
    let bar = Bar::new();
    let budget = budget(run.max_points, &cfg);
    let (cloud, mut outcome) = crate::read_and_run(&row.scan, row.side, &run, &cfg, &budget, &bar)?;
    crate::write_outputs(
        &cloud,
        &mut outcome,
        Some(labels_out),
        Some(report_out),
        None,
        &bar,
    )?;
    bar.finish();
    let info = bundle::Info {
        vessel: row.vessel.clone(),
        tank: row.tank.clone(),
        ..Default::default()
    };
    let (bytes, _) = crate::bundle_bytes(&cloud, &outcome, info, cad, a.bundle_points, None)
        .map_err(|e| Failure::writing(&bundled, e))?;
    bundle_out.write_bytes(&bytes)
}

/// A drawing file (as `tankseg table --drawing` reads it), checked, as the bundle's drawing
/// values.
fn read_drawing(path: &Path) -> Result<bundle::Cad, Failure> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| Failure::Input(format!("the drawing {}: {e}", path.display())))?;
    let typed: DrawingText = serde_json::from_str(&text).map_err(|e| {
        Failure::Input(format!(
            "the drawing {}: {e}; it is JSON with webframe_spacing_m, stringer_spacings_m, \
             stiffener_spacing_m and tolerance_m",
            path.display()
        ))
    })?;
    Drawing::read(&typed)
        .map_err(|e| Failure::Input(format!("the drawing {}: {e}", path.display())))?;
    Ok(bundle::Cad {
        webframe_spacing_m: typed.webframe_spacing_m,
        stringer_spacings_m: typed.stringer_spacings_m,
        stiffener_spacing_m: typed.stiffener_spacing_m,
        tolerance_m: typed.tolerance_m,
    })
}

fn sha256_of(path: &Path) -> Result<String, Failure> {
    let mut file = std::fs::File::open(path)
        .map_err(|e| Failure::Input(format!("{}: {e}", path.display())))?;
    let mut hasher = Sha256::new();
    let mut buf = vec![0u8; 1 << 20];
    loop {
        let n = file
            .read(&mut buf)
            .map_err(|e| Failure::Input(format!("{}: {e}", path.display())))?;
        if n == 0 {
            break;
        }
        hasher.update(&buf[..n]);
    }
    Ok(hex(&hasher.finalize()))
}

/// A hash of everything but the scan that decides a row's outputs: its columns, the drawing's
/// and the config's contents, the run's options.
fn settings_hash(row: &Row, a: &BatchArgs) -> Result<String, Failure> {
    let read = |p: &Option<PathBuf>, what: &str| -> Result<Vec<u8>, Failure> {
        match p {
            Some(p) => std::fs::read(p)
                .map_err(|e| Failure::Input(format!("the {what} {}: {e}", p.display()))),
            None => Ok(Vec::new()),
        }
    };
    let mut h = Sha256::new();
    let fields = [
        row.side.name().to_string(),
        row.vessel.clone(),
        row.tank.clone(),
        format!("{:?}", row.frames.or(a.run.frames)),
        format!(
            "{:?} {:?} {:?}",
            a.run.up.0, a.run.units.0, a.run.max_points
        ),
        a.bundle_points.to_string(),
    ];
    for f in fields {
        h.update((f.len() as u64).to_le_bytes());
        h.update(f.as_bytes());
    }
    for bytes in [
        read(&row.drawing, "drawing")?,
        read(&a.run.config, "config")?,
    ] {
        h.update((bytes.len() as u64).to_le_bytes());
        h.update(&bytes);
    }
    Ok(hex(&h.finalize()))
}

fn hex(bytes: &[u8]) -> String {
    bytes.iter().map(|b| format!("{b:02x}")).collect()
}

/// The manifest: CSV with a header row naming its columns (any order; `#` lines are comments).
fn read_manifest(path: &Path) -> Result<Vec<Row>, Failure> {
    let at =
        |line: u64, what: String| Failure::Input(format!("{} line {line}: {what}", path.display()));
    let bytes =
        std::fs::read(path).map_err(|e| Failure::Input(format!("{}: {e}", path.display())))?;
    let mut reader = csv::ReaderBuilder::new()
        .comment(Some(b'#'))
        .trim(csv::Trim::All)
        .from_reader(bytes.as_slice());
    let header: Vec<String> = reader
        .headers()
        .map_err(|e| at(1, e.to_string()))?
        .iter()
        .map(|h| h.trim_start_matches('\u{feff}').to_ascii_lowercase())
        .collect();
    for h in &header {
        if !COLUMNS.contains(&h.as_str()) {
            return Err(at(
                1,
                format!(
                    "no column '{}': the columns are {} (scan and side needed)",
                    printable(h),
                    COLUMNS.join(", ")
                ),
            ));
        }
    }
    let column = |name: &str| header.iter().position(|h| h == name);
    let (scan_at, side_at) = match (column("scan"), column("side")) {
        (Some(s), Some(d)) => (s, d),
        _ => {
            return Err(at(
                1,
                "the header must name the columns, scan and side among them (scan,side,vessel,\
                 tank,drawing,frames)"
                    .into(),
            ))
        }
    };
    let base = path.parent().unwrap_or(Path::new("."));
    // Absolute, and `..` resolved where the file is there (two spellings of one file are one).
    let relative = |p: &str| {
        let p = Path::new(p);
        let joined = if p.is_absolute() {
            p.to_path_buf()
        } else {
            base.join(p)
        };
        std::fs::canonicalize(&joined)
            .or_else(|_| std::path::absolute(&joined))
            .unwrap_or(joined)
    };
    let mut rows = Vec::new();
    for record in reader.records() {
        let record = record.map_err(|e| {
            let line = e.position().map_or(0, |p| p.line());
            at(line, e.to_string())
        })?;
        let line = record.position().map_or(0, |p| p.line());
        // A quote left open takes the lines after it into one field: the rows cannot be known.
        if record.iter().any(|c| c.contains(['\n', '\r'])) {
            return Err(at(
                line,
                "a quoted field runs on over several lines: a quote (\") is not closed".into(),
            ));
        }
        let cell = |name: &str| column(name).and_then(|k| record.get(k)).unwrap_or("");
        let scan = record.get(scan_at).unwrap_or("");
        if scan.is_empty() {
            return Err(at(line, "no scan path".into()));
        }
        let mut problem = None;
        let side = (record.get(side_at).unwrap_or(""))
            .parse::<Side>()
            .unwrap_or_else(|e| {
                problem = Some(format!("{} line {line}: {e}", path.display()));
                Side::Port
            });
        let frames = match cell("frames") {
            "" => None,
            f => f.parse::<FrameNumbering>().map_or_else(
                |e| {
                    problem.get_or_insert(format!("{} line {line}: {e}", path.display()));
                    None
                },
                Some,
            ),
        };
        let absolute = relative(scan);
        let folder = folder_name(scan, &absolute);
        if let Some(other) = (rows.iter()).find(|r: &&Row| r.scan == absolute || r.folder == folder)
        {
            return Err(at(
                line,
                format!(
                    "the scan {} is listed twice (as {} on an earlier line): each scan has one row",
                    printable(scan),
                    printable(&other.scan.display().to_string())
                ),
            ));
        }
        rows.push(Row {
            index: rows.len(),
            folder,
            scan: absolute,
            side,
            vessel: cell("vessel").to_string(),
            tank: cell("tank").to_string(),
            drawing: Some(cell("drawing"))
                .filter(|d| !d.is_empty())
                .map(relative),
            frames,
            problem,
        });
    }
    if rows.is_empty() {
        return Err(Failure::Input(format!(
            "{}: the manifest lists no scans",
            path.display()
        )));
    }
    Ok(rows)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn env<'a>(vars: &'a [(&'a str, &'a str)]) -> impl Fn(&str) -> Option<String> + 'a {
        move |k| {
            vars.iter()
                .find(|(n, _)| *n == k)
                .map(|(_, v)| v.to_string())
        }
    }

    #[test]
    fn the_shard_comes_from_the_flag_or_the_engine() {
        let s = |i, n| Shard { index: i, count: n };
        assert_eq!("1/3".parse::<Shard>().unwrap(), s(1, 3));
        assert!("3/3".parse::<Shard>().is_err() && "1/0".parse::<Shard>().is_err());
        assert_eq!(shard_of(None, None, &env(&[])).unwrap(), s(0, 1));
        // The flag wins over the environment.
        let k8s = [("JOB_COMPLETION_INDEX", "2")];
        assert_eq!(shard_of(Some(s(0, 2)), None, &env(&k8s)).unwrap(), s(0, 2));
        // Counts that disagree, and a count without an index, are refused; an empty index is
        // none.
        assert!(shard_of(Some(s(0, 2)), Some(3), &env(&[])).is_err());
        assert!(shard_of(None, Some(2), &env(&[])).is_err());
        assert_eq!(
            shard_of(None, None, &env(&[("JOB_COMPLETION_INDEX", " ")])).unwrap(),
            s(0, 1)
        );
        let slurm_two = [
            ("SLURM_ARRAY_TASK_ID", "0"),
            ("SLURM_ARRAY_TASK_COUNT", "2"),
        ];
        assert!(shard_of(None, Some(3), &env(&slurm_two)).is_err());
        // A Kubernetes index says no count: --shards must.
        let e = shard_of(None, None, &env(&k8s)).unwrap_err();
        assert!(e.message().contains("--shards"), "{}", e.message());
        assert_eq!(shard_of(None, Some(4), &env(&k8s)).unwrap(), s(2, 4));
        assert!(shard_of(None, Some(2), &env(&k8s)).is_err());
        // Slurm arrays may start anywhere and step.
        let slurm = [
            ("SLURM_ARRAY_TASK_ID", "7"),
            ("SLURM_ARRAY_TASK_MIN", "1"),
            ("SLURM_ARRAY_TASK_STEP", "2"),
            ("SLURM_ARRAY_TASK_COUNT", "5"),
        ];
        assert_eq!(shard_of(None, None, &env(&slurm)).unwrap(), s(3, 5));
        let aws = [
            ("AWS_BATCH_JOB_ARRAY_INDEX", "0"),
            ("AWS_BATCH_JOB_ARRAY_SIZE", "6"),
        ];
        assert_eq!(shard_of(None, None, &env(&aws)).unwrap(), s(0, 6));
        let bad = [("JOB_COMPLETION_INDEX", "x")];
        assert!(shard_of(None, Some(2), &env(&bad)).is_err());
    }

    #[test]
    fn a_failure_worth_retrying_outranks_a_bad_scan() {
        let worst = |codes: &[u8]| *codes.iter().max_by_key(|&&c| rank(c)).unwrap();
        assert_eq!(worst(&[2, 4]), 4);
        assert_eq!(worst(&[2, 70, 4]), 70);
        assert_eq!(worst(&[2, 3, 70]), 3);
        assert_eq!(worst(&[2, 2]), 2);
    }
}
