//! E57 (ASTM E2807) through the `e57` crate: every scan in the file, each with its pose applied;
//! Cartesian or spherical coordinates (converted); points flagged invalid, or only a direction,
//! are skipped — they have no position.

use crate::{Budget, CloudBuilder, FormatError, PointAttributes, ReadProgress, Source};
use e57::{CartesianCoordinate, E57Reader, PointCloud, RecordDataType};
use glam::DVec3;
use std::io::SeekFrom;
use tankseg_core::Cloud;

fn error(e: e57::Error) -> FormatError {
    FormatError::Other(format!("bad E57 file: {e}"))
}

/// The most a scan's values may unpack to, against its binary section's bytes: each unpacks to
/// 8 bytes (an f64 or i64 in the `e57` crate), and scanners store them as doubles (1×), floats
/// (2×) or scaled integers of 12–24 bits (3–5×), a few fixed ones (0 bits) at most beside them.
const MAX_EXPANSION: f64 = 100.0;

/// Refuses a scan the `e57` crate cannot read in memory linear in the file: one whose values
/// all take 0 bits (integers whose minimum is their maximum: the crate cannot count its records
/// off the data and fills its queues without end), or one announcing more records than its
/// binary section could plausibly hold.
fn check_scans(
    source: &mut impl Source,
    len: u64,
    page: u64,
    scans: &[PointCloud],
) -> Result<(), FormatError> {
    let fixed = |t: &RecordDataType| match *t {
        RecordDataType::ScaledInteger { min, max, .. } | RecordDataType::Integer { min, max } => {
            min == max
        }
        _ => false,
    };
    for (k, scan) in scans.iter().enumerate() {
        if scan.records > 0 && scan.prototype.iter().all(|r| fixed(&r.data_type)) {
            return Err(FormatError::Other(format!(
                "bad E57 file: every value of scan {} takes 0 bits (each type's minimum is \
                 its maximum), so its data cannot say how many records it holds",
                k + 1
            )));
        }
        // A section the file does not hold is left to the crate to report.
        if let Ok(section) = section_length(source, page, scan.file_offset) {
            let unpacked = scan.records.saturating_mul(8 * scan.prototype.len() as u64);
            crate::check_expansion("E57", section.min(len), unpacked, MAX_EXPANSION)?;
        }
    }
    Ok(())
}

/// The logical length of the binary section whose header is at physical offset `at` (its
/// second field), read across the checksums that end every page of `page` bytes.
fn section_length(source: &mut impl Source, page: u64, at: u64) -> std::io::Result<u64> {
    // The crate opened the file: `page` is more than the checksum's 4 bytes.
    let payload = page - 4;
    // As the crate maps a physical offset to a logical one.
    let mut logical = at - at / page * 4;
    let mut header = [0u8; 16];
    let mut done = 0;
    while done < header.len() {
        let n = ((payload - logical % payload) as usize).min(header.len() - done);
        source.seek(SeekFrom::Start(
            logical / payload * page + logical % payload,
        ))?;
        source.read_exact(&mut header[done..done + n])?;
        done += n;
        logical += n as u64;
    }
    Ok(u64::from_le_bytes(header[8..].try_into().expect("8 bytes")))
}

/// `len` (the file's size) turns points read into approximate bytes for the progress bar.
pub fn read(
    mut source: impl Source,
    len: u64,
    budget: &Budget,
    progress: ReadProgress,
) -> Result<Cloud, FormatError> {
    // Opened twice: the scans' sections are checked in the file before the crate reads them.
    let (scans, page) = {
        let reader = E57Reader::new(&mut source).map_err(error)?;
        (reader.pointclouds(), reader.header().page_size)
    };
    if scans.is_empty() {
        return Err(FormatError::Other(
            "the E57 file holds no point cloud".into(),
        ));
    }
    check_scans(&mut source, len, page, &scans)?;
    source.seek(SeekFrom::Start(0))?;
    let mut reader = E57Reader::new(source).map_err(error)?;
    let total: u64 = scans.iter().map(|s| s.records).sum();
    budget.check(total)?;
    // The header's record counts are claims: reserve no more than the file could plausibly hold.
    let mut cloud = CloudBuilder::with_capacity(total.min(len / 4).min(1 << 28) as usize);
    // Attributes only when every scan has them (they must stay point for point).
    cloud.enable(
        scans.iter().all(|s| s.has_intensity()),
        scans.iter().all(|s| s.has_color()),
        false,
    );
    let mut seen = 0u64;
    for scan in &scans {
        let mut points = reader.pointcloud_simple(scan).map_err(error)?;
        points.spherical_to_cartesian(true);
        points.apply_pose(true);
        points.normalize_color(true);
        points.normalize_intensity(true);
        for p in points {
            let p = p.map_err(error)?;
            if let CartesianCoordinate::Valid { x, y, z } = p.cartesian {
                let a = PointAttributes {
                    intensity: p.intensity.unwrap_or(0.0),
                    colour: p.color.map_or([0; 3], |c| {
                        [c.red, c.green, c.blue]
                            .map(|v| (v * 255.0).round().clamp(0.0, 255.0) as u8)
                    }),
                    ..Default::default()
                };
                cloud.push_with(DVec3::new(x, y, z), &a);
            }
            seen += 1;
            if seen.is_multiple_of(100_000) {
                progress(
                    (len as f64 * seen as f64 / total.max(1) as f64) as u64,
                    seen,
                );
            }
        }
    }
    progress(
        (len as f64 * seen as f64 / total.max(1) as f64) as u64,
        seen,
    );
    Ok(cloud.finish())
}

/// Writes scans (points in each scan's own frame, with its pose: rotation quaternion w, x, y, z
/// and translation) as an E57 file of Cartesian doubles. For tests and fixtures.
pub fn write<W: std::io::Read + std::io::Write + std::io::Seek>(
    w: W,
    scans: &[(Vec<DVec3>, [f64; 4], [f64; 3])],
) -> Result<(), FormatError> {
    use e57::{
        Quaternion, Record, RecordDataType, RecordName, RecordValue, Transform, Translation,
    };
    let mut writer = e57::E57Writer::new(w, "tankseg-fixture").map_err(error)?;
    for (i, (points, q, t)) in scans.iter().enumerate() {
        let double = RecordDataType::Double {
            min: None,
            max: None,
        };
        let prototype = [
            RecordName::CartesianX,
            RecordName::CartesianY,
            RecordName::CartesianZ,
        ]
        .into_iter()
        .map(|name| Record {
            name,
            data_type: double.clone(),
        })
        .collect();
        let mut pc = writer
            .add_pointcloud(&format!("scan-{i}"), prototype)
            .map_err(error)?;
        pc.set_transform(Some(Transform {
            rotation: Quaternion {
                w: q[0],
                x: q[1],
                y: q[2],
                z: q[3],
            },
            translation: Translation {
                x: t[0],
                y: t[1],
                z: t[2],
            },
        }));
        for p in points {
            pc.add_point(vec![
                RecordValue::Double(p.x),
                RecordValue::Double(p.y),
                RecordValue::Double(p.z),
            ])
            .map_err(error)?;
        }
        pc.finalize().map_err(error)?;
    }
    writer.finalize().map_err(error)
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::io::Cursor;

    #[test]
    fn every_scan_with_its_pose() {
        let a: Vec<DVec3> = (0..500)
            .map(|i| DVec3::new(i as f64 * 0.01, 0.0, 1.0))
            .collect();
        let b: Vec<DVec3> = (0..300)
            .map(|i| DVec3::new(1.0, i as f64 * 0.01, 0.0))
            .collect();
        // Scan b turned 90° about z and moved 10 m along x.
        let s = std::f64::consts::FRAC_1_SQRT_2;
        let mut buf = Cursor::new(Vec::new());
        write(
            &mut buf,
            &[
                (a.clone(), [1.0, 0.0, 0.0, 0.0], [0.0; 3]),
                (b, [s, 0.0, 0.0, s], [10.0, 0.0, 0.0]),
            ],
        )
        .unwrap();
        let cloud = crate::read_bytes(buf.get_ref(), "x.e57").unwrap();
        assert_eq!(cloud.points.len(), 800);
        let p = |i: usize| cloud.offset + cloud.points[i].as_dvec3();
        assert!((p(499) - a[499]).length() < 1e-5);
        // b[299] = (1, 2.99, 0) → rotated (-2.99, 1, 0) → moved (7.01, 1, 0).
        assert!(
            (p(799) - DVec3::new(7.01, 1.0, 0.0)).length() < 1e-5,
            "{}",
            p(799)
        );
    }

    /// Writes one scan with the given prototype and rows of values.
    fn write_raw(prototype: Vec<e57::Record>, rows: &[Vec<e57::RecordValue>]) -> Vec<u8> {
        write_edited(prototype, rows, |xml| xml)
    }

    /// [`write_raw`], its XML (which describes the scan) edited before it is written.
    fn write_edited(
        prototype: Vec<e57::Record>,
        rows: &[Vec<e57::RecordValue>],
        edit: impl Fn(String) -> String,
    ) -> Vec<u8> {
        let mut buf = Cursor::new(Vec::new());
        let mut writer = e57::E57Writer::new(&mut buf, "test").unwrap();
        let mut pc = writer.add_pointcloud("scan", prototype).unwrap();
        for r in rows {
            pc.add_point(r.clone()).unwrap();
        }
        pc.finalize().unwrap();
        writer.finalize_customized_xml(|xml| Ok(edit(xml))).unwrap();
        drop(writer);
        buf.into_inner()
    }

    /// x, y and z as the given type, and `n` rows of `value` for each.
    fn xyz_scan(
        data_type: e57::RecordDataType,
        value: e57::RecordValue,
        n: usize,
    ) -> (Vec<e57::Record>, Vec<Vec<e57::RecordValue>>) {
        use e57::RecordName as N;
        let prototype = [N::CartesianX, N::CartesianY, N::CartesianZ]
            .into_iter()
            .map(|name| e57::Record {
                name,
                data_type: data_type.clone(),
            })
            .collect();
        (prototype, vec![vec![value; 3]; n])
    }

    /// x, y and z as integers whose minimum is their maximum take 0 bits each: the `e57` crate,
    /// unable to count records off the data, filled its queues without end (8.9 GB, and on).
    /// Refused; written as 1-bit integers, the XML then made them 0-bit.
    #[test]
    fn values_of_0_bits_are_refused() {
        crate::bounded("e57::tests::values_of_0_bits_are_refused", 256, || {
            let one_bit = e57::RecordDataType::ScaledInteger {
                min: 0,
                max: 1,
                scale: 0.001,
                offset: 0.0,
            };
            let (prototype, rows) = xyz_scan(one_bit, e57::RecordValue::ScaledInteger(0), 100);
            let bytes = write_edited(prototype, &rows, |xml| {
                assert_eq!(xml.matches("maximum=\"1\"").count(), 3);
                xml.replace("maximum=\"1\"", "maximum=\"0\"")
            });
            let e = crate::read_bytes(&bytes, "x.e57").unwrap_err().to_string();
            assert!(e.contains("every value of scan 1 takes 0 bits"), "{e}");
        });
    }

    /// A scan announcing 50 M points of three doubles (1.2 GB) from a binary section of 24 KB
    /// is refused before it is read, naming the ratio.
    #[test]
    fn an_implausible_record_count_is_refused() {
        let double = e57::RecordDataType::Double {
            min: None,
            max: None,
        };
        let (prototype, rows) = xyz_scan(double.clone(), e57::RecordValue::Double(1.5), 1000);
        let bytes = write_edited(prototype, &rows, |xml| {
            assert!(xml.contains("recordCount=\"1000\""));
            xml.replace("recordCount=\"1000\"", "recordCount=\"50000000\"")
        });
        let e = crate::read_bytes(&bytes, "x.e57").unwrap_err().to_string();
        assert!(
            e.starts_with("the E57 file's 24") && e.contains("announce 1200000000 bytes"),
            "{e}"
        );
        // As written, the count is what the section holds.
        let (prototype, rows) = xyz_scan(double, e57::RecordValue::Double(1.5), 1000);
        assert_eq!(read_bytes(write_raw(prototype, &rows)).points.len(), 1000);
    }

    fn read_bytes(bytes: Vec<u8>) -> Cloud {
        crate::read_bytes(&bytes, "x.e57").unwrap()
    }

    /// Intensity (as a scanner's 12-bit integers) and colour (8-bit per channel) come with the
    /// points: intensity scaled to 0–1 over the range the file declares, colour as stored.
    #[test]
    fn intensity_and_colour() {
        use e57::{Record, RecordDataType as T, RecordName as N, RecordValue as V};
        let double = T::Double {
            min: None,
            max: None,
        };
        let channel = T::Integer { min: 0, max: 255 };
        let mut prototype: Vec<Record> = [N::CartesianX, N::CartesianY, N::CartesianZ]
            .into_iter()
            .map(|name| Record {
                name,
                data_type: double.clone(),
            })
            .collect();
        prototype.push(Record {
            name: N::Intensity,
            data_type: T::Integer { min: 0, max: 4095 },
        });
        for name in [N::ColorRed, N::ColorGreen, N::ColorBlue] {
            prototype.push(Record {
                name,
                data_type: channel.clone(),
            });
        }
        let rows: Vec<Vec<V>> = (0..4)
            .map(|i| {
                vec![
                    V::Double(i as f64),
                    V::Double(2.0),
                    V::Double(3.0),
                    V::Integer([0, 4095, 1365, 2730][i]),
                    V::Integer([255, 0, 10, 200][i]),
                    V::Integer([0, 255, 20, 100][i]),
                    V::Integer([0, 0, 30, 50][i]),
                ]
            })
            .collect();
        let cloud = read_bytes(write_raw(prototype, &rows));
        assert_eq!(cloud.points.len(), 4);
        let intensity = cloud.attributes.intensity.as_ref().expect("intensity read");
        for (got, want) in intensity.iter().zip([0.0, 1.0, 1.0 / 3.0, 2.0 / 3.0]) {
            assert!((got - want).abs() < 1e-3, "{intensity:?}");
        }
        assert_eq!(
            cloud.attributes.colour,
            Some(vec![[255, 0, 0], [0, 255, 0], [10, 20, 30], [200, 100, 50]])
        );
    }

    #[test]
    fn spherical_coordinates_and_invalid_points() {
        use e57::{Record, RecordDataType as T, RecordName as N, RecordValue as V};
        let double = || T::Double {
            min: None,
            max: None,
        };
        let spherical = vec![
            Record {
                name: N::SphericalRange,
                data_type: double(),
            },
            Record {
                name: N::SphericalAzimuth,
                data_type: double(),
            },
            Record {
                name: N::SphericalElevation,
                data_type: double(),
            },
        ];
        let quarter = std::f64::consts::FRAC_PI_2;
        let c = read_bytes(write_raw(
            spherical,
            &[
                vec![V::Double(2.0), V::Double(quarter), V::Double(0.0)],
                vec![V::Double(3.0), V::Double(0.0), V::Double(quarter)],
            ],
        ));
        let p = |i: usize| c.offset + c.points[i].as_dvec3();
        assert!(
            (p(0) - DVec3::new(0.0, 2.0, 0.0)).length() < 1e-6,
            "{}",
            p(0)
        );
        assert!(
            (p(1) - DVec3::new(0.0, 0.0, 3.0)).length() < 1e-6,
            "{}",
            p(1)
        );

        // cartesianInvalidState 2: the point has no position and is skipped; 0 is kept.
        let mut cartesian: Vec<Record> = [N::CartesianX, N::CartesianY, N::CartesianZ]
            .into_iter()
            .map(|name| Record {
                name,
                data_type: double(),
            })
            .collect();
        cartesian.push(Record {
            name: N::CartesianInvalidState,
            data_type: T::Integer { min: 0, max: 2 },
        });
        let row = |x: f64, state: i64| {
            vec![
                V::Double(x),
                V::Double(0.0),
                V::Double(0.0),
                V::Integer(state),
            ]
        };
        let rows: Vec<_> = (0..300)
            .map(|i| row(i as f64, if i % 3 == 1 { 2 } else { 0 }))
            .collect();
        let c = read_bytes(write_raw(cartesian, &rows));
        assert_eq!(c.points.len(), 200);
        assert!(((c.offset + c.points[1].as_dvec3()).x - 2.0).abs() < 1e-9);
    }

    #[test]
    fn a_broken_page_is_an_error() {
        let a: Vec<DVec3> = (0..5000)
            .map(|i| DVec3::new(i as f64 * 0.01, 0.0, 1.0))
            .collect();
        let mut buf = Cursor::new(Vec::new());
        write(&mut buf, &[(a, [1.0, 0.0, 0.0, 0.0], [0.0; 3])]).unwrap();
        let mut bytes = buf.into_inner();
        bytes[2000] ^= 0xff; // inside the first data page: its CRC no longer matches
        let e = crate::read_bytes(&bytes, "x.e57").unwrap_err();
        assert!(e.to_string().starts_with("bad E57 file"), "{e}");
    }
}
