//! Scans above the point budget: the stages segment an even sample, then every point is labelled
//! from the structures found. With the budget set small, a generated tank above it must give the
//! same structures, labels as good against the truth, and the same deviations and dents as the
//! same scan segmented whole.

use glam::DVec3;
use tankseg_core::{Config, Side};
use tankseg_synth::{Dent, ScanParams, TankLayout};
use tankseg_tests::{miou, run_scan, run_with, Case, OFFSET};

fn max_difference(a: &[f64], b: &[f64], what: &str) -> f64 {
    assert_eq!(a.len(), b.len(), "{what}: {a:?} against {b:?}");
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}

/// The deformation of `case` nearest `at` on `surface`.
fn nearest(case: &Case, surface: &str, at: DVec3) -> (f64, DVec3) {
    case.report
        .deformations
        .iter()
        .filter(|d| d.surface == surface)
        .map(|d| (d.depth_m, DVec3::from(d.centre)))
        .min_by(|a, b| (a.1 - at).length().total_cmp(&(b.1 - at).length()))
        .unwrap_or_else(|| panic!("no deformation on the {surface}"))
}

#[test]
fn a_scan_above_the_budget_is_segmented_on_a_sample_and_every_point_labelled() {
    let side = Side::Starboard;
    let params = ScanParams {
        points: 3_000_000,
        seed: 5,
        dents: Dent::demo(side),
        ..Default::default()
    };
    let layout = TankLayout::default();
    let scan = tankseg_synth::generate(&layout, &params, side).expect("valid synthetic tank");
    let whole = run_scan(scan.clone(), side, &Config::default());
    // The same tank scanned with as many points as the sample: what the sampled path must match.
    let small_params = ScanParams {
        points: 1_000_000,
        ..params.clone()
    };
    let small = run_with(&layout, &small_params, side, &Config::default());
    let mut cfg = Config::default();
    cfg.sampling.max_points = 1_000_000;
    let sampled = run_scan(scan, side, &cfg);

    let (w, s) = (&whole.report, &sampled.report);
    assert!(!w.input.sampled && w.input.points_segmented == 3_000_000);
    assert!(s.input.sampled, "{:?}", s.input);
    assert_eq!(s.input.points_read, 3_000_000);
    let share = s.input.points_segmented as f64 / 1e6;
    assert!((0.99..=1.01).contains(&share), "{:?}", s.input);
    assert_eq!(sampled.seg.labels.label.len(), 3_000_000);
    assert_eq!(sampled.seg.findings.deviation.len(), 3_000_000);

    // The same structures.
    assert_eq!(
        s.hull.values().filter(|v| v.is_some()).count(),
        7,
        "{:?}",
        s.warnings
    );
    let truth = &whole.scan.truth;
    for (name, other) in [("whole scan", w), ("sample-sized scan", &small.report)] {
        let wf = max_difference(&s.webframe_spacings, &other.webframe_spacings, "webframes");
        let st = max_difference(&s.stringer_spacings, &other.stringer_spacings, "stringers");
        println!("spacings against the {name}'s: webframes {wf:.4} m, stringer decks {st:.4} m");
        // 0.0003 m seen.
        assert!(wf <= 0.001 && st <= 0.001);
    }
    // Against the truth, as the whole scans' accuracy tests ask (Tolerances::REALISTIC).
    let tol = tankseg_tests::Tolerances::REALISTIC;
    let wf_truth = max_difference(&s.webframe_spacings, &truth.webframe_spacings, "truth");
    let st_truth = max_difference(&s.stringer_spacings, &truth.stringer_spacings, "truth");
    println!(
        "spacings against the truth: webframes {wf_truth:.4} m, stringer decks {st_truth:.4} m"
    );
    assert!(
        wf_truth <= tol.webframe_m && st_truth <= tol.stringer_m,
        "spacings {wf_truth:.4} / {st_truth:.4} m off the truth"
    );

    // Labels as good against the truth, every point of the scan counted.
    let (mw, ms) = (miou(&small), miou(&sampled));
    println!(
        "mIoU: sampled {ms:.4}, a whole scan of the sample's size {mw:.4}, the whole scan {:.4}",
        miou(&whole)
    );
    assert!(
        ms >= mw - 0.01,
        "mIoU {ms:.4} against {mw:.4} for a whole scan of the sample's size:{}",
        tankseg_tests::confusion(&sampled)
    );

    // The deviation of points outside the sample, carried over from their neighbours, agrees with
    // the whole scan's own.
    let (dw, ds) = (
        &whole.seg.findings.deviation,
        &sampled.seg.findings.deviation,
    );
    let mut diff: Vec<f32> = dw
        .iter()
        .zip(ds)
        .filter(|(a, b)| a.is_finite() && b.is_finite())
        .map(|(a, b)| (a - b).abs())
        .collect();
    let both = diff.len() as f64 / dw.iter().filter(|a| a.is_finite()).count() as f64;
    diff.sort_by(f32::total_cmp);
    let (median, p95) = (diff[diff.len() / 2], diff[diff.len() * 95 / 100]);
    println!(
        "deviation on {:.1} % of the whole scan's plate points; differs by {:.1} mm (median), {:.1} mm (95 %)",
        both * 100.0,
        median * 1e3,
        p95 * 1e3
    );
    assert!(both >= 0.95 && median <= 0.002 && p95 <= 0.006);
    // Every point labelled, the noise aside, as many as the whole scan keeps.
    let kept = |c: &Case| c.report.input.points_used as f64;
    assert!((kept(&sampled) / kept(&whole) - 1.0).abs() < 0.01);

    // The demo's dents, as the whole scan finds them.
    for dent in Dent::demo(side) {
        let [x, y, z] = dent.centre_m.map(|c| c as f64);
        let at = DVec3::from(truth.origin)
            + DVec3::from(truth.x_axis) * x
            + DVec3::from(truth.y_axis) * y
            + DVec3::Z * z
            + OFFSET;
        let (dw, cw) = nearest(&whole, &dent.class, at);
        let (ds, cs) = nearest(&sampled, &dent.class, at);
        println!(
            "{:<12} true {:+.3} m; whole {dw:+.4} m, {:.2} m off; sampled {ds:+.4} m, {:.2} m off",
            dent.class,
            dent.depth_m,
            (cw - at).length(),
            (cs - at).length()
        );
        // Seen: depths within 7.4 mm of each other, centres within 0.05 m.
        assert!((ds - dw).abs() <= 0.01 && (cs - cw).length() <= 0.15);
    }
}
