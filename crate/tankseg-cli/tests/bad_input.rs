//! Every kind of bad input gets a clear message and a non-zero exit, never a panic.

use glam::Vec3;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::time::Duration;
use tankseg_synth::{ScanParams, TankLayout};
use tankseg_tests::bound::output_within;

/// Every command here takes seconds at most: two minutes is a hang.
fn tankseg(args: &[&str]) -> Output {
    output_within(
        Command::new(env!("CARGO_BIN_EXE_tankseg")).args(args),
        Duration::from_secs(120),
    )
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

fn write_ply(path: &Path, points: &[Vec3]) {
    let mut f = std::io::BufWriter::new(std::fs::File::create(path).unwrap());
    tankseg_formats::ply::write_points(&mut f, Default::default(), points).unwrap();
}

fn small_tank(points: usize) -> Vec<Vec3> {
    tankseg_synth::generate(
        &TankLayout::default(),
        &ScanParams {
            points,
            ..Default::default()
        },
        tankseg_core::Side::Port,
    )
    .unwrap()
    .points
}

/// The message of a run refused as unusable input (exit 2).
fn failure(o: &Output) -> String {
    failure_with(o, 2)
}

/// The message of a run that failed with the exit `code` the contract gives its kind of failure.
fn failure_with(o: &Output, code: i32) -> String {
    assert!(!o.status.success(), "should fail: {}", stdout(o));
    assert_eq!(o.status.code(), Some(code), "{}", stderr(o));
    let e = stderr(o);
    assert!(!e.contains("panicked"), "{e}");
    e
}

fn tmp(dir: &tempfile::TempDir, name: &str) -> PathBuf {
    dir.path().join(name)
}

/// The message of `tankseg segment x.ply --config` with a config file of `json` (x.ply is
/// missing: a config that loads lets the run go on to say so).
fn with_config(json: &str) -> String {
    let dir = tempfile::tempdir().unwrap();
    let cfg = tmp(&dir, "cfg.json");
    std::fs::write(&cfg, json).unwrap();
    failure(&tankseg(&[
        "segment",
        "x.ply",
        "--side",
        "port",
        "--config",
        cfg.to_str().unwrap(),
    ]))
}

#[test]
fn missing_file() {
    let e = failure(&tankseg(&[
        "segment",
        "/nonexistent/scan.ply",
        "--side",
        "port",
    ]));
    assert!(
        e.contains("/nonexistent/scan.ply: cannot read the file"),
        "{e}"
    );
}

#[test]
fn unknown_side() {
    let e = stderr(&tankseg(&["segment", "x.ply", "--side", "portside"]));
    assert!(
        e.contains("unknown tank side 'portside': use 'port' or 'starboard'"),
        "{e}"
    );
}

/// `--up` takes an axis or auto, and says which when given something else; a config's own
/// `frame.up` is an axis too.
#[test]
fn unknown_up_axis() {
    let o = tankseg(&["segment", "x.ply", "--side", "port", "--up", "w"]);
    assert_eq!(o.status.code(), Some(2));
    let e = stderr(&o);
    assert!(
        e.contains("'w' is no axis: auto, z, -z, y, -y, x, -x"),
        "{e}"
    );
    // A negative axis as the help writes it (`--up -z`), not taken for a flag: the run goes on to
    // the scan, missing here.
    let e = failure(&tankseg(&[
        "segment", "x.ply", "--side", "port", "--up", "-z",
    ]));
    assert!(e.contains("x.ply: cannot read the file"), "{e}");
    let e = with_config(r#"{"frame": {"up": "up"}}"#);
    assert!(e.contains("unknown axis `up`"), "{e}");
}

/// A text file's lines that are not points are skipped and said, its cut last line left out and
/// said, in convert and in segment's report (the reader's notes are the report's warnings).
#[test]
fn a_text_file_with_bad_and_cut_lines_says_so() {
    let dir = tempfile::tempdir().unwrap();
    let p = tmp(&dir, "cut.xyz");
    let mut text = String::from("x y z\n");
    for q in small_tank(20_000) {
        text += &format!("{:.4} {:.4} {:.4}\n", q.x, q.y, q.z);
    }
    text += "not a point\n1.5 2.5";
    std::fs::write(&p, &text).unwrap();
    let out = tmp(&dir, "out.ply");
    let o = tankseg(&["convert", p.to_str().unwrap(), out.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    let e = stderr(&o);
    assert!(
        e.contains("warning: 1 lines of the text file are not points and were skipped (the first, line 20002: 'not a point')"),
        "{e}"
    );
    assert!(
        e.contains("warning: the text file's last line is cut off ('1.5 2.5')"),
        "{e}"
    );
    assert!(e.contains("wrote 20000 points"), "{e}");
    let report = tmp(&dir, "r.json");
    let o = tankseg(&[
        "segment",
        p.to_str().unwrap(),
        "--side",
        "port",
        "--report",
        report.to_str().unwrap(),
    ]);
    let json = std::fs::read_to_string(&report).unwrap_or_default();
    assert!(
        json.contains("last line is cut off"),
        "{}\n{json}",
        stderr(&o)
    );
}

#[test]
fn truncated_file() {
    let dir = tempfile::tempdir().unwrap();
    let p = tmp(&dir, "t.ply");
    write_ply(&p, &small_tank(20_000));
    let bytes = std::fs::read(&p).unwrap();
    std::fs::write(&p, &bytes[..bytes.len() / 2]).unwrap();
    let e = segment_refused(&p);
    assert!(
        e.contains(
            "the file is truncated: its header announces 20000 points but the data ends after"
        ),
        "{e}"
    );
}

#[test]
fn too_few_points() {
    let dir = tempfile::tempdir().unwrap();
    let p = tmp(&dir, "few.ply");
    write_ply(&p, &small_tank(20_000)[..500]);
    let e = segment_refused(&p);
    assert!(
        e.contains("the scan has only 500 valid points; at least 10000 are needed"),
        "{e}"
    );
}

/// Copies of one point are refused at once, saying what they are (they once cost the search N²
/// distances: 41 s for 100 000 copies, 1 000 000 never finished).
#[test]
fn copies_of_one_point() {
    let dir = tempfile::tempdir().unwrap();
    let p = tmp(&dir, "same.ply");
    write_ply(&p, &vec![Vec3::new(1.0, 2.0, 3.0); 300_000]);
    let e = segment_refused(&p);
    assert!(
        e.contains("the scan has only 0 valid points (299949 more only repeat others"),
        "{e}"
    );
}

/// Decompression bombs are refused from their headers, naming the expansion (a 1.8 MB LAZ once
/// grew to 4.6 GB, a 12 MB compressed PCD to 2 GB).
#[test]
fn decompression_bombs() {
    let dir = tempfile::tempdir().unwrap();
    let same = vec![glam::DVec3::new(1.0, 2.0, 3.0); 200_000];
    let laz = tmp(&dir, "bomb.laz");
    tankseg_formats::write_path(&laz, &same).unwrap();
    let e = segment_refused(&laz);
    assert!(
        e.contains("bytes of points (") && e.contains("more than any point cloud compresses"),
        "{e}"
    );
    // A PCD packed as far as LZF goes (88x) is no bomb: its header's points, within the budget,
    // bound what it unpacks to (organised clouds' rows of NaN reach 30-85x: PCL's capture0001).
    let pcd = tmp(&dir, "packed.pcd");
    std::fs::write(&pcd, lzf_bomb(200_000)).unwrap();
    let out = tmp(&dir, "packed.xyz");
    let o = tankseg(&["convert", pcd.to_str().unwrap(), out.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(
        std::fs::read_to_string(&out).unwrap().lines().count(),
        200_000
    );
    // Over the point budget it is refused from its header, before unpacking.
    let e = failure_with(
        &tankseg(&[
            "convert",
            pcd.to_str().unwrap(),
            out.to_str().unwrap(),
            "--max-points",
            "100000",
        ]),
        4,
    );
    assert!(
        e.contains("this scan holds 200000 points, more than the budget of 100000"),
        "{e}"
    );
}

/// A binary_compressed PCD of `n` points (1, 1, 1) whose LZF stream is one 4-byte literal and then
/// back-references of the longest kind: 264 bytes for every 3, the most LZF expands.
fn lzf_bomb(n: usize) -> Vec<u8> {
    let mut out = format!(
        "VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH {n}\nHEIGHT 1\n\
         POINTS {n}\nDATA binary_compressed\n"
    )
    .into_bytes();
    let one = 1.0f32.to_le_bytes();
    let mut stream = vec![3u8];
    stream.extend_from_slice(&one);
    let mut left = 12 * n - 4;
    while left > 0 {
        // A back-reference copies 2 to 264 bytes from 4 back (one value); a lone byte is a literal.
        if left == 1 {
            stream.extend_from_slice(&[0, one[(12 * n - 1) % 4]]);
            break;
        }
        let len = left.min(264);
        if len < 9 {
            stream.extend_from_slice(&[((len - 2) << 5) as u8, 3]);
        } else {
            stream.extend_from_slice(&[0xe0, (len - 9) as u8, 3]);
        }
        left -= len;
    }
    out.extend_from_slice(&(stream.len() as u32).to_le_bytes());
    out.extend_from_slice(&((12 * n) as u32).to_le_bytes());
    out.extend_from_slice(&stream);
    out
}

/// A scan over the memory budget is refused before it is read, saying what it needs.
#[test]
fn over_the_point_budget() {
    let dir = tempfile::tempdir().unwrap();
    let ply = tmp(&dir, "tank.ply");
    write_ply(&ply, &small_tank(20_000));
    let args = [
        "segment",
        ply.to_str().unwrap(),
        "--side",
        "port",
        "--max-points",
        "5000",
    ];
    let e = failure_with(&tankseg(&args), 4);
    assert!(
        e.contains("this scan holds 20000 points, more than the budget of 5000")
            && e.contains("--max-points"),
        "{e}"
    );
    // A header announcing 50 M points against a budget of 20 M: refused from the header, with
    // the memory model's figures (a sample segmented, every point labelled). The file is as long
    // as its header says, sparse: nothing of it is read.
    let big = tmp(&dir, "big.ply");
    let header = "ply\nformat binary_little_endian 1.0\nelement vertex 50000000\nproperty float x\nproperty float y\nproperty float z\nend_header\n";
    std::fs::write(&big, header).unwrap();
    let f = std::fs::OpenOptions::new().write(true).open(&big).unwrap();
    f.set_len(header.len() as u64 + 50_000_000 * 12).unwrap();
    let e = failure_with(
        &tankseg(&[
            "segment",
            big.to_str().unwrap(),
            "--side",
            "port",
            "--max-points",
            "20000000",
        ]),
        4,
    );
    let sample = tankseg_core::Config::default().sampling.max_points as u64;
    let gb = |points: u64| {
        format!(
            "{:.1}",
            tankseg_core::bytes_needed(points, sample) as f64 / 1e9
        )
    };
    let expected = format!(
        "this scan holds 50000000 points, more than the budget of 20000000 (segmenting takes about {} GB, the budget {} GB)",
        gb(50_000_000),
        gb(20_000_000)
    );
    assert!(e.contains(&expected), "{e}\nexpected: {expected}");
    // A text file has no count: reading stops at the budget.
    let xyz = tmp(&dir, "tank.xyz");
    tankseg(&["convert", ply.to_str().unwrap(), xyz.to_str().unwrap()]);
    let never = tmp(&dir, "never.las");
    let e = failure_with(
        &tankseg(&[
            "convert",
            xyz.to_str().unwrap(),
            never.to_str().unwrap(),
            "--max-points",
            "5000",
        ]),
        4,
    );
    assert!(!never.exists(), "nothing is left under the output's name");
    assert!(e.contains("this scan holds more than 5000 points"), "{e}");
}

/// A scan in millimetres (once refused) or feet (once a panic) is read in its unit, said so,
/// and its report is in metres; `--units` overrides the guess; a cloud no unit makes a tank is
/// refused, naming `--units`.
#[test]
fn millimetres_and_feet() {
    let dir = tempfile::tempdir().unwrap();
    let tank = small_tank(200_000);
    let run = |name: &str, factor: f32, extra: &[&str]| {
        let p = tmp(&dir, &format!("{name}.ply"));
        let pts: Vec<Vec3> = tank.iter().map(|p| *p * factor).collect();
        write_ply(&p, &pts);
        let report = tmp(&dir, &format!("{name}.json"));
        let mut args = vec![
            "segment",
            p.to_str().unwrap(),
            "--side",
            "port",
            "--report",
            report.to_str().unwrap(),
        ];
        args.extend(extra);
        let o = tankseg(&args);
        let json = std::fs::read_to_string(&report)
            .ok()
            .map(|t| serde_json::from_str::<serde_json::Value>(&t).unwrap());
        (o, json)
    };
    let (_, metres) = run("m", 1.0, &[]);
    let metres = metres.unwrap();
    assert_eq!(metres["input"]["units"], "m");
    for (name, factor, units, said) in [
        (
            "mm",
            1000.0,
            "mm",
            "which only in millimetres is the size of a cargo tank",
        ),
        ("ft", 1.0 / 0.3048, "ft", "the scan is in feet"),
    ] {
        let (o, json) = run(name, factor, &[]);
        assert!(o.status.success(), "{name}: {}", stderr(&o));
        assert!(stdout(&o).contains(said), "{name}: {}", stdout(&o));
        let json = json.unwrap();
        assert_eq!(json["input"]["units"], units, "{name}");
        for key in ["webframe_spacings", "stringer_spacings"] {
            let (got, want) = (
                json[key].as_array().unwrap(),
                metres[key].as_array().unwrap(),
            );
            assert_eq!(got.len(), want.len(), "{name} {key}");
            for (a, b) in got.iter().zip(want) {
                assert!(
                    (a.as_f64().unwrap() - b.as_f64().unwrap()).abs() < 0.003,
                    "{name} {key}"
                );
            }
        }
    }
    // Told it is in metres, the millimetre scan is no tank, and the message says its size.
    let (o, _) = run("mm-as-m", 1000.0, &["--units", "m"]);
    let e = failure(&o);
    assert!(e.contains("taken in metres (as given), it measures"), "{e}");
    assert!(e.contains("in millimetres it would measure"), "{e}");
    // Told it is in millimetres, a metre scan is too small for a tank.
    let (o, _) = run("m-as-mm", 1.0, &["--units", "mm"]);
    let e = failure(&o);
    assert!(
        e.contains("taken in millimetres (as given), it measures 0.0 m across"),
        "{e}"
    );
    // No unit makes this a tank.
    let (o, _) = run("huge", 1.0e7, &[]);
    let e = failure(&o);
    assert!(
        e.contains("more than any cargo tank in metres, feet, millimetres, inches or centimetres"),
        "{e}"
    );
    assert!(e.contains("--units"), "{e}");
    let (o, _) = run("bad-units", 1.0, &["--units", "yards"]);
    assert!(
        stderr(&o).contains("'yards' is no unit: auto, m, ft, mm, in, cm"),
        "{}",
        stderr(&o)
    );
}

/// Uniform numbers in [0, 1) from a fixed seed.
fn uniform(seed: u64) -> impl FnMut() -> f32 {
    let mut s = seed;
    move || {
        s = s
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (s >> 40) as f32 / (1u64 << 24) as f32
    }
}

/// Clouds that are not tanks are refused with the test that failed and its figure, or, where
/// some of it is plates, reported honestly: no volume, sphere, pipe or terrain passes as a tank
/// (a uniform box and a sphere once gave "hull surfaces: 7/7 found" with exit 0).
#[test]
fn shapes_that_are_not_tanks() {
    let dir = tempfile::tempdir().unwrap();
    let mut r = uniform(31);
    let box_volume: Vec<Vec3> = (0..300_000)
        .map(|_| Vec3::new(r() * 30.0, r() * 20.0, r() * 25.0))
        .collect();
    let mut r = uniform(32);
    let mut on_sphere = |radius: f32| {
        let (z, t) = (r() * 2.0 - 1.0, r() * std::f32::consts::TAU);
        let s = (1.0 - z * z).sqrt();
        Vec3::new(s * t.cos(), s * t.sin(), z) * radius
    };
    let sphere: Vec<Vec3> = (0..300_000).map(|_| on_sphere(8.0)).collect();
    let mut r = uniform(33);
    let pipe: Vec<Vec3> = (0..300_000)
        .map(|_| {
            let t = r() * std::f32::consts::TAU;
            Vec3::new(r() * 20.0, 3.0 * t.cos(), 3.0 * t.sin())
        })
        .collect();
    let mut r = uniform(34);
    let terrain: Vec<Vec3> = (0..300_000)
        .map(|_| {
            let (x, y) = (r() * 40.0, r() * 40.0);
            Vec3::new(x, y, (x / 5.0).sin() * (y / 7.0).cos() * 2.0)
        })
        .collect();
    for (name, cloud, expect) in [
        ("box", box_volume, "none of its six hull surfaces is there — bottom: its best plane is no plate: it holds 3"),
        ("sphere", sphere, "none of its six hull surfaces is there — bottom: the best plane found covers only"),
        ("pipe", pipe, "none of its six hull surfaces is there — bottom: the best plane found covers only 29 %"),
        ("terrain", terrain, "no dominant vertical walls: only 0 % of the normals at mid height are horizontal"),
    ] {
        let p = tmp(&dir, &format!("{name}.ply"));
        write_ply(&p, &cloud);
        let e = failure(&tankseg(&["segment", p.to_str().unwrap(), "--side", "port"]));
        assert!(e.contains("this does not look like a cargo tank"), "{name}: {e}");
        assert!(e.contains(expect), "{name}: {e}");
    }
    // Four bare walls are plates, but a box of walls with no hopper, webframe or stringer deck
    // in it is a room, not a tank (PCL's office scans were once taken for 6/7 and 3/7 tanks).
    let mut r = uniform(35);
    let room: Vec<Vec3> = (0..300_000)
        .map(|_| {
            let (a, h) = (r(), r() * 8.0);
            match (r() * 4.0) as u32 {
                0 => Vec3::new(a * 20.0, 0.0, h),
                1 => Vec3::new(a * 20.0, 12.0, h),
                2 => Vec3::new(0.0, a * 12.0, h),
                _ => Vec3::new(20.0, a * 12.0, h),
            }
        })
        .collect();
    let p = tmp(&dir, "room.ply");
    write_ply(&p, &room);
    let e = segment_refused(&p);
    assert!(
        e.contains("it looks like a room or a box: 4 of its six walls were found, no hopper plate, but no webframe and no stringer deck"),
        "{e}"
    );
}

/// Text from a file reaches the terminal escaped: a PLY header's escape sequences (set the title,
/// clear the screen) once went out raw.
#[test]
fn terminal_escapes_in_a_header_are_shown_escaped() {
    let dir = tempfile::tempdir().unwrap();
    let p = tmp(&dir, "evil.ply");
    let header = "ply\nformat ascii 1.0\nelement vertex 1\nproperty \u{1b}]0;pwned\u{7}\u{1b}[2J x\nend_header\n";
    std::fs::write(&p, header).unwrap();
    let e = refused_without_control_characters(&p);
    assert!(
        e.contains("unknown type '\\u{1b}]0;pwned\\u{7}\\u{1b}[2J'"),
        "{e}"
    );
}

/// The message of `segment` (a port tank) refusing `scan` as unusable input.
fn segment_refused(scan: &Path) -> String {
    failure(&tankseg(&[
        "segment",
        scan.to_str().unwrap(),
        "--side",
        "port",
    ]))
}

/// The message of `segment` refusing `scan`, which holds no raw control character.
fn refused_without_control_characters(scan: &Path) -> String {
    let e = segment_refused(scan);
    assert!(!e.chars().any(|c| c.is_control() && c != '\n'), "{e:?}");
    e
}

/// A file's name reaches the terminal escaped too (a name may hold any byte but '/' and NUL).
#[test]
fn control_characters_in_a_file_name_are_shown_escaped() {
    let dir = tempfile::tempdir().unwrap();
    let p = tmp(&dir, "scan\u{1b}[2J\u{7}.ply");
    std::fs::write(&p, "not a scan").unwrap();
    let e = refused_without_control_characters(&p);
    assert!(e.contains("scan\\u{1b}[2J\\u{7}.ply"), "{e}");
}

/// A file that cannot be read (no permission) names the file and why; a folder given as a scan too.
#[test]
fn unreadable_file() {
    let dir = tempfile::tempdir().unwrap();
    let e = failure(&tankseg(&[
        "segment",
        dir.path().to_str().unwrap(),
        "--side",
        "port",
    ]));
    assert!(e.contains(dir.path().to_str().unwrap()), "{e}");
    let p = tmp(&dir, "locked.ply");
    write_ply(&p, &small_tank(2_000));
    use std::os::unix::fs::PermissionsExt;
    std::fs::set_permissions(&p, std::fs::Permissions::from_mode(0o000)).unwrap();
    // Root reads it anyway: then there is nothing to refuse.
    if std::fs::read(&p).is_err() {
        let e = segment_refused(&p);
        assert!(e.contains("locked.ply: cannot read the file"), "{e}");
    }
}

#[test]
fn not_a_tank() {
    let dir = tempfile::tempdir().unwrap();
    let p = tmp(&dir, "floor.ply");
    // A flat floor with a few bumps: no walls.
    let pts: Vec<Vec3> = (0..40_000)
        .map(|i| {
            Vec3::new(
                (i % 200) as f32 * 0.1,
                (i / 200) as f32 * 0.1,
                ((i % 7) as f32) * 0.003,
            )
        })
        .collect();
    write_ply(&p, &pts);
    let e = failure(&tankseg(&[
        "segment",
        p.to_str().unwrap(),
        "--side",
        "starboard",
    ]));
    assert!(e.contains("this does not look like a cargo tank"), "{e}");
}

#[test]
fn nan_points_are_dropped_with_a_warning_and_a_missing_deck_is_null() {
    let dir = tempfile::tempdir().unwrap();
    let p = tmp(&dir, "nan.ply");
    let mut pts = small_tank(300_000);
    // No deck: drop everything 21 m above the bottom (the deck is at 22 m).
    let zmin = pts.iter().map(|p| p.z).fold(f32::INFINITY, f32::min);
    pts.retain(|p| p.z < zmin + 21.0);
    pts[10] = Vec3::new(f32::NAN, 0.0, 0.0);
    pts[20] = Vec3::new(0.0, f32::INFINITY, 0.0);
    write_ply(&p, &pts);
    let report = tmp(&dir, "r.json");
    let o = tankseg(&[
        "segment",
        p.to_str().unwrap(),
        "--side",
        "port",
        "--report",
        report.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let out = stdout(&o);
    assert!(
        out.contains("warning: 2 points with NaN or infinite coordinates were dropped"),
        "{out}"
    );
    assert!(out.contains("deck              NOT FOUND"), "{out}");
    let json = std::fs::read_to_string(&report).unwrap();
    assert!(json.contains("\"deck\": null"), "{json}");
    assert!(json.contains("hull surface not found — deck"), "{json}");
}

#[test]
fn bad_config() {
    let refusal = with_config;
    let e = refusal(r#"{"ransac": {"inlier_distance_m": -1}}"#);
    assert!(
        e.contains("ransac.inlier_distance_m must be a positive number"),
        "{e}"
    );
    let e = refusal(r#"{"ransac": {"inliers": 3}}"#);
    assert!(e.contains("unknown field `inliers`"), "{e}");
    let e = refusal(r#"{"labels": {"stiffener_web_min_tilt_deg": 95}}"#);
    assert!(
        e.contains(
            "labels.stiffener_web_min_tilt_deg must be an angle between 0 and 90 degrees (got 95)"
        ),
        "{e}"
    );
}

/// `tankseg config` lists each parameter with its default and bound, and `--json` writes a config
/// file that loads back as it is (the run goes on to the scan, which is missing here).
#[test]
fn the_config_command_lists_the_parameters_and_writes_a_file_that_loads() {
    let o = tankseg(&["config"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let list = stdout(&o);
    for line in [
        "ransac.inlier_distance_m = 0.1    (a positive number of metres)",
        "webframes.bins = 100    (a number from 3 to 100000)",
        "hull.coverage_cell_m = 1    (a number of metres from 0.05 to 10)",
        "findings.min_area_m2 = 0.04    (a positive number of square metres)",
        "findings.detection_threshold_m = null    (a positive number of metres)",
        "findings.statistics.bridge_iterations = 400    (a number from 1 to 10000)",
        "labels.stiffener_webs.second_direction_share = 0.25    (a share above 0 and at most 1)",
    ] {
        assert!(list.lines().any(|l| l == line), "{line} not in:\n{list}");
    }
    assert!(list.contains("Paper: \"All RANSAC fits use an inlier distance threshold of 0.1 m\""));
    let o = tankseg(&["config", "--json"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let json: serde_json::Value = serde_json::from_str(&stdout(&o)).unwrap();
    assert_eq!(json["preprocess"]["neighbours"], 50);
    assert_eq!(
        json["findings"]["limits"]["webframe_m"].as_f64().unwrap() as f32,
        0.007
    );
    let keys = list.lines().filter(|l| !l.starts_with(' ')).count();
    assert!(keys > 150, "{keys} parameters listed");
    let e = with_config(&stdout(&o));
    assert!(e.contains("x.ply: cannot read the file"), "{e}");
}

#[test]
fn labels_ply_follows_the_contract() {
    let dir = tempfile::tempdir().unwrap();
    let p = tmp(&dir, "s.ply");
    let pts = small_tank(200_000);
    write_ply(&p, &pts);
    let labels = tmp(&dir, "l.ply");
    let o = tankseg(&[
        "segment",
        p.to_str().unwrap(),
        "--side",
        "port",
        "--labels",
        labels.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let (xyz, lab, inst) = tankseg_formats::ply::read_labels(&mut std::io::BufReader::new(
        std::fs::File::open(&labels).unwrap(),
    ))
    .unwrap();
    assert_eq!(xyz.len(), pts.len());
    assert!(
        (xyz[123].as_vec3() - pts[123]).length() < 1e-3,
        "input order kept"
    );
    for code in 1..=10u8 {
        assert!(lab.contains(&code), "label {code} present");
    }
    // Webframes and stringer decks numbered from 1; a stiffener 1000 × its plate's code + its
    // number, or 0 where none was assigned; nothing else numbered.
    let stiffener = |i: u16| i == 0 || ((1..=7).contains(&(i / 1000)) && !i.is_multiple_of(1000));
    assert!(lab.iter().zip(&inst).all(|(&l, &i)| match l {
        8 | 9 => i > 0,
        10 => stiffener(i),
        _ => i == 0,
    }));
    let numbered = (lab.iter().zip(&inst))
        .filter(|&(&l, &i)| l == 10 && i > 0)
        .count();
    let stiffeners = lab.iter().filter(|&&l| l == 10).count();
    assert!(
        numbered * 2 > stiffeners,
        "{numbered} of {stiffeners} stiffener points numbered"
    );
}

/// A dent or unscanned patch placed off every plate of its class changed nothing, and the truth
/// still listed it: a port tank's inner side is at y −9 m, a starboard tank's at +9 m.
#[test]
fn generate_refuses_a_dent_or_patch_on_no_plate() {
    let dir = tempfile::tempdir().unwrap();
    let scan = tmp(&dir, "scan.ply");
    let generate = |side: &str, what: &str, value: &str| {
        tankseg(&[
            "generate",
            "--side",
            side,
            "--points",
            "20000",
            what,
            value,
            "--out",
            scan.to_str().unwrap(),
        ])
    };
    for (what, value) in [
        ("--dent", "inner_side:2,9,7,0.8,-0.06"),
        ("--unscanned", "inner_side:2,9,7,1.0"),
    ] {
        let e = failure(&generate("port", what, value));
        assert!(
            e.contains("is not on any inner_side plate of this port tank"),
            "{e}"
        );
        let o = generate("starboard", what, value);
        assert!(o.status.success(), "{}", stderr(&o));
    }
    let e = failure(&generate("port", "--dent", "webframe:1,0,11,0.6,0.05"));
    assert!(e.contains("not on any webframe plate"), "{e}");
}

#[test]
fn generate_writes_the_layout_asked_for_and_segment_recovers_it() {
    let dir = tempfile::tempdir().unwrap();
    let (scan, truth, report) = (tmp(&dir, "g.ply"), tmp(&dir, "g.json"), tmp(&dir, "r.json"));
    let o = tankseg(&[
        "generate",
        "--side",
        "starboard",
        "--points",
        "400000",
        "--seed",
        "3",
        "--webframes",
        "4",
        "--webframe-spacing",
        "4.2",
        "--stringers",
        "18,13,8.5",
        "--width",
        "20",
        "--height",
        "22",
        "--stringer-width",
        "1.6",
        "--ring-depth",
        "2.4",
        "--face-plate",
        "0.4",
        "--stiffener-spacing",
        "0.7",
        "--stiffener-depth",
        "0.35",
        "--unscanned",
        "inner_side:0,10,12,2",
        "--out",
        scan.to_str().unwrap(),
        "--truth",
        truth.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let t: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&truth).unwrap()).unwrap();
    let spacings: Vec<f64> = t["webframe_spacings"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap())
        .collect();
    assert_eq!(spacings.len(), 3);
    assert!(
        spacings.iter().all(|s| (s - 4.2).abs() < 1e-5),
        "{spacings:?}"
    );
    assert_eq!(t["layout"]["width_m"].as_f64(), Some(20.0));
    for (key, value) in [
        ("stringer_width_m", 1.6),
        ("ring_depth_m", 2.4),
        ("face_plate_width_m", 0.4),
        ("stiffener_spacing_m", 0.7),
        ("stiffener_depth_m", 0.35),
    ] {
        let got = t["layout"][key].as_f64().unwrap();
        assert!((got - value).abs() < 1e-6, "{key}: {got}");
    }
    assert_eq!(t["scan"]["unscanned"][0]["class"], "inner_side");
    assert_eq!(t["scan"]["unscanned"][0]["radius_m"].as_f64(), Some(2.0));
    let o = tankseg(&[
        "segment",
        scan.to_str().unwrap(),
        "--side",
        "starboard",
        "--report",
        report.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let r = std::fs::read_to_string(&report).unwrap();
    let out = stdout(&o);
    assert!(out.contains("hull surfaces: 7/7 found"), "{out}");
    assert!(
        out.contains("webframes: 4") && out.contains("spacings (m): 4.20, 4.20, 4.20"),
        "{out}"
    );
    assert!(
        out.contains("stringer decks: 3") && out.contains("spacings (m): 5.00, 4.50"),
        "{out}"
    );
    assert!(
        r.contains("\"timings_ms\"") && r.contains("\"read\""),
        "{r}"
    );
}

#[test]
fn bench_reports_medians_and_peak_memory() {
    let dir = tempfile::tempdir().unwrap();
    let scan = tmp(&dir, "b.ply");
    write_ply(&scan, &small_tank(200_000));
    let o = tankseg(&[
        "bench",
        "--scan",
        scan.to_str().unwrap(),
        "--side",
        "port",
        "--runs",
        "2",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let out = stdout(&o);
    for stage in [
        "read",
        "preprocess",
        "frame",
        "hull",
        "hopper",
        "webframes",
        "stringers",
        "labels",
        "write",
        "total",
    ] {
        assert!(
            out.contains(&format!("  {stage:<11} median")),
            "{stage}: {out}"
        );
    }
    assert!(out.contains("peak RSS    median"), "{out}");
    // The gates of `npm run test:full`: over one is a budget failure naming the figure and its gate.
    let gated = |gate: &[&str]| {
        let mut args = vec!["bench", "--scan", scan.to_str().unwrap(), "--side", "port"];
        args.extend_from_slice(gate);
        tankseg(&args)
    };
    let e = failure_with(&gated(&["--max-seconds", "0.001"]), 4);
    assert!(
        e.contains("benchmark gate: the median end-to-end time")
            && e.contains("is over --max-seconds 0.001"),
        "{e}"
    );
    let e = failure_with(&gated(&["--max-rss-gb", "0.0001"]), 4);
    assert!(e.contains("GB is over --max-rss-gb 0.0001"), "{e}");
    let o = gated(&["--max-seconds", "600", "--max-rss-gb", "100"]);
    assert!(o.status.success(), "{}", stderr(&o));
}

#[test]
fn drift_takes_two_or_three_numbers() {
    let e = failure(&tankseg(&[
        "generate",
        "--side",
        "port",
        "--drift",
        "0.25",
        "--out",
        "/tmp/never.ply",
    ]));
    assert!(e.contains("--drift takes two or three numbers"), "{e}");
}

/// An output never replaces the scan or another output, and a folder that does not exist is
/// said before the work (exit 3); nothing partial is left under an output's name.
#[test]
fn outputs_never_overwrite_the_input_and_are_checked_first() {
    let dir = tempfile::tempdir().unwrap();
    let scan = tmp(&dir, "x.ply");
    write_ply(&scan, &small_tank(20_000));
    let before = std::fs::read(&scan).unwrap();
    let s = scan.to_str().unwrap();
    let both = tmp(&dir, "both.ply");
    let r = both.to_str().unwrap();
    let spelled = format!("{}/./x.ply", dir.path().display());
    for (args, expect) in [
        (
            vec!["--labels", s],
            "x.ply is the input scan: an output must not be written over it",
        ),
        (vec!["--report", &spelled], "x.ply is the input scan"),
        (
            vec!["--report", r, "--labels", r],
            "is named for two outputs (report and labels must differ)",
        ),
        (
            vec!["--labels", "/nonexistent/folder/l.ply"],
            "the folder /nonexistent/folder does not exist",
        ),
        (vec!["--labels", "l.txt"], "cannot write labels as '.txt'"),
    ] {
        let mut all = vec!["segment", s, "--side", "port"];
        all.extend(args);
        let e = failure_with(&tankseg(&all), 3);
        assert!(e.contains(expect), "{all:?}: {e}");
    }
    assert_eq!(
        std::fs::read(&scan).unwrap(),
        before,
        "the scan is untouched"
    );
    assert_eq!(
        std::fs::read_dir(dir.path()).unwrap().count(),
        1,
        "no output, temporary or not, was left"
    );
    let e = failure_with(&tankseg(&["convert", s, s]), 3);
    assert!(e.contains("is the input scan"), "{e}");
    // Refused before the work starts: a cloud that is not a tank (segmenting it would fail with
    // exit 2) gets the output's refusal.
    let ball = tmp(&dir, "ball.ply");
    write_ply(
        &ball,
        &tankseg_synth::perturb::degenerate(tankseg_synth::perturb::Degenerate::Blob, 20_000, 1),
    );
    let out = tmp(&dir, "l.txt");
    let e = failure_with(
        &tankseg(&[
            "segment",
            ball.to_str().unwrap(),
            "--side",
            "port",
            "--labels",
            out.to_str().unwrap(),
        ]),
        3,
    );
    assert!(e.contains("cannot write labels as '.txt'"), "{e}");
    let e = failure_with(&tankseg(&["convert", s, "out.docx"]), 3);
    assert!(e.contains("cannot write '.docx'"), "{e}");
}

/// `convert` says what it left out: points with NaN coordinates, and a stray too far for LAS's
/// 32-bit coordinates at 0.1 mm (one point 10⁹ m away once coarsened the whole file to 0.5 m,
/// and the scan re-read found 2 of 7 hull surfaces, with exit 0).
#[test]
fn convert_says_what_it_left_out_and_keeps_the_precision() {
    let dir = tempfile::tempdir().unwrap();
    let mut points = small_tank(20_000);
    points.extend([
        Vec3::NAN,
        Vec3::new(0.0, f32::NAN, 1.0),
        Vec3::new(1e9, 0.0, 0.0),
    ]);
    let ply = tmp(&dir, "strays.ply");
    write_ply(&ply, &points);
    let las = tmp(&dir, "strays.las");
    let o = tankseg(&["convert", ply.to_str().unwrap(), las.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        stderr(&o).contains(&format!(
            "wrote 20000 points to {} (left out: 2 with NaN or infinite coordinates; 1 too far \
             from the rest for the format's coordinates)",
            las.display()
        )),
        "{}",
        stderr(&o)
    );
    let cloud = tankseg_formats::read_path(&las, &Default::default(), &mut |_, _| {}).unwrap();
    assert_eq!(cloud.points.len(), 20_000);
    let worst = cloud
        .points
        .iter()
        .zip(&points)
        .map(|(p, q)| {
            (cloud.offset + p.as_dvec3() - q.as_dvec3())
                .abs()
                .max_element()
        })
        .fold(0.0, f64::max);
    assert!(worst < 2e-4, "stored to {worst} m");
    let xyz = tmp(&dir, "strays.xyz");
    let o = tankseg(&["convert", ply.to_str().unwrap(), xyz.to_str().unwrap()]);
    assert!(
        stderr(&o).contains("wrote 20001 points to")
            && stderr(&o).contains("(left out: 2 with NaN or infinite coordinates)"),
        "{}",
        stderr(&o)
    );
}

/// The memory model the budgets rest on (`tankseg_core::PEAK_BYTES_PER_POINT`): a run on 3 M
/// points peaks within it, with 64 MB for the program itself (0.32 GB seen, the model's 0.30 GB
/// plus the program). Were the pipeline to need more, a budget would let a machine run out.
#[test]
fn a_run_peaks_within_the_memory_model() {
    let dir = tempfile::tempdir().unwrap();
    let scan = tmp(&dir, "m.ply");
    write_ply(&scan, &small_tank(3_000_000));
    let gate = (3_000_000 * tankseg_core::PEAK_BYTES_PER_POINT + 64_000_000) as f64 / 1e9;
    let o = tankseg(&[
        "bench",
        "--scan",
        scan.to_str().unwrap(),
        "--side",
        "port",
        "--runs",
        "1",
        "--max-rss-gb",
        &gate.to_string(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
}
