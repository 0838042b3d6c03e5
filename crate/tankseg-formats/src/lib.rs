//! Reading scans and writing results. Readers turn bytes into a [`tankseg_core::Cloud`] (metres,
//! f32 relative to an f64 offset, so UTM-sized coordinates keep their precision) and never panic
//! on bad input: every failure is a [`FormatError`] saying what is wrong with the file.
//!
//! [`read`] detects the format from the content (magic bytes), not the file name: PLY, LAS/LAZ,
//! E57, PCD, XYZ/CSV/TXT. Readers stream: the file is never held whole next to the cloud.

pub mod bundle;
pub mod e57;
pub mod fleet;
pub mod las;
pub mod pcd;
pub mod ply;
pub mod ptx;
mod scalar;
pub mod sliced;
pub mod xyz;

use glam::DVec3;
use std::io::{BufReader, Read, Seek, SeekFrom};
use tankseg_core::Cloud;

mod budget;
mod builder;
mod decode;
mod error;
mod format;
mod write;

pub use budget::*;
pub use builder::robust_origin;
pub(crate) use builder::*;
pub(crate) use decode::*;
pub use error::*;
pub use format::*;
pub use write::*;

/// A labels file read back: points (input coordinates), labels and instances, point for point.
pub type LabelledPoints = (Vec<DVec3>, Vec<u8>, Vec<u16>);

/// Progress while reading: (bytes read, points read).
pub type ReadProgress<'a> = &'a mut dyn FnMut(u64, u64);

/// What a reader can read from: a file, or in the browser a `File` read in slices.
/// (`Send + Sync + 'static` because the `las` crate's reader asks for it.)
pub trait Source: Read + Seek + Send + Sync + 'static {}
impl<T: Read + Seek + Send + Sync + 'static> Source for T {}

/// Reads a scan of `len` bytes in whichever format its content says, within `budget`.
pub fn read(
    mut source: impl Source,
    len: u64,
    name: &str,
    budget: &Budget,
    progress: ReadProgress,
) -> Result<Cloud, FormatError> {
    let mut head = vec![0u8; 512];
    let n = read_up_to(&mut source, &mut head)?;
    head.truncate(n);
    if n == 0 {
        return Err(FormatError::Unknown("the file is empty".into()));
    }
    source.seek(SeekFrom::Start(0))?;
    let format = detect(&head, name)?;
    let buffered = |s| BufReader::with_capacity(1 << 20, s);
    let cloud = match format {
        Format::Ply => ply::read(&mut buffered(source), Some(len), budget, progress),
        Format::Las => las::read(buffered(source), len, budget, progress),
        // The e57 crate reads whole pages itself (and seeks often: a buffer would only re-read).
        Format::E57 => e57::read(source, len, budget, progress),
        Format::Pcd => pcd::read(&mut buffered(source), len, budget, progress),
        Format::Ptx => ptx::read(&mut buffered(source), len, budget, progress),
        Format::Xyz => xyz::read(&mut buffered(source), len, budget, progress),
    }?;
    if cloud.points.is_empty() {
        return Err(FormatError::Other(format!(
            "the {} file holds no points",
            format.name()
        )));
    }
    Ok(cloud)
}

/// Reads a scan from disk (any format [`read`] knows), within `budget`.
pub fn read_path(
    path: &std::path::Path,
    budget: &Budget,
    progress: ReadProgress,
) -> Result<Cloud, FormatError> {
    let file = std::fs::File::open(path)?;
    let len = file.metadata()?.len();
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    read(file, len, &name, budget, progress)
}

/// [`read`] on bytes in memory, for the readers' tests.
#[cfg(test)]
pub(crate) fn read_bytes(bytes: &[u8], name: &str) -> Result<Cloud, FormatError> {
    read(
        std::io::Cursor::new(bytes.to_vec()),
        bytes.len() as u64,
        name,
        &Budget::default(),
        &mut |_, _| {},
    )
}

/// Runs a test's `body` in a child process (this test binary, running only `test`, the test's
/// path in the crate) whose heap is capped at `max_mb` and its time at a minute: a reader that
/// regresses to allocating without bound, or to looping, fails the test instead of taking the
/// machine down. The cap is `ulimit -d`, which Linux (since 4.7) applies to every private
/// writable mapping, large allocations included; off Unix the body runs in place.
#[cfg(test)]
pub(crate) fn bounded(test: &str, max_mb: u64, body: impl FnOnce()) {
    const CHILD: &str = "TANKSEG_BOUNDED_TEST";
    if !cfg!(unix) || std::env::var(CHILD).is_ok_and(|t| t == test) {
        return body();
    }
    let mut child = std::process::Command::new("sh")
        .arg("-c")
        .arg(format!("ulimit -d {} && exec \"$0\" \"$@\"", max_mb << 10))
        .arg(std::env::current_exe().unwrap())
        .args([test, "--exact", "--test-threads=1", "--nocapture"])
        .env(CHILD, test)
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let start = std::time::Instant::now();
    while child.try_wait().unwrap().is_none() {
        if start.elapsed().as_secs() >= 60 {
            child.kill().ok();
            break;
        }
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    let out = child.wait_with_output().unwrap();
    let said = |b: &[u8]| String::from_utf8_lossy(b).into_owned();
    let stdout = said(&out.stdout);
    // "1 passed": the filter found the test (a misspelt name runs none, and passes).
    assert!(
        out.status.success() && stdout.contains("1 passed"),
        "{test} within {max_mb} MB and a minute: {} after {:.1} s\n{stdout}{}",
        out.status,
        start.elapsed().as_secs_f64(),
        said(&out.stderr)
    );
}

#[cfg(test)]
mod tests {
    use super::*;
    use tankseg_core::Class;

    /// Every writer's points read back equal (to the format's precision), with the same bounds.
    #[test]
    fn every_format_round_trips() {
        let dir = std::env::temp_dir().join(format!("tankseg-roundtrip-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        // UTM-like coordinates: precision must survive the f32 storage.
        let points: Vec<DVec3> = (0..3000)
            .map(|i| {
                DVec3::new(
                    512_000.0 + i as f64 * 0.0125,
                    6_100_000.0 - (i % 97) as f64 * 0.25,
                    3.5 + (i % 13) as f64,
                )
            })
            .collect();
        for (ext, tolerance) in [
            ("ply", 1e-5),
            ("las", 1e-4),
            ("laz", 1e-4),
            ("e57", 1e-5),
            ("pcd", 1e-5),
            ("xyz", 1e-4),
            ("csv", 1e-4),
        ] {
            // The cloud itself keeps f32 offsets from its origin: ~1e-6 m over a tank's size.
            let path = dir.join(format!("points.{ext}"));
            write_path(&path, &points).unwrap();
            let cloud = read_path(&path, &Budget::default(), &mut |_, _| {}).unwrap();
            assert_eq!(cloud.points.len(), points.len(), "{ext}");
            let worst = cloud
                .points
                .iter()
                .zip(&points)
                .map(|(p, q)| (cloud.offset + p.as_dvec3() - *q).abs().max_element())
                .fold(0.0, f64::max);
            assert!(worst <= tolerance, "{ext}: off by {worst}");
        }
        std::fs::remove_dir_all(&dir).ok();
    }

    #[test]
    fn ply_attributes_intensity_colour_normals() {
        let ascii = "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n\
                     property uchar intensity\nproperty uchar red\nproperty uchar green\nproperty uchar blue\n\
                     property float nx\nproperty float ny\nproperty float nz\nend_header\n\
                     0 0 0 10 255 0 0 0 0 1\n1 0 0 110 0 255 0 1 0 0\n2 0 0 60 1 2 3 0 1 0\n";
        let c = read_bytes(ascii.as_bytes(), "a.ply").unwrap();
        assert_eq!(c.attributes.intensity, Some(vec![0.0, 1.0, 0.5]));
        assert_eq!(
            c.attributes.colour,
            Some(vec![[255, 0, 0], [0, 255, 0], [1, 2, 3]])
        );
        assert_eq!(c.attributes.normals.as_ref().unwrap()[1], glam::Vec3::X);
        // 16-bit colours come down to 8 bits; a file without attributes has none.
        let mut binary = b"ply\nformat binary_little_endian 1.0\nelement vertex 1\nproperty float x\nproperty float y\n\
                           property float z\nproperty ushort red\nproperty ushort green\nproperty ushort blue\nend_header\n".to_vec();
        for v in [1.0f32, 2.0, 3.0] {
            binary.extend_from_slice(&v.to_le_bytes());
        }
        for v in [65535u16, 32896, 0] {
            binary.extend_from_slice(&v.to_le_bytes());
        }
        let c = read_bytes(&binary, "b.ply").unwrap();
        assert_eq!(c.attributes.colour, Some(vec![[255, 128, 0]]));
        assert!(c.attributes.intensity.is_none() && c.attributes.normals.is_none());
        // Float colours (Open3D, some photogrammetry tools) are 0–1.
        let floats = "ply\nformat ascii 1.0\nelement vertex 2\nproperty float x\nproperty float y\nproperty float z\n\
                      property float red\nproperty float green\nproperty float blue\nend_header\n\
                      0 0 0 1.0 0.5 0.0\n1 0 0 0.2 0.4 1\n";
        let c = read_bytes(floats.as_bytes(), "f.ply").unwrap();
        assert_eq!(
            c.attributes.colour,
            Some(vec![[255, 128, 0], [51, 102, 255]])
        );
    }

    #[test]
    fn pcd_attributes_packed_rgb_intensity_normals() {
        let packed = f32::from_bits(0x00_20_40_80);
        let text = format!(
            "VERSION 0.7\nFIELDS x y z rgb intensity normal_x normal_y normal_z\nSIZE 4 4 4 4 4 4 4 4\nTYPE F F F F F F F F\n\
             COUNT 1 1 1 1 1 1 1 1\nWIDTH 2\nHEIGHT 1\nPOINTS 2\nDATA ascii\n1 2 3 {packed:e} 5 0 0 1\n4 5 6 {packed:e} 9 1 0 0\n"
        );
        let c = read_bytes(text.as_bytes(), "a.pcd").unwrap();
        assert_eq!(c.attributes.colour, Some(vec![[0x20, 0x40, 0x80]; 2]));
        assert_eq!(c.attributes.intensity, Some(vec![0.0, 1.0]));
        assert_eq!(c.attributes.normals.as_ref().unwrap()[0], glam::Vec3::Z);
        // PCL's rgba: an unsigned 32-bit 0xAARRGGBB, alpha ignored.
        let rgba =
            "VERSION 0.7\nFIELDS x y z rgba\nSIZE 4 4 4 4\nTYPE F F F U\nCOUNT 1 1 1 1\nWIDTH 2\n\
                    HEIGHT 1\nPOINTS 2\nDATA ascii\n1 2 3 4280303744\n4 5 6 2147483903\n";
        let c = read_bytes(rgba.as_bytes(), "b.pcd").unwrap();
        assert_eq!(
            c.attributes.colour,
            Some(vec![[0x20, 0x40, 0x80], [0x00, 0x00, 0xff]])
        );
    }

    /// An organised cloud (a depth camera's or a scanner's grid, HEIGHT > 1): the grid's cells
    /// with no return hold NaN; the points are the cells that hold one.
    #[test]
    fn pcd_organised_cloud() {
        let text = "VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH 3\nHEIGHT 2\n\
                    VIEWPOINT 0 0 0 1 0 0 0\nPOINTS 6\nDATA ascii\n1 2 3\nnan nan nan\n4 5 6\n7 8 9\nnan nan nan\n10 11 12\n";
        let c = read_bytes(text.as_bytes(), "o.pcd").unwrap();
        let finite: Vec<DVec3> = (0..c.points.len())
            .map(|i| c.offset + c.points[i].as_dvec3())
            .filter(|p| p.is_finite())
            .collect();
        assert_eq!(
            finite,
            [
                [1.0, 2.0, 3.0],
                [4.0, 5.0, 6.0],
                [7.0, 8.0, 9.0],
                [10.0, 11.0, 12.0]
            ]
            .map(DVec3::from)
        );
    }

    #[test]
    fn las_attributes_colour_and_intensity() {
        // The labels writer stores the class colours as 16-bit RGB.
        let points = vec![glam::Vec3::ZERO, glam::Vec3::X];
        let bytes = las::write_labels(
            std::io::Cursor::new(Vec::new()),
            false,
            DVec3::ZERO,
            &points,
            PointLabels {
                labels: &[8, 9],
                instances: &[1, 1],
                deviation: None,
            },
        )
        .unwrap()
        .0
        .into_inner();
        let c = read_bytes(&bytes, "l.las").unwrap();
        assert_eq!(
            c.attributes.colour,
            Some(vec![Class::Webframe.colour(), Class::StringerDeck.colour()])
        );
        assert_eq!(c.attributes.intensity.as_ref().map(Vec::len), Some(2));
    }

    /// A text line of ten million values (20 MB) costs about its length: its values are taken
    /// one at a time. The read, the text included, fits in 80 MB; it is held to 192 (the PLY and
    /// PCD readers listed the values, 16 bytes each, and needed over 300; XYZ took them one at a
    /// time already).
    #[test]
    fn a_long_line_costs_its_length() {
        bounded("tests::a_long_line_costs_its_length", 192, || {
            const ZEROS: usize = 10_000_000;
            let ply = "ply\nformat ascii 1.0\nelement vertex 2\nproperty float x\n\
                       property float y\nproperty float z\nend_header\n";
            let pcd = "VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\n\
                       WIDTH 2\nHEIGHT 1\nPOINTS 2\nDATA ascii\n";
            for (name, header) in [("l.ply", ply), ("l.pcd", pcd), ("l.xyz", "")] {
                let mut text = String::with_capacity(header.len() + 2 * ZEROS + 20);
                text += header;
                text += "1 2 3";
                (0..ZEROS).for_each(|_| text += " 0");
                text += "\n4 5 6\n";
                let len = text.len() as u64;
                let source = std::io::Cursor::new(text.into_bytes());
                let cloud = read(source, len, name, &Budget::default(), &mut |_, _| {}).unwrap();
                let points: Vec<DVec3> = cloud
                    .points
                    .iter()
                    .map(|p| cloud.offset + p.as_dvec3())
                    .collect();
                let want = [DVec3::new(1.0, 2.0, 3.0), DVec3::new(4.0, 5.0, 6.0)];
                assert_eq!(points, want, "{name}");
            }
        });
    }

    #[test]
    fn detection_by_content() {
        assert_eq!(
            detect(b"ply\nformat ascii 1.0\n", "a.las").unwrap(),
            Format::Ply
        );
        assert_eq!(detect(b"LASF\x00\x00", "a.ply").unwrap(), Format::Las);
        assert_eq!(detect(b"ASTM-E57\x00", "scan").unwrap(), Format::E57);
        assert_eq!(
            detect(b"# .PCD v0.7\nVERSION 0.7\n", "x").unwrap(),
            Format::Pcd
        );
        assert_eq!(detect(b"x,y,z\n1,2,3\n", "x.txt").unwrap(), Format::Xyz);
        assert_eq!(
            detect(b"\x89PNG\r\n\x1a\n", "photo.png")
                .unwrap_err()
                .to_string(),
            "not a point-cloud format tankseg reads (PLY, LAS/LAZ, E57, PCD, PTX, XYZ/CSV/TXT)"
        );
        // Named like a format it is not: the signature it lacks, from FORMATS.
        let named = |name: &str| detect(b"\x89PNG\r\n", name).unwrap_err().to_string();
        assert_eq!(
            named("a.ply"),
            "the file is named .ply but is not PLY (no 'ply' signature)"
        );
        assert_eq!(
            named("b.PCD"),
            "the file is named .pcd but is not PCD (no '# .PCD' or 'VERSION' or 'FIELDS' header)"
        );
        assert_eq!(
            named("c.pts"),
            "the file is named .pts but is not a text file of coordinates (no line of numbers)"
        );
        // A PCD header without its comment line is still one.
        assert_eq!(detect(b"\n  FIELDS x y z\n", "x").unwrap(), Format::Pcd);
    }
}
