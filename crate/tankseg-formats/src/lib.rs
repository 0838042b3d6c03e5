//! Reading scans and writing results. Readers turn bytes into a [`tankseg_core::Cloud`] (metres,
//! f32 relative to an f64 offset, so UTM-sized coordinates keep their precision) and never panic
//! on bad input: every failure is a [`FormatError`] saying what is wrong with the file.
//!
//! [`read`] detects the format from the content (magic bytes), not the file name: PLY, LAS/LAZ,
//! E57, PCD, XYZ/CSV/TXT. Readers stream: the file is never held whole next to the cloud.

pub mod bundle;
pub mod e57;
pub mod las;
pub mod pcd;
pub mod ply;
mod scalar;
pub mod sliced;
pub mod xyz;

use glam::DVec3;
use std::io::{BufRead, BufReader, Read, Seek, SeekFrom};
use tankseg_core::Cloud;
use thiserror::Error;

#[derive(Debug, Error)]
pub enum FormatError {
    #[error("cannot read the file: {0}")]
    Io(#[from] std::io::Error),
    #[error("{0}")]
    Unknown(String),
    #[error("not a PLY file: {0}")]
    NotPly(String),
    #[error("bad {0} header: {1}")]
    Header(&'static str, String),
    #[error("the file is truncated: its header announces {expected} points but the data ends after {found}")]
    Truncated { expected: u64, found: u64 },
    #[error("bad {format} data at point {index}: {reason}")]
    Data {
        format: &'static str,
        index: u64,
        reason: String,
    },
    #[error(
        "this scan holds {}{points} points, more than the budget of {max_points} (segmenting takes about \
         {} GB, the budget {} GB); {hint}",
        if *.more { "more than " } else { "" },
        gigabytes(*.points, *.max_segmented),
        gigabytes(*.max_points, *.max_segmented)
    )]
    OverBudget {
        points: u64,
        /// `points` is where reading stopped (a text file says no count up front).
        more: bool,
        max_points: u64,
        max_segmented: u64,
        hint: &'static str,
    },
    #[error(
        "the {format} file's {file_bytes} bytes announce {unpacked_bytes} bytes of points ({ratio:.0}× \
         the file), more than any point cloud compresses: the file is damaged or was made to exhaust \
         memory"
    )]
    Implausible {
        format: &'static str,
        file_bytes: u64,
        unpacked_bytes: u64,
        ratio: f64,
    },
    #[error("{0}")]
    Other(String),
}

fn gigabytes(points: u64, max_segmented: u64) -> String {
    format!(
        "{:.1}",
        tankseg_core::bytes_needed(points, max_segmented) as f64 / 1e9
    )
}

/// How many points a read may hold: what the memory of the run that will segment them allows
/// ([`tankseg_core::bytes_needed`]: a full run on up to `max_segmented` points, a sample of that
/// many beyond). Readers refuse a file that announces more before allocating for it.
#[derive(Clone, Copy, Debug)]
pub struct Budget {
    pub max_points: u64,
    /// The run's `sampling.max_points`, for the memory the message names.
    pub max_segmented: u64,
    /// What the user can do about it, for the message.
    pub hint: &'static str,
}

impl Default for Budget {
    /// 100 M points (a 12 M-point sample segmented, 2.4 GB held).
    fn default() -> Budget {
        Budget {
            max_points: 100_000_000,
            max_segmented: tankseg_core::config::SamplingConfig::default().max_points as u64,
            hint: "thin the scan, or segment it on a machine with more memory",
        }
    }
}

impl Budget {
    /// An error if a file announcing `points` points is over the budget.
    pub fn check(&self, points: u64) -> Result<(), FormatError> {
        if points <= self.max_points {
            return Ok(());
        }
        Err(FormatError::OverBudget {
            points,
            more: false,
            max_points: self.max_points,
            max_segmented: self.max_segmented,
            hint: self.hint,
        })
    }

    /// An error once a file without a count up front has given more than the budget.
    pub fn check_read(&self, read: usize) -> Result<(), FormatError> {
        if read as u64 <= self.max_points {
            return Ok(());
        }
        Err(FormatError::OverBudget {
            points: self.max_points,
            more: true,
            max_points: self.max_points,
            max_segmented: self.max_segmented,
            hint: self.hint,
        })
    }
}

/// An error if `unpacked` bytes from `file` bytes is more than `max_ratio`, more than any point
/// cloud compresses with the format's coder.
pub(crate) fn check_expansion(
    format: &'static str,
    file: u64,
    unpacked: u64,
    max_ratio: f64,
) -> Result<(), FormatError> {
    let ratio = unpacked as f64 / file.max(1) as f64;
    if ratio <= max_ratio {
        return Ok(());
    }
    Err(FormatError::Implausible {
        format,
        file_bytes: file,
        unpacked_bytes: unpacked,
        ratio,
    })
}

/// A labels file read back: points (input coordinates), labels and instances, point for point.
pub type LabelledPoints = (Vec<DVec3>, Vec<u8>, Vec<u16>);

/// Progress while reading: (bytes read, points read).
pub type ReadProgress<'a> = &'a mut dyn FnMut(u64, u64);

/// What a reader can read from: a file, or in the browser a `File` read in slices.
/// (`Send + Sync + 'static` because the `las` crate's reader asks for it.)
pub trait Source: Read + Seek + Send + Sync + 'static {}
impl<T: Read + Seek + Send + Sync + 'static> Source for T {}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Format {
    Ply,
    /// LAS or LAZ (the `las` crate reads both).
    Las,
    E57,
    Pcd,
    Xyz,
}

/// What tankseg knows of a format besides its reader and writer (PDAL's reader info is the
/// model): each fact is stated here once and every message and list is made from it.
pub struct FormatInfo {
    pub format: Format,
    /// What messages call it.
    pub name: &'static str,
    /// The file extensions it is read and written under.
    pub extensions: &'static [&'static str],
    /// Extensions it is only read under.
    pub also_reads: &'static [&'static str],
    /// What a file of it is, for the message when a file named like one is not.
    pub expected: &'static str,
}

/// Every format tankseg reads, in the order lists name them.
pub const FORMATS: [FormatInfo; 5] = [
    FormatInfo {
        format: Format::Ply,
        name: "PLY",
        extensions: &["ply"],
        also_reads: &[],
        expected: "PLY (no 'ply' line at the start)",
    },
    FormatInfo {
        format: Format::Las,
        name: "LAS/LAZ",
        extensions: &["las", "laz"],
        also_reads: &[],
        expected: "LAS/LAZ (no 'LASF' signature)",
    },
    FormatInfo {
        format: Format::E57,
        name: "E57",
        extensions: &["e57"],
        also_reads: &[],
        expected: "E57 (no 'ASTM-E57' signature)",
    },
    FormatInfo {
        format: Format::Pcd,
        name: "PCD",
        extensions: &["pcd"],
        also_reads: &[],
        expected: "PCD (no 'VERSION' or 'FIELDS' header)",
    },
    FormatInfo {
        format: Format::Xyz,
        name: "XYZ/CSV",
        extensions: &["xyz", "csv", "txt"],
        also_reads: &["pts"],
        expected: "a text file of coordinates (no line of numbers)",
    },
];

impl Format {
    pub fn info(self) -> &'static FormatInfo {
        FORMATS
            .iter()
            .find(|f| f.format == self)
            .expect("every format is listed")
    }

    pub fn name(self) -> &'static str {
        self.info().name
    }

    /// The format a file name's extension says (any case), if any.
    pub fn by_extension(name: &str, reading: bool) -> Option<&'static FormatInfo> {
        let ext = extension(name);
        FORMATS.iter().find(|f| {
            f.extensions.contains(&ext.as_str())
                || (reading && f.also_reads.contains(&ext.as_str()))
        })
    }

    /// The formats as a user reads them listed: "PLY, LAS/LAZ, E57, PCD, XYZ/CSV/TXT".
    pub fn list() -> String {
        FORMATS
            .iter()
            .map(|f| f.extensions.join("/").to_ascii_uppercase())
            .collect::<Vec<_>>()
            .join(", ")
    }

    /// Every extension a scan may have, for a file picker: ".ply,.las,…".
    pub fn accept() -> String {
        FORMATS
            .iter()
            .flat_map(|f| f.extensions.iter().chain(f.also_reads))
            .map(|e| format!(".{e}"))
            .collect::<Vec<_>>()
            .join(",")
    }
}

/// A file name's extension, lower case ("" when it has none).
fn extension(name: &str) -> String {
    name.rsplit_once('.')
        .map(|(_, e)| e.to_ascii_lowercase())
        .unwrap_or_default()
}

/// The format of a file from its first bytes; `name` only words the message when nothing matches.
pub fn detect(head: &[u8], name: &str) -> Result<Format, FormatError> {
    if head.starts_with(b"ply") {
        return Ok(Format::Ply);
    }
    if head.starts_with(b"LASF") {
        return Ok(Format::Las);
    }
    if head.starts_with(b"ASTM-E57") {
        return Ok(Format::E57);
    }
    let text = String::from_utf8_lossy(head);
    let first = text
        .lines()
        .map(str::trim)
        .find(|l| !l.is_empty())
        .unwrap_or("");
    if first.starts_with("# .PCD") || first.starts_with("VERSION") || first.starts_with("FIELDS") {
        return Ok(Format::Pcd);
    }
    if xyz::looks_like_xyz(head) {
        return Ok(Format::Xyz);
    }
    Err(FormatError::Unknown(
        match Format::by_extension(name, true) {
            Some(f) => format!(
                "the file is named .{} but is not {}",
                extension(name),
                f.expected
            ),
            None => format!(
                "not a point-cloud format tankseg reads ({})",
                Format::list()
            ),
        },
    ))
}

/// Reads a scan of `len` bytes in whichever format its content says, within `budget`.
pub fn read(
    mut source: impl Source,
    len: u64,
    name: &str,
    budget: &Budget,
    progress: ReadProgress,
) -> Result<Cloud, FormatError> {
    let mut head = vec![0u8; 512];
    let n = read_up_to(&mut source, &mut head)?;
    head.truncate(n);
    if n == 0 {
        return Err(FormatError::Unknown("the file is empty".into()));
    }
    source.seek(SeekFrom::Start(0))?;
    let format = detect(&head, name)?;
    let buffered = |s| BufReader::with_capacity(1 << 20, s);
    let cloud = match format {
        Format::Ply => ply::read(&mut buffered(source), Some(len), budget, progress),
        Format::Las => las::read(buffered(source), len, budget, progress),
        // The e57 crate reads whole pages itself (and seeks often: a buffer would only re-read).
        Format::E57 => e57::read(source, len, budget, progress),
        Format::Pcd => pcd::read(&mut buffered(source), len, budget, progress),
        Format::Xyz => xyz::read(&mut buffered(source), len, budget, progress),
    }?;
    if cloud.points.is_empty() {
        return Err(FormatError::Other(format!(
            "the {} file holds no points",
            format.name()
        )));
    }
    Ok(cloud)
}

/// Reads a scan from disk (any format [`read`] knows), within `budget`.
pub fn read_path(
    path: &std::path::Path,
    budget: &Budget,
    progress: ReadProgress,
) -> Result<Cloud, FormatError> {
    let file = std::fs::File::open(path)?;
    let len = file.metadata()?.len();
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    read(file, len, &name, budget, progress)
}

/// What a points writer wrote, and what it left out (said to the user: nothing is dropped
/// silently).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Written {
    pub points: usize,
    /// Points without finite coordinates (NaN, infinite): no format a user opens takes them well.
    pub not_finite: usize,
    /// Points beyond what the format can place at its precision (LAS: 32-bit integers).
    pub out_of_reach: usize,
}

impl Written {
    /// "; 12 points with NaN or infinite coordinates left out" (empty when nothing was).
    pub fn left_out(&self) -> String {
        let mut parts = Vec::new();
        if self.not_finite > 0 {
            parts.push(format!(
                "{} with NaN or infinite coordinates",
                self.not_finite
            ));
        }
        if self.out_of_reach > 0 {
            parts.push(format!(
                "{} too far from the rest for the format's coordinates",
                self.out_of_reach
            ));
        }
        match parts.is_empty() {
            true => String::new(),
            false => format!(" (left out: {})", parts.join("; ")),
        }
    }
}

/// Writes points (input coordinates) in the format the path's extension names: `.ply` (binary),
/// `.las`, `.laz`, `.pcd` (binary), `.xyz`/`.txt`/`.csv` (text) or `.e57`.
pub fn write_path(path: &std::path::Path, points: &[DVec3]) -> Result<Written, FormatError> {
    let name = path.to_string_lossy();
    point_format_of(&name)?;
    let file = std::fs::OpenOptions::new()
        .read(true)
        .write(true)
        .create(true)
        .truncate(true)
        .open(path)
        .map_err(|e| FormatError::Other(e.to_string()))?;
    write_points_to(file, &name, points)
}

/// The format a points file is written in, by its name's extension.
pub fn point_format_of(name: &str) -> Result<Format, FormatError> {
    match Format::by_extension(name, false) {
        Some(info) => Ok(info.format),
        None => {
            let all: Vec<String> = FORMATS
                .iter()
                .flat_map(|f| f.extensions)
                .map(|e| format!(".{e}"))
                .collect();
            let (last, rest) = all.split_last().expect("formats have extensions");
            Err(FormatError::Unknown(format!(
                "cannot write '.{}': use {} or {last}",
                extension(name),
                rest.join(", ")
            )))
        }
    }
}

/// [`write_path`] into a file opened for reading and writing (E57's writer reads back its pages),
/// the format by `name`'s extension. Points without finite coordinates are left out and counted.
pub fn write_points_to(
    file: std::fs::File,
    name: &str,
    points: &[DVec3],
) -> Result<Written, FormatError> {
    write_finite(file, name, points).map_err(|e| match e {
        // Said as what went wrong writing, not reading.
        FormatError::Io(e) => FormatError::Other(e.to_string()),
        e => e,
    })
}

fn write_finite(file: std::fs::File, name: &str, points: &[DVec3]) -> Result<Written, FormatError> {
    use std::io::{BufWriter, Write};
    let format = point_format_of(name)?;
    let finite: std::borrow::Cow<[DVec3]> = match points.iter().all(|p| p.is_finite()) {
        true => points.into(),
        false => points.iter().copied().filter(|p| p.is_finite()).collect(),
    };
    let mut written = Written {
        points: finite.len(),
        not_finite: points.len() - finite.len(),
        out_of_reach: 0,
    };
    let points = &finite[..];
    let buffered = || BufWriter::with_capacity(1 << 20, file.try_clone().expect("a file handle"));
    match format {
        Format::Ply => {
            let mut w = buffered();
            let origin = robust_origin(points);
            let local: Vec<glam::Vec3> = points.iter().map(|p| (*p - origin).as_vec3()).collect();
            ply::write_points(&mut w, origin, &local)?;
            w.flush()?;
        }
        Format::Las => {
            let (mut w, far) = las::write_points(buffered(), extension(name) == "laz", points)?;
            w.flush()?;
            written.points -= far;
            written.out_of_reach = far;
        }
        Format::Pcd => {
            let mut w = buffered();
            pcd::write(&mut w, points, true)?;
            w.flush()?;
        }
        Format::Xyz => {
            let mut w = buffered();
            xyz::write(&mut w, points, extension(name) == "csv")?;
            w.flush()?;
        }
        Format::E57 => {
            e57::write(file, &[(points.to_vec(), [1.0, 0.0, 0.0, 0.0], [0.0; 3])])?;
        }
    }
    Ok(written)
}

/// The files the per-point labels are written as: the contract's labels PLY, or LAS/LAZ
/// (classification, instance in the point source ID, segment colours in RGB).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum LabelsFormat {
    Ply,
    Las,
    Laz,
}

impl LabelsFormat {
    /// By a file name's extension.
    pub fn of(name: &str) -> Result<LabelsFormat, FormatError> {
        match extension(name).as_str() {
            "ply" => Ok(LabelsFormat::Ply),
            "las" => Ok(LabelsFormat::Las),
            "laz" => Ok(LabelsFormat::Laz),
            other => Err(FormatError::Unknown(format!(
                "cannot write labels as '.{other}': use .ply, .las or .laz"
            ))),
        }
    }
}

/// Per-point results as the labels files carry them: contract codes, instances and, where the
/// findings ran, the signed deviation from the plate (m, NaN off plates); input order.
#[derive(Clone, Copy)]
pub struct PointLabels<'a> {
    pub labels: &'a [u8],
    pub instances: &'a [u16],
    pub deviation: Option<&'a [f32]>,
}

/// Writes per-point labels with their points (relative to `offset`, input order); gives the
/// writer back, with the number of points stored at the edge of the format's reach.
pub fn write_labels<W: std::io::Write + Seek + Send + Sync + 'static>(
    mut w: W,
    format: LabelsFormat,
    offset: DVec3,
    points: &[glam::Vec3],
    per_point: PointLabels,
) -> Result<(W, usize), FormatError> {
    match format {
        LabelsFormat::Ply => {
            let PointLabels {
                labels,
                instances,
                deviation,
            } = per_point;
            ply::write_labels(&mut w, offset, points, labels, instances, deviation)?;
            Ok((w, 0))
        }
        LabelsFormat::Las | LabelsFormat::Laz => {
            las::write_labels(w, format == LabelsFormat::Laz, offset, points, per_point)
        }
    }
}

/// [`write_labels`] to a file, the format by its extension.
pub fn write_labels_path(
    path: &std::path::Path,
    offset: DVec3,
    points: &[glam::Vec3],
    per_point: PointLabels,
) -> Result<LabelsWritten, FormatError> {
    let file = std::fs::File::create(path).map_err(|e| FormatError::Other(e.to_string()))?;
    write_labels_to(file, &path.to_string_lossy(), offset, points, per_point)
}

/// What a labels writer wrote: every point, in input order; those beyond the format's reach
/// (LAS: 32-bit integers at 0.1 mm about the scan, ±214 km) stored at its edge, as noise.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct LabelsWritten {
    pub points: usize,
    pub moved_to_reach: usize,
}

/// [`write_labels`] into `file`, the format by `name`'s extension.
pub fn write_labels_to(
    file: std::fs::File,
    name: &str,
    offset: DVec3,
    points: &[glam::Vec3],
    per_point: PointLabels,
) -> Result<LabelsWritten, FormatError> {
    let format = LabelsFormat::of(name)?;
    // Said as what went wrong writing, not reading.
    let io = |e: std::io::Error| FormatError::Other(e.to_string());
    let file = std::io::BufWriter::with_capacity(1 << 20, file);
    let (mut w, moved_to_reach) = write_labels(file, format, offset, points, per_point)?;
    std::io::Write::flush(&mut w).map_err(io)?;
    Ok(LabelsWritten {
        points: points.len(),
        moved_to_reach,
    })
}

/// Binary records decoded at a time, on every core: their decoded points (up to 48 bytes each)
/// stay within a few MB.
pub(crate) const DECODE_RECORDS: usize = 1 << 16;

/// The most bytes of binary records read at a time: a header may declare records of any width
/// (200 000 properties a vertex made a block of [`DECODE_RECORDS`] 105 GB).
const DECODE_BYTES: usize = 16 << 20;

/// Records of `stride` bytes a block holds: [`DECODE_RECORDS`], fewer when they are wide, at
/// least one.
pub(crate) fn block_records(stride: usize) -> usize {
    (DECODE_BYTES / stride.max(1)).clamp(1, DECODE_RECORDS)
}

/// Parses a text record's values: the whitespace-separated tokens at `picks` ((token index,
/// slot), in token order) into `out[slot]`, taken one by one off the line, never collected (a
/// 40 MB line made a list of 357 MB). The line must hold `required` values at least;
/// `expected` is the count the message names. `Err` says what is wrong with the line.
pub(crate) fn text_values(
    line: &str,
    picks: &[(usize, usize)],
    required: usize,
    expected: usize,
    out: &mut [f64],
) -> Result<(), String> {
    let needed = picks.last().map_or(0, |&(k, _)| k + 1).max(required);
    let mut picks = picks.iter().peekable();
    let mut found = 0;
    for (k, token) in line.split_whitespace().take(needed).enumerate() {
        found = k + 1;
        while let Some(&(_, slot)) = picks.next_if(|&&(at, _)| at == k) {
            out[slot] = token
                .parse()
                .map_err(|_| format!("'{token}' is not a number"))?;
        }
    }
    if found < needed {
        return Err(format!("{found} values on the line, {expected} expected"));
    }
    Ok(())
}

fn read_up_to(r: &mut (impl Read + ?Sized), buf: &mut [u8]) -> std::io::Result<usize> {
    let mut n = 0;
    while n < buf.len() {
        match r.read(&mut buf[n..])? {
            0 => break,
            k => n += k,
        }
    }
    Ok(n)
}

/// Where a cloud in input coordinates is best kept relative to: the per-axis median of (an even
/// sample of) its finite points, rounded to the metre. A NaN, an infinity or a far outlier
/// anywhere, the first point included, does not move it; the origin when no point is finite.
pub fn robust_origin(points: &[DVec3]) -> DVec3 {
    const SAMPLE: usize = 4096;
    let step = (points.len() / SAMPLE).max(1);
    let finite: Vec<DVec3> = points
        .iter()
        .step_by(step)
        .copied()
        .filter(|p| p.is_finite())
        .collect();
    if finite.is_empty() {
        return DVec3::ZERO;
    }
    let median = |axis: usize| {
        let mut v: Vec<f64> = finite.iter().map(|p| p[axis]).collect();
        let mid = v.len() / 2;
        *v.select_nth_unstable_by(mid, f64::total_cmp).1
    };
    DVec3::new(median(0), median(1), median(2)).round()
}

/// Collects points given in input coordinates (f64) into a [`Cloud`]: relative to an offset chosen
/// from the first few thousand finite points ([`robust_origin`]; the points before it is chosen
/// wait in f64), so large world coordinates keep their precision in f32 whatever the first point
/// is. Attributes the reader enables ([`CloudBuilder::enable`]) are kept point for point.
#[derive(Default)]
pub(crate) struct CloudBuilder {
    cloud: Cloud,
    offset: Option<DVec3>,
    /// Points read before the offset is chosen, input coordinates.
    pending: Vec<DVec3>,
    finite_pending: usize,
}

/// The offset is chosen once this many finite points are read...
const OFFSET_POINTS: usize = 4096;
/// ...or this many points of any kind (a file that starts with a million invalid points).
const MAX_PENDING: usize = 1 << 20;

/// One point's attributes, as a reader decoded them (intensity in the file's own units).
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct PointAttributes {
    pub intensity: f32,
    pub colour: [u8; 3],
    pub normal: glam::Vec3,
}

impl CloudBuilder {
    pub fn with_capacity(n: usize) -> CloudBuilder {
        let mut b = CloudBuilder::default();
        b.cloud.points.reserve(n);
        b
    }

    /// Keeps these attributes for every point pushed with [`CloudBuilder::push_with`].
    pub fn enable(&mut self, intensity: bool, colour: bool, normals: bool) {
        let n = self.cloud.points.capacity();
        let a = &mut self.cloud.attributes;
        a.intensity = intensity.then(|| Vec::with_capacity(n));
        a.colour = colour.then(|| Vec::with_capacity(n));
        a.normals = normals.then(|| Vec::with_capacity(n));
    }

    #[inline]
    pub fn push(&mut self, p: DVec3) {
        match self.offset {
            Some(o) => self.cloud.points.push((p - o).as_vec3()),
            None => self.wait(p),
        }
    }

    /// [`CloudBuilder::push`] for each of `points`, in order.
    pub fn push_all(&mut self, points: impl IntoIterator<Item = DVec3>) {
        let mut points = points.into_iter();
        while self.offset.is_none() {
            let Some(p) = points.next() else {
                return;
            };
            self.wait(p);
        }
        let o = self.offset.expect("settled just above");
        self.cloud.points.extend(points.map(|p| (p - o).as_vec3()));
    }

    /// Keeps a point until the offset is chosen.
    fn wait(&mut self, p: DVec3) {
        self.pending.push(p);
        self.finite_pending += p.is_finite() as usize;
        if self.finite_pending >= OFFSET_POINTS || self.pending.len() >= MAX_PENDING {
            self.settle();
        }
    }

    /// Chooses the offset and stores the points that waited for it.
    fn settle(&mut self) {
        let o = robust_origin(&self.pending);
        self.offset = Some(o);
        let pending = std::mem::take(&mut self.pending);
        self.cloud
            .points
            .extend(pending.iter().map(|&p| (p - o).as_vec3()));
    }

    #[inline]
    pub fn push_with(&mut self, p: DVec3, a: &PointAttributes) {
        self.push_all_with(&[(p, *a)]);
    }

    /// [`CloudBuilder::push_with`] for each of `points`, in order, a column at a time.
    pub fn push_all_with(&mut self, points: &[(DVec3, PointAttributes)]) {
        self.push_all(points.iter().map(|&(p, _)| p));
        let attributes = &mut self.cloud.attributes;
        if let Some(v) = &mut attributes.intensity {
            v.extend(points.iter().map(|(_, a)| a.intensity));
        }
        if let Some(v) = &mut attributes.colour {
            v.extend(points.iter().map(|(_, a)| a.colour));
        }
        if let Some(v) = &mut attributes.normals {
            v.extend(points.iter().map(|(_, a)| a.normal));
        }
    }

    pub fn len(&self) -> usize {
        self.cloud.points.len() + self.pending.len()
    }

    /// Makes room for about `total` points in all (no more than a file can plausibly hold).
    pub fn reserve(&mut self, total: usize) {
        let more = total.min(1 << 28).saturating_sub(self.len());
        self.cloud.points.reserve(more);
    }

    /// The cloud, its intensities scaled to 0–1 over their own range.
    pub fn finish(mut self) -> Cloud {
        if self.offset.is_none() {
            self.settle();
        }
        self.cloud.offset = self.offset.unwrap_or_default();
        if let Some(v) = &mut self.cloud.attributes.intensity {
            let (lo, hi) = v
                .iter()
                .filter(|x| x.is_finite())
                .fold((f32::MAX, f32::MIN), |(l, h), &x| (l.min(x), h.max(x)));
            let span = if hi > lo { hi - lo } else { 1.0 };
            for x in v.iter_mut() {
                *x = if x.is_finite() && hi >= lo {
                    (*x - lo) / span
                } else {
                    0.0
                };
            }
        }
        self.cloud
    }
}

/// Counts the bytes a buffered reader hands out, for progress.
pub(crate) struct Counted<'a, R: BufRead> {
    pub inner: &'a mut R,
    pub bytes: u64,
}

impl<R: BufRead> Read for Counted<'_, R> {
    fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
        let n = self.inner.read(buf)?;
        self.bytes += n as u64;
        Ok(n)
    }
}

impl<R: BufRead> BufRead for Counted<'_, R> {
    fn fill_buf(&mut self) -> std::io::Result<&[u8]> {
        self.inner.fill_buf()
    }
    fn consume(&mut self, amount: usize) {
        self.bytes += amount as u64;
        self.inner.consume(amount)
    }
}

/// [`read`] on bytes in memory, for the readers' tests.
#[cfg(test)]
pub(crate) fn read_bytes(bytes: &[u8], name: &str) -> Result<Cloud, FormatError> {
    read(
        std::io::Cursor::new(bytes.to_vec()),
        bytes.len() as u64,
        name,
        &Budget::default(),
        &mut |_, _| {},
    )
}

/// Runs a test's `body` in a child process (this test binary, running only `test`, the test's
/// path in the crate) whose heap is capped at `max_mb` and its time at a minute: a reader that
/// regresses to allocating without bound, or to looping, fails the test instead of taking the
/// machine down. The cap is `ulimit -d`, which Linux (since 4.7) applies to every private
/// writable mapping, large allocations included; off Unix the body runs in place.
#[cfg(test)]
pub(crate) fn bounded(test: &str, max_mb: u64, body: impl FnOnce()) {
    const CHILD: &str = "TANKSEG_BOUNDED_TEST";
    if !cfg!(unix) || std::env::var(CHILD).is_ok_and(|t| t == test) {
        return body();
    }
    let mut child = std::process::Command::new("sh")
        .arg("-c")
        .arg(format!("ulimit -d {} && exec \"$0\" \"$@\"", max_mb << 10))
        .arg(std::env::current_exe().unwrap())
        .args([test, "--exact", "--test-threads=1", "--nocapture"])
        .env(CHILD, test)
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let start = std::time::Instant::now();
    while child.try_wait().unwrap().is_none() {
        if start.elapsed().as_secs() >= 60 {
            child.kill().ok();
            break;
        }
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    let out = child.wait_with_output().unwrap();
    let said = |b: &[u8]| String::from_utf8_lossy(b).into_owned();
    let stdout = said(&out.stdout);
    // "1 passed": the filter found the test (a misspelt name runs none, and passes).
    assert!(
        out.status.success() && stdout.contains("1 passed"),
        "{test} within {max_mb} MB and a minute: {} after {:.1} s\n{stdout}{}",
        out.status,
        start.elapsed().as_secs_f64(),
        said(&out.stderr)
    );
}

#[cfg(test)]
mod tests {
    use super::*;
    use tankseg_core::Class;

    /// Every writer's points read back equal (to the format's precision), with the same bounds.
    #[test]
    fn every_format_round_trips() {
        let dir = std::env::temp_dir().join(format!("tankseg-roundtrip-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        // UTM-like coordinates: precision must survive the f32 storage.
        let points: Vec<DVec3> = (0..3000)
            .map(|i| {
                DVec3::new(
                    512_000.0 + i as f64 * 0.0125,
                    6_100_000.0 - (i % 97) as f64 * 0.25,
                    3.5 + (i % 13) as f64,
                )
            })
            .collect();
        for (ext, tolerance) in [
            ("ply", 1e-5),
            ("las", 1e-4),
            ("laz", 1e-4),
            ("e57", 1e-5),
            ("pcd", 1e-5),
            ("xyz", 1e-4),
            ("csv", 1e-4),
        ] {
            // The cloud itself keeps f32 offsets from its origin: ~1e-6 m over a tank's size.
            let path = dir.join(format!("points.{ext}"));
            write_path(&path, &points).unwrap();
            let cloud = read_path(&path, &Budget::default(), &mut |_, _| {}).unwrap();
            assert_eq!(cloud.points.len(), points.len(), "{ext}");
            let worst = cloud
                .points
                .iter()
                .zip(&points)
                .map(|(p, q)| (cloud.offset + p.as_dvec3() - *q).abs().max_element())
                .fold(0.0, f64::max);
            assert!(worst <= tolerance, "{ext}: off by {worst}");
        }
        std::fs::remove_dir_all(&dir).ok();
    }

    #[test]
    fn ply_attributes_intensity_colour_normals() {
        let ascii = "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n\
                     property uchar intensity\nproperty uchar red\nproperty uchar green\nproperty uchar blue\n\
                     property float nx\nproperty float ny\nproperty float nz\nend_header\n\
                     0 0 0 10 255 0 0 0 0 1\n1 0 0 110 0 255 0 1 0 0\n2 0 0 60 1 2 3 0 1 0\n";
        let c = read_bytes(ascii.as_bytes(), "a.ply").unwrap();
        assert_eq!(c.attributes.intensity, Some(vec![0.0, 1.0, 0.5]));
        assert_eq!(
            c.attributes.colour,
            Some(vec![[255, 0, 0], [0, 255, 0], [1, 2, 3]])
        );
        assert_eq!(c.attributes.normals.as_ref().unwrap()[1], glam::Vec3::X);
        // 16-bit colours come down to 8 bits; a file without attributes has none.
        let mut binary = b"ply\nformat binary_little_endian 1.0\nelement vertex 1\nproperty float x\nproperty float y\n\
                           property float z\nproperty ushort red\nproperty ushort green\nproperty ushort blue\nend_header\n".to_vec();
        for v in [1.0f32, 2.0, 3.0] {
            binary.extend_from_slice(&v.to_le_bytes());
        }
        for v in [65535u16, 32896, 0] {
            binary.extend_from_slice(&v.to_le_bytes());
        }
        let c = read_bytes(&binary, "b.ply").unwrap();
        assert_eq!(c.attributes.colour, Some(vec![[255, 128, 0]]));
        assert!(c.attributes.intensity.is_none() && c.attributes.normals.is_none());
        // Float colours (Open3D, some photogrammetry tools) are 0–1.
        let floats = "ply\nformat ascii 1.0\nelement vertex 2\nproperty float x\nproperty float y\nproperty float z\n\
                      property float red\nproperty float green\nproperty float blue\nend_header\n\
                      0 0 0 1.0 0.5 0.0\n1 0 0 0.2 0.4 1\n";
        let c = read_bytes(floats.as_bytes(), "f.ply").unwrap();
        assert_eq!(
            c.attributes.colour,
            Some(vec![[255, 128, 0], [51, 102, 255]])
        );
    }

    #[test]
    fn pcd_attributes_packed_rgb_intensity_normals() {
        let packed = f32::from_bits(0x00_20_40_80);
        let text = format!(
            "VERSION 0.7\nFIELDS x y z rgb intensity normal_x normal_y normal_z\nSIZE 4 4 4 4 4 4 4 4\nTYPE F F F F F F F F\n\
             COUNT 1 1 1 1 1 1 1 1\nWIDTH 2\nHEIGHT 1\nPOINTS 2\nDATA ascii\n1 2 3 {packed:e} 5 0 0 1\n4 5 6 {packed:e} 9 1 0 0\n"
        );
        let c = read_bytes(text.as_bytes(), "a.pcd").unwrap();
        assert_eq!(c.attributes.colour, Some(vec![[0x20, 0x40, 0x80]; 2]));
        assert_eq!(c.attributes.intensity, Some(vec![0.0, 1.0]));
        assert_eq!(c.attributes.normals.as_ref().unwrap()[0], glam::Vec3::Z);
        // PCL's rgba: an unsigned 32-bit 0xAARRGGBB, alpha ignored.
        let rgba =
            "VERSION 0.7\nFIELDS x y z rgba\nSIZE 4 4 4 4\nTYPE F F F U\nCOUNT 1 1 1 1\nWIDTH 2\n\
                    HEIGHT 1\nPOINTS 2\nDATA ascii\n1 2 3 4280303744\n4 5 6 2147483903\n";
        let c = read_bytes(rgba.as_bytes(), "b.pcd").unwrap();
        assert_eq!(
            c.attributes.colour,
            Some(vec![[0x20, 0x40, 0x80], [0x00, 0x00, 0xff]])
        );
    }

    /// An organised cloud (a depth camera's or a scanner's grid, HEIGHT > 1): the grid's cells
    /// with no return hold NaN; the points are the cells that hold one.
    #[test]
    fn pcd_organised_cloud() {
        let text = "VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH 3\nHEIGHT 2\n\
                    VIEWPOINT 0 0 0 1 0 0 0\nPOINTS 6\nDATA ascii\n1 2 3\nnan nan nan\n4 5 6\n7 8 9\nnan nan nan\n10 11 12\n";
        let c = read_bytes(text.as_bytes(), "o.pcd").unwrap();
        let finite: Vec<DVec3> = (0..c.points.len())
            .map(|i| c.offset + c.points[i].as_dvec3())
            .filter(|p| p.is_finite())
            .collect();
        assert_eq!(
            finite,
            [
                [1.0, 2.0, 3.0],
                [4.0, 5.0, 6.0],
                [7.0, 8.0, 9.0],
                [10.0, 11.0, 12.0]
            ]
            .map(DVec3::from)
        );
    }

    #[test]
    fn las_attributes_colour_and_intensity() {
        // The labels writer stores the class colours as 16-bit RGB.
        let points = vec![glam::Vec3::ZERO, glam::Vec3::X];
        let bytes = las::write_labels(
            std::io::Cursor::new(Vec::new()),
            false,
            DVec3::ZERO,
            &points,
            PointLabels {
                labels: &[8, 9],
                instances: &[1, 1],
                deviation: None,
            },
        )
        .unwrap()
        .0
        .into_inner();
        let c = read_bytes(&bytes, "l.las").unwrap();
        assert_eq!(
            c.attributes.colour,
            Some(vec![Class::Webframe.colour(), Class::StringerDeck.colour()])
        );
        assert_eq!(c.attributes.intensity.as_ref().map(Vec::len), Some(2));
    }

    /// A text line of ten million values (20 MB) costs about its length: its values are taken
    /// one at a time. The read, the text included, fits in 80 MB; it is held to 192 (the PLY and
    /// PCD readers listed the values, 16 bytes each, and needed over 300; XYZ took them one at a
    /// time already).
    #[test]
    fn a_long_line_costs_its_length() {
        bounded("tests::a_long_line_costs_its_length", 192, || {
            const ZEROS: usize = 10_000_000;
            let ply = "ply\nformat ascii 1.0\nelement vertex 2\nproperty float x\n\
                       property float y\nproperty float z\nend_header\n";
            let pcd = "VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\n\
                       WIDTH 2\nHEIGHT 1\nPOINTS 2\nDATA ascii\n";
            for (name, header) in [("l.ply", ply), ("l.pcd", pcd), ("l.xyz", "")] {
                let mut text = String::with_capacity(header.len() + 2 * ZEROS + 20);
                text += header;
                text += "1 2 3";
                (0..ZEROS).for_each(|_| text += " 0");
                text += "\n4 5 6\n";
                let len = text.len() as u64;
                let source = std::io::Cursor::new(text.into_bytes());
                let cloud = read(source, len, name, &Budget::default(), &mut |_, _| {}).unwrap();
                let points: Vec<DVec3> = cloud
                    .points
                    .iter()
                    .map(|p| cloud.offset + p.as_dvec3())
                    .collect();
                let want = [DVec3::new(1.0, 2.0, 3.0), DVec3::new(4.0, 5.0, 6.0)];
                assert_eq!(points, want, "{name}");
            }
        });
    }

    #[test]
    fn detection_by_content() {
        assert_eq!(
            detect(b"ply\nformat ascii 1.0\n", "a.las").unwrap(),
            Format::Ply
        );
        assert_eq!(detect(b"LASF\x00\x00", "a.ply").unwrap(), Format::Las);
        assert_eq!(detect(b"ASTM-E57\x00", "scan").unwrap(), Format::E57);
        assert_eq!(
            detect(b"# .PCD v0.7\nVERSION 0.7\n", "x").unwrap(),
            Format::Pcd
        );
        assert_eq!(detect(b"x,y,z\n1,2,3\n", "x.txt").unwrap(), Format::Xyz);
        assert_eq!(
            detect(b"\x89PNG\r\n\x1a\n", "photo.png")
                .unwrap_err()
                .to_string(),
            "not a point-cloud format tankseg reads (PLY, LAS/LAZ, E57, PCD, XYZ/CSV/TXT)"
        );
    }
}
