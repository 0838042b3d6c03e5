//! LAS 1.0–1.4 (point formats 0–10) and LAZ, through the `las` crate (with `laz`): scale and offset
//! applied in f64, then recentred so UTM-sized coordinates keep their precision. And the labels
//! as LAS/LAZ: classification from [`Class::las_class`], the instance (webframe or
//! stringer number) in the point source ID, the segment colour in RGB, so the result opens coloured
//! in CloudCompare and Potree.

use crate::{
    Budget, CloudBuilder, FormatError, PointAttributes, ReadProgress, Source, DECODE_RECORDS,
};
use glam::{DVec3, Vec3};
use rayon::prelude::*;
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

fn laz_error(e: laz::LasZipError) -> FormatError {
    match e {
        laz::LasZipError::IoError(io) => error(las::Error::Io(io)),
        other => FormatError::Other(format!("bad LAZ file: {other}")),
    }
}

/// Runs a call into the `laz` crate, a panic in it (it indexes and asserts on what it reads)
/// turned into an error that names it. Natively only: a wasm build aborts on a panic, and the
/// page's hook reports it.
fn laz_call<T>(call: impl FnOnce() -> T) -> Result<T, FormatError> {
    std::panic::catch_unwind(std::panic::AssertUnwindSafe(call)).map_err(|panic| {
        let message = match panic.downcast_ref::<&str>() {
            Some(s) => s.to_string(),
            None => panic.downcast_ref::<String>().cloned().unwrap_or_default(),
        };
        FormatError::Other(format!("the LAZ decoder failed on this file: {message}"))
    })
}

/// Bytes of point records read at a time from a LAS file (a LAZ file decodes a few chunks per
/// thread at a time): far less than the cloud they fill.
const BLOCK_BYTES: usize = 32 << 20;

/// The largest LAZ chunk decoded in parallel (its records' bytes): LASzip writes 50 000 points a
/// chunk (~2 MB); a bigger claim is decoded one point at a time instead of allocated for.
const MAX_CHUNK_BYTES: u64 = 64 << 20;

/// The fields of a LAZ record [`RecordLayout`] reads: x, y (and the returns, which the rest is
/// predicted from), z, intensity, RGB. LAS 1.4's point formats 6–10 store each field in its own
/// layer, and the layers of the others (classification, flags, scan angle, user data, point source,
/// GPS time, NIR, waveform, extra bytes) are skipped, not decoded; formats 0–5 code all fields in
/// one stream and decode it whole.
const NEEDED_FIELDS: laz::DecompressionSelection = laz::DecompressionSelection(
    laz::DecompressionSelection::XY_RETURNS_CHANNEL
        | laz::DecompressionSelection::Z
        | laz::DecompressionSelection::INTENSITY
        | laz::DecompressionSelection::RGB,
);

/// Where a point record (LAS 1.4 R15, tables 7–17) holds what a scan needs: X, Y, Z as scaled
/// 32-bit integers from byte 0, the intensity at 12, and RGB right after the GPS time in the
/// formats that have it. Read straight from the bytes, a column at a time: the `las` crate's
/// per-point `Point` (every field of every format, ~120 bytes) cost more than decoding the LAZ.
struct RecordLayout {
    len: usize,
    colour_at: Option<usize>,
    scale: DVec3,
    offset: DVec3,
}

impl RecordLayout {
    fn of(header: &las::Header) -> RecordLayout {
        let f = header.point_format();
        let gps = if f.has_gps_time { 8 } else { 0 };
        let base = if f.is_extended { 30 } else { 20 + gps };
        let t = header.transforms();
        RecordLayout {
            len: f.len() as usize,
            colour_at: f.has_color.then_some(base),
            scale: DVec3::new(t.x.scale, t.y.scale, t.z.scale),
            offset: DVec3::new(t.x.offset, t.y.offset, t.z.offset),
        }
    }

    fn field<const N: usize>(record: &[u8], at: usize) -> [u8; N] {
        record[at..at + N].try_into().expect("within the record")
    }

    fn position(&self, record: &[u8]) -> DVec3 {
        let c = |at| i32::from_le_bytes(Self::field(record, at)) as f64;
        DVec3::new(c(0), c(4), c(8)) * self.scale + self.offset
    }

    fn intensity(&self, record: &[u8]) -> u16 {
        u16::from_le_bytes(Self::field(record, 12))
    }

    fn colour(&self, record: &[u8]) -> Option<[u16; 3]> {
        let at = self.colour_at?;
        Some([0, 2, 4].map(|k| u16::from_le_bytes(Self::field(record, at + k))))
    }
}

/// The point records, a block at a time: as stored (LAS), or decompressed (LAZ), chunks in
/// parallel where the file has a sound chunk table.
enum Records<'a, S: Source> {
    Plain(&'a mut S),
    Laz(Box<laz::LasZipDecompressor<'a, &'a mut S>>),
    /// With the points in the file's largest chunk.
    ParallelLaz(laz::ParLasZipDecompressor<&'a mut S>, usize),
}

impl<'a, S: Source> Records<'a, S> {
    /// At the first record (`data_start`, after the offset to the LAZ chunk table if any).
    fn new(
        source: &'a mut S,
        header: &las::Header,
        data_start: u64,
        len: u64,
    ) -> Result<Records<'a, S>, FormatError> {
        source.seek(std::io::SeekFrom::Start(data_start))?;
        if !header.point_format().is_compressed {
            return Ok(Records::Plain(source));
        }
        let vlr = laz_vlr(header)?;
        // The decoder asserts on this; a file may claim anything.
        if vlr.items_size() != header.point_format().len() as u64 {
            return Err(FormatError::Header(
                "LAZ",
                format!(
                    "its compressed points are {} bytes, its header says {}",
                    vlr.items_size(),
                    header.point_format().len()
                ),
            ));
        }
        let table = match point_wise(header) {
            true => None,
            false => sound_chunk_table(source, &vlr, header, data_start, len)?,
        };
        if table.is_none() {
            let points = header.number_of_points();
            check_layers(source, &vlr, data_start, len, points, None)?;
        }
        if let Some(chunk_points) = table {
            source.seek(std::io::SeekFrom::Start(data_start))?;
            return laz_call(|| laz::ParLasZipDecompressor::selective(source, vlr, NEEDED_FIELDS))?
                .map(|d| Records::ParallelLaz(d, chunk_points.max(1) as usize))
                .map_err(laz_error);
        }
        source.seek(std::io::SeekFrom::Start(data_start))?;
        laz_call(|| laz::LasZipDecompressor::selective(source, vlr, NEEDED_FIELDS))?
            .map(|d| Records::Laz(Box::new(d)))
            .map_err(laz_error)
    }

    /// Fills `out` with whole records: `Ok(Err(why))` where they are not there (the file ends,
    /// a chunk does not decode), `Err` where the decoder failed.
    fn fill(&mut self, out: &mut [u8]) -> Result<Result<(), String>, FormatError> {
        match self {
            Records::Plain(source) => Ok(source.read_exact(out).map_err(|e| e.to_string())),
            Records::Laz(d) => laz_call(|| d.decompress_many(out).map_err(|e| e.to_string())),
            Records::ParallelLaz(d, _) => {
                laz_call(|| d.decompress_many(out).map_err(|e| e.to_string()))
            }
        }
    }

    /// Records a block holds: with LAZ chunks in parallel, a few chunks for every thread.
    fn block_records(&self, layout: &RecordLayout) -> usize {
        match self {
            Records::ParallelLaz(_, chunk_points) => {
                4 * rayon::current_num_threads() * chunk_points
            }
            _ => BLOCK_BYTES / layout.len.max(1),
        }
    }
}

/// The LASzip VLR's record data.
fn laszip_data(header: &las::Header) -> Option<&[u8]> {
    header
        .vlrs()
        .iter()
        .chain(header.evlrs())
        .find(|v| v.user_id == laz::LazVlr::USER_ID && v.record_id == laz::LazVlr::RECORD_ID)
        .map(|v| v.data.as_slice())
}

/// Whether a LAZ file is compressed point by point, in no chunks (LASzip before 2.0): it has no
/// chunk table, nor the offset to one before its points, so its first point must not be read as
/// that offset. The `laz` crate keeps the compressor private; it is the VLR's first two bytes.
fn point_wise(header: &las::Header) -> bool {
    laszip_data(header)
        .and_then(|d| d.get(..2))
        .is_some_and(|c| u16::from_le_bytes([c[0], c[1]]) == 1)
}

/// The LASzip VLR as the decoders are to read it. A point-wise stream has no chunks, and its
/// writers left the chunk size (the record data's bytes 12–15) 0, which `laz` reads as
/// variable-size chunks and then panics for want of a chunk table ("Variable-size chunks, but no
/// chunk table"): it is read as LASzip's fixed size instead, which point-wise decoding ignores.
fn laz_vlr(header: &las::Header) -> Result<laz::LazVlr, FormatError> {
    let vlr = laz_call(|| header.laz_vlr())?.map_err(error)?;
    if !(point_wise(header) && vlr.uses_variable_size_chunks()) {
        return Ok(vlr);
    }
    let mut data = laszip_data(header).unwrap_or_default().to_vec();
    if let Some(size) = data.get_mut(12..16) {
        size.copy_from_slice(&(LASZIP_CHUNK_POINTS as u32).to_le_bytes());
    }
    laz_call(|| laz::LazVlr::from_buffer(data))?.map_err(laz_error)
}

/// The points in a LAZ file's largest chunk, if its chunk table is there and believable, so that
/// its chunks can be decoded in parallel (one whose chunks are too big is decoded in sequence).
/// A table claiming more chunks than the file has points or bytes is refused before the `laz`
/// crate allocates for it.
fn sound_chunk_table<S: Source>(
    source: &mut S,
    vlr: &laz::LazVlr,
    header: &las::Header,
    data_start: u64,
    len: u64,
) -> Result<Option<u64>, FormatError> {
    use std::io::SeekFrom;
    let mut word = [0u8; 8];
    source.seek(SeekFrom::Start(data_start))?;
    source.read_exact(&mut word)?;
    let mut at = i64::from_le_bytes(word);
    // A writer that could not seek back leaves the offset at the end of the file instead.
    if at <= data_start as i64 && len >= 8 {
        source.seek(SeekFrom::Start(len - 8))?;
        source.read_exact(&mut word)?;
        at = i64::from_le_bytes(word);
    }
    if at <= data_start as i64 || at as u64 + 8 > len {
        return Ok(None);
    }
    source.seek(SeekFrom::Start(at as u64 + 4))?;
    source.read_exact(&mut word[..4])?;
    let chunks = u32::from_le_bytes(word[..4].try_into().unwrap()) as u64;
    let points = header.number_of_points();
    if chunks > points.max(1) || chunks > len {
        return Err(FormatError::Header(
            "LAZ",
            format!("its chunk table claims {chunks} chunks for {points} points"),
        ));
    }
    source.seek(SeekFrom::Start(data_start))?;
    let Ok(table) = laz_call(|| laz::laszip::ChunkTable::read_from(&mut *source, vlr))? else {
        return Ok(None);
    };
    let entries: &[laz::laszip::ChunkTableEntry] = table.as_ref();
    let bytes: u64 = entries.iter().map(|e| e.byte_count).sum();
    let record = header.point_format().len() as u64;
    let biggest = entries.iter().map(|e| e.point_count).max().unwrap_or(0);
    if bytes > len - data_start || biggest.saturating_mul(record) > MAX_CHUNK_BYTES {
        return Ok(None);
    }
    check_layers(source, vlr, data_start, len, points, Some(entries))?;
    Ok(Some(biggest))
}

/// Layers a chunk of LAS 1.4's layered LAZ (point formats 6–10, items of version 3) holds for
/// `item`, each with its byte count in the chunk's head (laz's v3 decompressors): the point's
/// nine (returns and x, y; z; classification; flags; intensity; scan angle; user data; point
/// source; GPS time), RGB and a wave packet one, RGB and NIR two, extra bytes one a byte.
fn layers(item: &laz::LazItem) -> u64 {
    use laz::LazItemType as T;
    match item.item_type() {
        _ if item.version() != 3 => 0,
        T::Point14 => 9,
        T::RGB14 | T::WavePacket14 => 1,
        T::RGBNIR14 => 2,
        T::Byte14(n) => n as u64,
        _ => 0,
    }
}

/// Checks the heads of a layered LAZ's chunks against the file before `laz` allocates for them:
/// it sizes each layer's buffer from the byte count the chunk's head gives it, and fills it
/// before reading into it, so one count of 4 GB made a 490 KB file take 4.2 GB. A chunk is its
/// first point as is, its point count, its layers' byte counts, its layers; it starts after the
/// offset to the chunk table, and where the last ends (decoded in sequence) or where the table
/// says (in parallel: each is cut to its table's byte count). Read in one pass forward: a seek
/// would refill the reader's buffer for every chunk.
fn check_layers<S: Source>(
    source: &mut S,
    vlr: &laz::LazVlr,
    data_start: u64,
    len: u64,
    points: u64,
    table: Option<&[laz::laszip::ChunkTableEntry]>,
) -> Result<(), FormatError> {
    let layers: u64 = vlr.items().iter().map(layers).sum();
    if layers == 0 {
        return Ok(());
    }
    let mut head = vec![0u8; 4 + 4 * layers as usize];
    let before = vlr.items_size() + head.len() as u64;
    let skip = |source: &mut S, n: u64| {
        let mut part = std::io::Read::take(&mut *source, n);
        std::io::copy(&mut part, &mut std::io::sink()).is_ok_and(|done| done == n)
    };
    let (mut at, mut read) = (data_start + 8, 0);
    source.seek(std::io::SeekFrom::Start(at))?;
    for k in 0.. {
        let room = match table {
            Some(entries) => match entries.get(k) {
                Some(entry) => entry.byte_count,
                None => break,
            },
            // After the last, the chunk table or extended VLRs.
            None if read >= points => break,
            None => len.saturating_sub(at),
        };
        if room < before {
            // A table's chunk too short for its head fails in laz; the next is checked.
            if table.is_none() || !skip(source, room) {
                break;
            }
            at += room;
            continue;
        }
        // Where the file ends, laz says it is truncated.
        if !skip(source, vlr.items_size()) || source.read_exact(&mut head).is_err() {
            break;
        }
        let layer_bytes: u64 = head[4..]
            .chunks_exact(4)
            .map(|w| u32::from_le_bytes(w.try_into().expect("4 bytes")) as u64)
            .sum();
        if layer_bytes > room - before {
            return Err(FormatError::Other(format!(
                "bad LAZ file: chunk {} claims {layer_bytes} bytes of layers, more than the {} \
                 it can hold",
                k + 1,
                room - before
            )));
        }
        read += u32::from_le_bytes(head[..4].try_into().expect("4 bytes")) as u64;
        let length = if table.is_some() {
            room
        } else {
            before + layer_bytes
        };
        if !skip(source, length - before) {
            break;
        }
        at += length;
    }
    Ok(())
}

/// `len` (the file's size) turns points read into approximate bytes for the progress bar.
pub fn read(
    mut source: impl Source,
    len: u64,
    budget: &Budget,
    progress: ReadProgress,
) -> Result<Cloud, FormatError> {
    check_header(&mut source, len)?;
    let header = las::Header::new(&mut source).map_err(error)?;
    let expected = header.number_of_points();
    let format = header.point_format();
    let compressed = format.is_compressed;
    let data_start = header
        .clone()
        .into_raw()
        .map_or(0, |h| h.offset_to_point_data as u64);
    // Never allocate from the header's claim alone: LAZ compresses, but not without bound.
    if compressed {
        let record = format.len() as u64;
        // LASzip packs real scans 5–15×; a hundredfold is a bomb (or not a scan).
        crate::check_expansion("LAZ", len, expected.saturating_mul(record), 100.0)?;
    } else {
        let fits = len.saturating_sub(data_start) / (format.len() as u64).max(1);
        if fits < expected {
            return Err(FormatError::Truncated {
                expected,
                found: fits,
            });
        }
    }
    budget.check(expected)?;
    let layout = RecordLayout::of(&header);
    let mut records = Records::new(&mut source, &header, data_start, len)?;
    let mut cloud = CloudBuilder::with_capacity(expected.min(len).min(1 << 28) as usize);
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
            if compressed {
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
#[derive(Clone, Copy)]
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

/// Where LAS stores a point's coordinates: 32-bit integers, in steps of `scale` from `offset`.
#[derive(Clone, Copy)]
struct Quantizer {
    scale: f64,
    offset: DVec3,
}

impl Quantizer {
    /// About `origin` rounded to the metre, to 0.1 mm unless points reach farther than that
    /// allows (`reach_m`).
    fn around(origin: DVec3, reach_m: f64) -> Quantizer {
        Quantizer {
            scale: scale_for(reach_m),
            offset: origin.round(),
        }
    }

    /// The integers of `p`; None where they would not fit.
    fn ints(&self, p: DVec3) -> Option<[i32; 3]> {
        let q = ((p - self.offset) / self.scale).round();
        let range = i32::MIN as f64..=i32::MAX as f64;
        q.to_array()
            .iter()
            .all(|c| range.contains(c))
            .then(|| q.to_array().map(|c| c as i32))
    }

    fn position(&self, ints: [i32; 3]) -> DVec3 {
        DVec3::from_array(ints.map(f64::from)) * self.scale + self.offset
    }

    /// The storable position nearest `p` (finite): each coordinate clamped to the integers' range.
    fn nearest(&self, p: DVec3) -> DVec3 {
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
fn header(layout: Layout, q: Quantizer) -> Result<las::Header, FormatError> {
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
enum RecordSink<W: std::io::Write + std::io::Seek + Send + Sync> {
    Plain(W),
    Laz(laz::ParLasZipCompressor<W>),
}

/// LASzip's chunk: the compressor packs each of a batch's chunks on its own thread.
const LASZIP_CHUNK_POINTS: usize = 50_000;

/// Writes `n` point records of `layout` with coordinates `position(i)` (one that is not finite is
/// stored as the offset, as the `las` crate stores it, and left out of the bounds) and the rest
/// of each record, from byte 12, filled by `rest(i, bytes)`. The records are built as bytes on
/// every core, a few LAZ chunks per thread at a time, then written or compressed; the header's
/// counts and bounds last. (The `las` crate's writer builds a `Point` per point on one thread,
/// which cost more than compressing them.) Gives the writer back at the file's start.
fn write_records<W: std::io::Write + std::io::Seek + Send + Sync>(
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
fn reach_of(points: &[Vec3], offset_rounding: f64) -> f64 {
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

    #[test]
    fn truncated_laz_is_an_error() {
        // Truncated, not refused as a bomb first.
        let pts = scattered(100_000);
        for compress in [false, true] {
            let mut bytes = write_points(Cursor::new(Vec::new()), compress, &pts)
                .unwrap()
                .0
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
