//! Helpers the readers share: decoding binary records in blocks, parsing text records' values.

use std::io::Read;

/// Binary records decoded at a time, on every core: their decoded points (up to 48 bytes each)
/// stay within a few MB.
pub(crate) const DECODE_RECORDS: usize = 1 << 16;

/// The most bytes of binary records read at a time: a header may declare records of any width
/// (200 000 properties a vertex made a block of [`DECODE_RECORDS`] 105 GB).
pub(crate) const DECODE_BYTES: usize = 16 << 20;

/// Records of `stride` bytes a block holds: [`DECODE_RECORDS`], fewer when they are wide, at
/// least one.
pub(crate) fn block_records(stride: usize) -> usize {
    (DECODE_BYTES / stride.max(1)).clamp(1, DECODE_RECORDS)
}

/// Parses a text record's values: the tokens (separated by whitespace or commas) at `picks` ((token index,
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
    // Commas too: PDAL reads, and some tools write, comma-separated ASCII PCDs.
    let tokens = line
        .split(|c: char| c.is_whitespace() || c == ',')
        .filter(|t| !t.is_empty());
    for (k, token) in tokens.take(needed).enumerate() {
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

pub(crate) fn read_up_to(r: &mut (impl Read + ?Sized), buf: &mut [u8]) -> std::io::Result<usize> {
    let mut n = 0;
    while n < buf.len() {
        match r.read(&mut buf[n..])? {
            0 => break,
            k => n += k,
        }
    }
    Ok(n)
}
