//! LAS 1.0–1.4 (point formats 0–10) and LAZ, through the `las` crate (with `laz`): scale and offset
//! applied in f64, then recentred so UTM-sized coordinates keep their precision. And the labels
//! as LAS/LAZ: classification from [`Class::las_class`], the instance (webframe or
//! stringer number) in the point source ID, the segment colour in RGB, so the result opens coloured
//! in CloudCompare and Potree.

use crate::{Budget, CloudBuilder, FormatError, PointAttributes, ReadProgress, Source};
use glam::{DVec3, Vec3};
use tankseg_core::{Class, Cloud};

fn error(e: las::Error) -> FormatError {
    match e {
        las::Error::Io(io) if io.kind() == std::io::ErrorKind::UnexpectedEof => {
            FormatError::Other("the LAS/LAZ file is truncated".into())
        }
        las::Error::Io(io) => FormatError::Io(io),
        other => FormatError::Other(format!("bad LAS/LAZ file: {other}")),
    }
}

/// Points decoded at a time: a `las::Point` is ~100 bytes, so this is the reader's fixed ~1 MB.
const CHUNK: u64 = 8192;

/// `len` (the file's size) turns points read into approximate bytes for the progress bar.
pub fn read(
    mut source: impl Source,
    len: u64,
    budget: &Budget,
    progress: ReadProgress,
) -> Result<Cloud, FormatError> {
    check_header(&mut source, len)?;
    let mut reader = las::Reader::new(source).map_err(error)?;
    let expected = reader.header().number_of_points();
    let format = reader.header().point_format();
    let compressed = format.is_compressed;
    // Never allocate from the header's claim alone: LAZ compresses, but not without bound.
    let bound = if compressed {
        let record = format.len() as u64;
        // LASzip packs real scans 5–15×; a hundredfold is a bomb (or not a scan).
        crate::check_expansion("LAZ", len, expected.saturating_mul(record), 100.0)?;
        len
    } else {
        let data_offset = reader
            .header()
            .clone()
            .into_raw()
            .map_or(0, |h| h.offset_to_point_data as u64);
        let fits = len.saturating_sub(data_offset) / (format.len() as u64).max(1);
        if fits < expected {
            return Err(FormatError::Truncated {
                expected,
                found: fits,
            });
        }
        fits
    };
    budget.check(expected)?;
    let mut cloud = CloudBuilder::with_capacity(expected.min(bound).min(1 << 28) as usize);
    cloud.enable(true, format.has_color, false);
    let mut eight_bit_colour = None;
    let mut chunk = Vec::with_capacity(CHUNK as usize);
    loop {
        chunk.clear();
        let found = cloud.len() as u64;
        let n = match reader.read_points_into(CHUNK, &mut chunk) {
            Ok(n) => n,
            // A LAZ chunk that does not decode reads as an early end: say what it most likely is.
            Err(e) if compressed => {
                return Err(FormatError::Other(format!(
                    "bad LAZ file: the compressed points cannot be decoded after point {found} of {expected} \
                     ({e}); the file is damaged or truncated"
                )))
            }
            Err(las::Error::Io(io)) if io.kind() == std::io::ErrorKind::UnexpectedEof => {
                return Err(FormatError::Truncated { expected, found })
            }
            Err(e) => return Err(error(e)),
        };
        if n == 0 {
            break;
        }
        if eight_bit_colour.is_none() {
            // Many writers put 8-bit colours in LAS's 16-bit fields: the first chunk tells.
            eight_bit_colour = Some(
                chunk
                    .iter()
                    .filter_map(|p| p.color)
                    .all(|c| c.red.max(c.green).max(c.blue) <= 255),
            );
        }
        let shift = if eight_bit_colour == Some(true) { 0 } else { 8 };
        for p in &chunk {
            let colour = p.color.map_or([0; 3], |c| {
                [c.red, c.green, c.blue].map(|v| (v >> shift).min(255) as u8)
            });
            cloud.push_with(
                DVec3::new(p.x, p.y, p.z),
                &PointAttributes {
                    intensity: p.intensity as f32,
                    colour,
                    ..Default::default()
                },
            );
        }
        progress(
            (len as f64 * cloud.len() as f64 / expected.max(1) as f64) as u64,
            cloud.len() as u64,
        );
    }
    if (cloud.len() as u64) < expected {
        return Err(FormatError::Truncated {
            expected,
            found: cloud.len() as u64,
        });
    }
    Ok(cloud.finish())
}

/// Checks the header's claims before the `las` crate computes or allocates with them (found by
/// fuzzing: `count × record length` overflows, and an extended VLR's 64-bit length is allocated
/// before it is read).
fn check_header(source: &mut impl Source, len: u64) -> Result<(), FormatError> {
    let raw = las::raw::Header::read_from(&mut *source).map_err(error)?;
    let legacy = raw.number_of_point_records as u64;
    let count = match raw.large_file {
        Some(lf) if legacy == 0 => lf.number_of_point_records,
        _ => legacy,
    };
    let compressed = raw.point_data_record_format & 0xC0 != 0;
    let record = raw.point_data_record_length as u64;
    match count
        .checked_mul(record)
        .and_then(|b| b.checked_add(raw.offset_to_point_data as u64))
    {
        None => {
            let why =
                format!("it announces {count} points of {record} bytes: more than any file holds");
            return Err(FormatError::Header("LAS", why));
        }
        Some(end) if end > len && !compressed => {
            let found = len.saturating_sub(raw.offset_to_point_data as u64) / record.max(1);
            return Err(FormatError::Truncated {
                expected: count,
                found,
            });
        }
        Some(_) => {}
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
    source.seek(std::io::SeekFrom::Start(0))?;
    Ok(())
}

/// The finest scale, from 0.1 mm up in steps of 1, 2, 5, at which coordinates up to `reach_m`
/// from the offset fit LAS's 32-bit integers (a far outlier coarsens it rather than failing).
fn scale_for(reach_m: f64) -> f64 {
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
struct Layout<'a> {
    version: (u8, u8),
    format: u8,
    compress: bool,
    extra_floats: &'a [(&'a str, &'a str)],
}

/// The Extra Bytes VLR (LAS 1.4 R15, record 4 of LASF_Spec) describing 32-bit float attributes
/// with NaN as "no data".
fn extra_bytes_vlr(floats: &[(&str, &str)]) -> las::Vlr {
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

/// A writer of `layout` with coordinates around `origin`, to 0.1 mm unless points reach farther
/// than that allows (`reach_m`).
fn writer<W: std::io::Write + std::io::Seek + Send + Sync + 'static>(
    w: W,
    layout: Layout,
    origin: DVec3,
    reach_m: f64,
) -> Result<las::Writer<W>, FormatError> {
    let mut builder = las::Builder::from(layout.version);
    builder.generating_software = format!("tankseg {}", env!("CARGO_PKG_VERSION"));
    builder.point_format = las::point::Format::new(layout.format).map_err(error)?;
    builder.point_format.is_compressed = layout.compress;
    if !layout.extra_floats.is_empty() {
        builder.point_format.extra_bytes = 4 * layout.extra_floats.len() as u16;
        builder.vlrs.push(extra_bytes_vlr(layout.extra_floats));
    }
    let scale = scale_for(reach_m);
    let t = |o: f64| las::Transform {
        scale,
        offset: o.round(),
    };
    builder.transforms = las::Vector {
        x: t(origin.x),
        y: t(origin.y),
        z: t(origin.z),
    };
    las::Writer::new(w, builder.into_header().map_err(error)?).map_err(error)
}

/// Writes the labels as LAS 1.4 point format 7 (LAZ when `compress`), coordinates to 0.1 mm,
/// the deviation (where given) as the extra bytes attribute `deviation`; gives the writer back.
pub fn write_labels<W: std::io::Write + std::io::Seek + Send + Sync + 'static>(
    w: W,
    compress: bool,
    offset: DVec3,
    points: &[Vec3],
    per_point: crate::PointLabels,
) -> Result<W, FormatError> {
    let crate::PointLabels {
        labels,
        instances,
        deviation,
    } = per_point;
    let reach = points
        .iter()
        .filter(|p| p.is_finite())
        .map(|p| p.abs().max_element() as f64)
        .fold(0.0, f64::max)
        + (offset - offset.round()).abs().max_element();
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
    let mut writer = writer(w, layout, offset, reach)?;
    for (i, ((p, &label), &instance)) in points.iter().zip(labels).zip(instances).enumerate() {
        let q = offset + p.as_dvec3();
        // A code outside the contract is written as noise.
        let class = Class::from_code(label).unwrap_or(Class::Noise);
        let [r, g, b] = class.colour().map(|c| c as u16 * 257);
        let point = las::Point {
            x: q.x,
            y: q.y,
            z: q.z,
            classification: las::point::Classification::new(class.las_class()).map_err(error)?,
            point_source_id: instance,
            color: Some(las::Color::new(r, g, b)),
            // Point format 7 carries a GPS time; a segmentation has none to give.
            gps_time: Some(0.0),
            extra_bytes: deviation.map_or(Vec::new(), |d| d[i].to_le_bytes().to_vec()),
            ..Default::default()
        };
        writer.write_point(point).map_err(error)?;
    }
    writer.into_inner().map_err(error)
}

/// Writes plain points as LAS 1.2 point format 0 (LAZ when `compress`): `tankseg convert`, tests
/// and fixtures.
pub fn write_points<W: std::io::Write + std::io::Seek + Send + Sync + 'static>(
    w: W,
    compress: bool,
    points: &[DVec3],
) -> Result<W, FormatError> {
    let origin = crate::robust_origin(points);
    // LAS has no NaN: points without finite coordinates are left out.
    let finite = || points.iter().filter(|p| p.is_finite());
    let reach = finite()
        .map(|p| (*p - origin.round()).abs().max_element())
        .fold(0.0, f64::max);
    let layout = Layout {
        version: (1, 2),
        format: 0,
        compress,
        extra_floats: &[],
    };
    let mut writer = writer(w, layout, origin, reach)?;
    for p in finite() {
        writer
            .write_point(las::Point {
                x: p.x,
                y: p.y,
                z: p.z,
                ..Default::default()
            })
            .map_err(error)?;
    }
    writer.into_inner().map_err(error)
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
    use std::io::Cursor;

    fn sample() -> (DVec3, Vec<Vec3>, Vec<u8>, Vec<u16>) {
        let offset = DVec3::new(512_345.0, 6_123_456.0, 10.0);
        let points: Vec<Vec3> = (0..5000)
            .map(|i| Vec3::new(i as f32 * 0.01, (i % 7) as f32, -(i as f32) * 0.002))
            .collect();
        let labels: Vec<u8> = (0..5000).map(|i| [0, 1, 8, 9, 255, 10][i % 6]).collect();
        let instances: Vec<u16> = (0..5000).map(|i| (i % 4) as u16).collect();
        (offset, points, labels, instances)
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
            let per_point = crate::PointLabels {
                labels: &labels,
                instances: &instances,
                deviation: Some(&deviation),
            };
            let bytes = write_labels(
                Cursor::new(Vec::new()),
                compress,
                offset,
                &points,
                per_point,
            )
            .unwrap()
            .into_inner();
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

    #[test]
    fn truncated_laz_is_an_error() {
        let pts: Vec<DVec3> = (0..100_000)
            .map(|i| DVec3::new(i as f64 * 0.001, 1.0, 2.0))
            .collect();
        for compress in [false, true] {
            let mut bytes = write_points(Cursor::new(Vec::new()), compress, &pts)
                .unwrap()
                .into_inner();
            bytes.truncate(bytes.len() * 2 / 3);
            let e = crate::read_bytes(&bytes, "t.laz").unwrap_err();
            assert!(
                e.to_string().contains("truncated") || e.to_string().contains("bad LAS/LAZ"),
                "{e}"
            );
        }
    }
}
