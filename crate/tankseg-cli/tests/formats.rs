//! Every scan format gives the same segmentation: one generated tank converted to each format with
//! `tankseg convert`, segmented with `tankseg segment`, must give the PLY's spacings; the labels
//! come back from LAS and LAZ as they were written.

use std::path::Path;
use std::process::Command;
use std::time::Duration;
use tankseg_tests::bound::output_within;

/// Every command here takes seconds at most: two minutes is a hang.
fn tankseg(args: &[&str]) -> String {
    let o = output_within(
        Command::new(env!("CARGO_BIN_EXE_tankseg")).args(args),
        Duration::from_secs(120),
    );
    assert!(
        o.status.success(),
        "tankseg {args:?}: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    String::from_utf8_lossy(&o.stdout).into_owned()
}

/// A temporary folder holding `tank.ply`, a generated tank; `path(name)` names files beside it.
struct Tank {
    dir: tempfile::TempDir,
}

impl Tank {
    fn generate(side: &str, points: usize, seed: u64) -> Tank {
        let tank = Tank {
            dir: tempfile::tempdir().unwrap(),
        };
        let (points, seed) = (points.to_string(), seed.to_string());
        tankseg(&[
            "generate",
            "--side",
            side,
            "--points",
            &points,
            "--seed",
            &seed,
            "--out",
            &tank.path("tank.ply"),
        ]);
        tank
    }

    fn path(&self, name: &str) -> String {
        self.dir.path().join(name).to_string_lossy().into_owned()
    }
}

fn spacings(report: &Path) -> (Vec<f64>, Vec<f64>) {
    let r: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(report).unwrap()).unwrap();
    let list = |k: &str| {
        r[k].as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_f64().unwrap())
            .collect()
    };
    (list("webframe_spacings"), list("stringer_spacings"))
}

#[test]
fn every_format_gives_the_same_spacings() {
    let tank = Tank::generate("port", 600000, 11);
    let p = |name: &str| tank.path(name);
    tankseg(&[
        "segment",
        &p("tank.ply"),
        "--side",
        "port",
        "--report",
        &p("ply.json"),
    ]);
    let (wf, st) = spacings(Path::new(&p("ply.json")));
    assert_eq!((wf.len(), st.len()), (4, 3));
    // A wrong extension must not matter: the format is read from the content.
    for out in [
        "tank.las",
        "tank.laz",
        "tank.e57",
        "tank.pcd",
        "tank.xyz",
        "tank.csv",
        "tank.ptx",
        "las-named.ply",
    ] {
        let target = if out == "las-named.ply" {
            p("tmp.las")
        } else {
            p(out)
        };
        tankseg(&["convert", &p("tank.ply"), &target]);
        if out == "las-named.ply" {
            std::fs::rename(&target, p(out)).unwrap();
        }
        let report = p(&format!("{out}.json"));
        tankseg(&["segment", &p(out), "--side", "port", "--report", &report]);
        let (w, s) = spacings(Path::new(&report));
        assert_eq!((w.len(), s.len()), (wf.len(), st.len()), "{out}");
        // Each is the format its name says (the content is read, not the name: a file must
        // still be what it claims for other tools).
        let head = std::fs::read(p(out)).unwrap();
        let magic: &[u8] = match out.rsplit('.').next().unwrap() {
            "las" | "laz" => b"LASF",
            "e57" => b"ASTM-E57",
            "pcd" => b"# .PCD",
            _ => b"",
        };
        assert!(head.starts_with(magic), "{out}");
        for (a, b) in w.iter().zip(&wf).chain(s.iter().zip(&st)) {
            assert!(
                (a - b).abs() < 0.002,
                "{out}: spacing {a} vs {b} from the PLY"
            );
        }
    }
}

/// `generate` writes the format its output is named for (a `.las` once held a PLY), and a name
/// it cannot write is refused before the work.
#[test]
fn generate_writes_the_format_its_output_names() {
    let dir = tempfile::tempdir().unwrap();
    for (name, magic) in [
        ("t.las", &b"LASF"[..]),
        ("t.e57", b"ASTM-E57"),
        ("t.ply", b"ply"),
    ] {
        let path = dir.path().join(name);
        let path = path.to_str().unwrap();
        tankseg(&[
            "generate", "--side", "port", "--points", "20000", "--out", path,
        ]);
        assert!(std::fs::read(path).unwrap().starts_with(magic), "{name}");
    }
    let o = Command::new(env!("CARGO_BIN_EXE_tankseg"))
        .args(["generate", "--side", "port", "--out"])
        .arg(dir.path().join("t.docx"))
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(3));
    assert!(String::from_utf8_lossy(&o.stderr).contains("cannot write '.docx'"));
}

#[test]
fn labels_as_las_and_laz_match_the_labels_ply() {
    let tank = Tank::generate("starboard", 400000, 12);
    let p = |name: &str| tank.path(name);
    tankseg(&[
        "segment",
        &p("tank.ply"),
        "--side",
        "starboard",
        "--labels",
        &p("labels.ply"),
    ]);
    let file = std::fs::File::open(p("labels.ply")).unwrap();
    let (points, labels, instances) =
        tankseg_formats::ply::read_labels(&mut std::io::BufReader::new(file)).unwrap();
    assert!(labels.contains(&8) && labels.contains(&9));
    for ext in ["las", "laz"] {
        let out = p(&format!("labels.{ext}"));
        tankseg(&[
            "segment",
            &p("tank.ply"),
            "--side",
            "starboard",
            "--labels",
            &out,
        ]);
        let (pts, lab, inst) =
            tankseg_formats::las::read_labels(std::fs::File::open(&out).unwrap()).unwrap();
        assert_eq!(lab, labels, "{ext}");
        assert_eq!(inst, instances, "{ext}");
        let worst = pts
            .iter()
            .zip(&points)
            .map(|(a, b)| (*a - *b).abs().max_element())
            .fold(0.0, f64::max);
        assert!(worst < 1e-4, "{ext}: coordinates differ by {worst}");
    }
}

#[test]
fn share_writes_a_bundle_with_the_report_and_the_budget() {
    let tank = Tank::generate("port", 500000, 13);
    let p = |name: &str| tank.path(name);
    tankseg(&[
        "segment",
        &p("tank.ply"),
        "--side",
        "port",
        "--report",
        &p("report.json"),
    ]);
    tankseg(&[
        "share",
        &p("tank.ply"),
        "--side",
        "port",
        "--out",
        &p("tank.tankseg"),
        "--points",
        "100000",
        "--vessel",
        "MT Example",
        "--imo",
        "9876543",
        "--inspector",
        "A. Inspector",
        "--class-society",
        "DNV",
        "--scanner",
        "Ouster OS0-128",
        "--cad-webframe",
        "4.85",
    ]);
    let b = tankseg_formats::bundle::read(&std::fs::read(p("tank.tankseg")).unwrap()).unwrap();
    assert_eq!(b.points.len(), 100_000);
    assert_eq!(b.meta.cloud.source_points, 500_000);
    assert_eq!(b.meta.info.vessel, "MT Example");
    let info = &b.meta.info;
    let header = [
        &info.imo,
        &info.inspector,
        &info.class_society,
        &info.scanner,
    ];
    assert_eq!(header, ["9876543", "A. Inspector", "DNV", "Ouster OS0-128"]);
    assert_eq!(b.meta.cad.webframe_spacing_m, "4.85");
    let (wf, st) = spacings(Path::new(&p("report.json")));
    let from_bundle = |k: &str| -> Vec<f64> {
        b.meta.report[k]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_f64().unwrap())
            .collect()
    };
    assert_eq!(from_bundle("webframe_spacings"), wf);
    assert_eq!(from_bundle("stringer_spacings"), st);
    assert!(b.labels.contains(&8) && b.labels.contains(&9));
}

/// A tank in UTM coordinates whose first point is NaN and with one point 10 000 km away gives the
/// spacings of the same tank near the origin, in every format that carries doubles or scaled
/// integers: the f32 offset comes from the points' median, not from the first point read.
#[test]
fn utm_coordinates_with_a_nan_first_point_and_a_far_outlier() {
    let tank = Tank::generate("starboard", 400000, 21);
    let p = |name: &str| tank.path(name);
    // The tank as text to 0.1 mm, near the origin and shifted to UTM-sized coordinates.
    tankseg(&["convert", &p("tank.ply"), &p("near.xyz")]);
    let near = std::fs::read_to_string(p("near.xyz")).unwrap();
    let (east, north) = (512_345.0, 6_198_765.0);
    let mut far = String::from("nan nan nan\n");
    for line in near.lines() {
        let v: Vec<f64> = line.split(' ').map(|s| s.parse().unwrap()).collect();
        far += &format!("{:.4} {:.4} {:.4}\n", v[0] + east, v[1] + north, v[2]);
    }
    far += &format!("{:.4} {:.4} 0\n", east + 1e7, north);
    std::fs::write(p("far.xyz"), far).unwrap();
    let segment = |file: &str| {
        let report = p(&format!("{file}.json"));
        let summary = tankseg(&[
            "segment",
            &p(file),
            "--side",
            "starboard",
            "--report",
            &report,
        ]);
        assert!(summary.contains("hull surfaces: 7/7"), "{file}: {summary}");
        spacings(Path::new(&report))
    };
    let (wf, st) = segment("near.xyz");
    assert_eq!((wf.len(), st.len()), (4, 3));
    for ext in ["xyz", "ply", "las", "laz", "e57"] {
        let file = format!("far.{ext}");
        if ext != "xyz" {
            tankseg(&["convert", &p("far.xyz"), &p(&file)]);
        }
        let (wf2, st2) = segment(&file);
        assert_eq!((wf2.len(), st2.len()), (wf.len(), st.len()), "{ext}");
        for (a, b) in wf.iter().chain(&st).zip(wf2.iter().chain(&st2)) {
            assert!((a - b).abs() <= 0.001, "{ext}: {a} vs {b}");
        }
    }
}

/// The labels LAS and LAZ read by an independent reader (Python's laspy, installed by
/// tests/run.sh): classification, instance, colours and coordinates point for point with the
/// labels PLY of the same run.
#[test]
fn labels_las_reads_back_in_laspy() {
    let tank = Tank::generate("starboard", 300000, 31);
    let p = |name: &str| tank.path(name);
    for labels in ["labels.ply", "labels.las", "labels.laz"] {
        tankseg(&[
            "segment",
            &p("tank.ply"),
            "--side",
            "starboard",
            "--labels",
            &p(labels),
        ]);
    }
    let script = concat!(env!("CARGO_MANIFEST_DIR"), "/../../tests/las_check.py");
    let o = Command::new("python3")
        .args([script, &p("labels.ply"), &p("labels.las"), &p("labels.laz")])
        .output()
        .expect("python3 runs");
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(
        o.status.success(),
        "{out}{} (laspy missing? python3 -m pip install 'laspy[lazrs]')",
        String::from_utf8_lossy(&o.stderr)
    );
    assert_eq!(out.matches(": ok (").count(), 2, "{out}");
}

/// The ship's frame numbering (`--frames`, issue 30 §2): the generated tank's webframes stand
/// 4.85 m apart, five frames of 0.97 m, so they are Fr. 62, 67, 72, 77, 82; every finding's position
/// along the tank reads in frames too, and a numbering that is none is refused before the work.
#[test]
fn frames_name_the_webframes_and_place_the_findings() {
    let tank = Tank::generate("port", 300_000, 4);
    let p = |name: &str| tank.path(name);
    let out = tankseg(&[
        "segment",
        &p("tank.ply"),
        "--side",
        "port",
        "--frames",
        "62,0.97",
        "--report",
        &p("r.json"),
    ]);
    assert!(
        out.contains("frames:       Fr. 62, Fr. 67, Fr. 72, Fr. 77"),
        "{out}"
    );
    // The stiffeners in the summary, per plate from its datum: the bulkheads' verticals stand
    // 0.8 m apart from the inner side outward.
    let bulkhead = out
        .lines()
        .find(|l| l.starts_with("  fore_bulkhead") && l.contains("from the inner side"))
        .unwrap_or_else(|| panic!("no fore bulkhead stiffeners in\n{out}"));
    let spacing: f64 = bulkhead
        .split("spacing ")
        .nth(1)
        .and_then(|t| t.split(' ').next()?.parse().ok())
        .unwrap_or_else(|| panic!("no spacing in {bulkhead}"));
    assert!((spacing - 0.8).abs() < 0.005, "{bulkhead}");
    let r: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(p("r.json")).unwrap()).unwrap();
    let frames: Vec<&str> = r["webframes"]
        .as_array()
        .unwrap()
        .iter()
        .map(|w| w["frame_number"].as_str().unwrap())
        .collect();
    assert_eq!(frames, ["Fr. 62", "Fr. 67", "Fr. 72", "Fr. 77", "Fr. 82"]);
    assert_eq!(r["frame_numbering"]["frames_per_webframe"], 5.0);
    // A hole's frame agrees with its distance from the first webframe.
    let first = r["webframes"][0]["x_from_aft_m"].as_f64().unwrap();
    let holes: Vec<&serde_json::Value> = r["coverage"]
        .as_object()
        .unwrap()
        .values()
        .flat_map(|c| c["holes"].as_array().unwrap())
        .collect();
    assert!(!holes.is_empty());
    for h in holes {
        let from_first = h["x_from_aft_m"].as_f64().unwrap() - first;
        let said = h["frame_number"].as_str().unwrap();
        let (frame, rest) = said
            .strip_prefix("Fr. ")
            .unwrap()
            .split_once(" + ")
            .map_or((said[4..].to_string(), 0.0), |(f, r)| {
                (f.to_string(), r.trim_end_matches(" m").parse().unwrap())
            });
        let at = (frame.parse::<f64>().unwrap() - 62.0) * 0.97 + rest;
        assert!(
            (at - from_first).abs() < 0.006,
            "{said}: {at} against {from_first}"
        );
    }
    // Frames aft of frame 0 are numbered too; a frame spacing the webframes do not stand on
    // is said (a helper's hunt: 0.48 frames per webframe, silently).
    let out = tankseg(&[
        "segment",
        &p("tank.ply"),
        "--side",
        "port",
        "--frames",
        "-5,0.97",
    ]);
    assert!(
        out.contains("frames:       Fr. -5, Fr. 0, Fr. 5, Fr. 10, Fr. 15"),
        "{out}"
    );
    let out = tankseg(&[
        "segment",
        &p("tank.ply"),
        "--side",
        "port",
        "--frames",
        "62,10",
    ]);
    assert!(
        out.contains("frame numbers may be wrong: the webframes stand 4.85 m apart, 0.4"),
        "{out}"
    );
    let o = Command::new(env!("CARGO_BIN_EXE_tankseg"))
        .args([
            "segment",
            &p("tank.ply"),
            "--side",
            "port",
            "--frames",
            "62",
        ])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("give the first webframe's frame number"));
}

/// The members table as CSV (`--members`, issue 30 §4): one row per member of report.json's
/// `members`, its place from the datum and its frame; the close-up survey said in the summary.
#[test]
fn the_members_csv_has_every_member_and_the_summary_the_close_up_survey() {
    let tank = Tank::generate("starboard", 300_000, 5);
    let p = |name: &str| tank.path(name);
    let out = tankseg(&[
        "segment",
        &p("tank.ply"),
        "--side",
        "starboard",
        "--frames",
        "62,0.97",
        "--report",
        &p("r.json"),
        "--members",
        &p("members.csv"),
    ]);
    let r: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(p("r.json")).unwrap()).unwrap();
    let members = r["members"].as_array().unwrap();
    let csv = std::fs::read_to_string(p("members.csv")).unwrap();
    let rows: Vec<Vec<String>> = csv
        .lines()
        .map(|l| serde_json::from_str(&format!("[{l}]")).unwrap())
        .collect();
    assert_eq!(rows.len(), members.len() + 1);
    assert_eq!(rows[0][..4], ["id", "kind", "name", "x_from_aft_m"]);
    for (row, m) in rows[1..].iter().zip(members) {
        assert_eq!(row[0], m["id"].as_str().unwrap());
        if let Some(x) = m["x_from_aft_m"].as_f64() {
            assert!(
                (row[3].parse::<f64>().unwrap() - x).abs() < 0.0005,
                "{row:?}"
            );
        }
    }
    let webframe = rows.iter().find(|r| r[0] == "webframe:2").unwrap();
    assert_eq!(webframe[6], "Fr. 67");
    let survey = &r["close_up_survey"]["kinds"];
    let rings = &survey[0];
    let line = format!(
        "web frame rings {}/{} ({})",
        rings["seen"],
        rings["of"],
        rings["covers"].as_str().unwrap()
    );
    assert!(
        out.contains("close-up survey (seen from 90 %): ") && out.contains(&line),
        "{out}"
    );
}
