//! Hard scans: a sparsely seen top deck, a rough flight, determinism across thread counts, and
//! degenerate points (copies, tight clusters) that must neither slow the search nor move a result.

use glam::{DVec3, Vec3};
use tankseg_core::{Config, Side};
use tankseg_synth::{Drift, ScanParams, TankLayout};
use tankseg_tests::{check, check_stiffeners, run, segment, Tolerances};

/// A noisier scan (5 cm): labels a little below the realistic tanks' (mIoU 0.935 seen, hull plates
/// ≥ 0.925, the stiffeners 0.876), spacings as good.
const NOISY: Tolerances = Tolerances {
    miou: 0.92,
    plate_iou: 0.9,
    stiffener_iou: 0.8,
    ..Tolerances::REALISTIC
};

/// The paper missed this case by 0.34 m (V1S, ∆z1).
#[test]
fn sparse_top_stringer_deck() {
    let p = ScanParams {
        points: 1_500_000,
        seed: 21,
        top_stringer_coverage: 0.05,
        ..Default::default()
    };
    let case = run(&TankLayout::default(), &p, Side::Starboard);
    check(&case, Tolerances::REALISTIC);
}

/// A sparse top deck (10 % of the others' points) 0.21 m above the face plate of the deck
/// transverse (rings 2.86 m deep): the fit drew the deck towards the face plate (spacing off by
/// 0.21 m) until the webframes' face plates left the stringer search with their webframes.
#[test]
fn sparse_top_deck_beside_a_deck_transverse_face_plate() {
    let layout = TankLayout {
        webframes: 5,
        webframe_spacing_m: 5.411,
        width_m: 23.87,
        height_m: 26.24,
        hopper_height_m: 3.78,
        hopper_width_m: 3.74,
        stringer_heights_m: vec![23.59, 17.83],
        stringer_walls: tankseg_synth::StringerWalls::All,
        stringer_width_m: 2.07,
        ring_depth_m: 2.86,
        face_plate_width_m: 0.47,
        stiffener_depth_m: 0.35,
        stiffener_spacing_m: 1.08,
        ..Default::default()
    };
    let p = ScanParams {
        points: 1_000_000,
        seed: 17,
        outlier_fraction: 0.05,
        top_stringer_coverage: 0.1,
        ..Default::default()
    };
    check(&run(&layout, &p, Side::Starboard), Tolerances::REALISTIC);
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
            step_m: 0.0,
        },
        outlier_fraction: 0.03,
        ..Default::default()
    };
    // Seen: spacings within 0.0006 / 0.0022 m, mIoU 0.899 (the bulkheads 0.881, the stiffeners
    // 0.796, the decks 0.922).
    let rough = Tolerances {
        webframe_m: 0.002,
        stringer_m: 0.005,
        miou: 0.88,
        plate_iou: 0.86,
        deck_iou: 0.88,
        stiffener_iou: 0.75,
        ..Tolerances::REALISTIC
    };
    check(&run(&TankLayout::default(), &p, Side::Port), rough);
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
    let bits = |c: &tankseg_tests::Case| -> Vec<u32> {
        c.seg
            .findings
            .deviation
            .iter()
            .map(|d| d.to_bits())
            .collect()
    };
    assert!(bits(&a) == bits(&b), "the deviation maps differ");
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
        check(&run(&layout, &p, Side::Port), Tolerances::REALISTIC);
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
        check(&run(&layout, &p, Side::Port), NOISY);
    }
}

/// 100 000 copies of one point, or 100 000 points in one cubic millimetre, added to a tank: the
/// same webframes and stringer decks as without them, and each copy labelled as the point it
/// repeats. (The search once spent N² distances on N coincident points: 42 s for this tank.)
#[test]
fn copies_and_tight_clusters_change_nothing() {
    let p = ScanParams {
        points: 400_000,
        seed: 24,
        ..Default::default()
    };
    let clean = run(&TankLayout::default(), &p, Side::Starboard);
    let original = clean.scan.points.len() / 2;
    let mid = clean.scan.points[original];
    let mut rnd = 0x9e37_79b9_7f4a_7c15u64;
    let mut jitter = move || {
        rnd ^= rnd << 13;
        rnd ^= rnd >> 7;
        rnd ^= rnd << 17;
        (rnd >> 40) as f32 / (1u64 << 24) as f32 * 0.001
    };
    let copies: Vec<Vec3> = vec![mid; 100_000];
    let cluster: Vec<Vec3> = (0..100_000)
        .map(|_| mid + Vec3::new(jitter(), jitter(), jitter()))
        .collect();
    for (what, extra) in [("copies", copies), ("a 1 mm cluster", cluster)] {
        let mut points = clean.scan.points.clone();
        points.extend(&extra);
        let cloud = tankseg_core::Cloud::new(DVec3::ZERO, points);
        let seg = segment(&cloud, Side::Starboard, &Config::default()).unwrap();
        let r = seg.report("degenerate", &[]);
        assert_eq!(r.webframes.len(), clean.report.webframes.len(), "{what}");
        assert_eq!(
            r.stringer_decks.len(),
            clean.report.stringer_decks.len(),
            "{what}"
        );
        let pairs = r
            .webframe_spacings
            .iter()
            .zip(&clean.report.webframe_spacings)
            .chain(
                r.stringer_spacings
                    .iter()
                    .zip(&clean.report.stringer_spacings),
            );
        for (a, b) in pairs {
            assert!((a - b).abs() < 0.002, "{what}: {a} vs {b}");
        }
        assert!(
            r.warnings.iter().any(|w| w.contains("only repeat others")),
            "{what}: {:?}",
            r.warnings
        );
        // Each copy is labelled as the point it repeats, class and instance, and that point as
        // without the copies.
        if what == "copies" {
            let l = &seg.labels;
            let (class, instance) = (l.label[original], l.instance[original]);
            assert_eq!(
                (class, instance),
                (
                    clean.seg.labels.label[original],
                    clean.seg.labels.instance[original]
                ),
                "{what}: the original point's label moved"
            );
            let n = clean.scan.points.len();
            assert!(
                (n..l.label.len()).all(|i| l.label[i] == class && l.instance[i] == instance),
                "{what}: a copy labelled otherwise than the point it repeats ({class}, {instance})"
            );
        }
    }
}

/// Top decks seen with 2 % of their returns, 2–3 m below the deck, in tanks of other sizes: one
/// was lost (3 of 4 decks, no warning) and others placed on the web of the longitudinal beside
/// them, 0.09–0.23 m off. Each is found within 0.05 m, and marked doubtful for its few points.
#[test]
fn thin_top_decks_are_found_and_doubted() {
    let tanks = [
        (
            15.34,
            24.47,
            4.03,
            3.01,
            6,
            5.026,
            vec![21.87, 17.98, 14.67, 10.41],
            444,
            Side::Starboard,
        ),
        (
            15.73,
            21.49,
            3.91,
            3.85,
            5,
            3.408,
            vec![18.56, 15.59, 12.44, 6.98],
            481,
            Side::Port,
        ),
    ];
    for (
        width_m,
        height_m,
        hopper_height_m,
        hopper_width_m,
        webframes,
        spacing,
        decks,
        seed,
        side,
    ) in tanks
    {
        let layout = TankLayout {
            width_m,
            height_m,
            hopper_height_m,
            hopper_width_m,
            webframes,
            webframe_spacing_m: spacing,
            stringer_heights_m: decks,
            ..Default::default()
        };
        let p = ScanParams {
            points: 1_500_000,
            seed,
            top_stringer_coverage: 0.02,
            ..Default::default()
        };
        let case = run(&layout, &p, side);
        check(&case, Tolerances::REALISTIC);
        let top = &case.report.stringer_decks[0].confidence;
        assert!(
            top.value < 0.5
                && top.doubts[0]
                    .starts_with("fewer than 10 % of the median stringer deck's points"),
            "{top:?}"
        );
    }
}

/// The default tank scanned with `seed`, without the points `hidden` picks (index into the
/// scan, whose truth it may read), segmented: its report.
fn segment_without(
    seed: u64,
    side: Side,
    hidden: impl Fn(&tankseg_synth::SynthScan, usize) -> bool,
) -> tankseg_core::Report {
    let p = ScanParams {
        points: 1_500_000,
        seed,
        ..Default::default()
    };
    let scan = tankseg_synth::generate(&TankLayout::default(), &p, side).unwrap();
    let seen: Vec<Vec3> = (0..scan.points.len())
        .filter(|&i| !hidden(&scan, i))
        .map(|i| scan.points[i])
        .collect();
    let cloud = tankseg_core::Cloud::new(DVec3::ZERO, seen);
    let seg = segment(&cloud, side, &Config::default()).unwrap();
    seg.report("partly seen", &[])
}

/// A webframe the drone did not see is not invented, and not forgotten either: the others'
/// spacing expects it, and the report says where.
#[test]
fn a_webframe_not_seen_is_said_where_the_spacing_expects_it() {
    let layout = TankLayout::default();
    // Webframe 3's points gone, as if hidden from the whole flight.
    let webframe = tankseg_core::Class::Webframe.code();
    let r = segment_without(5, Side::Port, |scan, i| {
        scan.labels[i] == webframe && scan.instances[i] == 3
    });
    assert_eq!(r.webframes.len(), 4, "{:?}", r.webframe_spacings);
    let expected: Vec<_> = r
        .unconfirmed
        .iter()
        .filter(|u| u.kind == "webframe")
        .collect();
    assert_eq!(expected.len(), 1, "{:#?}", r.unconfirmed);
    let u = expected[0];
    assert!(
        u.why
            .starts_with("expected from the other webframes' spacing (4.85 m)"),
        "{}",
        u.why
    );
    // Where the truth has it, from the aft bulkhead.
    let truth_from_aft = (layout.webframe_x()[2] + layout.length() / 2.0) as f64;
    let found = u.x_from_aft_m.unwrap();
    assert!(
        (found - truth_from_aft).abs() < 0.05,
        "{found} vs {truth_from_aft}"
    );
}

/// A top deck seen along a third of the tank only is not taken for a deck (it could be a bracket
/// run), but it is not passed over either: the report says a deck-like peak was there, at its
/// height above the bottom, and why it was not confirmed.
#[test]
fn a_deck_seen_along_a_third_of_the_tank_is_said_not_confirmed() {
    let layout = TankLayout::default();
    let deck = tankseg_core::Class::StringerDeck.code();
    let aft_third = -layout.length() as f64 / 2.0 + layout.length() as f64 / 3.0;
    let r = segment_without(6, Side::Starboard, |scan, i| {
        let t = &scan.truth;
        let x = (scan.points[i].as_dvec3() - DVec3::from(t.origin)).dot(DVec3::from(t.x_axis));
        scan.labels[i] == deck && scan.instances[i] == 1 && x > aft_third
    });
    assert_eq!(r.stringer_decks.len(), 3, "{:?}", r.stringer_spacings);
    let said: Vec<_> = r
        .unconfirmed
        .iter()
        .filter(|u| u.kind == "stringer_deck")
        .collect();
    assert_eq!(said.len(), 1, "{:#?}", r.unconfirmed);
    let u = said[0];
    assert!((u.z_from_bottom_m.unwrap() - 19.5).abs() < 0.3, "{u:?}");
    assert!(
        u.why
            .contains("of the wall's length (a deck runs along at least 50 %)"),
        "{}",
        u.why
    );
}

/// A sparse scan (200–400 k points): a stiffener is seen by tens of points, and the webframes'
/// roots on a side shell stand in lines too. Whatever is found, what is not doubted is true: at its
/// number, within 0.04 m, 90 % of its spacings within 0.04 m (nothing need be found; seen: 2–3 cm
/// where 1.2 M points place them within millimetres).
#[test]
fn a_sparse_scans_confident_stiffeners_are_true_ones() {
    let sparse = Tolerances {
        stiffener_m: 0.04,
        stiffener_spacing_m: 0.04,
        stiffeners_found: 0.0,
        stiffeners_confident: 0.0,
        ..Tolerances::REALISTIC
    };
    for (points, seed, side) in [
        (300_000, 41, Side::Port),
        (200_000, 42, Side::Starboard),
        (400_000, 43, Side::Starboard),
    ] {
        let p = ScanParams {
            points,
            seed,
            ..Default::default()
        };
        check_stiffeners(&run(&TankLayout::default(), &p, side), &sparse);
    }
}

/// A weak line between two stiffeners (a bracket's, a manhole rim's) must not halve a plate's
/// spacing and double its numbers (a helper's hunt: a 3-webframe tank's bottom numbered 1–33 for
/// its 17 longitudinals, every location's L number wrong): whatever the webframes, each plate's
/// confident stiffeners carry the truth's numbers where its first is seen, and no plate's numbers
/// run past its truth's count.
#[test]
fn stiffener_numbers_are_the_drawings_whatever_the_webframes() {
    for (webframes, seed) in [(3, 2), (7, 4)] {
        let layout = TankLayout {
            webframes,
            ..TankLayout::default()
        };
        let p = ScanParams {
            points: 1_000_000,
            seed,
            ..Default::default()
        };
        let case = run(&layout, &p, Side::Starboard);
        let (r, t) = (&case.report, &case.scan.truth);
        for plate in tankseg_core::HullSurface::ALL {
            let truth: Vec<_> = t
                .stiffeners
                .iter()
                .filter(|s| s.plate == plate.key())
                .collect();
            let found: Vec<_> = r.stiffeners.iter().filter(|s| s.plate == plate).collect();
            let Some(last) = found.last() else { continue };
            assert!(
                last.number as usize <= truth.len(),
                "{webframes} webframes, {}: numbered to {} for {} stiffeners",
                plate.key(),
                last.number,
                truth.len()
            );
            let first_seen = truth
                .first()
                .is_some_and(|s| (found[0].position_m - s.position_m).abs() < 0.05);
            for f in found
                .iter()
                .filter(|f| first_seen && f.confidence.value >= 0.5)
            {
                let s = truth
                    .iter()
                    .find(|s| (s.position_m - f.position_m).abs() < 0.05);
                assert_eq!(
                    s.map(|s| s.number),
                    Some(f.number),
                    "{webframes} webframes: {} at {} m",
                    f.id,
                    f.position_m
                );
            }
        }
    }
}
