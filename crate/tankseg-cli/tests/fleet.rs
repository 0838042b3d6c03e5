//! `tankseg table`, the paper's Table I for a fleet: generated sister tanks (the demo's layout on
//! both sides, one with wider webframe spacing and one fewer webframe) segmented, then tabled
//! against the drawing; every number is the reports' own, each deviation is the drawing's, the
//! marks are where the tolerance says, and tanks numbered from other frames line up by frame.

use std::path::{Path, PathBuf};
mod common;
use common::{run, stdout_of};

/// Generates and segments a tank; `extra` are generator options, `frames` the numbering.
fn tank(
    dir: &Path,
    name: &str,
    side: &str,
    seed: u64,
    extra: &[&str],
    frames: Option<&str>,
) -> PathBuf {
    let scan = dir.join(format!("{name}.ply"));
    let report = dir.join(format!("{name}.json"));
    let seed = seed.to_string();
    let mut args = vec![
        "generate", "--side", side, "--points", "300000", "--seed", &seed,
    ];
    args.extend(extra);
    args.extend(["--out", scan.to_str().unwrap()]);
    stdout_of(&args);
    let mut args = vec![
        "segment",
        scan.to_str().unwrap(),
        "--side",
        side,
        "--report",
        report.to_str().unwrap(),
    ];
    if let Some(f) = frames {
        args.extend(["--frames", f]);
    }
    stdout_of(&args);
    report
}

fn report(path: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

fn spacings(r: &serde_json::Value, key: &str) -> Vec<f64> {
    r[key]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap())
        .collect()
}

/// The CSV back as rows of cells (every cell quoted, quotes doubled inside).
fn csv(path: &Path) -> Vec<Vec<String>> {
    let cells = |line: &str| {
        let (mut out, mut cell, mut quoted) = (Vec::new(), String::new(), false);
        let mut chars = line.chars().peekable();
        while let Some(c) = chars.next() {
            match (c, quoted) {
                ('"', true) if chars.peek() == Some(&'"') => {
                    cell.push('"');
                    chars.next();
                }
                ('"', _) => quoted = !quoted,
                (',', false) => out.push(std::mem::take(&mut cell)),
                (c, _) => cell.push(c),
            }
        }
        out.push(cell);
        out
    };
    std::fs::read_to_string(path)
        .unwrap()
        .lines()
        .map(cells)
        .collect()
}

#[test]
fn the_fleet_table_holds_each_tanks_spacings_against_the_drawing() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let tanks = [
        tank(d, "sb", "starboard", 7, &["--demo-dents"], None),
        tank(d, "ps", "port", 8, &[], None),
        tank(
            d,
            "wide",
            "starboard",
            9,
            &["--webframes", "4", "--webframe-spacing", "5.1"],
            None,
        ),
    ];
    let drawing = d.join("drawing.json");
    std::fs::write(
        &drawing,
        r#"{"webframe_spacing_m": "4,85", "stringer_spacings_m": "5.53, 5.53, 3.20", "stiffener_spacing_m": "800 mm", "tolerance_m": "0.01"}"#,
    )
    .unwrap();
    let out = d.join("fleet.csv");
    let html = d.join("fleet.html");
    let mut args = vec!["table"];
    args.extend(tanks.iter().map(|p| p.to_str().unwrap()));
    args.extend([
        "--drawing",
        drawing.to_str().unwrap(),
        "--csv",
        out.to_str().unwrap(),
    ]);
    args.extend(["--html", html.to_str().unwrap()]);
    stdout_of(&args);
    let rows = csv(&out);
    assert_eq!(
        rows[0][..6],
        [
            "spacing",
            "drawing_m",
            "sb m",
            "sb deviation m",
            "sb beyond",
            "sb doubted"
        ]
        .map(String::from)
    );
    let reports: Vec<_> = tanks.iter().map(|p| report(p)).collect();
    let row = |label: &str| {
        rows.iter()
            .find(|r| r[0] == label)
            .unwrap_or_else(|| panic!("no row {label}"))
    };
    // Every webframe and stringer spacing of every tank, in its row, deviation from the drawing's.
    // A spacing is doubted where the report doubts either member, and then not said beyond.
    for (kind, key, members, drawn) in [
        ("Δx", "webframe_spacings", "webframes", vec![4.85; 4]),
        (
            "Δz",
            "stringer_spacings",
            "stringer_decks",
            vec![5.53, 5.53, 3.2],
        ),
    ] {
        let longest = reports
            .iter()
            .map(|r| spacings(r, key).len())
            .max()
            .unwrap();
        for i in 0..longest {
            let r = row(&format!("{kind}{}", i + 1));
            let drawing = drawn.get(i).copied().unwrap_or(4.85);
            assert_eq!(r[1].parse::<f64>().unwrap(), drawing, "{kind}{}", i + 1);
            for (t, rep) in reports.iter().enumerate() {
                let cells = &r[2 + 4 * t..6 + 4 * t];
                let doubted = [i, i + 1].iter().any(|&m| {
                    rep[members][m]["confidence"]["value"]
                        .as_f64()
                        .is_some_and(|v| v < 0.5)
                });
                match spacings(rep, key).get(i) {
                    Some(&v) => {
                        let shown: f64 = cells[0].parse().unwrap();
                        assert!(
                            (shown - v).abs() < 5e-5,
                            "{kind}{} tank {t}: {shown} vs {v}",
                            i + 1
                        );
                        let dev: f64 = cells[1].parse().unwrap();
                        assert!((dev - (v - drawing)).abs() < 5e-5);
                        let beyond = !doubted && (v - drawing).abs() > 0.01 + 1e-9;
                        assert_eq!(cells[2], beyond.to_string());
                        assert_eq!(cells[3], doubted.to_string());
                    }
                    None => assert_eq!(
                        cells,
                        ["", "", "", ""],
                        "{kind}{} of tank {t} is none",
                        i + 1
                    ),
                }
            }
        }
    }
    // The wide tank's webframes are 5.1 m apart: beyond the drawing in every row it has, and it
    // has no fourth spacing.
    let wide = |label: &str| row(label)[10..14].to_vec();
    for k in 1..=3 {
        assert_eq!(wide(&format!("Δx{k}"))[2..], ["true", "false"]);
    }
    assert_eq!(wide("Δx4"), ["", "", "", ""]);
    // A plate's mean stiffener spacing: the demo's longitudinals stand 0.8 m apart.
    let bottom = row("L̄ bottom");
    assert!(
        (bottom[2].parse::<f64>().unwrap() - 0.8).abs() < 0.01,
        "{bottom:?}"
    );
    let page = std::fs::read_to_string(&html).unwrap();
    let marked = |column: usize| {
        (rows.iter().skip(1))
            .flat_map(|r| r.iter().skip(2).skip(column).step_by(4))
            .filter(|c| *c == "true")
            .count()
    };
    assert_eq!(page.matches("<td class=\"out\">").count(), marked(2));
    assert_eq!(page.matches("<td class=\"doubted\">").count(), marked(3));
    assert!(page.contains("<a href=\"") && page.contains("wide.json"));
}

#[test]
fn tanks_numbered_from_other_frames_line_up_by_frame_and_a_bundle_names_its_tank() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    // The second tank's aft-most webframe stands where the first's second does (Fr. 67): its
    // spacings are the first's second to fourth.
    let first = tank(d, "five", "starboard", 11, &[], Some("62,0.97"));
    let second = tank(
        d,
        "four",
        "starboard",
        12,
        &["--webframes", "4"],
        Some("67,0.97"),
    );
    let scan = d.join("four.ply");
    let bundle = d.join("four.tankseg");
    stdout_of(&[
        "share",
        scan.to_str().unwrap(),
        "--side",
        "starboard",
        "--out",
        bundle.to_str().unwrap(),
        "--points",
        "50000",
        "--vessel",
        "MT Sister",
        "--tank",
        "COT 4S",
        "--cad-webframe",
        "4.85",
        "--frames",
        "67,0.97",
    ]);
    let table = stdout_of(&["table", first.to_str().unwrap(), bundle.to_str().unwrap()]);
    let lines: Vec<&str> = table.lines().collect();
    assert!(
        lines[0].contains("| five | MT Sister COT 4S |"),
        "{}",
        lines[0]
    );
    let row = |label: &str| {
        lines
            .iter()
            .find(|l| l.starts_with(&format!("| {label} |")))
            .copied()
    };
    // Rows by frames, along the ship; the drawing's 4.85 from the bundle.
    let spacings_five = spacings(&report(&first), "webframe_spacings");
    let spacings_four = spacings(&report(&second), "webframe_spacings");
    for (k, frames) in ["Fr. 62–67", "Fr. 67–72", "Fr. 72–77", "Fr. 77–82"]
        .iter()
        .enumerate()
    {
        let line =
            row(&format!("Δx {frames}")).unwrap_or_else(|| panic!("no row for {frames}: {table}"));
        let cells: Vec<&str> = line.split(" | ").collect();
        assert_eq!(cells[1], "4.850");
        assert!(
            cells[2].starts_with(&format!("{:.3}", spacings_five[k])),
            "{line}"
        );
        match k {
            0 => assert_eq!(cells[3].trim_end_matches(" |"), "—", "{line}"),
            _ => assert!(
                cells[3].starts_with(&format!("{:.3}", spacings_four[k - 1])),
                "{line}"
            ),
        }
    }
    assert!(table.contains("lined up by frame number"));
}

#[test]
fn what_is_no_report_is_refused_with_a_reason() {
    let dir = tempfile::tempdir().unwrap();
    let junk = dir.path().join("status.json");
    std::fs::write(&junk, r#"{"row": 3}"#).unwrap();
    let o = run(&["table", junk.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("neither a tankseg report.json nor a .tankseg bundle"),
        "{err}"
    );
    let drawing = dir.path().join("drawing.json");
    std::fs::write(&drawing, r#"{"webframe_spacing_m": "48.5"}"#).unwrap();
    let empty = dir.path().join("empty");
    std::fs::create_dir(&empty).unwrap();
    let o = run(&[
        "table",
        empty.to_str().unwrap(),
        "--drawing",
        drawing.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("no report.json or .tankseg bundle"));
}
