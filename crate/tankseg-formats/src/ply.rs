//! PLY: ascii and binary (little and big endian), float or double coordinates; other vertex
//! properties are skipped, other elements (faces) ignored. And the contract's labelled PLY.

use crate::scalar::{Decoder, Scalar};
use crate::{Budget, CloudBuilder, FormatError, PointAttributes, ReadProgress};
use glam::{DVec3, Vec3};
use rayon::prelude::*;
use std::io::{BufRead, Write};
use tankseg_core::Cloud;

/// The most properties a vertex is read for: x, y, z, intensity, colour and normal.
const MAX_WANTED: usize = 10;

#[derive(Clone, Copy, Debug, PartialEq)]
enum Encoding {
    Ascii,
    BinaryLittle,
    BinaryBig,
}

/// A PLY property type by its name.
fn scalar(name: &str) -> Option<Scalar> {
    Some(match name {
        "char" | "int8" => Scalar::I8,
        "uchar" | "uint8" => Scalar::U8,
        "short" | "int16" => Scalar::I16,
        "ushort" | "uint16" => Scalar::U16,
        "int" | "int32" => Scalar::I32,
        "uint" | "uint32" => Scalar::U32,
        "float" | "float32" => Scalar::F32,
        "double" | "float64" => Scalar::F64,
        _ => return None,
    })
}

#[derive(Debug)]
struct Element {
    name: String,
    count: u64,
    properties: Vec<(String, Property)>,
}

#[derive(Debug, Clone, Copy)]
enum Property {
    Scalar(Scalar),
    /// Lists (face indices) are only allowed outside the vertex element.
    List,
}

struct Header {
    encoding: Encoding,
    elements: Vec<Element>,
    bytes: u64,
}

fn read_header(r: &mut dyn BufRead) -> Result<Header, FormatError> {
    let mut line = Vec::new();
    let mut bytes = 0u64;
    let mut next_line = |r: &mut dyn BufRead, line: &mut Vec<u8>| -> Result<String, FormatError> {
        line.clear();
        let n = std::io::Read::take(&mut *r, 4096).read_until(b'\n', line)?;
        if n == 0 {
            return Err(FormatError::Header(
                "PLY",
                "the header ends before 'end_header'".into(),
            ));
        }
        bytes += n as u64;
        String::from_utf8(line.clone())
            .map(|s| s.trim_end_matches(['\r', '\n']).to_string())
            .map_err(|_| FormatError::Header("PLY", "the header is not text".into()))
    };
    if next_line(r, &mut line)?.trim() != "ply" {
        return Err(FormatError::NotPly("it does not start with 'ply'".into()));
    }
    let mut encoding = None;
    let mut elements: Vec<Element> = Vec::new();
    loop {
        let l = next_line(r, &mut line)?;
        let words: Vec<&str> = l.split_whitespace().collect();
        match words.as_slice() {
            ["end_header"] => break,
            ["format", f, _version] => {
                encoding = Some(match *f {
                    "ascii" => Encoding::Ascii,
                    "binary_little_endian" => Encoding::BinaryLittle,
                    "binary_big_endian" => Encoding::BinaryBig,
                    other => {
                        return Err(FormatError::Header(
                            "PLY",
                            format!("unknown format '{other}'"),
                        ))
                    }
                })
            }
            ["comment", ..] | ["obj_info", ..] | [] => {}
            ["element", name, count] => {
                let count = count.parse::<u64>().map_err(|_| {
                    FormatError::Header(
                        "PLY",
                        format!("element '{name}' has a bad count '{count}'"),
                    )
                })?;
                elements.push(Element {
                    name: name.to_string(),
                    count,
                    properties: Vec::new(),
                });
            }
            ["property", "list", c, i, name] => {
                let el = elements.last_mut().ok_or_else(|| {
                    FormatError::Header("PLY", "property before any element".into())
                })?;
                if scalar(c).is_none() || scalar(i).is_none() {
                    return Err(FormatError::Header(
                        "PLY",
                        format!("property '{name}' has an unknown type '{c} {i}'"),
                    ));
                }
                el.properties.push((name.to_string(), Property::List));
            }
            ["property", t, name] => {
                let el = elements.last_mut().ok_or_else(|| {
                    FormatError::Header("PLY", "property before any element".into())
                })?;
                let s = scalar(t).ok_or_else(|| {
                    FormatError::Header(
                        "PLY",
                        format!("property '{name}' has an unknown type '{t}'"),
                    )
                })?;
                el.properties.push((name.to_string(), Property::Scalar(s)));
            }
            _ => {
                return Err(FormatError::Header(
                    "PLY",
                    format!("cannot read the header line '{l}'"),
                ))
            }
        }
    }
    let encoding = encoding.ok_or_else(|| FormatError::Header("PLY", "no 'format' line".into()))?;
    Ok(Header {
        encoding,
        elements,
        bytes,
    })
}

/// The scalar type of property `k`.
fn layout_scalar(properties: &[(String, Property)], k: usize) -> Option<Scalar> {
    match properties.get(k)? {
        (_, Property::Scalar(s)) => Some(*s),
        _ => None,
    }
}

/// Reads the vertices of a PLY file. `file_len` (if known) bounds allocations: a header claiming more
/// points than the file can hold is reported as truncated instead of allocating for it.
pub fn read(
    r: &mut dyn BufRead,
    file_len: Option<u64>,
    budget: &Budget,
    progress: ReadProgress,
) -> Result<Cloud, FormatError> {
    let header = read_header(r)?;
    let mut cloud = CloudBuilder::default();
    let mut bytes = header.bytes;
    let mut vertices_read = false;
    for el in &header.elements {
        if el.name != "vertex" {
            if !vertices_read && header.elements.iter().any(|e| e.name == "vertex") {
                // Elements before the vertices would have to be skipped; no writer we know does that.
                return Err(FormatError::Header(
                    "PLY",
                    format!("element '{}' comes before the vertices", el.name),
                ));
            }
            break; // faces etc. after the vertices are ignored
        }
        vertices_read = true;
        let v = Vertices::of(el)?;
        let bound = match (header.encoding, file_len) {
            (Encoding::Ascii, Some(len)) => len / 6, // "0 0 0\n" at least
            (_, Some(len)) => len / v.stride.max(1) as u64,
            _ => u64::MAX,
        };
        // A count beyond what the file holds is a truncated file, said when its data runs out.
        budget.check(el.count.min(bound))?;
        cloud = CloudBuilder::with_capacity(el.count.min(bound).min(1 << 28) as usize);
        cloud.enable(v.intensity.is_some(), v.rgb.is_some(), v.normal.is_some());
        let mut records = Records {
            r: &mut *r,
            count: el.count,
            bytes: &mut bytes,
            progress: &mut *progress,
        };
        if header.encoding == Encoding::Ascii {
            records.ascii(&v, &mut cloud)?;
        } else {
            let big = header.encoding == Encoding::BinaryBig;
            records.binary(&v, big, bound, &mut cloud)?;
        }
        progress(bytes, el.count);
    }
    Ok(cloud.finish())
}

/// Where a vertex record holds what a scan needs: the coordinates, then the attributes present,
/// as properties of the record (`wanted`, in that order) and their slots in it.
struct Vertices {
    /// (byte offset, scalar) per property (binary records).
    layout: Vec<(usize, Scalar)>,
    stride: usize,
    /// The property index of x, y and z.
    xyz: [usize; 3],
    /// The properties read: x, y, z, then the attributes'.
    wanted: Vec<usize>,
    /// Slots in `wanted` of the intensity, the colour and the normal, where the vertices have them.
    intensity: Option<usize>,
    rgb: Option<[usize; 3]>,
    normal: Option<[usize; 3]>,
    /// Colours may be 8-bit, 16-bit or 0–1 floats: the factor to 8 bits.
    colour_scale: f64,
}

impl Vertices {
    fn of(el: &Element) -> Result<Vertices, FormatError> {
        let mut xyz = [usize::MAX; 3];
        let mut layout = Vec::new();
        let mut stride = 0usize;
        for (k, (name, prop)) in el.properties.iter().enumerate() {
            let Property::Scalar(s) = prop else {
                return Err(FormatError::Header(
                    "PLY",
                    format!("the vertex property '{name}' is a list"),
                ));
            };
            if let Some(axis) = ["x", "y", "z"]
                .iter()
                .position(|a| a.eq_ignore_ascii_case(name))
            {
                xyz[axis] = k;
            }
            layout.push((stride, *s));
            stride += s.size();
        }
        if xyz.contains(&usize::MAX) {
            return Err(FormatError::Header(
                "PLY",
                "the vertices have no x, y and z properties".into(),
            ));
        }
        let find = |names: &[&str]| {
            el.properties
                .iter()
                .position(|(n, _)| names.iter().any(|m| m.eq_ignore_ascii_case(n)))
        };
        let mut wanted = xyz.to_vec();
        let mut slot = |k: usize| {
            wanted.push(k);
            wanted.len() - 1
        };
        let intensity = find(&["intensity", "scalar_intensity", "reflectance"]).map(&mut slot);
        let mut triple = |names: [&[&str]; 3]| match names.map(find) {
            [Some(a), Some(b), Some(c)] => Some([slot(a), slot(b), slot(c)]),
            _ => None,
        };
        let rgb = triple([
            &["red", "r", "diffuse_red"],
            &["green", "g", "diffuse_green"],
            &["blue", "b", "diffuse_blue"],
        ]);
        let normal = triple([
            &["nx", "normal_x"],
            &["ny", "normal_y"],
            &["nz", "normal_z"],
        ]);
        let colour_scale = rgb.map_or(1.0, |c| match layout_scalar(&el.properties, wanted[c[0]]) {
            Some(Scalar::U16) | Some(Scalar::I16) => 1.0 / 257.0,
            Some(Scalar::F32) | Some(Scalar::F64) => 255.0,
            _ => 1.0,
        });
        Ok(Vertices {
            layout,
            stride,
            xyz,
            wanted,
            intensity,
            rgb,
            normal,
            colour_scale,
        })
    }

    fn has_attributes(&self) -> bool {
        self.intensity.is_some() || self.rgb.is_some() || self.normal.is_some()
    }

    /// One record's wanted values (in `wanted`'s order) as a point and its attributes.
    fn point(&self, vals: &[f64]) -> (DVec3, PointAttributes) {
        let p = DVec3::new(vals[0], vals[1], vals[2]);
        let a = PointAttributes {
            intensity: self.intensity.map_or(0.0, |j| vals[j] as f32),
            colour: self.rgb.map_or([0; 3], |c| {
                c.map(|j| (vals[j] * self.colour_scale).round().clamp(0.0, 255.0) as u8)
            }),
            normal: self.normal.map_or(Vec3::ZERO, |n| {
                Vec3::new(vals[n[0]] as f32, vals[n[1]] as f32, vals[n[2]] as f32)
            }),
        };
        (p, a)
    }
}

/// The vertex records being read: `count` of them from `r`, the bytes read so far.
struct Records<'a> {
    r: &'a mut dyn BufRead,
    count: u64,
    bytes: &'a mut u64,
    progress: ReadProgress<'a>,
}

impl Records<'_> {
    /// Text records, a line each, their values taken off the line one by one.
    fn ascii(&mut self, v: &Vertices, cloud: &mut CloudBuilder) -> Result<(), FormatError> {
        let mut vals = vec![0f64; v.wanted.len()];
        // (property, slot in `wanted`) in the order the line gives them.
        let mut picks: Vec<(usize, usize)> = v.wanted.iter().copied().zip(0..).collect();
        picks.sort_unstable();
        let properties = v.layout.len();
        let mut line = String::new();
        let step = (self.count / 200).max(1);
        for index in 0..self.count {
            line.clear();
            let n = self.r.read_line(&mut line)?;
            if n == 0 {
                return Err(FormatError::Truncated {
                    expected: self.count,
                    found: index,
                });
            }
            *self.bytes += n as u64;
            crate::text_values(&line, &picks, properties, properties, &mut vals).map_err(
                |reason| FormatError::Data {
                    format: "PLY",
                    index,
                    reason,
                },
            )?;
            let (p, a) = v.point(&vals);
            cloud.push_with(p, &a); // keeps only the attributes enabled
            if index % step == 0 {
                (self.progress)(*self.bytes, index);
            }
        }
        Ok(())
    }

    /// Binary records a block at a time, each block's records decoded on every core; no more at
    /// a time than the file holds (`bound` records: one record is smaller than the header that
    /// declares it).
    fn binary(
        &mut self,
        v: &Vertices,
        big: bool,
        bound: u64,
        cloud: &mut CloudBuilder,
    ) -> Result<(), FormatError> {
        let (layout, stride, xyz) = (&v.layout, v.stride, v.xyz);
        let fields: Vec<(usize, Decoder)> = v
            .wanted
            .iter()
            .map(|&k| (layout[k].0, layout[k].1.decoder(big)))
            .collect();
        let value = |record: &[u8], j: usize| {
            let (at, decode) = fields[j];
            decode(&record[at..])
        };
        let coordinates =
            |record: &[u8]| DVec3::new(value(record, 0), value(record, 1), value(record, 2));
        let xyz_at = xyz.map(|k| layout[k].0);
        // The one type of x, y and z when they share it, little-endian.
        let xyz_le =
            Some(layout[xyz[0]].1).filter(|&s| !big && xyz.iter().all(|&k| layout[k].1 == s));
        let per_block = (crate::block_records(stride) as u64)
            .min(self.count.min(bound))
            .max(1);
        let mut block = vec![0u8; per_block as usize * stride];
        let mut index = 0u64;
        while index < self.count {
            let n = (self.count - index).min(per_block) as usize;
            let want = n * stride;
            let got = crate::read_up_to(self.r, &mut block[..want])?;
            if got < want {
                return Err(FormatError::Truncated {
                    expected: self.count,
                    found: index + (got / stride) as u64,
                });
            }
            // x, y and z are in every record: `stride` is at least 3.
            let records = block[..want].par_chunks(stride);
            if v.has_attributes() {
                let decoded: Vec<(DVec3, PointAttributes)> = records
                    .map(|record| {
                        let mut vals = [0f64; MAX_WANTED];
                        for (j, val) in vals[..fields.len()].iter_mut().enumerate() {
                            *val = value(record, j);
                        }
                        v.point(&vals[..fields.len()])
                    })
                    .collect();
                cloud.push_all_with(&decoded);
            } else {
                // The usual layouts (x, y, z all little-endian floats, or all doubles) without
                // a call per value: it is most of the read in the page.
                macro_rules! all_le {
                    ($t:ty) => {
                        records
                            .map(|r| {
                                DVec3::from(xyz_at.map(|a| {
                                    let b = r[a..a + size_of::<$t>()].try_into();
                                    <$t>::from_le_bytes(b.expect("inside the record")) as f64
                                }))
                            })
                            .collect()
                    };
                }
                let decoded: Vec<DVec3> = match xyz_le {
                    Some(Scalar::F32) => all_le!(f32),
                    Some(Scalar::F64) => all_le!(f64),
                    _ => records.map(coordinates).collect(),
                };
                cloud.push_all(decoded);
            }
            *self.bytes += want as u64;
            index += n as u64;
            (self.progress)(*self.bytes, index);
        }
        Ok(())
    }
}

/// Writes points (input coordinates) as binary little-endian x, y, z: `float`, or `double` when
/// the coordinates are large enough (beyond ±10 km) that f32 would lose centimetres.
pub fn write_points(w: &mut dyn Write, offset: DVec3, points: &[Vec3]) -> std::io::Result<()> {
    let double = offset.abs().max_element()
        + points
            .iter()
            .map(|p| p.abs().max_element())
            .fold(0.0, f32::max) as f64
        > 1e4;
    let t = if double { "double" } else { "float" };
    write!(
        w,
        "ply\nformat binary_little_endian 1.0\ncomment written by tankseg\nelement vertex {}\n",
        points.len()
    )?;
    write!(
        w,
        "property {t} x\nproperty {t} y\nproperty {t} z\nend_header\n"
    )?;
    let mut buf = Vec::with_capacity(24 * 65536);
    for chunk in points.chunks(65536) {
        buf.clear();
        for p in chunk {
            let q = offset + p.as_dvec3();
            for c in q.to_array() {
                if double {
                    buf.extend_from_slice(&c.to_le_bytes());
                } else {
                    buf.extend_from_slice(&(c as f32).to_le_bytes());
                }
            }
        }
        w.write_all(&buf)?;
    }
    Ok(())
}

/// The contract's labels PLY: one vertex per input point, input order,
/// `float x, float y, float z, uchar label, ushort instance`, and with `deviation` a
/// `float deviation` (m, NaN off the plates: CloudCompare shows it as a scalar field).
pub fn write_labels(
    w: &mut dyn Write,
    offset: DVec3,
    points: &[Vec3],
    labels: &[u8],
    instances: &[u16],
    deviation: Option<&[f32]>,
) -> std::io::Result<()> {
    assert_eq!(points.len(), labels.len());
    assert_eq!(points.len(), instances.len());
    assert!(deviation.is_none_or(|d| d.len() == points.len()));
    write!(w, "ply\nformat binary_little_endian 1.0\ncomment tankseg labels (see segmentation-output contract)\n")?;
    write!(
        w,
        "element vertex {}\nproperty float x\nproperty float y\nproperty float z\n",
        points.len()
    )?;
    write!(w, "property uchar label\nproperty ushort instance\n")?;
    if deviation.is_some() {
        writeln!(w, "property float deviation")?;
    }
    writeln!(w, "end_header")?;
    let mut buf = Vec::with_capacity(19 * 65536);
    for start in (0..points.len()).step_by(65536) {
        buf.clear();
        let end = (start + 65536).min(points.len());
        for i in start..end {
            let q = offset + points[i].as_dvec3();
            for c in [q.x as f32, q.y as f32, q.z as f32] {
                buf.extend_from_slice(&c.to_le_bytes());
            }
            buf.push(labels[i]);
            buf.extend_from_slice(&instances[i].to_le_bytes());
            if let Some(d) = deviation {
                buf.extend_from_slice(&d[i].to_le_bytes());
            }
        }
        w.write_all(&buf)?;
    }
    Ok(())
}

/// Reads a labels PLY back: points (input coordinates), labels, instances.
pub fn read_labels(r: &mut dyn BufRead) -> Result<crate::LabelledPoints, FormatError> {
    let header = read_header(r)?;
    let el = header
        .elements
        .first()
        .filter(|e| e.name == "vertex")
        .ok_or_else(|| FormatError::Header("PLY", "no vertices".into()))?;
    let names: Vec<&str> = el.properties.iter().map(|p| p.0.as_str()).collect();
    const LABELS: [&str; 5] = ["x", "y", "z", "label", "instance"];
    let with_deviation = names.len() == 6 && names[5] == "deviation";
    if header.encoding != Encoding::BinaryLittle
        || names[..names.len().min(5)] != LABELS
        || !(names.len() == 5 || with_deviation)
    {
        return Err(FormatError::Header(
            "PLY",
            "not a tankseg labels PLY".into(),
        ));
    }
    let (mut pts, mut labels, mut inst) = (Vec::new(), Vec::new(), Vec::new());
    let mut rec = [0u8; 19];
    let rec = &mut rec[..if with_deviation { 19 } else { 15 }];
    for index in 0..el.count {
        r.read_exact(rec).map_err(|_| FormatError::Truncated {
            expected: el.count,
            found: index,
        })?;
        let f = |k: usize| f32::from_le_bytes(rec[k..k + 4].try_into().unwrap()) as f64;
        pts.push(DVec3::new(f(0), f(4), f(8)));
        labels.push(rec[12]);
        inst.push(u16::from_le_bytes([rec[13], rec[14]]));
    }
    Ok((pts, labels, inst))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Property names in any case, attributes too.
    #[test]
    fn upper_case_properties_are_read() {
        let text = "ply\nformat ascii 1.0\nelement vertex 2\nproperty float X\nproperty float Y\n\
                    property float Z\nproperty float Intensity\nend_header\n1 2 3 40\n4 5 6 50\n";
        let c = crate::read_bytes(text.as_bytes(), "u.ply").unwrap();
        assert_eq!(c.points.len(), 2);
        assert_eq!(
            c.offset + c.points[1].as_dvec3(),
            glam::DVec3::new(4.0, 5.0, 6.0)
        );
        // (scaled to 0–1 from the file's range)
        assert_eq!(c.attributes.intensity.as_deref(), Some(&[0.0, 1.0][..]));
    }
    use crate::DECODE_RECORDS;

    fn read_bytes(b: &[u8]) -> Result<Cloud, FormatError> {
        read(
            &mut &b[..],
            Some(b.len() as u64),
            &Budget::default(),
            &mut |_, _| {},
        )
    }

    #[test]
    fn ascii_with_extra_properties_and_faces() {
        let text = "ply\nformat ascii 1.0\nelement vertex 2\nproperty float x\nproperty uchar red\nproperty float y\nproperty float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n1 255 2 3\n4.5 0 5 6\n3 0 1 1\n";
        let c = read_bytes(text.as_bytes()).unwrap();
        let abs: Vec<DVec3> = c.points.iter().map(|p| c.offset + p.as_dvec3()).collect();
        assert_eq!(
            abs,
            vec![DVec3::new(1.0, 2.0, 3.0), DVec3::new(4.5, 5.0, 6.0)]
        );
    }

    #[test]
    fn binary_big_endian_doubles_keep_precision_far_from_origin() {
        let mut b = b"ply\nformat binary_big_endian 1.0\nelement vertex 2\nproperty double x\nproperty double y\nproperty double z\nend_header\n".to_vec();
        for v in [500000.125, 6000000.25, 10.5, 500001.0, 6000001.0, 11.0f64] {
            b.extend_from_slice(&v.to_be_bytes());
        }
        let c = read_bytes(&b).unwrap();
        let q = c.offset + c.points[0].as_dvec3();
        assert!((q - DVec3::new(500000.125, 6000000.25, 10.5)).length() < 1e-6);
    }

    #[test]
    fn round_trip_points_and_labels() {
        let pts = vec![Vec3::new(1.0, 2.0, 3.0), Vec3::new(-4.0, 5.5, 0.25)];
        let mut b = Vec::new();
        write_points(&mut b, DVec3::new(100.0, 0.0, 0.0), &pts).unwrap();
        let c = read_bytes(&b).unwrap();
        assert_eq!(c.points.len(), 2);
        assert!((c.offset + c.points[1].as_dvec3() - DVec3::new(96.0, 5.5, 0.25)).length() < 1e-5);
        let mut b = Vec::new();
        write_labels(&mut b, DVec3::ZERO, &pts, &[3, 255], &[0, 7], None).unwrap();
        let (p, l, i) = read_labels(&mut &b[..]).unwrap();
        assert_eq!(p[1], DVec3::new(-4.0, 5.5, 0.25));
        assert_eq!((l, i), (vec![3, 255], vec![0, 7]));
    }

    /// Binary records over several blocks, each layout's decoder: floats (the fast path), doubles
    /// next to a float (the general one), and attributes; a file cut inside a later block says
    /// how many whole records it holds.
    #[test]
    fn binary_records_over_several_blocks() {
        let n = DECODE_RECORDS + 3;
        let point = |i: usize| DVec3::new(i as f64 * 0.25, -(i as f64), 7.0);
        let header = |props: &str| {
            format!("ply\nformat binary_little_endian 1.0\nelement vertex {n}\n{props}end_header\n")
        };
        let mut floats =
            header("property float x\nproperty float y\nproperty float z\n").into_bytes();
        let mut mixed = header(
            "property double x\nproperty float y\nproperty double z\nproperty ushort intensity\n\
             property uchar red\nproperty uchar green\nproperty uchar blue\n",
        )
        .into_bytes();
        for i in 0..n {
            let p = point(i);
            for v in [p.x, p.y, p.z] {
                floats.extend_from_slice(&(v as f32).to_le_bytes());
            }
            mixed.extend_from_slice(&p.x.to_le_bytes());
            mixed.extend_from_slice(&(p.y as f32).to_le_bytes());
            mixed.extend_from_slice(&p.z.to_le_bytes());
            mixed.extend_from_slice(&(i as u16).to_le_bytes());
            mixed.extend_from_slice(&[(i % 256) as u8, 1, 2]);
        }
        for bytes in [&floats, &mixed] {
            let c = read_bytes(bytes).unwrap();
            assert_eq!(c.points.len(), n);
            for i in [0, 1, DECODE_RECORDS - 1, DECODE_RECORDS, n - 1] {
                let q = c.offset + c.points[i].as_dvec3();
                assert!((q - point(i)).length() < 1e-3, "point {i}: {q}");
            }
        }
        let c = read_bytes(&mixed).unwrap();
        let colour = c.attributes.colour.as_ref().expect("colours read");
        assert_eq!(
            colour[DECODE_RECORDS + 1],
            [((DECODE_RECORDS + 1) % 256) as u8, 1, 2]
        );
        let intensity = c.attributes.intensity.as_ref().expect("intensities read");
        // Scaled over their range, 0–65535 (the u16 wraps after the first block).
        assert_eq!((intensity[0], intensity[DECODE_RECORDS - 1]), (0.0, 1.0));
        assert!((intensity[n - 1] - 2.0 / 65535.0).abs() < 1e-7);
        let cut = &floats[..floats.len() - 12 - 5];
        let e = read_bytes(cut).unwrap_err().to_string();
        assert!(
            e.ends_with(&format!("the data ends after {}", n - 2)),
            "{e}"
        );
    }

    /// Records so wide that a block of [`DECODE_RECORDS`] would not fit in memory (200 000
    /// properties a vertex: 52 GB, which aborted) are read a few at a time, over several blocks.
    #[test]
    fn wide_records_a_few_at_a_time() {
        crate::bounded("ply::tests::wide_records_a_few_at_a_time", 512, || {
            const EXTRA: usize = 200_000;
            let n = 30;
            let mut b = format!(
                "ply\nformat binary_little_endian 1.0\nelement vertex {n}\n\
                 property float x\nproperty float y\nproperty float z\n"
            );
            for k in 0..EXTRA {
                b += &format!("property float p{k}\n");
            }
            b += "end_header\n";
            let mut b = b.into_bytes();
            let point = |i: usize| DVec3::new(i as f64, -(i as f64), 0.5);
            for i in 0..n {
                for v in point(i).to_array() {
                    b.extend_from_slice(&(v as f32).to_le_bytes());
                }
                b.resize(b.len() + 4 * EXTRA, 0);
            }
            let c = read_bytes(&b).unwrap();
            assert_eq!(c.points.len(), n);
            for (i, p) in c.points.iter().enumerate() {
                assert_eq!(c.offset + p.as_dvec3(), point(i));
            }
        });
    }

    #[test]
    fn bad_files_say_what_is_wrong() {
        let msg = |b: &[u8]| read_bytes(b).err().unwrap().to_string();
        assert!(msg(b"PK\x03\x04 zip").contains("not a PLY file"));
        assert!(
            msg(b"ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\n")
                .contains("ends before 'end_header'")
        );
        assert!(msg(
            b"ply\nformat ascii 1.0\nelement vertex 1\nproperty quaternion x\nend_header\n"
        )
        .contains("unknown type 'quaternion'"));
        let truncated = b"ply\nformat binary_little_endian 1.0\nelement vertex 1000000000\nproperty float x\nproperty float y\nproperty float z\nend_header\n\0\0\0\0\0\0\0\0\0\0\0\0";
        assert_eq!(msg(truncated), "the file is truncated: its header announces 1000000000 points but the data ends after 1");
        assert!(msg(b"ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\nproperty float z\nend_header\n1 2 zz\n").contains("'zz' is not a number"));
        assert!(msg(b"ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\nproperty float z\nproperty float w\nend_header\n1 2 3\n").ends_with("point 0: 3 values on the line, 4 expected"));
        assert!(
            msg(b"ply\nformat ascii 1.0\nelement vertex 1\nproperty float a\nend_header\n1\n")
                .contains("no x, y and z")
        );
    }
}
