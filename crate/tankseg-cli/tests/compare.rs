//! `tankseg compare`: one generated tank scanned twice — another seed (so another random pose
//! and trajectory noise), odometry drift in the second — with one dent deepened, two added and
//! two left as they were: exactly those changes reported, each depth change within its ± of the
//! truth, nothing else changed; the current survey's bundle carries the previous findings.

use std::path::Path;
mod common;
use common::{ok, run};

/// Both surveys' dents (a starboard tank: its inner side at y +9 m, outer side shell at −9 m).
const KEPT: [&str; 2] = ["webframe:0,8,11,0.6,0.05", "bottom:-3,2,0,1.0,-0.05"];
const DEEPENED: (&str, &str, f64) = (
    "inner_side:2,9,7,0.8,-0.06",
    "inner_side:2,9,7,0.8,-0.10",
    -0.04,
);
const ADDED: [(&str, f64); 2] = [
    ("outer_side_shell:-6,-9,11,0.8,-0.06", -0.06),
    ("fore_bulkhead:12.5,3,11,0.8,-0.06", -0.06),
];

fn generate(out: &Path, seed: &str, dents: &[&str], extra: &[&str]) {
    let mut args = vec![
        "generate",
        "--side",
        "starboard",
        "--points",
        "1000000",
        "--seed",
        seed,
    ];
    for d in dents {
        args.extend(["--dent", d]);
    }
    args.extend(extra);
    args.extend(["--out", out.to_str().unwrap()]);
    ok(&args);
}

/// The tank scanned twice, from seeds `seeds`: the previous scan with the kept dents and the one
/// deepened as it was, the current one with it deepened and two added, drifting.
fn scanned_twice(prev_scan: &Path, cur_scan: &Path, seeds: [&str; 2]) {
    let mut before: Vec<&str> = KEPT.to_vec();
    before.push(DEEPENED.0);
    generate(prev_scan, seeds[0], &before, &[]);
    let mut after: Vec<&str> = KEPT.to_vec();
    after.push(DEEPENED.1);
    after.extend(ADDED.map(|a| a.0));
    generate(cur_scan, seeds[1], &after, &["--drift", "0.1,0.3"]);
}

#[test]
fn a_tank_scanned_twice_reports_exactly_the_dents_that_changed() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let (prev_scan, cur_scan) = (d.join("2024.ply"), d.join("2026.ply"));
    scanned_twice(&prev_scan, &cur_scan, ["1", "2"]);
    let prev = d.join("2024.tankseg");
    ok(&[
        "share",
        prev_scan.to_str().unwrap(),
        "--side",
        "starboard",
        "--out",
        prev.to_str().unwrap(),
        "--vessel",
        "MT Sister",
        "--tank",
        "COT 3S",
        "--date",
        "2024-05",
        "--cad-webframe",
        "4.85",
    ]);
    let (change_path, bundle) = (d.join("change.json"), d.join("2026.tankseg"));
    let said = ok(&[
        "compare",
        prev.to_str().unwrap(),
        cur_scan.to_str().unwrap(),
        "--side",
        "starboard",
        "--out",
        change_path.to_str().unwrap(),
        "--bundle",
        bundle.to_str().unwrap(),
        "--date",
        "2026-11",
    ]);
    let change: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&change_path).unwrap()).unwrap();
    // Aligned: the generator poses every seed at random, so this undid a real rigid motion.
    let a = &change["alignment"];
    assert_eq!(a["converged"], true, "{a}");
    assert!(a["method"].as_str().unwrap().contains("ICP"), "{a}");
    let rms = a["residual_rms_m"].as_f64().unwrap();
    // Two surveys' range noise (σ 0.02 m each) between corresponding points: ~0.028 m.
    assert!(rms < 0.035, "residual {rms} m");
    assert!(a["inliers"].as_u64().unwrap() > 50_000, "{a}");

    // The deformations: by plate, exactly the truth's changes.
    let deformations = change["deformations"].as_array().unwrap();
    let of = |surface: &str| -> Vec<&serde_json::Value> {
        deformations
            .iter()
            .filter(|x| x["surface"] == surface)
            .collect()
    };
    let within = |x: &serde_json::Value, truth: f64| {
        let (c, pm) = (
            x["change_m"].as_f64().unwrap(),
            x["change_uncertainty_m"].as_f64().unwrap(),
        );
        assert!(pm > 0.0 && pm < 0.03, "± {pm}: {x}");
        assert!(
            (c - truth).abs() <= pm,
            "change {c} ± {pm} vs the truth's {truth}: {x}"
        );
    };
    let deepened = of("inner_side");
    assert_eq!(deepened.len(), 1, "{deepened:?}");
    assert_eq!(deepened[0]["status"], "grown");
    within(deepened[0], DEEPENED.2);
    for (surface, truth) in [
        ("outer_side_shell", ADDED[0].1),
        ("fore_bulkhead", ADDED[1].1),
    ] {
        let added = of(surface);
        assert_eq!(added.len(), 1, "{surface}: {added:?}");
        assert_eq!(added[0]["status"], "new", "{surface}");
        // Read flat in the previous survey's points there, within its detection.
        assert_eq!(added[0]["previous_read"], true);
        assert!(added[0]["previous_depth_m"].as_f64().unwrap().abs() < 0.02);
        within(added[0], truth);
    }
    for surface in ["webframe", "bottom"] {
        let kept = of(surface);
        assert_eq!(kept.len(), 1, "{surface}: {kept:?}");
        assert_eq!(kept[0]["status"], "unchanged", "{surface}: {}", kept[0]);
        within(kept[0], 0.0);
    }
    assert_eq!(deformations.len(), 5, "{deformations:?}");
    let s = &change["summary"];
    assert_eq!(
        [
            &s["deformations_new"],
            &s["deformations_grown"],
            &s["deformations_shrunk"],
            &s["deformations_gone"],
            &s["deformations_unchanged"],
        ],
        [2, 1, 0, 0, 2]
    );

    // Nothing else changed: every member the same, no spacing changed beyond its detection.
    for key in ["webframes", "stringer_decks"] {
        for m in change[key].as_array().unwrap() {
            assert_eq!(m["status"], "same", "{m}");
            // Each survey places a member within the paper's 0.01 m: two, within 0.02 m.
            assert!(m["moved_m"].as_f64().unwrap().abs() <= 0.02, "{m}");
        }
    }
    assert_eq!(change["webframe_spacings"].as_array().unwrap().len(), 4);
    assert_eq!(change["stringer_spacings"].as_array().unwrap().len(), 3);
    assert_eq!(s["spacings_changed"], 0);
    assert_eq!(s["members_not_matched"], 0);
    assert!(said.contains("2 new, 1 grown; 2 unchanged"), "{said}");

    // The current survey's bundle: its own report, the previous one's findings and the change.
    let b = tankseg_formats::bundle::read(&std::fs::read(&bundle).unwrap()).unwrap();
    let carried = b.meta.previous.expect("the previous survey's findings");
    assert_eq!(carried.info.date, "2024-05");
    assert_eq!(carried.change, change);
    let previous = tankseg_formats::bundle::read(&std::fs::read(&prev).unwrap()).unwrap();
    assert_eq!(
        carried.report, previous.meta.report,
        "the previous survey's own report"
    );
    assert!(b.points.len() > 100_000 && previous.meta.previous.is_none());
    assert_eq!(
        (b.meta.info.vessel.as_str(), b.meta.info.date.as_str()),
        ("MT Sister", "2026-11")
    );
    assert_eq!(b.meta.cad.webframe_spacing_m, "4.85");
}

#[test]
fn surveys_that_cannot_be_compared_say_why() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let scan = d.join("s.ply");
    ok(&[
        "generate",
        "--side",
        "port",
        "--points",
        "200000",
        "--out",
        scan.to_str().unwrap(),
    ]);
    let out = d.join("change.json");
    // A scan without its side.
    let o = run(&[
        "compare",
        scan.to_str().unwrap(),
        scan.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("--side"));
    // A port tank's survey against a starboard tank's.
    let (port, starboard) = (d.join("port.tankseg"), d.join("sb.ply"));
    ok(&[
        "share",
        scan.to_str().unwrap(),
        "--side",
        "port",
        "--out",
        port.to_str().unwrap(),
    ]);
    ok(&[
        "generate",
        "--side",
        "starboard",
        "--points",
        "200000",
        "--out",
        starboard.to_str().unwrap(),
    ]);
    let refused = |args: &[&str], says: &str| {
        let o = run(args);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{err}");
        assert!(err.contains(says), "{err}");
    };
    let (port_s, out_s) = (port.to_str().unwrap(), out.to_str().unwrap());
    refused(
        &[
            "compare",
            port_s,
            starboard.to_str().unwrap(),
            "--side",
            "starboard",
            "--out",
            out_s,
        ],
        "--side starboard is given, but this bundle is of a port tank",
    );
    // Two bundles, of a port and a starboard tank.
    let sb_bundle = d.join("sb.tankseg");
    ok(&[
        "share",
        starboard.to_str().unwrap(),
        "--side",
        "starboard",
        "--out",
        sb_bundle.to_str().unwrap(),
    ]);
    refused(
        &[
            "compare",
            port_s,
            sb_bundle.to_str().unwrap(),
            "--out",
            out_s,
        ],
        "port tank and this one of a starboard tank",
    );
    assert!(!out.exists());
}

/// A dent the current survey's own detection misses (seed 4 sees the outer side shell too
/// sparsely to report it) is still found as a change, cell by cell, against the previous survey.
#[test]
fn a_dent_neither_survey_reports_is_found_from_the_change_itself() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let (prev_scan, cur_scan, prev) = (d.join("a.ply"), d.join("b.ply"), d.join("a.tankseg"));
    scanned_twice(&prev_scan, &cur_scan, ["3", "4"]);
    ok(&[
        "share",
        prev_scan.to_str().unwrap(),
        "--side",
        "starboard",
        "--out",
        prev.to_str().unwrap(),
    ]);
    let out = d.join("change.json");
    ok(&[
        "compare",
        prev.to_str().unwrap(),
        cur_scan.to_str().unwrap(),
        "--side",
        "starboard",
        "--out",
        out.to_str().unwrap(),
    ]);
    let change: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&out).unwrap()).unwrap();
    let deformations = change["deformations"].as_array().unwrap();
    let statuses: Vec<(&str, &str)> = deformations
        .iter()
        .map(|x| {
            (
                x["surface"].as_str().unwrap(),
                x["status"].as_str().unwrap(),
            )
        })
        .collect();
    assert_eq!(deformations.len(), 5, "{statuses:?}");
    for (surface, status, truth) in [
        ("outer_side_shell", "new", ADDED[0].1),
        ("fore_bulkhead", "new", ADDED[1].1),
        ("inner_side", "grown", DEEPENED.2),
        ("webframe", "unchanged", 0.0),
        ("bottom", "unchanged", 0.0),
    ] {
        let x = deformations
            .iter()
            .find(|x| x["surface"] == surface)
            .unwrap_or_else(|| panic!("no {surface}: {statuses:?}"));
        assert_eq!(x["status"], status, "{x}");
        let (c, pm) = (
            x["change_m"].as_f64().unwrap(),
            x["change_uncertainty_m"].as_f64().unwrap(),
        );
        assert!((c - truth).abs() <= pm, "{surface}: {c} ± {pm} vs {truth}");
    }
}
