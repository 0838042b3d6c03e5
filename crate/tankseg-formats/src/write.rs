//! Writing points and labels in the formats users open back in their tools.

use crate::format::extension;
use crate::{e57, las, pcd, ply, ptx, robust_origin, xyz, Format, FormatError, FORMATS};
use glam::DVec3;
use std::io::Seek;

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

pub(crate) fn write_finite(
    file: std::fs::File,
    name: &str,
    points: &[DVec3],
) -> Result<Written, FormatError> {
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
        Format::Ptx => {
            let mut w = buffered();
            ptx::write(&mut w, points)?;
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

/// A segmented cloud as it is written: its points relative to `offset`, in input order, and their
/// labels.
#[derive(Clone, Copy)]
pub struct Labelled<'a> {
    pub offset: DVec3,
    pub points: &'a [glam::Vec3],
    pub per_point: PointLabels<'a>,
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
