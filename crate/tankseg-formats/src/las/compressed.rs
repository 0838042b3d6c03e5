//! LAZ: the checks made on a file's LASzip VLR and chunk table before the `laz` crate decodes it
//! (it would allocate or loop on what a file claims), and every call into it caught.

use super::error;
use super::write::LASZIP_CHUNK_POINTS;
use crate::{FormatError, Source};

pub(crate) fn laz_error(e: laz::LasZipError) -> FormatError {
    match e {
        laz::LasZipError::IoError(io) => error(las::Error::Io(io)),
        other => FormatError::Other(format!("bad LAZ file: {other}")),
    }
}

/// Runs a call into the `laz` crate, a panic in it (it indexes and asserts on what it reads)
/// turned into an error that names it. Natively only: a wasm build aborts on a panic, and the
/// page's hook reports it.
pub(crate) fn laz_call<T>(call: impl FnOnce() -> T) -> Result<T, FormatError> {
    std::panic::catch_unwind(std::panic::AssertUnwindSafe(call)).map_err(|panic| {
        let message = match panic.downcast_ref::<&str>() {
            Some(s) => s.to_string(),
            None => panic.downcast_ref::<String>().cloned().unwrap_or_default(),
        };
        FormatError::Other(format!("the LAZ decoder failed on this file: {message}"))
    })
}

/// The largest LAZ chunk decoded in parallel (its records' bytes): LASzip writes 50 000 points a
/// chunk (~2 MB); a bigger claim is decoded one point at a time instead of allocated for.
pub(crate) const MAX_CHUNK_BYTES: u64 = 64 << 20;

/// The LASzip VLR's record data.
pub(crate) fn laszip_data(header: &las::Header) -> Option<&[u8]> {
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
pub(crate) fn point_wise(header: &las::Header) -> bool {
    laszip_data(header)
        .and_then(|d| d.get(..2))
        .is_some_and(|c| u16::from_le_bytes([c[0], c[1]]) == 1)
}

/// The LASzip VLR as the decoders are to read it. A point-wise stream has no chunks, and its
/// writers left the chunk size (the record data's bytes 12–15) 0, which `laz` reads as
/// variable-size chunks and then panics for want of a chunk table ("Variable-size chunks, but no
/// chunk table"): it is read as LASzip's fixed size instead, which point-wise decoding ignores.
pub(crate) fn laz_vlr(header: &las::Header) -> Result<laz::LazVlr, FormatError> {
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
pub(crate) fn sound_chunk_table<S: Source>(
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
pub(crate) fn layers(item: &laz::LazItem) -> u64 {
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
pub(crate) fn check_layers<S: Source>(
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
