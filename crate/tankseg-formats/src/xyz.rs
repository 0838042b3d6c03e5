//! XYZ / CSV / TXT: one point per line, separated by whitespace, commas or semicolons; x, y, z are
//! the first three numbers, or the columns a header line names (`label,x,y,z`); header lines (any
//! line before the first point) and `#` or `//` comments are skipped; further columns (intensity,
//! colour) are ignored.

use crate::{Budget, CloudBuilder, Counted, FormatError, ReadProgress};
use glam::DVec3;
use std::io::BufRead;
use tankseg_core::Cloud;

fn format() -> &'static str {
    crate::Format::Xyz.name()
}

fn fields(line: &str, decimal_comma: bool) -> impl Iterator<Item = &str> {
    line.split(move |c: char| c.is_whitespace() || c == ';' || (c == ',' && !decimal_comma))
        .filter(|s| !s.is_empty())
}

/// Whether a line writes its numbers with decimal commas, as spreadsheets in much of Europe do
/// (`49,7982;94,1528;1,5564`): separated by semicolons, tabs or spaces, and some field a number
/// whose one comma has digits on both sides. Read with commas as separators it gave (49, 7982,
/// 94) with exit 0.
fn decimal_commas(line: &str) -> bool {
    let decimal = |t: &str| {
        t.split_once(',').is_some_and(|(a, b)| {
            !b.is_empty()
                && b.bytes().all(|c| c.is_ascii_digit())
                && a.trim_start_matches(['-', '+'])
                    .bytes()
                    .all(|c| c.is_ascii_digit())
                && !a.trim_start_matches(['-', '+']).is_empty()
        })
    };
    // The first three fields only: a line may be 40 MB long.
    let tokens: Vec<&str> = fields(line, true).take(3).collect();
    tokens.len() == 3
        && tokens.iter().any(|t| decimal(t))
        && tokens
            .iter()
            .all(|t| decimal(t) || t.parse::<f64>().is_ok())
}

/// Where a line's x, y and z are: by default its first three fields; a header naming its columns
/// (`label,x,y,z`, CloudCompare's `//X,Y,Z,R,G,B`) says which. And whether its numbers have
/// decimal commas.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Columns {
    at: [usize; 3],
    decimal_comma: bool,
}

impl Columns {
    const FIRST: Columns = Columns {
        at: [0, 1, 2],
        decimal_comma: false,
    };

    /// The columns a header line names x, y and z (any case, `//` before the first); `None`
    /// for a line that names none of them (a title, a date), an error for one that names some of
    /// them but not each of the three once (`X,Y,X`): which column is which cannot be guessed.
    fn named(header: &str) -> Option<Result<Columns, String>> {
        let names: Vec<String> = fields(header.trim_start_matches('/'), false)
            .map(|f| f.trim_matches('"').to_ascii_lowercase())
            .collect();
        let count = |n: &str| names.iter().filter(|f| *f == n).count();
        let counts = ["x", "y", "z"].map(count);
        if counts == [0; 3] {
            return None;
        }
        if counts != [1; 3] {
            return Some(Err(format!(
                "its header '{}' names its columns, but not x, y and z once each",
                shorten(header)
            )));
        }
        let at = |n: &str| names.iter().position(|f| f == n).expect("counted");
        Some(Ok(Columns {
            at: [at("x"), at("y"), at("z")],
            decimal_comma: false,
        }))
    }

    /// x, y, z of a data line, or `None` when those fields are not all numbers.
    fn of(self, line: &str) -> Option<DVec3> {
        let mut xyz = [f64::NAN; 3];
        let mut found = 0;
        for (k, f) in fields(line, self.decimal_comma)
            .enumerate()
            .take(self.at.iter().max().unwrap() + 1)
        {
            if let Some(axis) = self.at.iter().position(|&c| c == k) {
                xyz[axis] = match self.decimal_comma {
                    true => f.replacen(',', ".", 1).parse().ok()?,
                    false => f.parse().ok()?,
                };
                found += 1;
            }
        }
        (found == 3).then(|| DVec3::from(xyz))
    }
}

/// x, y, z of a data line, or `None` when the line does not start with three numbers.
fn coordinates(line: &str) -> Option<DVec3> {
    Columns::FIRST.of(line)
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

/// Lines after the first point that are not points are skipped and counted, up to this share of
/// the points (beyond it the file is not a list of points, and is refused where the first was).
const MAX_SKIPPED_SHARE: f64 = 0.01;

/// `len` (the file's size, 0 if unknown) sizes the cloud once the first lines show how long a line
/// is, so the point array is not regrown (and copied) as it fills. A header line naming the
/// columns says where x, y and z are; a line that is not a point is skipped (counted, said with the
/// result); a last line cut off by the end of the file is left out, and said.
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
    let mut columns = Columns::FIRST;
    // The fields of the data lines, and the lines skipped (the first with its number).
    let mut data_fields = 0;
    let mut skipped: Vec<(u64, String)> = Vec::new();
    let mut skipped_count = 0u64;
    let mut cut = None;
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
        let last = !line.ends_with('\n');
        // A byte-order mark before the first line (Excel's UTF-8 CSV) is no part of its words.
        let l = line.trim().trim_start_matches('\u{feff}');
        if is_comment(l) {
            continue;
        }
        if cloud.len() == 0 && !columns.decimal_comma && decimal_commas(l) {
            columns.decimal_comma = true;
            cloud.note(format!(
                "the text file writes decimal commas ('{}'): read so",
                shorten(l)
            ));
        }
        // A last line without its end, shorter than the lines before it: cut off.
        if last && cloud.len() > 0 && fields(l, columns.decimal_comma).count() < data_fields {
            cut = Some(shorten(l));
            break;
        }
        match columns.of(l) {
            Some(p) => {
                if cloud.len() == 0 {
                    data_fields = fields(l, columns.decimal_comma).count();
                }
                cloud.push(p);
                if cloud.len().is_multiple_of(4096) {
                    budget.check_read(cloud.len())?;
                }
            }
            // Header lines come before the data only, and there are few of them; the last one
            // may name the columns.
            None if cloud.len() == 0 && header_lines < 20 => {
                header_lines += 1;
                match Columns::named(l) {
                    Some(Ok(named)) => {
                        columns = Columns {
                            decimal_comma: columns.decimal_comma,
                            ..named
                        }
                    }
                    Some(Err(reason)) => {
                        return Err(FormatError::Data {
                            format: format(),
                            index: 0,
                            reason: format!("line {line_no}: {reason}"),
                        })
                    }
                    None => {}
                }
            }
            None => {
                skipped_count += 1;
                if skipped.is_empty() {
                    skipped.push((line_no, shorten(l)));
                }
                if skipped_count as f64 > MAX_SKIPPED_SHARE * cloud.len() as f64 + 10.0 {
                    let (first, text) = &skipped[0];
                    return Err(FormatError::Data {
                        format: format(),
                        index: cloud.len() as u64,
                        reason: format!(
                            "{skipped_count} lines are not points, the first line {first}: '{text}' \
                             (where x, y and z are three numbers, or the columns a header names)"
                        ),
                    });
                }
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
    if let Some((first, text)) = skipped.first() {
        cloud.note(format!(
            "{skipped_count} lines of the text file are not points and were skipped (the first, \
             line {first}: '{text}')"
        ));
    }
    if let Some(text) = cut {
        cloud.note(format!(
            "the text file's last line is cut off ('{text}'): it was left out, the {} points \
             before it read (a file copied or downloaded only in part?)",
            cloud.len()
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

/// A line as a message quotes it: its first 60 characters.
pub(crate) fn shorten(s: &str) -> String {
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

    /// A line that is not a point is skipped and said; a file of many is refused, saying where
    /// the first is.
    #[test]
    fn bad_lines_are_skipped_and_said_or_refused() {
        let c = read_str("1 2 3\n4 five 6\n7 8 9\n").unwrap();
        assert_eq!(c.points.len(), 2);
        assert_eq!(
            c.notes,
            ["1 lines of the text file are not points and were skipped (the first, line 2: '4 five 6')"]
        );
        let many: String = (0..100).map(|i| format!("{i} 2 3\nword\n")).collect();
        let e = read_str(&many).unwrap_err().to_string();
        assert!(
            e.contains("11 lines are not points, the first line 2: 'word'"),
            "{e}"
        );
        let e = read_str("just words\n").unwrap_err().to_string();
        assert!(e.contains("no line of three numbers"), "{e}");
    }

    /// A header naming the columns says where x, y and z are (a label column first read as x).
    #[test]
    fn named_columns() {
        let c = read_str("label,x,y,z\n3,1.5,2,3\n4,4,5,6\n").unwrap();
        assert_eq!(c.offset + c.points[0].as_dvec3(), DVec3::new(1.5, 2.0, 3.0));
        let c = read_str("//X,Y,Z,R,G,B\n1 2 3 255 0 0\n").unwrap();
        assert_eq!(c.offset + c.points[0].as_dvec3(), DVec3::new(1.0, 2.0, 3.0));
        let c = read_str("\"id\";\"Z\";\"Y\";\"X\"\n9;3;2;1\n").unwrap();
        assert_eq!(c.offset + c.points[0].as_dvec3(), DVec3::new(1.0, 2.0, 3.0));
        // A header naming some of them, not each once (PDAL's badheader.txt), is refused: its
        // columns were once read as x, y, z in order.
        let e = read_str("X,Y,X\n\n0, 0, 0\n").unwrap_err().to_string();
        assert!(
            e.contains(
                "line 1: its header 'X,Y,X' names its columns, but not x, y and z once each"
            ),
            "{e}"
        );
        // Excel's CSV: a byte-order mark, semicolons and decimal commas (a helper's hunt: read as
        // six fields, (49, 7982, 94)); and the same with tabs, no header.
        let c = read_str("\u{feff}x;y;z\n49,7982;94,1528;-1,5564\n50;95,5;2\n").unwrap();
        let p = |c: &Cloud, i: usize| c.offset + c.points[i].as_dvec3();
        assert!(
            (p(&c, 0) - DVec3::new(49.7982, 94.1528, -1.5564)).length() < 1e-4,
            "{}",
            p(&c, 0)
        );
        assert!((p(&c, 1) - DVec3::new(50.0, 95.5, 2.0)).length() < 1e-4);
        assert!(c.notes[0].contains("decimal commas"), "{:?}", c.notes);
        let c = read_str("1,5\t2,25\t3\n4\t5,5\t6,75\n").unwrap();
        assert!((p(&c, 1) - DVec3::new(4.0, 5.5, 6.75)).length() < 1e-4);
        // Commas and spaces between numbers are separators still.
        let c = read_str("1.5, 2, 3\n4, 5, 6\n").unwrap();
        assert!((p(&c, 0) - DVec3::new(1.5, 2.0, 3.0)).length() < 1e-4);
        assert!(c.notes.is_empty());
        // A title naming none of them is no header of columns.
        let c = read_str("Scan exported 2026-12-01\n1 2 3\n").unwrap();
        assert_eq!(c.points.len(), 1);
    }

    /// A last line cut off by the end of the file is left out and said; a last line that is whole
    /// but has no end is a point.
    #[test]
    fn a_cut_last_line_is_left_out_and_said() {
        let c = read_str("1 2 3 0.5\n4 5 6 0.7\n7 8").unwrap();
        assert_eq!(c.points.len(), 2);
        assert!(
            c.notes[0].starts_with("the text file's last line is cut off ('7 8')"),
            "{:?}",
            c.notes
        );
        let c = read_str("1 2 3\n4 5 6").unwrap();
        assert_eq!(c.points.len(), 2);
        assert!(c.notes.is_empty());
    }

    #[test]
    fn detection() {
        assert!(looks_like_xyz(b"x y z\n1 2 3\n4 5"));
        assert!(!looks_like_xyz(b"hello world\nthis is prose\n"));
        assert!(!looks_like_xyz(b"\0\x01\x02binary"));
    }
}
