//! PTX (Leica Cyclone's text export, also FARO's and others'): one or more scans, each a header of
//! its grid (columns, rows), the scanner's position and axes (3 lines of 3 numbers), and the
//! transform that registers the scan (4 lines of 4 numbers, row-major, the last row the
//! translation: a point is `[x y z 1] · M`), then columns × rows lines `x y z intensity [r g b]` in
//! the scanner's own frame. A line `0 0 0 …` is a cell with no return, not a point.
//!
//! Read as XYZ text, a PTX file's header lines become points and every scan lies at its scanner,
//! unregistered: each scan's transform is applied here.

use crate::builder::PointAttributes;
use crate::{Budget, CloudBuilder, Counted, FormatError, ReadProgress};
use glam::{DMat4, DVec3, DVec4};
use std::io::BufRead;
use tankseg_core::Cloud;

fn format() -> &'static str {
    crate::Format::Ptx.name()
}

fn numbers(line: &str) -> Option<Vec<f64>> {
    line.split_whitespace().map(|f| f.parse().ok()).collect()
}

/// Whether a file starts as a PTX scan does: two counts, then 3 × 3 and 4 × 4 numbers. Loosely:
/// two lone words and the pose, or the pose and the transform, are enough, so that a PTX file
/// with a damaged header is refused as PTX, not read as rows of numbers (its pose as points).
pub fn looks_like_ptx(head: &[u8]) -> bool {
    let text = String::from_utf8_lossy(head);
    let lines: Vec<&str> = text.lines().map(str::trim).take(10).collect();
    if lines.len() < 6 {
        return false;
    }
    let lone = |l: &str| l.split_whitespace().count() == 1;
    let width = |l: &str, n: usize| numbers(l).is_some_and(|v| v.len() == n);
    let rows = |at: usize, count: usize, n: usize| {
        lines.len() >= at + count && lines[at..at + count].iter().all(|l| width(l, n))
    };
    // The pose and the transform after one or two lines of counts (both on one line, damaged).
    let pose_and_transform = (1..=2).any(|at| rows(at, 4, 3) && rows(at + 4, 4, 4));
    (lone(lines[0]) && lone(lines[1]) && rows(2, 4, 3)) || pose_and_transform
}

/// Reads a line; `None` at the end of the file.
fn next_line(
    input: &mut Counted<impl BufRead>,
    line: &mut String,
) -> Result<Option<()>, FormatError> {
    line.clear();
    let n = input.read_line(line).map_err(|e| match e.kind() {
        std::io::ErrorKind::InvalidData => FormatError::Other(format!(
            "the {} file is not text (a binary file with a .ptx extension?)",
            format()
        )),
        _ => FormatError::Io(e),
    })?;
    Ok((n > 0).then_some(()))
}

/// One scan's header: its cell count and its registration.
struct ScanHeader {
    cells: u64,
    transform: DMat4,
}

/// What follows a scan (or the start of the file).
enum Next {
    Scan(ScanHeader),
    End,
    /// The file ends within a scan's header, after this many of its lines.
    Cut(usize),
}

/// The header of the next scan (blank lines between scans are allowed).
fn scan_header(
    input: &mut Counted<impl BufRead>,
    line: &mut String,
    scan: usize,
) -> Result<Next, FormatError> {
    let bad = |what: String| {
        FormatError::Other(format!(
            "bad {} header (scan {}): {what}",
            format(),
            scan + 1
        ))
    };
    let mut rows: Vec<Vec<f64>> = Vec::with_capacity(10);
    while rows.len() < 10 {
        let at_end = next_line(input, line)?.is_none() || !line.ends_with('\n');
        if at_end && (line.trim().is_empty() || rows.len() < 9) {
            return Ok(match rows.len() {
                0 if line.trim().is_empty() => Next::End,
                n => Next::Cut(n),
            });
        }
        let l = line.trim();
        if l.is_empty() && rows.is_empty() {
            continue;
        }
        let want = match rows.len() {
            0 | 1 => 1,
            2..=5 => 3,
            _ => 4,
        };
        match numbers(l) {
            Some(v) if v.len() == want => rows.push(v),
            _ => {
                return Err(bad(format!(
                    "line {} should hold {want} number{}, it reads '{}'",
                    rows.len() + 1,
                    if want == 1 { "" } else { "s" },
                    crate::xyz::shorten(l)
                )))
            }
        }
    }
    let count = |v: f64, what: &str| {
        if v >= 1.0 && v.fract() == 0.0 && v < 1e12 {
            Ok(v as u64)
        } else {
            Err(bad(format!("its {what} count is {v}")))
        }
    };
    let (columns, rows_n) = (count(rows[0][0], "column")?, count(rows[1][0], "row")?);
    let cells = columns.checked_mul(rows_n).ok_or_else(|| {
        bad(format!(
            "{columns} × {rows_n} cells: more than any file holds"
        ))
    })?;
    let m: Vec<f64> = rows[6..10].concat();
    if m.iter().any(|v| !v.is_finite()) {
        return Err(bad("its transform is not finite".into()));
    }
    // A registration: rotation and translation, its last column 0 0 0 1 (a column-major export
    // puts the translation there, and is refused rather than read unmoved).
    let last = [m[3], m[7], m[11], m[15]];
    if last != [0.0, 0.0, 0.0, 1.0] {
        return Err(bad(format!(
            "its transform's last column is {last:?}, not 0 0 0 1: not a rigid registration \
             (written column-major, with the translation in the last column?)"
        )));
    }
    // `[x y z 1] · M` is the sum of M's rows weighted by x, y, z, 1: the file's rows are the
    // columns of the matrix that multiplies a column vector.
    let transform = DMat4::from_cols_array(&m.try_into().expect("16 numbers"));
    let det = transform.determinant();
    if !(0.5..=2.0).contains(&det.abs()) {
        return Err(bad(format!(
            "its transform's rotation has determinant {det:.3}, not ±1: it would collapse or \
             stretch the scan"
        )));
    }
    Ok(Next::Scan(ScanHeader { cells, transform }))
}

/// Every scan of a PTX file, each registered by its transform; cells with no return are left
/// out. A file that ends before its last scan's cells is read to where it ends, and said.
pub fn read(
    r: &mut impl BufRead,
    len: u64,
    budget: &Budget,
    progress: ReadProgress,
) -> Result<Cloud, FormatError> {
    let mut input = Counted { inner: r, bytes: 0 };
    let mut cloud = CloudBuilder::default();
    let mut line = String::new();
    let mut scans = 0usize;
    let mut attributes_known = false;
    let mut fields = 0;
    let mut cut: Option<String> = None;
    'scans: loop {
        let header = match scan_header(&mut input, &mut line, scans)? {
            Next::Scan(h) => h,
            Next::End => break,
            Next::Cut(_) if scans == 0 => {
                return Err(FormatError::Other(format!(
                    "bad {} header: the file ends within it",
                    format()
                )))
            }
            Next::Cut(lines) => {
                cut = Some(format!(
                    "within scan {}'s header ({lines} of its 10 lines)",
                    scans + 1
                ));
                break;
            }
        };
        scans += 1;
        for cell in 0..header.cells {
            // The end of the file, or a last line cut short (fewer numbers than the lines before).
            let ended = next_line(&mut input, &mut line)?.is_none();
            let short = !line.ends_with('\n') && line.split_whitespace().count() < fields;
            if ended || short {
                cut = Some(format!(
                    "in its scan {scans} after {cell} of the {} cells its header announces",
                    header.cells
                ));
                break 'scans;
            }
            let v = numbers(line.trim())
                .filter(|v| v.len() >= 3)
                .ok_or_else(|| FormatError::Data {
                    format: format(),
                    index: cloud.len() as u64,
                    reason: format!(
                        "scan {scans}, cell {}: '{}' is not x y z [intensity [r g b]]",
                        cell + 1,
                        crate::xyz::shorten(line.trim())
                    ),
                })?;
            if !attributes_known {
                fields = v.len();
                cloud.enable(v.len() >= 4, v.len() >= 7, false);
                if cloud.len() == 0 && len > 0 {
                    cloud.reserve((len / (line.len() as u64).max(1)) as usize);
                }
                attributes_known = true;
            }
            if v[..3] == [0.0; 3] {
                continue;
            }
            let p = header.transform * DVec4::new(v[0], v[1], v[2], 1.0);
            let colour = |k: usize| v.get(k).map_or(0, |&c| c.clamp(0.0, 255.0) as u8);
            let a = PointAttributes {
                intensity: v.get(3).map_or(0.0, |&i| i as f32),
                colour: [colour(4), colour(5), colour(6)],
                normal: glam::Vec3::ZERO,
            };
            cloud.push_with(DVec3::new(p.x, p.y, p.z), &a);
            if cloud.len().is_multiple_of(4096) {
                budget.check_read(cloud.len())?;
            }
            if cloud.len() % 100_000 == 0 {
                progress(input.bytes, cloud.len() as u64);
            }
        }
    }
    if scans == 0 {
        return Err(FormatError::Other(format!(
            "the {} file holds no scan",
            format()
        )));
    }
    if let Some(where_) = cut {
        cloud.note(format!(
            "the {} file ends {where_}: the {} points before read (a file copied or exported \
             only in part?)",
            format(),
            cloud.len()
        ));
    }
    progress(input.bytes, cloud.len() as u64);
    Ok(cloud.finish())
}

/// Writes the points as one scan of one row, registered where they are (identity transform),
/// intensity 0.5 (PTX has no line without one).
pub fn write(w: &mut dyn std::io::Write, points: &[DVec3]) -> std::io::Result<()> {
    writeln!(w, "{}\n1", points.len())?;
    w.write_all(b"0 0 0\n1 0 0\n0 1 0\n0 0 1\n1 0 0 0\n0 1 0 0\n0 0 1 0\n0 0 0 1\n")?;
    for p in points {
        writeln!(w, "{:.4} {:.4} {:.4} 0.5", p.x, p.y, p.z)?;
    }
    Ok(())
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

    const HEADER: &str = "2\n2\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n";

    #[test]
    fn each_scan_is_registered_by_its_transform_and_empty_cells_are_no_points() {
        // Scan 1: turned 90° about z (x → y), moved by (10, 20, 30); one empty cell.
        let one = format!(
            "{HEADER}0 1 0 0\n-1 0 0 0\n0 0 1 0\n10 20 30 1\n1 0 0 0.5 10 20 30\n0 0 0 0.5 0 0 0\n0 2 0 0.25 1 2 3\n0 0 3 1 4 5 6\n"
        );
        // Scan 2: in place, no colour.
        let two = format!("{HEADER}1 0 0 0\n0 1 0 0\n0 0 1 0\n0 0 0 1\n5 5 5 0.1\n6 6 6 0.2\n7 7 7 0.3\n8 8 8 0.4\n");
        let cloud = read_str(&format!("{one}\n{two}")).unwrap();
        let got: Vec<DVec3> = cloud
            .points
            .iter()
            .map(|p| cloud.offset + p.as_dvec3())
            .collect();
        let want = [
            DVec3::new(10.0, 21.0, 30.0),
            DVec3::new(8.0, 20.0, 30.0),
            DVec3::new(10.0, 20.0, 33.0),
            DVec3::splat(5.0),
            DVec3::splat(6.0),
            DVec3::splat(7.0),
            DVec3::splat(8.0),
        ];
        assert_eq!(got.len(), want.len());
        for (g, w) in got.iter().zip(&want) {
            assert!((*g - *w).length() < 1e-5, "{g} against {w}");
        }
        assert_eq!(cloud.attributes.colour.as_ref().unwrap()[0], [10, 20, 30]);
        assert!(cloud.notes.is_empty(), "{:?}", cloud.notes);
    }

    #[test]
    fn a_file_cut_short_keeps_its_points_and_says_so() {
        let s = format!("{HEADER}1 0 0 0\n0 1 0 0\n0 0 1 0\n0 0 0 1\n1 1 1 0.5\n2 2 2 0.5\n");
        let cloud = read_str(&s).unwrap();
        assert_eq!(cloud.points.len(), 2);
        assert!(
            cloud.notes[0].contains("after 2 of the 4 cells"),
            "{:?}",
            cloud.notes
        );
    }

    #[test]
    fn bad_headers_are_refused_naming_the_line() {
        let e = read_str(&format!("{HEADER}1 0 0\n"))
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("line 7 should hold 4 numbers, it reads '1 0 0'"),
            "{e}"
        );
        let e = read_str("0\n2\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n1 0 0 0\n0 1 0 0\n0 0 1 0\n0 0 0 1\n")
            .unwrap_err()
            .to_string();
        assert!(e.contains("its column count is 0"), "{e}");
        let ident = "1 0 0 0\n0 1 0 0\n0 0 1 0\n";
        // The translation in the last column (column-major), a singular transform, counts past
        // any file: refused, not read unmoved, collapsed or wrapped (a helper's hunt).
        let e = read_str(&format!(
            "{HEADER}1 0 0 5\n0 1 0 6\n0 0 1 7\n0 0 0 1\n1 1 1 0.5\n"
        ))
        .unwrap_err()
        .to_string();
        assert!(
            e.contains("last column is [5.0, 6.0, 7.0, 1.0], not 0 0 0 1"),
            "{e}"
        );
        let e = read_str(&format!(
            "{HEADER}0 0 0 0\n0 0 0 0\n0 0 0 0\n0 0 0 1\n1 1 1 0.5\n"
        ))
        .unwrap_err()
        .to_string();
        assert!(e.contains("determinant 0.000, not ±1"), "{e}");
        let e = read_str(&format!(
            "4294967296\n4294967296\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n{ident}0 0 0 1\n"
        ))
        .unwrap_err()
        .to_string();
        assert!(
            e.contains("4294967296 × 4294967296 cells: more than any file holds"),
            "{e}"
        );
        // A damaged header is still PTX (refused as such), not rows of numbers.
        for damaged in ["abc\n2\n", "-5\n2\n", "2 2\n2\n", "2 2\n"] {
            let file = format!("{damaged}0 0 0\n1 0 0\n0 1 0\n0 0 1\n{ident}0 0 0 1\n1 1 1 0.5\n");
            assert!(looks_like_ptx(file.as_bytes()), "{damaged:?}");
            assert!(
                read_str(&file)
                    .unwrap_err()
                    .to_string()
                    .starts_with("bad PTX header"),
                "{damaged:?}"
            );
        }
    }

    /// Cut mid-line, or within a later scan's header: the scans before are kept, and said.
    #[test]
    fn a_file_cut_anywhere_keeps_what_came_before() {
        let scan = format!("{HEADER}1 0 0 0\n0 1 0 0\n0 0 1 0\n0 0 0 1\n1 1 1 0.5\n2 2 2 0.5\n3 3 3 0.5\n4 4 4 0.5\n");
        let cloud = read_str(&format!("{scan}{HEADER}1 0 0 0\n0 1")).unwrap();
        assert_eq!(cloud.points.len(), 4);
        assert!(
            cloud.notes[0].contains("within scan 2's header (7 of its 10 lines)"),
            "{:?}",
            cloud.notes
        );
        let cloud = read_str(&scan[..scan.len() - 6]).unwrap();
        assert_eq!(cloud.points.len(), 3);
        assert!(
            cloud.notes[0].contains("after 3 of the 4 cells"),
            "{:?}",
            cloud.notes
        );
    }

    #[test]
    fn detection_and_writing_read_back() {
        let points = [DVec3::new(1.0, 2.0, 3.0), DVec3::new(-4.5, 5.25, 6.0)];
        let mut out = Vec::new();
        write(&mut out, &points).unwrap();
        assert!(looks_like_ptx(&out));
        assert!(!looks_like_ptx(b"1 2 3\n4 5 6\n"));
        let cloud = read_str(std::str::from_utf8(&out).unwrap()).unwrap();
        assert_eq!(cloud.points.len(), 2);
        assert!((cloud.offset + cloud.points[1].as_dvec3() - points[1]).length() < 1e-4);
    }
}
