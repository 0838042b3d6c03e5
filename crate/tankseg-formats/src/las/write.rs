//! Writing points and labels as LAS/LAZ: the quantizer, the header, the records.

use super::compressed::laz_error;
use super::error;
use crate::FormatError;
use glam::{DVec3, Vec3};
use rayon::prelude::*;
use tankseg_core::Class;

/// The finest scale, from 0.1 mm up in steps of 1, 2, 5, at which coordinates up to `reach_m`
/// from the offset fit LAS's 32-bit integers (a far outlier coarsens it rather than failing).
pub(crate) fn scale_for(reach_m: f64) -> f64 {
    let limit = 0.99 * i32::MAX as f64;
    let mut decade = 1e-4;
    loop {
        for step in [1.0, 2.0, 5.0] {
            let scale = decade * step;
            if !(reach_m / scale >= limit) {
                return scale;
            }
        }
        decade *= 10.0;
    }
}

/// What a LAS writer is asked for: `version`, point `format` (LAZ when `compress`), and the extra
/// bytes attributes every point carries (name, description; 32-bit floats).
#[derive(Clone, Copy)]
pub(crate) struct Layout<'a> {
    pub(super) version: (u8, u8),
    pub(super) format: u8,
    pub(super) compress: bool,
    pub(super) extra_floats: &'a [(&'a str, &'a str)],
}

/// The Extra Bytes VLR (LAS 1.4 R15, record 4 of LASF_Spec) describing 32-bit float attributes
/// with NaN as "no data".
pub(crate) fn extra_bytes_vlr(floats: &[(&str, &str)]) -> las::Vlr {
    const FLOAT: u8 = 9;
    const NO_DATA_VALID: u8 = 1;
    let mut data = Vec::with_capacity(192 * floats.len());
    for (name, description) in floats {
        let text = |s: &str, n: usize| {
            let mut b = s.as_bytes()[..s.len().min(n - 1)].to_vec();
            b.resize(n, 0);
            b
        };
        data.extend_from_slice(&[0, 0, FLOAT, NO_DATA_VALID]);
        data.extend(text(name, 32));
        data.extend_from_slice(&[0; 4]);
        data.extend_from_slice(&f64::NAN.to_le_bytes());
        data.extend_from_slice(&[0; 16 + 24 * 4]); // no_data[1..], min, max, scale, offset
        data.extend(text(description, 32));
    }
    las::Vlr {
        user_id: "LASF_Spec".into(),
        record_id: 4,
        description: "Extra Bytes Record".into(),
        data,
    }
}

/// Where LAS stores a point's coordinates: 32-bit integers, in steps of `scale` from `offset`.
#[derive(Clone, Copy)]
pub(crate) struct Quantizer {
    pub(super) scale: f64,
    pub(super) offset: DVec3,
}

impl Quantizer {
    /// About `origin` rounded to the metre, to 0.1 mm unless points reach farther than that
    /// allows (`reach_m`).
    pub(super) fn around(origin: DVec3, reach_m: f64) -> Quantizer {
        Quantizer {
            scale: scale_for(reach_m),
            offset: origin.round(),
        }
    }

    /// The integers of `p`; None where they would not fit.
    pub(super) fn ints(&self, p: DVec3) -> Option<[i32; 3]> {
        let q = ((p - self.offset) / self.scale).round();
        let range = i32::MIN as f64..=i32::MAX as f64;
        q.to_array()
            .iter()
            .all(|c| range.contains(c))
            .then(|| q.to_array().map(|c| c as i32))
    }

    pub(super) fn position(&self, ints: [i32; 3]) -> DVec3 {
        DVec3::from_array(ints.map(f64::from)) * self.scale + self.offset
    }

    /// The storable position nearest `p` (finite): each coordinate clamped to the integers' range.
    pub(super) fn nearest(&self, p: DVec3) -> DVec3 {
        let q = ((p - self.offset) / self.scale).round();
        let (lo, hi) = (i32::MIN as f64 + 1.0, i32::MAX as f64 - 1.0);
        self.position(
            q.clamp(DVec3::splat(lo), DVec3::splat(hi))
                .to_array()
                .map(|c| c as i32),
        )
    }
}

/// The header of `layout` with coordinates as `q` stores them, its counts and bounds still zero.
pub(crate) fn header(layout: Layout, q: Quantizer) -> Result<las::Header, FormatError> {
    let mut builder = las::Builder::from(layout.version);
    builder.generating_software = format!("tankseg {}", env!("CARGO_PKG_VERSION"));
    builder.point_format = las::point::Format::new(layout.format).map_err(error)?;
    builder.point_format.is_compressed = layout.compress;
    if !layout.extra_floats.is_empty() {
        builder.point_format.extra_bytes = 4 * layout.extra_floats.len() as u16;
        builder.vlrs.push(extra_bytes_vlr(layout.extra_floats));
    }
    let t = |offset: f64| las::Transform {
        scale: q.scale,
        offset,
    };
    builder.transforms = las::Vector {
        x: t(q.offset.x),
        y: t(q.offset.y),
        z: t(q.offset.z),
    };
    let mut header = builder.into_header().map_err(error)?;
    if layout.compress {
        header.add_laz_vlr().map_err(error)?;
    }
    Ok(header)
}

/// Where point records go: into the file as they are (LAS), or through the `laz` crate's parallel
/// compressor (LAZ).
pub(crate) enum RecordSink<W: std::io::Write + std::io::Seek + Send + Sync> {
    Plain(W),
    Laz(laz::ParLasZipCompressor<W>),
}

/// LASzip's chunk: the compressor packs each of a batch's chunks on its own thread.
pub(crate) const LASZIP_CHUNK_POINTS: usize = 50_000;

/// Writes `n` point records of `layout` with coordinates `position(i)` (one that is not finite is
/// stored as the offset, as the `las` crate stores it, and left out of the bounds) and the rest
/// of each record, from byte 12, filled by `rest(i, bytes)`. The records are built as bytes on
/// every core, a few LAZ chunks per thread at a time, then written or compressed; the header's
/// counts and bounds last. (The `las` crate's writer builds a `Point` per point on one thread,
/// which cost more than compressing them.) Gives the writer back at the file's start.
pub(crate) fn write_records<W: std::io::Write + std::io::Seek + Send + Sync>(
    mut w: W,
    layout: Layout,
    q: Quantizer,
    n: usize,
    position: impl Fn(usize) -> DVec3 + Sync,
    rest: impl Fn(usize, &mut [u8]) + Sync,
) -> Result<W, FormatError> {
    use std::io::SeekFrom;
    const BLOCK_RECORDS: usize = 4096;
    let header = header(layout, q)?;
    let start = w.stream_position()?;
    header.write_to(&mut w).map_err(error)?;
    let len = header.point_format().len() as usize;
    let mut sink = match layout.compress {
        true => {
            let vlr = header.laz_vlr().map_err(error)?;
            RecordSink::Laz(laz::ParLasZipCompressor::new(w, vlr).map_err(laz_error)?)
        }
        false => RecordSink::Plain(w),
    };
    let empty = (DVec3::INFINITY, DVec3::NEG_INFINITY);
    let union = |a: (DVec3, DVec3), b: (DVec3, DVec3)| (a.0.min(b.0), a.1.max(b.1));
    let mut bounds = empty;
    let batch = 4 * rayon::current_num_threads() * LASZIP_CHUNK_POINTS;
    let mut bytes = Vec::new();
    for first in (0..n).step_by(batch) {
        bytes.clear();
        bytes.resize(batch.min(n - first) * len, 0);
        let part = bytes
            .par_chunks_mut(BLOCK_RECORDS * len)
            .enumerate()
            .map(|(b, block)| {
                let mut bounds = empty;
                for (j, record) in block.chunks_exact_mut(len).enumerate() {
                    let i = first + b * BLOCK_RECORDS + j;
                    let p = position(i);
                    let ints = match p.is_finite() {
                        true => q.ints(p).ok_or(i)?,
                        false => [0; 3],
                    };
                    for (k, c) in ints.iter().enumerate() {
                        record[4 * k..4 * k + 4].copy_from_slice(&c.to_le_bytes());
                    }
                    rest(i, &mut record[12..]);
                    if p.is_finite() {
                        let at = q.position(ints);
                        bounds = union(bounds, (at, at));
                    }
                }
                Ok::<_, usize>(bounds)
            })
            .try_reduce(|| empty, |a, b| Ok(union(a, b)))
            .map_err(|i| {
                FormatError::Other(format!(
                    "point {i} lies beyond the reach of LAS's 32-bit coordinates at {} m",
                    q.scale
                ))
            })?;
        bounds = union(bounds, part);
        match &mut sink {
            RecordSink::Plain(w) => w.write_all(&bytes)?,
            RecordSink::Laz(c) => c.compress_many(&bytes)?,
        }
    }
    let mut w = match sink {
        RecordSink::Plain(w) => w,
        RecordSink::Laz(mut c) => {
            c.done().map_err(laz_error)?;
            c.into_inner()
        }
    };
    let end = w.stream_position()?;
    let mut raw = header.into_raw().map_err(error)?;
    let count = n as u64;
    // LAS 1.4 keeps the legacy count 0 for the extended formats; 1.2 has only the legacy one.
    raw.number_of_point_records = match layout.format >= 6 {
        true => 0,
        false => u32::try_from(n).map_err(|_| {
            FormatError::Other(format!("{n} points are more than LAS 1.2 can hold"))
        })?,
    };
    if let Some(large) = raw.large_file.as_mut() {
        large.number_of_point_records = count;
    }
    if let Some(evlr) = raw.evlr.as_mut() {
        evlr.start_of_first_evlr = end;
    }
    let (min, max) = match bounds.0.is_finite() {
        true => bounds,
        false => (DVec3::ZERO, DVec3::ZERO),
    };
    (raw.min_x, raw.min_y, raw.min_z) = (min.x, min.y, min.z);
    (raw.max_x, raw.max_y, raw.max_z) = (max.x, max.y, max.z);
    w.seek(SeekFrom::Start(start))?;
    raw.write_to(&mut w).map_err(error)?;
    w.seek(SeekFrom::Start(start))?;
    Ok(w)
}

/// How far from the offset a file's coordinates must reach: the cloud's bulk (`points` relative
/// to the offset, NaN allowed) widened by its own largest side and a kilometre. Every point of a
/// scan lies there; a stray beyond it must not coarsen the whole file's scale (one point 10⁹ m
/// away once stored every other at 0.5 m).
pub(crate) fn reach_of(points: &[Vec3], offset_rounding: f64) -> f64 {
    let Some(bulk) = tankseg_core::geometry::Bulk::of(points) else {
        return 1.0;
    };
    let far = bulk.lo.abs().max(bulk.hi.abs()).max_element() as f64;
    far + bulk.extent() as f64 + 1000.0 + offset_rounding
}

/// Writes the labels as LAS 1.4 point format 7 (LAZ when `compress`), coordinates to 0.1 mm,
/// the deviation (where given) as the extra bytes attribute `deviation`; gives the writer back,
/// with the number of points too far from the scan for LAS's coordinates (see [`reach_of`]):
/// they keep their place in the file, stored at the edge of its reach and classified noise.
pub fn write_labels<W: std::io::Write + std::io::Seek + Send + Sync>(
    w: W,
    compress: bool,
    offset: DVec3,
    points: &[Vec3],
    per_point: crate::PointLabels,
) -> Result<(W, usize), FormatError> {
    let crate::PointLabels {
        labels,
        instances,
        deviation,
    } = per_point;
    // As the labels PLY: one of each per point, checked before a byte is written.
    assert_eq!(points.len(), labels.len());
    assert_eq!(points.len(), instances.len());
    assert!(deviation.is_none_or(|d| d.len() == points.len()));
    let q = Quantizer::around(
        offset,
        reach_of(points, (offset - offset.round()).abs().max_element()),
    );
    let position = |i: usize| offset + points[i].as_dvec3();
    let placed = |i: usize| !position(i).is_finite() || q.ints(position(i)).is_some();
    let moved = (0..points.len())
        .into_par_iter()
        .filter(|&i| !placed(i))
        .count();
    let extra: &[(&str, &str)] = match deviation {
        Some(_) => &[("deviation", "from the plate, m, + into tank")],
        None => &[],
    };
    let layout = Layout {
        version: (1, 4),
        format: 7,
        compress,
        extra_floats: extra,
    };
    // Point format 7 from byte 12 (LAS 1.4 R15, table 12): intensity, return and flag bytes, the
    // class at 16, user data, scan angle, the source ID at 20, the GPS time (a segmentation has
    // none: 0), RGB at 30, then the extra bytes.
    let rest = |i: usize, r: &mut [u8]| {
        // A code outside the contract, or a point moved to the edge, is written as noise.
        let class = match placed(i) {
            true => Class::from_code(labels[i]).unwrap_or(Class::Noise),
            false => Class::Noise,
        };
        r[16 - 12] = class.las_class();
        r[20 - 12..22 - 12].copy_from_slice(&instances[i].to_le_bytes());
        for (k, c) in class.colour().into_iter().enumerate() {
            let at = 30 - 12 + 2 * k;
            r[at..at + 2].copy_from_slice(&(c as u16 * 257).to_le_bytes());
        }
        if let Some(d) = deviation {
            r[36 - 12..40 - 12].copy_from_slice(&d[i].to_le_bytes());
        }
    };
    let stored = |i: usize| match placed(i) {
        true => position(i),
        false => q.nearest(position(i)),
    };
    let w = write_records(w, layout, q, points.len(), stored, rest)?;
    Ok((w, moved))
}

/// Writes plain points as LAS 1.2 point format 0 (LAZ when `compress`): `tankseg convert`, tests
/// and fixtures. Points without finite coordinates, or too far from the scan for LAS's
/// coordinates (see [`reach_of`]), are left out: gives the writer back with how many were too far.
pub fn write_points<W: std::io::Write + std::io::Seek + Send + Sync>(
    w: W,
    compress: bool,
    points: &[DVec3],
) -> Result<(W, usize), FormatError> {
    let origin = crate::robust_origin(points).round();
    let step = (points.len() / tankseg_core::geometry::SAMPLE_POINTS).max(1);
    let sample: Vec<Vec3> = points
        .iter()
        .step_by(step)
        .map(|p| (*p - origin).as_vec3())
        .collect();
    let q = Quantizer::around(origin, reach_of(&sample, 0.0));
    // `ints` is None for a point without finite coordinates too.
    let placed = |p: &DVec3| q.ints(*p).is_some();
    let kept: std::borrow::Cow<[DVec3]> = match points.par_iter().all(placed) {
        true => points.into(),
        false => points.iter().copied().filter(placed).collect(),
    };
    let far = points
        .par_iter()
        .filter(|p| p.is_finite() && !placed(p))
        .count();
    let layout = Layout {
        version: (1, 2),
        format: 0,
        compress,
        extra_floats: &[],
    };
    // Point format 0 holds nothing else a bare point has: the rest stays 0.
    let position = |i: usize| kept[i];
    let w = write_records(w, layout, q, kept.len(), position, |_, _| {})?;
    Ok((w, far))
}
