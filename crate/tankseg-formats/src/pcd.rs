//! PCD (the Point Cloud Library's format), v0.5–0.7: `DATA ascii`, `binary` and
//! `binary_compressed` (LZF, fields stored one after the other). Fields other than x, y, z are
//! skipped; `VIEWPOINT` is ignored, as PCL's own tools do.

use crate::scalar::Scalar;
use crate::{Budget, CloudBuilder, Counted, FormatError, PointAttributes, ReadProgress};
use glam::DVec3;
use std::io::{BufRead, Read};
use tankseg_core::Cloud;

fn format() -> &'static str {
    crate::Format::Pcd.name()
}

#[derive(Clone, Copy, Debug, PartialEq)]
enum Data {
    Ascii,
    Binary,
    BinaryCompressed,
}

#[derive(Debug)]
struct Field {
    name: String,
    scalar: Scalar,
    count: usize,
}

impl Field {
    /// Bytes of the field in one record.
    fn bytes(&self) -> usize {
        self.scalar.size() * self.count
    }

    /// Its (first) value at the start of `b`.
    fn decode(&self, b: &[u8]) -> f64 {
        self.scalar.decode(b, false)
    }
}

/// A PCD field's TYPE (F, I or U) and SIZE (bytes) as a number type.
fn scalar(kind: u8, size: usize) -> Option<Scalar> {
    Some(match (kind, size) {
        (b'F', 4) => Scalar::F32,
        (b'F', 8) => Scalar::F64,
        (b'I', 1) => Scalar::I8,
        (b'U', 1) => Scalar::U8,
        (b'I', 2) => Scalar::I16,
        (b'U', 2) => Scalar::U16,
        (b'I', 4) => Scalar::I32,
        (b'U', 4) => Scalar::U32,
        (b'I', 8) => Scalar::I64,
        (b'U', 8) => Scalar::U64,
        _ => return None,
    })
}

struct Header {
    fields: Vec<Field>,
    points: u64,
    data: Data,
}

fn bad(reason: impl Into<String>) -> FormatError {
    FormatError::Header(format(), reason.into())
}

fn read_header(r: &mut impl BufRead) -> Result<Header, FormatError> {
    let (mut names, mut sizes, mut kinds, mut counts) =
        (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    let (mut width, mut height, mut points) = (None, None, None);
    let mut line = Vec::new();
    for _ in 0..64 {
        line.clear();
        if r.take(4096).read_until(b'\n', &mut line)? == 0 {
            return Err(bad("the header ends before its DATA line"));
        }
        let l = String::from_utf8_lossy(&line);
        let words: Vec<&str> = l.split_whitespace().collect();
        let number = |w: &[&str]| -> Result<u64, FormatError> {
            w.get(1)
                .and_then(|s| s.parse().ok())
                .ok_or_else(|| bad(format!("'{}' needs a number", l.trim())))
        };
        match words.first().copied() {
            None => {}
            Some(w) if w.starts_with('#') => {}
            Some("VERSION") | Some("VIEWPOINT") => {}
            Some("FIELDS") => names = words[1..].iter().map(|s| s.to_string()).collect(),
            Some("SIZE") => {
                sizes = words[1..]
                    .iter()
                    .map(|s| s.parse::<usize>())
                    .collect::<Result<_, _>>()
                    .map_err(|_| bad("SIZE is not a list of numbers"))?
            }
            Some("TYPE") => {
                kinds = words[1..]
                    .iter()
                    .map(|s| s.as_bytes()[0].to_ascii_uppercase())
                    .collect()
            }
            Some("COUNT") => {
                counts = words[1..]
                    .iter()
                    .map(|s| s.parse::<usize>())
                    .collect::<Result<_, _>>()
                    .map_err(|_| bad("COUNT is not a list of numbers"))?
            }
            Some("WIDTH") => width = Some(number(&words)?),
            Some("HEIGHT") => height = Some(number(&words)?),
            Some("POINTS") => points = Some(number(&words)?),
            Some("DATA") => {
                let data = match words.get(1).copied() {
                    Some("ascii") => Data::Ascii,
                    Some("binary") => Data::Binary,
                    Some("binary_compressed") => Data::BinaryCompressed,
                    other => {
                        return Err(bad(format!("unknown DATA type '{}'", other.unwrap_or(""))))
                    }
                };
                if counts.is_empty() {
                    counts = vec![1; names.len()];
                }
                if names.is_empty()
                    || sizes.len() != names.len()
                    || kinds.len() != names.len()
                    || counts.len() != names.len()
                {
                    return Err(bad(format!(
                        "FIELDS, SIZE, TYPE and COUNT disagree ({}, {}, {} and {} entries)",
                        names.len(),
                        sizes.len(),
                        kinds.len(),
                        counts.len()
                    )));
                }
                let points = match (points, width, height) {
                    (Some(p), _, _) => p,
                    (None, Some(w), Some(h)) => w.saturating_mul(h),
                    _ => return Err(bad("neither POINTS nor WIDTH and HEIGHT")),
                };
                let mut fields = Vec::with_capacity(names.len());
                for (((name, size), kind), count) in
                    names.into_iter().zip(sizes).zip(kinds).zip(counts)
                {
                    match scalar(kind, size) {
                        Some(scalar) if count > 0 && count <= 1 << 16 => fields.push(Field {
                            name,
                            scalar,
                            count,
                        }),
                        _ => {
                            return Err(bad(format!(
                                "field '{name}' has an unknown type {}{size} × {count}",
                                kind as char
                            )))
                        }
                    }
                }
                return Ok(Header {
                    fields,
                    points,
                    data,
                });
            }
            Some(other) => return Err(bad(format!("unknown header line '{other}'"))),
        }
    }
    Err(bad("no DATA line in the first 64 lines"))
}

/// The fields that carry attributes: `intensity`, `rgb`/`rgba` (packed 8-bit colour in a float's
/// or an integer's bits, as PCL writes it), `normal_x`/`_y`/`_z`.
struct Attributes {
    intensity: Option<usize>,
    rgb: Option<usize>,
    normal: Option<[usize; 3]>,
}

impl Attributes {
    fn find(fields: &[Field]) -> Attributes {
        let at = |n: &str| fields.iter().position(|f| f.name.eq_ignore_ascii_case(n));
        let normal = match (at("normal_x"), at("normal_y"), at("normal_z")) {
            (Some(x), Some(y), Some(z)) => Some([x, y, z]),
            _ => None,
        };
        Attributes {
            intensity: at("intensity"),
            rgb: at("rgb").or_else(|| at("rgba")),
            normal,
        }
    }

    /// The fields they are read from.
    fn fields(&self) -> impl Iterator<Item = usize> {
        self.intensity
            .into_iter()
            .chain(self.rgb)
            .chain(self.normal.into_iter().flatten())
    }

    fn decode(
        &self,
        fields: &[Field],
        get: &mut dyn FnMut(usize) -> Result<f64, FormatError>,
    ) -> Result<PointAttributes, FormatError> {
        let mut a = PointAttributes::default();
        if let Some(k) = self.intensity {
            a.intensity = get(k)? as f32;
        }
        if let Some(k) = self.rgb {
            let v = get(k)?;
            let bits = if fields[k].scalar.is_float() {
                (v as f32).to_bits()
            } else {
                v as u32
            };
            a.colour = [(bits >> 16) as u8, (bits >> 8) as u8, bits as u8];
        }
        if let Some([x, y, z]) = self.normal {
            a.normal = glam::Vec3::new(get(x)? as f32, get(y)? as f32, get(z)? as f32);
        }
        Ok(a)
    }
}

pub fn read(
    r: &mut impl BufRead,
    file_len: u64,
    budget: &Budget,
    progress: ReadProgress,
) -> Result<Cloud, FormatError> {
    let mut input = Counted { inner: r, bytes: 0 };
    let h = read_header(&mut input)?;
    // Names in any case: PDAL writes `FIELDS X Y Z`.
    let axis = |a: &str| h.fields.iter().position(|f| f.name.eq_ignore_ascii_case(a));
    let attrs = Attributes::find(&h.fields);
    let (Some(ix), Some(iy), Some(iz)) = (axis("x"), axis("y"), axis("z")) else {
        return Err(bad("the points have no x, y and z fields"));
    };
    // Byte offset of each field's first value within a record.
    let mut at = Vec::with_capacity(h.fields.len());
    let mut stride = 0usize;
    for f in &h.fields {
        at.push(stride);
        stride += f.bytes();
    }
    let remaining = file_len.saturating_sub(input.bytes);
    let bound = match h.data {
        Data::Ascii => remaining / 6,
        Data::Binary => remaining / stride as u64,
        Data::BinaryCompressed => u64::MAX,
    };
    if h.data == Data::Binary && h.points > bound {
        return Err(FormatError::Truncated {
            expected: h.points,
            found: bound,
        });
    }
    budget.check(h.points.min(bound))?;
    let mut cloud = CloudBuilder::with_capacity(h.points.min(bound).min(1 << 28) as usize);
    cloud.enable(
        attrs.intensity.is_some(),
        attrs.rgb.is_some(),
        attrs.normal.is_some(),
    );
    if h.points == 0 {
        // Nothing to read, and no record buffer: a header may declare records of 300 MB.
        return Ok(cloud.finish());
    }
    let step = (h.points / 200).max(1);
    match h.data {
        Data::Ascii => {
            // Value index of each field's first value on a line.
            let mut first = Vec::new();
            let mut values_per_line = 0;
            for f in &h.fields {
                first.push(values_per_line);
                values_per_line += f.count;
            }
            // (value index, field) of the fields read, in the order a line gives them.
            let mut picks: Vec<(usize, usize)> = [ix, iy, iz]
                .into_iter()
                .chain(attrs.fields())
                .map(|k| (first[k], k))
                .collect();
            picks.sort_unstable();
            picks.dedup();
            let mut vals = vec![0f64; h.fields.len()];
            let mut line = String::new();
            for index in 0..h.points {
                line.clear();
                if input.read_line(&mut line)? == 0 {
                    return Err(FormatError::Truncated {
                        expected: h.points,
                        found: index,
                    });
                }
                // PCL writes "nan" for missing points: it parses.
                crate::text_values(&line, &picks, 0, values_per_line, &mut vals).map_err(
                    |reason| FormatError::Data {
                        format: format(),
                        index,
                        reason,
                    },
                )?;
                let a = attrs.decode(&h.fields, &mut |k| Ok(vals[k]))?;
                cloud.push_with(DVec3::new(vals[ix], vals[iy], vals[iz]), &a);
                if index % step == 0 {
                    progress(input.bytes, index);
                }
            }
        }
        Data::Binary => {
            let mut record = vec![0u8; stride];
            for index in 0..h.points {
                input
                    .read_exact(&mut record)
                    .map_err(|e| truncated(e, h.points, index))?;
                let get = |k: usize| h.fields[k].decode(&record[at[k]..]);
                let a = attrs.decode(&h.fields, &mut |k| Ok(get(k)))?;
                cloud.push_with(DVec3::new(get(ix), get(iy), get(iz)), &a);
                if index % step == 0 {
                    progress(input.bytes, index);
                }
            }
        }
        Data::BinaryCompressed => {
            let mut sizes = [0u8; 8];
            input
                .read_exact(&mut sizes)
                .map_err(|e| truncated(e, h.points, 0))?;
            let compressed = u32::from_le_bytes(sizes[..4].try_into().unwrap()) as u64;
            let uncompressed = u32::from_le_bytes(sizes[4..].try_into().unwrap()) as u64;
            if uncompressed != h.points.saturating_mul(stride as u64) {
                return Err(bad(format!(
                    "the compressed block unpacks to {uncompressed} bytes, but {} points of {stride} bytes need {}",
                    h.points,
                    h.points.saturating_mul(stride as u64)
                )));
            }
            // The header's points (within the budget) and fields say what the block unpacks to,
            // checked above; beyond LZF's own limit (a 3-byte back-reference stands for at most
            // 264 bytes: 88×) it is damaged. Organised clouds' rows of NaN reach 30–85×.
            crate::check_expansion(format(), compressed, uncompressed, 88.0)?;
            if compressed > file_len.saturating_sub(input.bytes) {
                return Err(FormatError::Truncated {
                    expected: h.points,
                    found: 0,
                });
            }
            let mut packed = vec![0u8; compressed as usize];
            input
                .read_exact(&mut packed)
                .map_err(|e| truncated(e, h.points, 0))?;
            let data = lzf_decompress(&packed, uncompressed as usize).map_err(|reason| {
                FormatError::Data {
                    format: format(),
                    index: 0,
                    reason,
                }
            })?;
            drop(packed);
            // Fields one after the other: field k of point i at n·at[k] + i·size·count.
            let n = h.points as usize;
            for i in 0..n {
                let get = |k: usize| {
                    let f = &h.fields[k];
                    f.decode(&data[n * at[k] + i * f.bytes()..])
                };
                let a = attrs.decode(&h.fields, &mut |k| Ok(get(k)))?;
                cloud.push_with(DVec3::new(get(ix), get(iy), get(iz)), &a);
            }
        }
    }
    progress(input.bytes, h.points);
    Ok(cloud.finish())
}

fn truncated(e: std::io::Error, expected: u64, found: u64) -> FormatError {
    match e.kind() {
        std::io::ErrorKind::UnexpectedEof => FormatError::Truncated { expected, found },
        _ => FormatError::Io(e),
    }
}

/// LZF (liblzf) decompression into exactly `out_len` bytes; any inconsistency is an error.
fn lzf_decompress(input: &[u8], out_len: usize) -> Result<Vec<u8>, String> {
    let corrupt = |what: &str| format!("the compressed data is corrupt ({what})");
    let mut out = Vec::with_capacity(out_len);
    let mut i = 0;
    while i < input.len() {
        let ctrl = input[i] as usize;
        i += 1;
        if ctrl < 32 {
            let n = ctrl + 1;
            let literal = input
                .get(i..i + n)
                .ok_or_else(|| corrupt("a literal runs past the end"))?;
            if out.len() + n > out_len {
                return Err(corrupt("it unpacks to more than announced"));
            }
            out.extend_from_slice(literal);
            i += n;
        } else {
            let mut len = ctrl >> 5;
            if len == 7 {
                len += *input
                    .get(i)
                    .ok_or_else(|| corrupt("a back-reference is cut off"))?
                    as usize;
                i += 1;
            }
            let low = *input
                .get(i)
                .ok_or_else(|| corrupt("a back-reference is cut off"))?
                as usize;
            i += 1;
            let distance = ((ctrl & 0x1f) << 8) + low + 1;
            len += 2;
            if distance > out.len() {
                return Err(corrupt("a back-reference points before the start"));
            }
            if out.len() + len > out_len {
                return Err(corrupt("it unpacks to more than announced"));
            }
            let start = out.len() - distance;
            for k in 0..len {
                out.push(out[start + k]);
            }
        }
    }
    if out.len() != out_len {
        return Err(corrupt(&format!(
            "it unpacks to {} bytes, {out_len} announced",
            out.len()
        )));
    }
    Ok(out)
}

/// Writes points as PCD `binary_compressed` (float x, y, z); with liblzf's literal-only encoding,
/// which every LZF decoder reads. For tests and fixtures.
pub fn write_compressed(w: &mut dyn std::io::Write, points: &[DVec3]) -> std::io::Result<()> {
    write_header(w, points.len(), "binary_compressed", 4)?;
    let n = points.len();
    let mut soa = Vec::with_capacity(n * 12);
    for axis in 0..3 {
        for p in points {
            soa.extend_from_slice(&(p[axis] as f32).to_le_bytes());
        }
    }
    let mut packed = Vec::with_capacity(soa.len() + soa.len() / 32 + 1);
    for chunk in soa.chunks(32) {
        packed.push((chunk.len() - 1) as u8);
        packed.extend_from_slice(chunk);
    }
    w.write_all(&(packed.len() as u32).to_le_bytes())?;
    w.write_all(&(soa.len() as u32).to_le_bytes())?;
    w.write_all(&packed)
}

/// Writes points as PCD `ascii` or `binary`: x, y, z as `float`, or `double` when the coordinates
/// are large enough (beyond ±10 km) that f32 would lose centimetres.
pub fn write(w: &mut dyn std::io::Write, points: &[DVec3], binary: bool) -> std::io::Result<()> {
    let double = points.iter().any(|p| p.abs().max_element() > 1e4);
    write_header(
        w,
        points.len(),
        if binary { "binary" } else { "ascii" },
        if double { 8 } else { 4 },
    )?;
    for p in points {
        match (binary, double) {
            (true, true) => p
                .to_array()
                .iter()
                .try_for_each(|c| w.write_all(&c.to_le_bytes()))?,
            (true, false) => p
                .to_array()
                .iter()
                .try_for_each(|c| w.write_all(&(*c as f32).to_le_bytes()))?,
            (false, true) => writeln!(w, "{} {} {}", p.x, p.y, p.z)?,
            (false, false) => writeln!(w, "{} {} {}", p.x as f32, p.y as f32, p.z as f32)?,
        }
    }
    Ok(())
}

fn write_header(
    w: &mut dyn std::io::Write,
    n: usize,
    data: &str,
    size: usize,
) -> std::io::Result<()> {
    write!(
        w,
        "# .PCD v0.7 - Point Cloud Data file format\nVERSION 0.7\nFIELDS x y z\nSIZE {size} {size} {size}\n\
         TYPE F F F\nCOUNT 1 1 1\nWIDTH {n}\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS {n}\nDATA {data}\n"
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    fn pts() -> Vec<DVec3> {
        (0..1000)
            .map(|i| DVec3::new(i as f64 * 0.5, -(i as f64), 3.25))
            .collect()
    }

    fn round_trip(bytes: Vec<u8>) -> Result<Cloud, FormatError> {
        let len = bytes.len() as u64;
        read(
            &mut bytes.as_slice(),
            len,
            &Budget::default(),
            &mut |_, _| {},
        )
    }

    #[test]
    fn every_encoding_round_trips() {
        for mode in 0..3 {
            let mut out = Vec::new();
            match mode {
                0 => write(&mut out, &pts(), false).unwrap(),
                1 => write(&mut out, &pts(), true).unwrap(),
                _ => write_compressed(&mut out, &pts()).unwrap(),
            }
            let c = round_trip(out).unwrap();
            assert_eq!(c.points.len(), 1000);
            for (p, q) in c.points.iter().zip(pts()) {
                assert_eq!(c.offset + p.as_dvec3(), q, "mode {mode}");
            }
        }
    }

    /// Field names in any case (PDAL writes `FIELDS X Y Z`), attributes too.
    #[test]
    fn upper_case_fields_are_read() {
        let text = "# .PCD v0.7\nVERSION 0.7\nFIELDS X Y Z Intensity\nSIZE 4 4 4 4\n\
                    TYPE F F F F\nCOUNT 1 1 1 1\nWIDTH 2\nHEIGHT 1\nPOINTS 2\nDATA ascii\n\
                    1 2 3 40\n4 5 6 50\n";
        let c = crate::read_bytes(text.as_bytes(), "u.pcd").unwrap();
        assert_eq!(c.points.len(), 2);
        assert_eq!(
            c.offset + c.points[1].as_dvec3(),
            glam::DVec3::new(4.0, 5.0, 6.0)
        );
        // (scaled to 0–1 from the file's range)
        assert_eq!(c.attributes.intensity.as_deref(), Some(&[0.0, 1.0][..]));
    }

    #[test]
    fn lzf_back_references() {
        // "abcabcabc": literal "abc", then a back-reference of length 6 at distance 3.
        let packed = [2, b'a', b'b', b'c', (4 << 5) as u8, 2];
        assert_eq!(lzf_decompress(&packed, 9).unwrap(), b"abcabcabc");
        assert!(lzf_decompress(&packed, 8)
            .unwrap_err()
            .contains("more than announced"));
        assert!(lzf_decompress(&[(1 << 5) as u8, 9], 3)
            .unwrap_err()
            .contains("before the start"));
    }

    /// A header declaring records of 300 MB (600 fields of 65 536 doubles) and no points
    /// allocates nothing for them (it allocated one record).
    #[test]
    fn no_points_allocate_no_record() {
        crate::bounded("pcd::tests::no_points_allocate_no_record", 128, || {
            let wide = |one: &str| format!(" {one}").repeat(600);
            let header = format!(
                "VERSION 0.7\nFIELDS x y z{}\nSIZE 4 4 4{}\nTYPE F F F{}\nCOUNT 1 1 1{}\n\
                 WIDTH 0\nHEIGHT 1\nPOINTS 0\nDATA binary\n",
                wide("w"),
                wide("8"),
                wide("F"),
                wide("65536")
            );
            let e = crate::read_bytes(header.as_bytes(), "w.pcd").unwrap_err();
            assert_eq!(e.to_string(), "the PCD file holds no points");
        });
    }

    #[test]
    fn bad_files_say_why() {
        let mut out = Vec::new();
        write(&mut out, &pts(), true).unwrap();
        out.truncate(out.len() - 100);
        assert!(matches!(
            round_trip(out),
            Err(FormatError::Truncated { expected: 1000, .. })
        ));
        let e = round_trip(
            b"VERSION 0.7\nFIELDS x y z\nSIZE 4 4\nTYPE F F F\nPOINTS 1\nDATA ascii\n1 2 3\n"
                .to_vec(),
        )
        .unwrap_err();
        assert!(
            e.to_string()
                .contains("FIELDS, SIZE, TYPE and COUNT disagree"),
            "{e}"
        );
        let e = round_trip(
            b"VERSION 0.7\nFIELDS x y intensity z\nSIZE 4 4 4 4\nTYPE F F F F\nCOUNT 1 1 2 1\n\
              POINTS 2\nDATA ascii\n1 2 3 4 5\n1 2 3 4\n"
                .to_vec(),
        )
        .unwrap_err();
        assert_eq!(
            e.to_string(),
            "bad PCD data at point 1: 4 values on the line, 5 expected"
        );
        let mut out = Vec::new();
        write_compressed(&mut out, &pts()).unwrap();
        // The last chunk's control byte (33 bytes from the end): a 1-byte literal throws the rest off.
        let ctrl = out.len() - 33;
        assert_eq!(out[ctrl], 31);
        out[ctrl] = 0;
        assert!(round_trip(out).unwrap_err().to_string().contains("corrupt"));
    }
}
