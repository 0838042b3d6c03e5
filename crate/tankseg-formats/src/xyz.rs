//! XYZ / CSV / TXT: one point per line, the first three numbers are x, y, z; separated by
//! whitespace, commas or semicolons; header lines (any line before the first line of numbers) and
//! `#` or `//` comments are skipped; further columns (intensity, colour) are ignored.

use crate::{Budget, CloudBuilder, Counted, FormatError, ReadProgress};
use glam::DVec3;
use std::io::BufRead;
use tankseg_core::Cloud;

fn format() -> &'static str {
    crate::Format::Xyz.name()
}

fn fields(line: &str) -> impl Iterator<Item = &str> {
    line.split(|c: char| c.is_whitespace() || c == ',' || c == ';')
        .filter(|s| !s.is_empty())
}

/// x, y, z of a data line, or `None` when the line does not start with three numbers.
fn coordinates(line: &str) -> Option<DVec3> {
    let mut f = fields(line).map(|s| s.parse::<f64>());
    match (f.next(), f.next(), f.next()) {
        (Some(Ok(x)), Some(Ok(y)), Some(Ok(z))) => Some(DVec3::new(x, y, z)),
        _ => None,
    }
}

fn is_comment(line: &str) -> bool {
    line.is_empty() || line.starts_with('#') || line.starts_with("//")
}

/// Whether the start of a file reads as text with a line of three numbers.
pub fn looks_like_xyz(head: &[u8]) -> bool {
    if head.contains(&0) {
        return false;
    }
    let text = String::from_utf8_lossy(head);
    // The last line may be cut off by the end of `head`.
    let complete = text.rsplit_once('\n').map_or(&*text, |(a, _)| a);
    complete
        .lines()
        .map(str::trim)
        .filter(|l| !is_comment(l))
        .take(4)
        .any(|l| coordinates(l).is_some())
}

/// `len` (the file's size, 0 if unknown) sizes the cloud once the first lines show how long a line
/// is, so the point array is not regrown (and copied) as it fills.
pub fn read(
    r: &mut impl BufRead,
    len: u64,
    budget: &Budget,
    progress: ReadProgress,
) -> Result<Cloud, FormatError> {
    let mut input = Counted { inner: r, bytes: 0 };
    let mut cloud = CloudBuilder::default();
    let mut line = String::new();
    let mut line_no = 0u64;
    let mut header_lines = 0;
    loop {
        line.clear();
        let n = input.read_line(&mut line).map_err(|e| match e.kind() {
            std::io::ErrorKind::InvalidData => FormatError::Data {
                format: format(),
                index: cloud.len() as u64,
                reason: format!(
                    "line {} is not text (a binary file with a text extension?)",
                    line_no + 1
                ),
            },
            _ => FormatError::Io(e),
        })?;
        if n == 0 {
            break;
        }
        line_no += 1;
        let l = line.trim();
        if is_comment(l) {
            continue;
        }
        match coordinates(l) {
            Some(p) => {
                cloud.push(p);
                if cloud.len().is_multiple_of(4096) {
                    budget.check_read(cloud.len())?;
                }
            }
            // Header lines come before the data only, and there are few of them.
            None if cloud.len() == 0 && header_lines < 20 => header_lines += 1,
            None => {
                return Err(FormatError::Data {
                    format: format(),
                    index: cloud.len() as u64,
                    reason: format!(
                        "line {line_no} does not start with three numbers: '{}'",
                        shorten(l)
                    ),
                })
            }
        }
        if cloud.len() == 1000 && len > 0 {
            let bytes_per_point = input.bytes as f64 / 1000.0;
            let expected = (len as f64 / bytes_per_point * 1.05) as usize;
            cloud.reserve(expected.min(budget.max_points as usize + 1));
        }
        if cloud.len() % 100_000 == 0 {
            progress(input.bytes, cloud.len() as u64);
        }
    }
    if cloud.len() == 0 {
        return Err(FormatError::Other(
            "the text file holds no line of three numbers (x y z)".into(),
        ));
    }
    progress(input.bytes, cloud.len() as u64);
    Ok(cloud.finish())
}

/// Writes one point per line, space separated (comma separated for CSV), to 0.1 mm.
pub fn write(w: &mut dyn std::io::Write, points: &[DVec3], csv: bool) -> std::io::Result<()> {
    let sep = if csv { "," } else { " " };
    for p in points {
        writeln!(w, "{:.4}{sep}{:.4}{sep}{:.4}", p.x, p.y, p.z)?;
    }
    Ok(())
}

fn shorten(s: &str) -> String {
    if s.chars().count() > 60 {
        format!("{}…", s.chars().take(60).collect::<String>())
    } else {
        s.to_string()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn read_str(s: &str) -> Result<Cloud, FormatError> {
        read(
            &mut s.as_bytes(),
            s.len() as u64,
            &Budget::default(),
            &mut |_, _| {},
        )
    }

    #[test]
    fn separators_headers_and_extra_columns() {
        let c =
            read_str("X,Y,Z,Intensity\n1.5,2,3,100\n# comment\n4;5;6\n7 8 9 0.5 1 2\n").unwrap();
        assert_eq!(c.points.len(), 3);
        assert_eq!(c.offset + c.points[2].as_dvec3(), DVec3::new(7.0, 8.0, 9.0));
        assert_eq!(c.offset + c.points[0].as_dvec3(), DVec3::new(1.5, 2.0, 3.0));
    }

    #[test]
    fn large_coordinates_keep_precision() {
        let c = read_str("500000.125 6000000.250 12.5\n500001.125 6000001.250 13.5\n").unwrap();
        // The offset: the points' (upper) median, rounded.
        assert_eq!(c.offset, DVec3::new(500001.0, 6000001.0, 14.0));
        assert_eq!(
            c.offset + c.points[1].as_dvec3(),
            DVec3::new(500001.125, 6000001.25, 13.5)
        );
    }

    #[test]
    fn a_bad_line_says_where() {
        let e = read_str("1 2 3\n4 five 6\n").unwrap_err().to_string();
        assert_eq!(
            e,
            "bad XYZ/CSV data at point 1: line 2 does not start with three numbers: '4 five 6'"
        );
        let e = read_str("just words\n").unwrap_err().to_string();
        assert!(e.contains("no line of three numbers"), "{e}");
    }

    #[test]
    fn detection() {
        assert!(looks_like_xyz(b"x y z\n1 2 3\n4 5"));
        assert!(!looks_like_xyz(b"hello world\nthis is prose\n"));
        assert!(!looks_like_xyz(b"\0\x01\x02binary"));
    }
}
