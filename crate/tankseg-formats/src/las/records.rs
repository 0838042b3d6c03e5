//! Point records read straight from their bytes, a block at a time, LAS or LAZ.

use super::compressed::{
    check_layers, laz_call, laz_error, laz_vlr, point_wise, sound_chunk_table,
};
use crate::{FormatError, Source};
use glam::DVec3;

/// Bytes of point records read at a time from a LAS file (a LAZ file decodes a few chunks per
/// thread at a time): far less than the cloud they fill.
pub(crate) const BLOCK_BYTES: usize = 32 << 20;

/// The fields of a LAZ record [`RecordLayout`] reads: x, y (and the returns, which the rest is
/// predicted from), z, intensity, RGB. LAS 1.4's point formats 6–10 store each field in its own
/// layer, and the layers of the others (classification, flags, scan angle, user data, point source,
/// GPS time, NIR, waveform, extra bytes) are skipped, not decoded; formats 0–5 code all fields in
/// one stream and decode it whole.
pub(crate) const NEEDED_FIELDS: laz::DecompressionSelection = laz::DecompressionSelection(
    laz::DecompressionSelection::XY_RETURNS_CHANNEL
        | laz::DecompressionSelection::Z
        | laz::DecompressionSelection::INTENSITY
        | laz::DecompressionSelection::RGB,
);

/// Where a point record (LAS 1.4 R15, tables 7–17) holds what a scan needs: X, Y, Z as scaled
/// 32-bit integers from byte 0, the intensity at 12, and RGB right after the GPS time in the
/// formats that have it. Read straight from the bytes, a column at a time: the `las` crate's
/// per-point `Point` (every field of every format, ~120 bytes) cost more than decoding the LAZ.
pub(crate) struct RecordLayout {
    pub(super) len: usize,
    pub(super) colour_at: Option<usize>,
    pub(super) scale: DVec3,
    pub(super) offset: DVec3,
}

impl RecordLayout {
    pub(super) fn of(header: &las::Header) -> RecordLayout {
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

    pub(super) fn field<const N: usize>(record: &[u8], at: usize) -> [u8; N] {
        record[at..at + N].try_into().expect("within the record")
    }

    pub(super) fn position(&self, record: &[u8]) -> DVec3 {
        let c = |at| i32::from_le_bytes(Self::field(record, at)) as f64;
        DVec3::new(c(0), c(4), c(8)) * self.scale + self.offset
    }

    pub(super) fn intensity(&self, record: &[u8]) -> u16 {
        u16::from_le_bytes(Self::field(record, 12))
    }

    pub(super) fn colour(&self, record: &[u8]) -> Option<[u16; 3]> {
        let at = self.colour_at?;
        Some([0, 2, 4].map(|k| u16::from_le_bytes(Self::field(record, at + k))))
    }
}

/// The point records, a block at a time: as stored (LAS), or decompressed (LAZ), chunks in
/// parallel where the file has a sound chunk table.
pub(crate) enum Records<'a, S: Source> {
    Plain(&'a mut S),
    Laz(Box<laz::LasZipDecompressor<'a, &'a mut S>>),
    /// With the points in the file's largest chunk.
    ParallelLaz(laz::ParLasZipDecompressor<&'a mut S>, usize),
}

impl<'a, S: Source> Records<'a, S> {
    /// At the first record (`data_start`, after the offset to the LAZ chunk table if any).
    pub(super) fn new(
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
    pub(super) fn fill(&mut self, out: &mut [u8]) -> Result<Result<(), String>, FormatError> {
        match self {
            Records::Plain(source) => Ok(source.read_exact(out).map_err(|e| e.to_string())),
            Records::Laz(d) => laz_call(|| d.decompress_many(out).map_err(|e| e.to_string())),
            Records::ParallelLaz(d, _) => {
                laz_call(|| d.decompress_many(out).map_err(|e| e.to_string()))
            }
        }
    }

    /// Records a block holds: with LAZ chunks in parallel, a few chunks for every thread.
    pub(super) fn block_records(&self, layout: &RecordLayout) -> usize {
        match self {
            Records::ParallelLaz(_, chunk_points) => {
                4 * rayon::current_num_threads() * chunk_points
            }
            _ => BLOCK_BYTES / layout.len.max(1),
        }
    }
}
