//! Hard scans: a sparsely seen top deck, a rough flight, and determinism across thread counts.

use tankseg_core::Side;
use tankseg_synth::{Drift, ScanParams, TankLayout};
use tankseg_tests::{check, run};

/// The paper missed this case by 0.34 m (V1S, ∆z1); we must stay within 0.05 m.
#[test]
fn sparse_top_stringer_deck() {
    let p = ScanParams { points: 1_500_000, seed: 21, top_stringer_coverage: 0.05, ..Default::default() };
    let case = run(&TankLayout::default(), &p, Side::Starboard);
    check(&case, 0.01, 0.05, 0.85);
}

#[test]
fn rough_scan_noise_waves_drift_outliers() {
    let p = ScanParams {
        points: 1_500_000,
        seed: 22,
        range_noise_m: 0.05,
        waviness_m: 0.02,
        drift: Drift { translation_m: 0.25, yaw_deg: 0.5 },
        outlier_fraction: 0.03,
        ..Default::default()
    };
    check(&run(&TankLayout::default(), &p, Side::Port), 0.02, 0.05, 0.80);
}

#[test]
fn same_output_whatever_the_thread_count() {
    let p = ScanParams { points: 400_000, seed: 23, ..Default::default() };
    let one = rayon::ThreadPoolBuilder::new().num_threads(1).build().unwrap();
    let three = rayon::ThreadPoolBuilder::new().num_threads(3).build().unwrap();
    let a = one.install(|| run(&TankLayout::default(), &p, Side::Starboard));
    let b = three.install(|| run(&TankLayout::default(), &p, Side::Starboard));
    assert_eq!(a.report, b.report);
    assert_eq!(a.seg.labels.label, b.seg.labels.label);
    assert_eq!(a.seg.labels.instance, b.seg.labels.instance);
}
