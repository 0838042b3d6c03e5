//! Helpers for the end-to-end tests: run a synthetic tank through the pipeline and score the result
//! against its exact truth.

use glam::DVec3;
use tankseg_core::{Config, HullSurface, Report, Segmentation, Side, Silent};
use tankseg_synth::{ScanParams, SynthScan, TankLayout};

pub struct Case {
    pub scan: SynthScan,
    pub seg: Segmentation,
    pub report: Report,
}

pub fn run(layout: &TankLayout, params: &ScanParams, side: Side) -> Case {
    let scan = tankseg_synth::generate(layout, params, side).expect("valid synthetic tank");
    let cloud = tankseg_core::Cloud::new(DVec3::ZERO, scan.points.clone());
    let seg = tankseg_core::segment(&cloud, side, &Config::default(), &Silent, &|| {
        std::time::Duration::ZERO
    })
    .expect("segmentation runs");
    let report = seg.report("synthetic", &[]);
    Case { scan, seg, report }
}

/// Per hull surface: (angle between fitted and true normal in degrees, mean offset of the true
/// surface's points from the fitted plane in m). Panics naming any surface not found.
pub fn hull_errors(case: &Case) -> Vec<(&'static str, f64, f64)> {
    HullSurface::ALL
        .iter()
        .enumerate()
        .map(|(k, h)| {
            let key = h.key();
            let truth = case
                .scan
                .truth
                .hull
                .iter()
                .find(|(n, _)| n == key)
                .unwrap()
                .1;
            let fit = case.report.hull[key]
                .as_ref()
                .unwrap_or_else(|| panic!("{key} not found: {:?}", case.report.warnings))
                .plane;
            let cos = truth[0] * fit[0] + truth[1] * fit[1] + truth[2] * fit[2];
            let angle = cos.abs().min(1.0).acos().to_degrees();
            assert!(cos > 0.0, "{key}: fitted normal points out of the tank");
            let code = k as u8 + 1;
            let (mut sum, mut n) = (0f64, 0usize);
            for (p, _) in case
                .scan
                .points
                .iter()
                .zip(&case.scan.labels)
                .filter(|(_, l)| **l == code)
            {
                let p = p.as_dvec3();
                sum += fit[0] * p.x + fit[1] * p.y + fit[2] * p.z + fit[3];
                n += 1;
            }
            (key, angle, (sum / n as f64).abs())
        })
        .collect()
}

/// Largest |found − true| over consecutive spacings; panics if the counts differ.
pub fn spacing_error(found: &[f64], truth: &[f64], what: &str) -> f64 {
    assert_eq!(
        found.len(),
        truth.len(),
        "{what}: found spacings {found:?}, true {truth:?}"
    );
    found
        .iter()
        .zip(truth)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max)
}

/// IoU per class 1..=9 of the pipeline's labels against the truth (all points count).
pub fn class_iou(case: &Case) -> Vec<f64> {
    let (pred, truth) = (&case.seg.labels.label, &case.scan.labels);
    (1u8..=9)
        .map(|c| {
            let (mut inter, mut union) = (0usize, 0usize);
            for (&p, &t) in pred.iter().zip(truth) {
                let (a, b) = (p == c, t == c);
                inter += (a && b) as usize;
                union += (a || b) as usize;
            }
            inter as f64 / union.max(1) as f64
        })
        .collect()
}

pub fn miou(case: &Case) -> f64 {
    let iou = class_iou(case);
    iou.iter().sum::<f64>() / iou.len() as f64
}

/// All of the accuracy requirements for one case, with the tolerances given.
pub fn check(case: &Case, webframe_tol_m: f64, stringer_tol_m: f64, min_miou: f64) {
    let r = &case.report;
    let t = &case.scan.truth;
    for (key, angle, offset) in hull_errors(case) {
        assert!(angle <= 2.0, "{key}: normal off by {angle:.2}°");
        assert!(offset <= 0.05, "{key}: offset by {offset:.3} m");
    }
    assert_eq!(
        r.webframes.len(),
        t.webframe_x.len(),
        "webframe count; warnings {:?}",
        r.warnings
    );
    assert_eq!(
        r.stringer_decks.len(),
        t.stringer_z.len(),
        "stringer count: found z {:?}",
        r.stringer_decks.iter().map(|s| s.z).collect::<Vec<_>>()
    );
    let we = spacing_error(&r.webframe_spacings, &t.webframe_spacings, "webframes");
    assert!(
        we <= webframe_tol_m,
        "webframe spacing error {we:.4} m: {:?} vs {:?}",
        r.webframe_spacings,
        t.webframe_spacings
    );
    let se = spacing_error(&r.stringer_spacings, &t.stringer_spacings, "stringers");
    assert!(
        se <= stringer_tol_m,
        "stringer spacing error {se:.4} m: {:?} vs {:?}",
        r.stringer_spacings,
        t.stringer_spacings
    );
    let iou = class_iou(case);
    let m = iou.iter().sum::<f64>() / 9.0;
    assert!(
        m >= min_miou,
        "mIoU {m:.3} < {min_miou}: per class {iou:.3?}"
    );
    eprintln!(
        "ok: webframe err {we:.4} m, stringer err {se:.4} m, mIoU {m:.3}, per class {iou:.3?}"
    );
}
