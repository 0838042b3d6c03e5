//! LAS 1.0–1.4 (point formats 0–10) and LAZ, through the `las` crate (with `laz`): scale and offset
//! applied in f64, then recentred so UTM-sized coordinates keep their precision. And the labels
//! as LAS/LAZ: classification from [`Class::las_class`], the instance (webframe or
//! stringer number) in the point source ID, the segment colour in RGB, so the result opens coloured
//! in CloudCompare and Potree.

use crate::{
    Budget, CloudBuilder, FormatError, PointAttributes, ReadProgress, Source, DECODE_RECORDS,
};
use glam::DVec3;
use rayon::prelude::*;
use std::io::{Read, Seek};
use tankseg_core::{Class, Cloud};

mod compressed;
mod records;
mod write;

use records::{RecordLayout, Records};
pub use write::{write_labels, write_points};

fn error(e: las::Error) -> FormatError {
    match e {
        las::Error::Io(io) if io.kind() == std::io::ErrorKind::UnexpectedEof => {
            FormatError::Other("the LAS/LAZ file is truncated".into())
        }
        las::Error::Io(io) => FormatError::Io(io),
        other => FormatError::Other(format!("bad LAS/LAZ file: {other}")),
    }
}

/// `len` (the file's size) turns points read into approximate bytes for the progress bar.
pub fn read(
    mut source: impl Source,
    len: u64,
    budget: &Budget,
    progress: ReadProgress,
) -> Result<Cloud, FormatError> {
    // Where the points start as the file says (the `las` crate recomputes it from the VLRs, 2 bytes
    // off for LAS 1.0's start signature, and not at all for headers it cannot write back, such
    // as Leica's LAS 1.3 with unscaled bounds: points were then read from byte 0).
    // LAS 1.5 (2024) keeps 1.4's header and point formats 6–10, which the `las` crate reads but
    // refuses under 1.5 ("version 1.5 does not support format 9"): it is shown them as 1.4, and
    // so are the checks (read as 1.5, a header's 64-bit count went unchecked: found by fuzzing).
    let mut minor = [0u8];
    source.seek(std::io::SeekFrom::Start(MINOR_VERSION_AT))?;
    let patch = source.read(&mut minor)? == 1 && minor[0] == 5;
    source.seek(std::io::SeekFrom::Start(0))?;
    let mut source = AsLas14 {
        inner: source,
        at: 0,
        patch,
    };
    let data_start = check_header(&mut source, len)?;
    let header = las::Header::new(&mut source).map_err(|e| match e {
        // Before any point: the VLRs the header announces run past them (PDAL's
        // bad_vlr_count.las), or the file ends in its header.
        las::Error::Io(io) if io.kind() == std::io::ErrorKind::UnexpectedEof => FormatError::Other(
            "the LAS file ends within the records its header announces before the points (its \
             VLR count is wrong, or the file is cut off): the header is damaged"
                .into(),
        ),
        other => error(other),
    })?;
    let announced = header.number_of_points();
    let format = header.point_format();
    let compressed = format.is_compressed;
    // Never allocate from the header's claim alone: LAZ compresses, but not without bound.
    if compressed {
        let record = format.len() as u64;
        // LASzip packs real scans 5–15×; a hundredfold is a bomb (or not a scan).
        crate::check_expansion("LAZ", len, announced.saturating_mul(record), 100.0)?;
    }
    // An uncompressed file cut short is read to where it ends, and said (PDAL and laspy read
    // such files too); one cut before its first point is refused.
    let fits = match compressed {
        true => announced,
        false => len.saturating_sub(data_start) / (format.len() as u64).max(1),
    };
    let expected = announced.min(fits);
    if expected == 0 && announced > 0 {
        return Err(FormatError::Truncated {
            expected: announced,
            found: 0,
        });
    }
    budget.check(expected)?;
    let layout = RecordLayout::of(&header);
    let mut records = Records::new(&mut source, &header, data_start, len)?;
    let mut cloud = CloudBuilder::with_capacity(expected.min(len).min(1 << 28) as usize);
    if expected < announced {
        cloud.note(format!(
            "the LAS file ends after {expected} of the {announced} points its header announces: \
             those were read (a file copied or exported only in part?)"
        ));
    }
    cloud.enable(true, layout.colour_at.is_some(), false);
    let block_records = records.block_records(&layout).max(1) as u64;
    // Block `k + 1` is read and decoded while block `k` is taken onto the cloud: taken in
    // between, a 10 M-point LAZ kept 1.72 of 2 cores busy, overlapped 1.85.
    let decode = |records: &mut Records<'_, _>, block: &mut Vec<u8>, found: u64| {
        let n = (expected - found).min(block_records) as usize;
        block.resize(n * layout.len, 0);
        if n == 0 {
            return Ok(());
        }
        records.fill(block)?.map_err(|why| {
            if compressed && why.contains("is not supported") {
                // LASzip's newer item versions (v4, 2024) are not decoded by the `laz` crate.
                FormatError::Other(format!(
                    "this LAZ file is compressed in a way tankseg's LAZ reader does not decode \
                     ({why}): write it as LAS, or as LAZ with its items at version 3 (LAStools' \
                     laszip, or PDAL)"
                ))
            } else if compressed {
                // A LAZ chunk that does not decode reads as an early end: say what it most likely is.
                FormatError::Other(format!(
                    "bad LAZ file: points {}–{} of {expected} cannot be decoded ({why}); the file \
                     is damaged or truncated",
                    found + 1,
                    found + n as u64
                ))
            } else {
                FormatError::Truncated { expected, found }
            }
        })
    };
    let (mut block, mut next) = (Vec::new(), Vec::new());
    decode(&mut records, &mut block, 0)?;
    let mut eight_bit_colour = None;
    while !block.is_empty() {
        let decoded = cloud.len() as u64 + (block.len() / layout.len) as u64;
        // The file is read on this thread (in the page, only the thread that opened it can),
        // the block taken on the pool meanwhile.
        rayon::in_place_scope(|scope| {
            scope.spawn(|_| take_records(&block, &layout, &mut eight_bit_colour, &mut cloud));
            decode(&mut records, &mut next, decoded)
        })?;
        std::mem::swap(&mut block, &mut next);
        progress(
            (len as f64 * cloud.len() as f64 / expected.max(1) as f64) as u64,
            cloud.len() as u64,
        );
    }
    Ok(cloud.finish())
}

/// Puts a block of point records onto the cloud, decoded on every core in parts of a few MB (a
/// whole block's would take 2.4× its bytes).
fn take_records(
    block: &[u8],
    layout: &RecordLayout,
    eight_bit_colour: &mut Option<bool>,
    cloud: &mut CloudBuilder,
) {
    // Many writers put 8-bit colours in LAS's 16-bit fields: the first block tells.
    let eight_bit = *eight_bit_colour.get_or_insert_with(|| {
        block
            .chunks_exact(layout.len)
            .filter_map(|r| layout.colour(r))
            .all(|c| c.into_iter().max().unwrap_or(0) <= 255)
    });
    let shift = if eight_bit { 0 } else { 8 };
    for part in block.chunks(DECODE_RECORDS * layout.len) {
        let decoded: Vec<(DVec3, PointAttributes)> = part
            .par_chunks_exact(layout.len)
            .map(|r| {
                let colour = layout
                    .colour(r)
                    .map_or([0; 3], |c| c.map(|v| (v >> shift).min(255) as u8));
                let a = PointAttributes {
                    intensity: layout.intensity(r) as f32,
                    colour,
                    ..Default::default()
                };
                (layout.position(r), a)
            })
            .collect();
        cloud.push_all_with(&decoded);
    }
}

/// A source whose LAS header says minor version 4 where it says 5 (see [`read`]).
struct AsLas14<S> {
    inner: S,
    at: u64,
    patch: bool,
}

/// Where a LAS header keeps its minor version.
const MINOR_VERSION_AT: u64 = 25;

impl<S: std::io::Read> std::io::Read for AsLas14<S> {
    fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
        let n = self.inner.read(buf)?;
        if self.patch && (self.at..self.at + n as u64).contains(&MINOR_VERSION_AT) {
            buf[(MINOR_VERSION_AT - self.at) as usize] = 4;
        }
        self.at += n as u64;
        Ok(n)
    }
}

impl<S: std::io::Seek> std::io::Seek for AsLas14<S> {
    fn seek(&mut self, to: std::io::SeekFrom) -> std::io::Result<u64> {
        self.at = self.inner.seek(to)?;
        Ok(self.at)
    }
}

/// Checks the header's claims before the `las` crate computes or allocates with them (found by
/// fuzzing: `count × record length` overflows, and an extended VLR's 64-bit length is allocated
/// before it is read); gives the offset to the point data it states.
fn check_header(source: &mut (impl Read + Seek), len: u64) -> Result<u64, FormatError> {
    let raw = las::raw::Header::read_from(&mut *source).map_err(error)?;
    let legacy = raw.number_of_point_records as u64;
    let count = match raw.large_file {
        Some(lf) if legacy == 0 => lf.number_of_point_records,
        _ => legacy,
    };
    let record = raw.point_data_record_length as u64;
    let end = count
        .checked_mul(record)
        .and_then(|b| b.checked_add(raw.offset_to_point_data as u64));
    if end.is_none() {
        let why =
            format!("it announces {count} points of {record} bytes: more than any file holds");
        return Err(FormatError::Header("LAS", why));
    }
    if let Some(evlr) = &raw.evlr {
        let mut at = evlr.start_of_first_evlr;
        for k in 0..evlr.number_of_evlrs {
            // Header: reserved, user ID, record ID, then the u64 length at byte 20; 60 bytes in all.
            let mut head = [0u8; 60];
            let length = if at.saturating_add(60) > len {
                None
            } else {
                source.seek(std::io::SeekFrom::Start(at))?;
                source
                    .read_exact(&mut head)
                    .ok()
                    .map(|_| u64::from_le_bytes(head[20..28].try_into().unwrap()))
            };
            match length.and_then(|l| at.checked_add(60)?.checked_add(l)) {
                Some(end) if end <= len => at = end,
                _ => {
                    return Err(FormatError::Header(
                        "LAS",
                        format!("extended VLR {} runs past the end of the file", k + 1),
                    ))
                }
            }
        }
    }
    // Coordinates are integers times these: zero puts every point in one place, a NaN nowhere.
    let scales = [raw.x_scale_factor, raw.y_scale_factor, raw.z_scale_factor];
    if scales
        .iter()
        .any(|s| !s.is_finite() || *s == 0.0 || s.abs() > 1e6)
    {
        let why = format!("its scale factors {scales:?} are not usable (a coordinate is an integer times its scale)");
        return Err(FormatError::Header("LAS", why));
    }
    source.seek(std::io::SeekFrom::Start(0))?;
    Ok(raw.offset_to_point_data as u64)
}

/// Reads a labels LAS/LAZ back: points, labels, instances (tests and round trips).
pub fn read_labels(source: impl Source) -> Result<crate::LabelledPoints, FormatError> {
    let mut reader = las::Reader::new(source).map_err(error)?;
    let (mut points, mut labels, mut instances) = (Vec::new(), Vec::new(), Vec::new());
    for p in reader.points() {
        let p = p.map_err(error)?;
        points.push(DVec3::new(p.x, p.y, p.z));
        let class = Class::from_las_class(u8::from(p.classification)).unwrap_or(Class::Other);
        labels.push(class.code());
        instances.push(p.point_source_id);
    }
    Ok((points, labels, instances))
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Vec3;
    use std::io::Cursor;

    /// The points start where the header says: LAS 1.0 writers put a 2-byte start signature
    /// (0xDDCC) after the VLRs, which the `las` crate's recomputed offset does not count (laz-perf's
    /// point10-1.0.las was refused as truncated, or read 2 bytes off).
    #[test]
    fn the_points_start_at_the_offset_the_header_states() {
        let points: Vec<DVec3> = (0..300)
            .map(|i| DVec3::new(i as f64 * 0.5, 2.0 + (i % 9) as f64, -(i as f64) * 0.1))
            .collect();
        let bytes = write_points(Cursor::new(Vec::new()), false, &points)
            .unwrap()
            .0
            .into_inner();
        let at = u32::from_le_bytes(bytes[96..100].try_into().unwrap()) as usize;
        let mut with_signature = bytes.clone();
        with_signature.splice(at..at, [0xDD, 0xCC]);
        with_signature[96..100].copy_from_slice(&(at as u32 + 2).to_le_bytes());
        // As LAS 1.0 (whose writers may or may not put the signature), and as the version written.
        let as_1_0 = |mut b: Vec<u8>| {
            b[24..26].copy_from_slice(&[1, 0]);
            b
        };
        for (what, file) in [
            ("a signature", with_signature.clone()),
            ("1.0, a signature", as_1_0(with_signature)),
            ("1.0, none", as_1_0(bytes)),
        ] {
            let cloud =
                crate::read_bytes(&file, "signature.las").unwrap_or_else(|e| panic!("{what}: {e}"));
            assert_eq!(cloud.points.len(), points.len(), "{what}");
            for (p, q) in cloud.points.iter().zip(&points) {
                assert!(
                    (cloud.offset + p.as_dvec3() - *q).length() < 1e-3,
                    "{what}: {p} vs {q}"
                );
            }
        }
    }

    fn sample() -> (DVec3, Vec<Vec3>, Vec<u8>, Vec<u16>) {
        let offset = DVec3::new(512_345.0, 6_123_456.0, 10.0);
        let points: Vec<Vec3> = (0..5000)
            .map(|i| Vec3::new(i as f32 * 0.01, (i % 7) as f32, -(i as f32) * 0.002))
            .collect();
        let labels: Vec<u8> = (0..5000).map(|i| [0, 1, 8, 9, 255, 10][i % 6]).collect();
        let instances: Vec<u16> = (0..5000).map(|i| (i % 4) as u16).collect();
        (offset, points, labels, instances)
    }

    /// The labels LAS (LAZ when `compress`) of these points, with a deviation for each.
    fn labels_bytes(
        compress: bool,
        offset: DVec3,
        points: &[Vec3],
        labels: &[u8],
        instances: &[u16],
        deviation: &[f32],
    ) -> Vec<u8> {
        let per_point = crate::PointLabels {
            labels,
            instances,
            deviation: Some(deviation),
        };
        write_labels(Cursor::new(Vec::new()), compress, offset, points, per_point)
            .unwrap()
            .0
            .into_inner()
    }

    /// One stray 10⁹ m away keeps the file at 0.1 mm: in the labels, point for point, it is stored
    /// at the edge of LAS's reach as noise and counted.
    #[test]
    fn a_far_stray_does_not_coarsen_the_labels() {
        let (offset, mut points, mut labels, mut instances) = sample();
        points.push(Vec3::new(1e9, 0.0, 0.0));
        labels.push(1);
        instances.push(0);
        let per_point = crate::PointLabels {
            labels: &labels,
            instances: &instances,
            deviation: None,
        };
        let (w, moved) =
            write_labels(Cursor::new(Vec::new()), true, offset, &points, per_point).unwrap();
        assert_eq!(moved, 1);
        let (p, l, _) = read_labels(Cursor::new(w.into_inner())).unwrap();
        assert_eq!(p.len(), points.len());
        assert_eq!(*l.last().unwrap(), Class::Noise.code());
        assert_eq!(&l[..l.len() - 1], &labels[..labels.len() - 1]);
        for (a, b) in p.iter().zip(&points).take(points.len() - 1) {
            assert!((*a - (offset + b.as_dvec3())).abs().max_element() < 1e-4);
        }
    }

    #[test]
    fn labels_round_trip_las_and_laz() {
        let (offset, points, labels, instances) = sample();
        let deviation: Vec<f32> = (0..5000)
            .map(|i| {
                if i % 3 == 0 {
                    f32::NAN
                } else {
                    i as f32 * 1e-5
                }
            })
            .collect();
        for compress in [false, true] {
            let bytes = labels_bytes(compress, offset, &points, &labels, &instances, &deviation);
            // The deviation, as the extra bytes every point carries.
            let mut reader = las::Reader::new(Cursor::new(bytes.clone())).unwrap();
            let vlr = reader
                .header()
                .vlrs()
                .iter()
                .find(|v| v.record_id == 4)
                .unwrap();
            assert_eq!(&vlr.data[4..13], b"deviation");
            let back: Vec<f32> = reader
                .points()
                .map(|p| f32::from_le_bytes(p.unwrap().extra_bytes[..4].try_into().unwrap()))
                .collect();
            assert!(back
                .iter()
                .zip(&deviation)
                .all(|(a, b)| a.to_bits() == b.to_bits()));
            let (p, l, i) = read_labels(Cursor::new(bytes.clone())).unwrap();
            assert_eq!(l, labels);
            assert_eq!(i, instances);
            for (a, b) in p.iter().zip(&points) {
                assert!(
                    (*a - (offset + b.as_dvec3())).abs().max_element() < 1e-4,
                    "compress {compress}"
                );
            }
            // Read as a scan too: UTM-sized coordinates come back to 0.1 mm.
            let cloud = crate::read_bytes(&bytes, "x.las").unwrap();
            assert_eq!(cloud.points.len(), points.len());
            let back = cloud.offset + cloud.points[4321].as_dvec3();
            assert!(
                (back - (offset + points[4321].as_dvec3()))
                    .abs()
                    .max_element()
                    < 2e-4
            );
        }
    }

    /// A labels LAZ of several chunks, written a batch at a time on every core, reads back in the
    /// `las` crate as it was written: count, bounds, class, source ID, colour, deviation.
    #[test]
    fn labels_of_many_chunks_read_back_in_the_las_crate() {
        let n = 130_001;
        let offset = DVec3::new(500_000.5, 6_200_000.0, -3.0);
        let points: Vec<Vec3> = (0..n)
            .map(|i| {
                let f = |k: f64| ((i as f64 * k).fract() * 30.0 - 5.0) as f32;
                Vec3::new(f(0.618_034), f(0.414_214), f(0.732_051))
            })
            .collect();
        let labels: Vec<u8> = (0..n).map(|i| [1, 8, 9, 10, 0, 255][i % 6]).collect();
        let instances: Vec<u16> = (0..n).map(|i| (i % 11) as u16).collect();
        let deviation: Vec<f32> = (0..n).map(|i| i as f32 * -1e-6).collect();
        for compress in [false, true] {
            let bytes = labels_bytes(compress, offset, &points, &labels, &instances, &deviation);
            let mut reader = las::Reader::new(Cursor::new(bytes)).unwrap();
            let header = reader.header().clone();
            assert_eq!(header.number_of_points(), n as u64);
            let back: Vec<las::Point> = reader.points().map(Result::unwrap).collect();
            assert_eq!(back.len(), n);
            let b = header.bounds();
            let lo = back
                .iter()
                .fold(DVec3::INFINITY, |m, p| m.min(DVec3::new(p.x, p.y, p.z)));
            let hi = back
                .iter()
                .fold(DVec3::NEG_INFINITY, |m, p| m.max(DVec3::new(p.x, p.y, p.z)));
            assert!(
                (DVec3::new(b.min.x, b.min.y, b.min.z) - lo)
                    .abs()
                    .max_element()
                    < 1e-9
            );
            assert!(
                (DVec3::new(b.max.x, b.max.y, b.max.z) - hi)
                    .abs()
                    .max_element()
                    < 1e-9
            );
            for (i, p) in back.iter().enumerate().step_by(997) {
                let want = offset + points[i].as_dvec3();
                assert!((DVec3::new(p.x, p.y, p.z) - want).abs().max_element() <= 5e-5);
                let class = Class::from_code(labels[i]).unwrap();
                assert_eq!(u8::from(p.classification), class.las_class(), "point {i}");
                assert_eq!(p.point_source_id, instances[i]);
                let c = p.color.unwrap();
                assert_eq!(
                    [c.red, c.green, c.blue],
                    class.colour().map(|v| v as u16 * 257)
                );
                assert_eq!(p.extra_bytes, deviation[i].to_le_bytes());
                assert_eq!(p.gps_time, Some(0.0));
            }
        }
    }

    /// The columns read straight from the records match the `las` crate's own points, in every
    /// layout a scan comes in (GPS time or not, colour or not, legacy or extended), LAS and LAZ;
    /// and a LAZ of several chunks is decoded on the parallel path.
    /// A LAS (or LAZ) file of `n` points as the `las` crate writes it: version `version`, point
    /// format `format`, every field varied (the ones the reader skips too), UTM-sized.
    fn las_crate_file(version: (u8, u8), format: u8, compress: bool, n: usize) -> Vec<u8> {
        let mut builder = las::Builder::from(version);
        builder.point_format = las::point::Format::new(format).unwrap();
        builder.point_format.is_compressed = compress;
        builder.transforms = las::Vector {
            x: las::Transform {
                scale: 0.001,
                offset: 500_000.0,
            },
            y: las::Transform {
                scale: 0.001,
                offset: 6_200_000.0,
            },
            z: las::Transform {
                scale: 0.001,
                offset: 0.0,
            },
        };
        let header = builder.into_header().unwrap();
        let fmt = *header.point_format();
        let mut writer = las::Writer::new(Cursor::new(Vec::new()), header).unwrap();
        let points: Vec<las::Point> = (0..n)
            .map(|i| {
                let f = |k: f64| (i as f64 * k).fract() * 20.0;
                las::Point {
                    x: 500_000.0 + f(0.618_034),
                    y: 6_200_000.0 + f(0.414_214),
                    z: f(0.732_051),
                    intensity: (i * 7 % 65_536) as u16,
                    gps_time: fmt.has_gps_time.then_some(i as f64),
                    color: fmt
                        .has_color
                        .then(|| las::Color::new(i as u16, (i * 3) as u16, 40_000)),
                    nir: fmt.has_nir.then_some(7),
                    waveform: fmt.has_waveform.then(|| las::raw::point::Waveform {
                        wave_packet_descriptor_index: 1,
                        byte_offset_to_waveform_data: i as u64 * 64,
                        waveform_packet_size_in_bytes: 64,
                        return_point_waveform_location: 0.5,
                        x_t: 0.1,
                        y_t: 0.2,
                        z_t: -0.3,
                    }),
                    // Fields the reader does not keep vary too: in formats 6–10 their layers are
                    // skipped, and x, y, z must not depend on them.
                    return_number: (i % 3 + 1) as u8,
                    number_of_returns: 3,
                    classification: las::point::Classification::new([1, 2, 5, 6, 9, 18][i % 6])
                        .unwrap(),
                    scan_angle: (i % 90) as f32 - 45.0,
                    user_data: (i % 251) as u8,
                    point_source_id: (i / 1000) as u16,
                    is_synthetic: i % 5 == 0,
                    ..Default::default()
                }
            })
            .collect();
        writer.write_points(&points).unwrap();
        writer.into_inner().unwrap().into_inner()
    }

    /// `bytes` read here give the `las` crate's points: coordinates to 0.01 mm, intensities
    /// scaled to 0–1 over their own range, colours to 8 bits.
    fn assert_read_as_the_las_crate_reads(bytes: &[u8], what: &str) {
        let cloud = crate::read_bytes(bytes, "t.las").unwrap_or_else(|e| panic!("{what}: {e}"));
        let back: Vec<las::Point> = las::Reader::new(Cursor::new(bytes.to_vec()))
            .unwrap()
            .points()
            .map(Result::unwrap)
            .collect();
        assert_eq!(cloud.points.len(), back.len(), "{what}");
        let lo = back.iter().map(|p| p.intensity).min().unwrap() as f32;
        let hi = back.iter().map(|p| p.intensity).max().unwrap() as f32;
        for (k, p) in back.iter().enumerate() {
            let q = cloud.offset + cloud.points[k].as_dvec3();
            let d = (q - DVec3::new(p.x, p.y, p.z)).abs().max_element();
            assert!(d < 1e-5, "{what} point {k}: {d} m");
            let intensity = cloud.attributes.intensity.as_ref().unwrap()[k];
            let want = (p.intensity as f32 - lo) / (hi - lo);
            assert!((intensity - want).abs() < 1e-6, "{what} point {k}");
            match (p.color, &cloud.attributes.colour) {
                (Some(c), Some(colour)) => {
                    assert_eq!(colour[k], [c.red, c.green, c.blue].map(|v| (v >> 8) as u8))
                }
                (None, None) => {}
                other => panic!("{what}: colour {other:?}"),
            }
        }
    }

    #[test]
    fn records_read_as_the_las_crate_reads_them() {
        let n = 120_000; // three LASzip chunks
        for format in [0, 1, 2, 3, 6, 7, 8] {
            for compress in [false, true] {
                let bytes = las_crate_file((1, 4), format, compress, n);
                if compress {
                    let mut source = Cursor::new(bytes.clone());
                    let header = las::Header::new(&mut source).unwrap();
                    let start = header.clone().into_raw().unwrap().offset_to_point_data as u64;
                    let records =
                        Records::new(&mut source, &header, start, bytes.len() as u64).unwrap();
                    assert!(
                        matches!(records, Records::ParallelLaz(..)),
                        "format {format}"
                    );
                }
                assert_read_as_the_las_crate_reads(
                    &bytes,
                    &format!("LAZ {compress} format {format}"),
                );
            }
        }
    }

    /// Every version from 1.0 to 1.4 with every point format it defines (the waveform formats 4,
    /// 5, 9 and 10 included; LAS 1.0 and 1.1 have 0 and 1, 1.2 adds 2 and 3, 1.3 4 and 5, 1.4
    /// 6 to 10), read as the `las` crate reads them.
    #[test]
    fn every_version_and_point_format() {
        for (version, formats) in [
            ((1, 0), 0..=1),
            ((1, 1), 0..=1),
            ((1, 2), 0..=3),
            ((1, 3), 0..=5),
            ((1, 4), 0..=10),
        ] {
            for format in formats {
                let bytes = las_crate_file(version, format, false, 5_000);
                assert_read_as_the_las_crate_reads(
                    &bytes,
                    &format!("LAS {}.{} format {format}", version.0, version.1),
                );
            }
        }
    }

    /// A file that may be read only on the thread that opened it, as a `File` in the page.
    struct OpenedHere {
        bytes: Cursor<Vec<u8>>,
        thread: std::thread::ThreadId,
    }

    impl OpenedHere {
        fn check(&self) -> std::io::Result<()> {
            match std::thread::current().id() == self.thread {
                true => Ok(()),
                false => Err(std::io::Error::other("read on another thread")),
            }
        }
    }

    impl std::io::Read for OpenedHere {
        fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
            self.check()?;
            self.bytes.read(buf)
        }
    }

    impl std::io::Seek for OpenedHere {
        fn seek(&mut self, to: std::io::SeekFrom) -> std::io::Result<u64> {
            self.check()?;
            self.bytes.seek(to)
        }
    }

    #[test]
    fn las_and_laz_are_read_on_the_calling_thread_only() {
        // More than one block of LASzip's 50 000-point chunks, whatever the pool's size.
        let n = (4 * rayon::current_num_threads() + 1) * 50_000 + 7;
        let points: Vec<DVec3> = (0..n)
            .map(|i| {
                let f = |k: f64| (i as f64 * k).fract() * 20.0;
                DVec3::new(f(0.618_034), f(0.414_214), f(0.732_051))
            })
            .collect();
        for compress in [false, true] {
            let bytes = write_points(Cursor::new(Vec::new()), compress, &points)
                .unwrap()
                .0
                .into_inner();
            let len = bytes.len() as u64;
            let source = OpenedHere {
                bytes: Cursor::new(bytes),
                thread: std::thread::current().id(),
            };
            let cloud = read(source, len, &Budget::default(), &mut |_, _| {}).unwrap();
            assert_eq!(cloud.points.len(), n);
            let last = cloud.offset + cloud.points[n - 1].as_dvec3();
            assert!((last - points[n - 1]).length() < 1e-3, "{last}");
        }
    }

    #[test]
    fn point_wise_laz_is_read_in_sequence() {
        // LASzip before 2.0 wrote one stream of points: a one-chunk file's stream, without the
        // chunk table or the offset to it before the points, and the compressor set to 1.
        let n = 5_000;
        let mut builder = las::Builder::from((1, 2));
        builder.point_format = las::point::Format::new(0).unwrap();
        builder.point_format.is_compressed = true;
        let t = |offset| las::Transform {
            scale: 0.001,
            offset,
        };
        builder.transforms = las::Vector {
            x: t(500_000.0),
            y: t(6_200_000.0),
            z: t(0.0),
        };
        // Its first point's X, Y (100 000 and 0), read as an offset to a chunk table, point past
        // the points, where a claim of four billion chunks is put below.
        let points: Vec<DVec3> = (0..n)
            .map(|i| {
                let f = |k: f64| (i as f64 * k).fract() * 20.0;
                match i {
                    0 => DVec3::new(500_100.0, 6_200_000.0, 1.0),
                    _ => DVec3::new(500_000.0 + f(0.618_034), 6_200_000.0 + f(0.414_214), f(0.7)),
                }
            })
            .collect();
        let mut writer =
            las::Writer::new(Cursor::new(Vec::new()), builder.into_header().unwrap()).unwrap();
        for p in &points {
            let point = las::Point {
                x: p.x,
                y: p.y,
                z: p.z,
                ..Default::default()
            };
            writer.write_point(point).unwrap();
        }
        let mut bytes = writer.into_inner().unwrap().into_inner();
        let header = las::Header::new(&mut Cursor::new(&bytes)).unwrap();
        let start = header.clone().into_raw().unwrap().offset_to_point_data as usize;
        let vlr = bytes
            .windows(14)
            .position(|w| w == b"laszip encoded")
            .unwrap();
        bytes[vlr + 52..vlr + 54].copy_from_slice(&1u16.to_le_bytes());
        bytes.drain(start..start + 8);
        assert!(bytes.len() < 100_000);
        bytes.resize(100_004, 0);
        bytes.extend(u32::MAX.to_le_bytes());

        // With the chunk size as the las crate wrote it (50 000), and 0 as LASzip before 2.0
        // wrote it, which `laz` reads as variable-size chunks (and panicked on, finding no table).
        for chunk_size in [None, Some(0u32)] {
            if let Some(size) = chunk_size {
                bytes[vlr + 64..vlr + 68].copy_from_slice(&size.to_le_bytes());
            }
            let mut source = Cursor::new(bytes.clone());
            let header = las::Header::new(&mut source).unwrap();
            let records = Records::new(&mut source, &header, start as u64, bytes.len() as u64);
            assert!(matches!(records, Ok(Records::Laz(_))));
            let cloud = crate::read_bytes(&bytes, "old.laz").unwrap();
            assert_eq!(cloud.points.len(), n);
            for (k, p) in points.iter().enumerate() {
                let d = (cloud.offset + cloud.points[k].as_dvec3() - *p)
                    .abs()
                    .max_element();
                assert!(d < 1e-3, "chunk size {chunk_size:?}, point {k}: {d} m");
            }
        }
    }

    /// A chunk table that claims four billion chunks is refused before anything is allocated
    /// for it.
    #[test]
    fn chunk_table_claims_are_checked() {
        let pts: Vec<DVec3> = (0..60_000)
            .map(|i| DVec3::new((i as f64 * 0.618_034).fract() * 9.0, 1.0, i as f64 * 1e-4))
            .collect();
        let mut bytes = write_points(Cursor::new(Vec::new()), true, &pts)
            .unwrap()
            .0
            .into_inner();
        let header = las::Header::new(Cursor::new(&bytes)).unwrap();
        let start = header.into_raw().unwrap().offset_to_point_data as usize;
        let table = i64::from_le_bytes(bytes[start..start + 8].try_into().unwrap()) as usize;
        bytes[table + 4..table + 8].copy_from_slice(&u32::MAX.to_le_bytes());
        let e = crate::read_bytes(&bytes, "t.laz").unwrap_err().to_string();
        assert!(
            e.contains("chunk table claims 4294967295 chunks for 60000 points"),
            "{e}"
        );
    }

    /// Points scattered like a scan's, so that LAZ packs them no more than a scan (a line of
    /// points packs a thousandfold, which the bomb check refuses).
    fn scattered(n: usize) -> Vec<DVec3> {
        (0..n)
            .map(|i| {
                let f = |k: f64| (i as f64 * k).fract() * 10.0;
                DVec3::new(f(0.618_034), f(0.414_214), f(0.732_051))
            })
            .collect()
    }

    /// A panic in the `laz` crate becomes an error naming it. Here: variable-size chunks
    /// whose table lists one chunk of the two (its byte count too large to decode it in
    /// parallel): read in sequence, `laz` indexed the table past its end after the first chunk.
    #[test]
    fn a_panic_in_the_laz_decoder_is_an_error() {
        let mut bytes = write_points(Cursor::new(Vec::new()), true, &scattered(50_001))
            .unwrap()
            .0
            .into_inner();
        let header = las::Header::new(Cursor::new(&bytes)).unwrap();
        let start = header.into_raw().unwrap().offset_to_point_data as usize;
        let table = i64::from_le_bytes(bytes[start..start + 8].try_into().unwrap()) as usize;
        // The LASzip VLR: its user ID 2 bytes into its header, its record length 20, its data
        // 54; the data's bytes 12–15, the chunk size, 0: variable-size chunks.
        let head = bytes
            .windows(14)
            .position(|w| w == b"laszip encoded")
            .unwrap()
            - 2;
        let length = u16::from_le_bytes([bytes[head + 20], bytes[head + 21]]) as usize;
        let data = head + 54;
        bytes[data + 12..data + 16].copy_from_slice(&0u32.to_le_bytes());
        let laz_vlr = laz::LazVlr::from_buffer(&bytes[data..data + length]).unwrap();
        assert!(laz_vlr.uses_variable_size_chunks());
        let mut entries = laz::laszip::ChunkTable::with_capacity(1);
        entries.push(laz::laszip::ChunkTableEntry {
            point_count: 50_000,
            byte_count: 10 * bytes.len() as u64,
        });
        bytes.truncate(table);
        entries.write_to(&mut bytes, &laz_vlr).unwrap();
        let e = crate::read_bytes(&bytes, "t.laz").unwrap_err().to_string();
        assert_eq!(
            e,
            "the LAZ decoder failed on this file: index out of bounds: the len is 1 but the \
             index is 1"
        );
    }

    /// A layered LAZ (LAS 1.4's point formats 6–10) whose chunk claims a layer of 4 GB is
    /// refused from the chunk's head, decoded in parallel or in sequence: `laz` allocated and
    /// filled the layer before reading into it (a 490 KB file took 4.2 GB and 9 s).
    #[test]
    fn layer_claims_are_checked() {
        crate::bounded("las::tests::layer_claims_are_checked", 512, || {
            let n = 120_000;
            let points: Vec<Vec3> = scattered(n).iter().map(|p| p.as_vec3()).collect();
            let (labels, instances, deviation) = (vec![1; n], vec![0; n], vec![0.0; n]);
            let mut bytes =
                labels_bytes(true, DVec3::ZERO, &points, &labels, &instances, &deviation);
            let header = las::Header::new(Cursor::new(&bytes)).unwrap();
            let (record, vlr) = (header.point_format().len() as usize, header.laz_vlr());
            let start = header.into_raw().unwrap().offset_to_point_data as usize;
            // The first chunk's head: its first point, its point count, its layers' byte counts
            // (z's second).
            let z = start + 8 + record + 4 + 4;
            bytes[z..z + 4].copy_from_slice(&0xFFFF_FF00u32.to_le_bytes());
            let refused = |bytes: &[u8]| {
                let e = crate::read_bytes(bytes, "l.laz").unwrap_err().to_string();
                assert!(e.starts_with("bad LAZ file: chunk 1 claims 4295"), "{e}");
            };
            refused(&bytes);
            // The chunk table's byte counts made too large to decode the chunks in parallel.
            let vlr = vlr.unwrap();
            let mut source = Cursor::new(&bytes);
            source.set_position(start as u64);
            let table = laz::laszip::ChunkTable::read_from(&mut source, &vlr).unwrap();
            let mut entries = laz::laszip::ChunkTable::with_capacity(table.len());
            for entry in &table {
                entries.push(laz::laszip::ChunkTableEntry {
                    byte_count: 100 * entry.byte_count,
                    ..*entry
                });
            }
            let at = i64::from_le_bytes(bytes[start..start + 8].try_into().unwrap()) as usize;
            bytes.truncate(at);
            entries.write_to(&mut bytes, &vlr).unwrap();
            refused(&bytes);
        });
    }

    /// A LAZ cut short is an error (not refused as a bomb first); a LAS cut short is read to where
    /// it ends, and said (PDAL's 1.2-with-color-clipped.las was refused whole), or refused where
    /// not one point is left.
    #[test]
    fn truncated_files() {
        let pts = scattered(100_000);
        let file = |compress: bool| {
            write_points(Cursor::new(Vec::new()), compress, &pts)
                .unwrap()
                .0
                .into_inner()
        };
        let mut laz = file(true);
        laz.truncate(laz.len() * 2 / 3);
        let e = crate::read_bytes(&laz, "t.laz").unwrap_err().to_string();
        assert!(e.contains("truncated") || e.contains("bad LAS/LAZ"), "{e}");
        let mut las = file(false);
        let start = u32::from_le_bytes(las[96..100].try_into().unwrap()) as usize;
        let record = u16::from_le_bytes(las[105..107].try_into().unwrap()) as usize;
        las.truncate(start + 1000 * record + record / 2);
        let cloud = crate::read_bytes(&las, "t.las").unwrap();
        assert_eq!(cloud.points.len(), 1000);
        assert!(
            cloud.notes[0].contains("ends after 1000 of the 100000 points"),
            "{:?}",
            cloud.notes
        );
        for (got, want) in cloud.points.iter().zip(&pts) {
            assert!((cloud.offset + got.as_dvec3() - *want).length() < 0.002);
        }
        las.truncate(start + 10);
        let e = crate::read_bytes(&las, "t.las").unwrap_err().to_string();
        assert!(
            e.contains("announces 100000 points but the data ends after 0"),
            "{e}"
        );
        // A scale of 0 or NaN (a helper's hunt: 400 000 points in one place, exit 0).
        for scale in [0.0, f64::NAN] {
            let mut bad = file(false);
            bad[131..139].copy_from_slice(&scale.to_le_bytes());
            let e = crate::read_bytes(&bad, "t.las").unwrap_err().to_string();
            assert!(
                e.contains("its scale factors") && e.contains("are not usable"),
                "{e}"
            );
        }
    }
}
