//! Hard scans: a sparsely seen top deck, a rough flight, and determinism across thread counts.

use tankseg_core::Side;
use tankseg_synth::{Drift, ScanParams, TankLayout};
use tankseg_tests::{check, run};

/// The paper missed this case by 0.34 m (V1S, ∆z1); we must stay within 0.05 m.
#[test]
fn sparse_top_stringer_deck() {
    let p = ScanParams {
        points: 1_500_000,
        seed: 21,
        top_stringer_coverage: 0.05,
        ..Default::default()
    };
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
        drift: Drift {
            translation_m: 0.25,
            yaw_deg: 0.5,
        },
        outlier_fraction: 0.03,
        ..Default::default()
    };
    check(
        &run(&TankLayout::default(), &p, Side::Port),
        0.02,
        0.05,
        0.80,
    );
}

#[test]
fn same_output_whatever_the_thread_count() {
    let p = ScanParams {
        points: 400_000,
        seed: 23,
        ..Default::default()
    };
    let one = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap();
    let three = rayon::ThreadPoolBuilder::new()
        .num_threads(3)
        .build()
        .unwrap();
    let a = one.install(|| run(&TankLayout::default(), &p, Side::Starboard));
    let b = three.install(|| run(&TankLayout::default(), &p, Side::Starboard));
    assert_eq!(a.report, b.report);
    assert_eq!(a.seg.labels.label, b.seg.labels.label);
    assert_eq!(a.seg.labels.instance, b.seg.labels.instance);
}

/// Layouts that broke earlier versions, found by a random sweep of layouts, noise and coverage.
mod regressions {
    use super::*;

    /// A steep hopper (normal 57° from vertical) on a tank about as long as it is wide: the paper's
    /// PCA axis was arbitrary there and |nx| < 0.1 left the hopper no candidates; the frame flipped.
    #[test]
    fn steep_hopper_nearly_square_tank() {
        let layout = TankLayout {
            webframes: 5,
            webframe_spacing_m: 4.411,
            stringer_heights_m: vec![17.17, 13.39],
            width_m: 21.13,
            height_m: 20.37,
            hopper_height_m: 3.55,
            hopper_width_m: 2.33,
            ..Default::default()
        };
        let p = ScanParams {
            points: 1_000_000,
            seed: 13,
            outlier_fraction: 0.05,
            waviness_m: 0.02,
            ..Default::default()
        };
        check(&run(&layout, &p, Side::Port), 0.01, 0.03, 0.85);
    }

    /// Noisy normals let the webs of the hopper's longitudinals (as steep as the hopper, facing
    /// away) win the hopper fit, and the hopper band then no longer hid the hopper from the
    /// stringer search.
    #[test]
    fn noisy_hopper_is_not_its_stiffeners() {
        let layout = TankLayout {
            webframes: 4,
            webframe_spacing_m: 4.972,
            stringer_heights_m: vec![16.01, 12.36, 7.96],
            width_m: 18.33,
            height_m: 18.92,
            hopper_height_m: 4.17,
            hopper_width_m: 3.79,
            ..Default::default()
        };
        let p = ScanParams {
            points: 1_500_000,
            seed: 7,
            range_noise_m: 0.05,
            outlier_fraction: 0.05,
            ..Default::default()
        };
        check(&run(&layout, &p, Side::Port), 0.01, 0.03, 0.85);
    }
}
