//! The shared-results bundle (`*.tankseg`, format 2.1, documented in `docs/bundle-format.md`):
//! a report, what the sender typed (title, vessel, tank, date, drawing values, limits, notes), the view,
//! and the labelled cloud with its deviation map, decimated to a point budget, quantised (16 bits
//! per axis, 0.1 mm deviation steps) and deflated. Format 1.x bundles (no deviation) still open.
//!
//! A bundle comes from someone else: every length and count is checked against the bytes that are
//! really there before anything is allocated, and inflation is capped at the size the header
//! announces.

use crate::{FormatError, Labelled, PointLabels};
use glam::{DVec3, Vec3};
use serde::{Deserialize, Serialize};

pub const MAGIC: &[u8; 8] = b"TANKSEG\0";
pub const MAJOR: u16 = 2;
/// 2.1: the inspector's notes; 2.2: the previous survey's findings.
pub const MINOR: u16 = 2;
/// Largest metadata block a reader accepts (a report is a few kB).
const MAX_META_BYTES: u64 = 16 << 20;
/// Largest cloud a reader accepts: well above any budget the writer offers.
pub const MAX_POINTS: u64 = 50_000_000;
/// Bytes per point in the inflated payload: x, y, z (u16 each), label (u8), instance (u16), and
/// from format 2 the deviation (i16).
const fn bytes_per_point(major: u16) -> u64 {
    if major >= 2 {
        11
    } else {
        9
    }
}
/// The deviation's quantum, m: 0.1 mm, so ±3.27 m fit in an i16.
pub const DEVIATION_STEP_M: f32 = 1e-4;
/// The quantised deviation of a point on no plate.
const NO_DEVIATION: i16 = i16::MIN;

/// What the bundle says besides the points (stored as JSON).
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
#[serde(default)]
pub struct Meta {
    /// The contract's report.json, as the sender's tankseg wrote it.
    pub report: serde_json::Value,
    pub info: Info,
    pub cad: Cad,
    /// Permissible distortion limits as typed in the page, mm per limit key
    /// (`DistortionLimits`'s fields): the sender's grading of the findings.
    pub limits: std::collections::BTreeMap<String, String>,
    /// Camera as the sender left it, input coordinates: position, target, up.
    pub view: Option<[[f64; 3]; 3]>,
    pub cloud: CloudInfo,
    /// The inspector's notes (format 2.1; none before).
    pub notes: Vec<Note>,
    /// The previous survey of the tank, its findings and what changed since (format 2.2; none
    /// before, or where no survey was compared): not its points.
    pub previous: Option<Previous>,
}

/// The previous survey a bundle was compared with: its report, what its sender said of it, and
/// the change (`change.json`, docs/change-format.md).
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
#[serde(default)]
pub struct Previous {
    pub report: serde_json::Value,
    pub info: Info,
    pub change: serde_json::Value,
}

/// An inspector's note: a status and words on a finding, a hole or a member, a note at a point of
/// the view, or a measurement between two points. Free text, shown as text, never as markup.
#[derive(Clone, Debug, Default, Serialize, Deserialize, PartialEq)]
#[serde(default)]
pub struct Note {
    /// What it is on: `deformation`, `hole`, `member`, `point` or `measurement`.
    pub on: String,
    /// Which one, as the page keys it: a member's id; a finding's or hole's surface, instance
    /// and centre (input coordinates to the millimetre: regrading reorders the findings, their
    /// places stay); empty for a point or a measurement.
    pub key: String,
    /// What it is on, in words, when the note was made ("inner side, bay between webframes 3
    /// and 4, …").
    pub about: String,
    /// One of [`NOTE_STATUSES`].
    pub status: String,
    pub text: String,
    /// A point note's point, a measurement's two: input coordinates.
    pub points: Vec<[f64; 3]>,
    /// When it was written (ISO 8601, as the page's clock had it).
    pub time: String,
}

/// A note's status: the inspector's word on the finding.
pub const NOTE_STATUSES: [&str; 4] = ["open", "confirmed", "false", "needs_close_up"];
/// What notes may hold: far more than a survey writes, far less than would stall a page.
const MAX_NOTES: usize = 10_000;
const MAX_NOTE_CHARS: usize = 10_000;
const NOTE_TARGETS: [&str; 5] = ["deformation", "hole", "member", "point", "measurement"];

/// The first thing wrong with the notes a bundle carries, in words.
fn check_notes(notes: &[Note]) -> Result<(), String> {
    if notes.len() > MAX_NOTES {
        return Err(format!(
            "it carries {} notes (at most {MAX_NOTES})",
            notes.len()
        ));
    }
    for (k, n) in notes.iter().enumerate() {
        let which = k + 1;
        if !NOTE_TARGETS.contains(&n.on.as_str()) {
            return Err(format!(
                "note {which} is on \"{}\", which is nothing a note can be on",
                n.on
            ));
        }
        if !NOTE_STATUSES.contains(&n.status.as_str()) {
            return Err(format!(
                "note {which} has the status \"{}\" (one of {} expected)",
                n.status,
                NOTE_STATUSES.join(", ")
            ));
        }
        let longest = [&n.key, &n.about, &n.text, &n.time]
            .iter()
            .map(|t| t.chars().count())
            .max();
        if longest > Some(MAX_NOTE_CHARS) || n.points.len() > 2 {
            return Err(format!("note {which} is larger than a note can be"));
        }
        if n.points.iter().flatten().any(|v| !v.is_finite()) {
            return Err(format!("note {which} has a point that is not a number"));
        }
    }
    Ok(())
}

/// Free text the sender typed; shown as text, never as markup.
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
#[serde(default)]
pub struct Info {
    pub title: String,
    pub vessel: String,
    pub tank: String,
    pub date: String,
    /// The survey's header (bundles written before it: empty): the vessel's IMO number, who
    /// inspected, for which class society, and with what scanner.
    pub imo: String,
    pub inspector: String,
    pub class_society: String,
    pub scanner: String,
}

/// Drawing values and tolerance, as typed in the page (text, so "4.85" stays "4.85").
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
#[serde(default)]
pub struct Cad {
    pub webframe_spacing_m: String,
    pub stringer_spacings_m: String,
    /// The stiffener spacing (bundles written before it: empty).
    pub stiffener_spacing_m: String,
    pub tolerance_m: String,
}

#[derive(Clone, Debug, Default, Serialize, Deserialize)]
#[serde(default)]
pub struct CloudInfo {
    /// Points in the bundle, and in the scan it was taken from.
    pub points: u64,
    pub source_points: u64,
    /// Quantisation box, input coordinates.
    pub lo: [f64; 3],
    pub hi: [f64; 3],
}

/// A bundle in memory: points relative to `offset` (the box's low corner), input order kept.
#[derive(Clone, Debug, Default)]
pub struct Bundle {
    pub meta: Meta,
    pub offset: DVec3,
    pub points: Vec<Vec3>,
    pub labels: Vec<u8>,
    pub instances: Vec<u16>,
    /// Per point, the signed deviation from its plate, m (NaN off plates); none in a 1.x bundle.
    pub deviation: Option<Vec<f32>>,
}

/// Indices of an even sample of at most `budget` of `n` points, in input order (a fixed seed: the
/// same scan always gives the same bundle).
pub fn decimate(n: usize, budget: usize) -> Vec<u32> {
    if budget >= n {
        return (0..n as u32).collect();
    }
    let mut order: Vec<u32> = (0..n as u32).collect();
    let mut state = 0x2545_F491_4F6C_DD1Du64;
    for i in 0..budget {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        let j = i + (state % (n - i) as u64) as usize;
        order.swap(i, j);
    }
    order.truncate(budget);
    order.sort_unstable();
    order
}

/// Writes a bundle of `cloud`'s points at `keep` (indices into the cloud; see [`decimate`]);
/// without a deviation map every point is stored as on no plate.
pub fn write(
    out: &mut Vec<u8>,
    mut meta: Meta,
    cloud: Labelled,
    keep: &[u32],
) -> Result<(), FormatError> {
    let Labelled {
        offset,
        points,
        per_point:
            PointLabels {
                labels,
                instances,
                deviation,
            },
    } = cloud;
    let world = |i: u32| offset + points[i as usize].as_dvec3();
    let (mut lo, mut hi) = (DVec3::splat(f64::MAX), DVec3::splat(f64::MIN));
    for &i in keep {
        let p = world(i);
        if p.is_finite() {
            lo = lo.min(p);
            hi = hi.max(p);
        }
    }
    if lo.x > hi.x {
        return Err(FormatError::Other(
            "no valid point to put in the bundle".into(),
        ));
    }
    let span = (hi - lo).max(DVec3::splat(1e-6));
    let n = keep.len();
    let mut raw = Vec::with_capacity(n * bytes_per_point(MAJOR) as usize);
    for axis in 0..3 {
        for &i in keep {
            let p = world(i);
            let t = if p.is_finite() {
                ((p[axis] - lo[axis]) / span[axis]).clamp(0.0, 1.0)
            } else {
                0.0
            };
            raw.extend_from_slice(&((t * 65535.0).round() as u16).to_le_bytes());
        }
    }
    raw.extend(keep.iter().map(|&i| labels[i as usize]));
    for &i in keep {
        raw.extend_from_slice(&instances[i as usize].to_le_bytes());
    }
    for &i in keep {
        let q = deviation
            .map(|d| d[i as usize] / DEVIATION_STEP_M)
            .filter(|q| q.is_finite())
            .map_or(NO_DEVIATION, |q| {
                q.round().clamp(NO_DEVIATION as f32 + 1.0, i16::MAX as f32) as i16
            });
        raw.extend_from_slice(&q.to_le_bytes());
    }
    meta.cloud = CloudInfo {
        points: n as u64,
        source_points: points.len() as u64,
        lo: lo.to_array(),
        hi: hi.to_array(),
    };
    let json = serde_json::to_vec(&meta)
        .map_err(|e| FormatError::Other(format!("cannot encode the bundle: {e}")))?;
    let payload = miniz_oxide::deflate::compress_to_vec(&raw, 6);
    out.extend_from_slice(MAGIC);
    out.extend_from_slice(&MAJOR.to_le_bytes());
    out.extend_from_slice(&MINOR.to_le_bytes());
    out.extend_from_slice(&(json.len() as u32).to_le_bytes());
    out.extend_from_slice(&json);
    out.extend_from_slice(&(payload.len() as u64).to_le_bytes());
    out.extend_from_slice(&payload);
    Ok(())
}

fn corrupt(what: impl Into<String>) -> FormatError {
    FormatError::Other(format!("this .tankseg bundle is damaged: {}", what.into()))
}

/// Reads a bundle; refuses newer major versions and anything inconsistent, with a message.
pub fn read(bytes: &[u8]) -> Result<Bundle, FormatError> {
    if bytes.len() < 16 || &bytes[..8] != MAGIC {
        return Err(FormatError::Other(
            "not a tankseg bundle (no 'TANKSEG' signature)".into(),
        ));
    }
    let major = u16::from_le_bytes([bytes[8], bytes[9]]);
    let minor = u16::from_le_bytes([bytes[10], bytes[11]]);
    if major > MAJOR {
        return Err(FormatError::Other(format!(
            "this bundle was written by a newer tankseg (bundle format {major}.{minor}); this viewer reads format {MAJOR}.x: update tankseg to open it"
        )));
    }
    if major == 0 {
        return Err(corrupt("its format version is 0.x"));
    }
    let meta_len = u32::from_le_bytes(bytes[12..16].try_into().unwrap()) as u64;
    let rest = bytes.len() as u64 - 16;
    if meta_len > MAX_META_BYTES || meta_len + 8 > rest {
        return Err(corrupt(format!(
            "its header announces {meta_len} bytes of metadata, but only {rest} bytes follow"
        )));
    }
    let meta_end = 16 + meta_len as usize;
    let meta: Meta = serde_json::from_slice(&bytes[16..meta_end])
        .map_err(|e| corrupt(format!("its metadata is not valid ({e})")))?;
    check_notes(&meta.notes).map_err(corrupt)?;
    let payload_len = u64::from_le_bytes(bytes[meta_end..meta_end + 8].try_into().unwrap());
    let payload = &bytes[meta_end + 8..];
    if payload_len != payload.len() as u64 {
        return Err(corrupt(format!(
            "it announces {payload_len} bytes of points but holds {} (truncated?)",
            payload.len()
        )));
    }
    let n = meta.cloud.points;
    if n > MAX_POINTS {
        return Err(corrupt(format!(
            "it announces {n} points (at most {MAX_POINTS} are allowed)"
        )));
    }
    // Quantised points deflate 1.5–3×: a far higher ratio is a bomb, refused before inflating.
    crate::check_expansion("bundle", payload_len, n * bytes_per_point(major), 50.0)?;
    let expected = (n * bytes_per_point(major)) as usize;
    let raw =
        miniz_oxide::inflate::decompress_to_vec_with_limit(payload, expected).map_err(|_| {
            corrupt(format!(
                "its points do not unpack to the {n} points it announces"
            ))
        })?;
    if raw.len() != expected {
        return Err(corrupt(format!(
            "its points unpack to {} bytes, {expected} expected for {n} points",
            raw.len()
        )));
    }
    let (lo, hi) = (
        DVec3::from_array(meta.cloud.lo),
        DVec3::from_array(meta.cloud.hi),
    );
    if !lo.is_finite() || !hi.is_finite() || hi.cmplt(lo).any() {
        return Err(corrupt("its bounding box is not valid"));
    }
    let n = n as usize;
    let q = |axis: usize, i: usize| {
        u16::from_le_bytes([raw[2 * (axis * n + i)], raw[2 * (axis * n + i) + 1]]) as f64 / 65535.0
    };
    let span = hi - lo;
    let points = (0..n)
        .map(|i| (DVec3::new(q(0, i), q(1, i), q(2, i)) * span).as_vec3())
        .collect();
    let labels = raw[6 * n..7 * n].to_vec();
    let instances = raw[7 * n..9 * n]
        .chunks_exact(2)
        .map(|c| u16::from_le_bytes([c[0], c[1]]))
        .collect();
    let deviation = (major >= 2).then(|| {
        raw[9 * n..]
            .chunks_exact(2)
            .map(|c| match i16::from_le_bytes([c[0], c[1]]) {
                NO_DEVIATION => f32::NAN,
                q => q as f32 * DEVIATION_STEP_M,
            })
            .collect()
    });
    Ok(Bundle {
        meta,
        offset: lo,
        points,
        labels,
        instances,
        deviation,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample() -> Vec<u8> {
        let offset = DVec3::new(500_000.0, 6_000_000.0, 0.0);
        let points: Vec<Vec3> = (0..10_000)
            .map(|i| Vec3::new(i as f32 * 0.003, (i % 50) as f32 * 0.4, (i % 7) as f32))
            .collect();
        let labels: Vec<u8> = (0..10_000).map(|i| (i % 11) as u8).collect();
        let instances: Vec<u16> = (0..10_000).map(|i| (i % 5) as u16).collect();
        let deviation: Vec<f32> = (0..10_000).map(deviation_of).collect();
        let mut meta = Meta::default();
        meta.info.title = "<script>alert(1)</script>".into();
        meta.cad.webframe_spacing_m = "4.85".into();
        meta.notes = vec![Note {
            on: "point".into(),
            status: "needs_close_up".into(),
            text: "pitting by the <b>drain</b>".into(),
            points: vec![[500_001.25, 6_000_002.5, 3.0]],
            ..Note::default()
        }];
        let keep = decimate(points.len(), 4000);
        let mut out = Vec::new();
        let cloud = Labelled {
            offset,
            points: &points,
            per_point: PointLabels {
                labels: &labels,
                instances: &instances,
                deviation: Some(&deviation),
            },
        };
        write(&mut out, meta, cloud, &keep).unwrap();
        out
    }

    /// Point i's deviation in the sample: on no plate every seventh point, else up to ±0.1 m.
    fn deviation_of(i: u32) -> f32 {
        if i.is_multiple_of(7) {
            f32::NAN
        } else {
            (i as f32 * 0.37).sin() * 0.1
        }
    }

    #[test]
    fn round_trip_within_the_quantisation() {
        let b = read(&sample()).unwrap();
        assert_eq!(b.points.len(), 4000);
        assert_eq!(b.meta.cloud.source_points, 10_000);
        assert_eq!(b.meta.info.title, "<script>alert(1)</script>");
        assert_eq!(b.meta.cad.webframe_spacing_m, "4.85");
        assert_eq!(b.meta.notes.len(), 1);
        assert_eq!(b.meta.notes[0].text, "pitting by the <b>drain</b>");
        assert_eq!(b.meta.notes[0].points, vec![[500_001.25, 6_000_002.5, 3.0]]);
        // Point k of the bundle is input point keep[k]: label i % 11, x = 0.003 i.
        let keep = decimate(10_000, 4000);
        for (k, &i) in keep.iter().enumerate() {
            assert_eq!(b.labels[k], (i % 11) as u8);
            assert_eq!(b.instances[k], (i % 5) as u16);
            let (d, truth) = (b.deviation.as_ref().unwrap()[k], deviation_of(i));
            if truth.is_nan() {
                assert!(d.is_nan());
            } else {
                assert!(
                    (d - truth).abs() <= 0.5 * DEVIATION_STEP_M + 1e-6,
                    "{d} vs {truth}"
                );
            }
            let x = b.offset.x + b.points[k].x as f64;
            assert!(
                (x - (500_000.0 + i as f64 * 0.003)).abs() < 1e-3,
                "quantised to 30 m / 65535"
            );
        }
    }

    #[test]
    fn a_format_1_bundle_opens_without_deviations() {
        // The same bundle as format 1.0 wrote it: no deviation array.
        let good = sample();
        let meta_end = 16 + u32::from_le_bytes(good[12..16].try_into().unwrap()) as usize;
        let raw = miniz_oxide::inflate::decompress_to_vec(&good[meta_end + 8..]).unwrap();
        let payload = miniz_oxide::deflate::compress_to_vec(&raw[..9 * 4000], 6);
        let mut old = good[..meta_end].to_vec();
        old[8..10].copy_from_slice(&1u16.to_le_bytes());
        old.extend_from_slice(&(payload.len() as u64).to_le_bytes());
        old.extend_from_slice(&payload);
        let (a, b) = (read(&old).unwrap(), read(&good).unwrap());
        assert!(a.deviation.is_none());
        assert_eq!((a.labels, a.instances), (b.labels, b.instances));
    }

    #[test]
    fn decimation_is_even_and_ordered() {
        let keep = decimate(1_000_000, 100_000);
        assert_eq!(keep.len(), 100_000);
        assert!(keep.windows(2).all(|w| w[0] < w[1]));
        let first_half = keep.iter().filter(|&&i| i < 500_000).count();
        assert!((first_half as i64 - 50_000).abs() < 1000, "{first_half}");
        assert_eq!(decimate(10, 20).len(), 10);
    }

    #[test]
    fn hostile_bundles_are_refused_with_a_reason() {
        let good = sample();
        let msg = |b: &[u8]| read(b).unwrap_err().to_string();
        assert!(msg(&good[..good.len() - 10]).contains("holds"), "truncated");
        let mut newer = good.clone();
        newer[8] = 3;
        assert!(msg(&newer).contains(&format!("newer tankseg (bundle format 3.{MINOR})")));
        assert!(msg(b"PK\x03\x04 a zip file, not ours").contains("not a tankseg bundle"));
        let mut huge_meta = good.clone();
        huge_meta[12..16].copy_from_slice(&u32::MAX.to_le_bytes());
        assert!(msg(&huge_meta).contains("metadata"));
        // A bundle that claims more points than it holds.
        let b = read(&good).unwrap();
        // The good bundle with its metadata replaced by `meta` (its points as they were).
        let with_meta = |meta: serde_json::Value| {
            let json = serde_json::to_vec(&meta).unwrap();
            let meta_len = u32::from_le_bytes(good[12..16].try_into().unwrap()) as usize;
            let mut lying = good[..12].to_vec();
            lying.extend_from_slice(&(json.len() as u32).to_le_bytes());
            lying.extend_from_slice(&json);
            lying.extend_from_slice(&good[16 + meta_len..]);
            lying
        };
        let claiming = |points: u64| {
            let mut meta = b.meta.clone();
            meta.cloud.points = points;
            msg(&with_meta(serde_json::to_value(&meta).unwrap()))
        };
        // Notes that are not notes.
        let noting = |notes: serde_json::Value| {
            let mut meta = serde_json::to_value(&b.meta).unwrap();
            meta["notes"] = notes;
            read(&with_meta(meta))
                .map(|b| b.meta.notes.len())
                .map_err(|e| e.to_string())
        };
        let note =
            |status: &str, on: &str| serde_json::json!([{"on": on, "status": status, "text": "x"}]);
        assert_eq!(noting(note("confirmed", "deformation")), Ok(1));
        assert!(noting(note("fixed", "deformation"))
            .unwrap_err()
            .contains("note 1 has the status \"fixed\""));
        assert!(noting(note("open", "ship"))
            .unwrap_err()
            .contains("note 1 is on \"ship\""));
        let many = serde_json::Value::Array(vec![note("open", "point")[0].clone(); 10_001]);
        assert!(noting(many).unwrap_err().contains("10001 notes"));
        let far = serde_json::json!([{"on": "point", "status": "open", "points": [[1.0, 2.0, 3.0], [1.0, 2.0, 3.0], [0.0, 0.0, 0.0]]}]);
        assert!(noting(far).unwrap_err().contains("larger than a note"));
        // 49 M points from a few kB: refused before inflating, naming the ratio.
        let bomb = claiming(49_000_000);
        assert!(
            bomb.contains("announce 539000000 bytes of points") && bomb.contains("× the file"),
            "{bomb}"
        );
        // Twice the points it holds: inflation stops at what is really there.
        let lie = claiming(8_000);
        assert!(
            lie.contains("unpack to 44000 bytes, 88000 expected"),
            "{lie}"
        );
    }
}
