//! The inspection findings against the generator's truth: dents found on their surface with their
//! depth and centre, no false ones on wavy, drifted plates, an unscanned patch reported as a hole,
//! a failed loop closure reported as a double surface and not as dents; no deformation on noisy,
//! drifted tanks without dents, each dent's depth within its stated uncertainty, a plate too noisy
//! for its limit said so, holes only where the plates can be.

use glam::DVec3;
use tankseg_core::report::DeformationInfo;
use tankseg_core::{Config, HullSurface, Side};
use tankseg_synth::perturb::random_layout;
use tankseg_synth::{Dent, Drift, ScanParams, TankLayout, Truth};
use tankseg_tests::{run, run_with, Case, OFFSET};

/// 5 cm and 0.1° over the flight.
const MILD_DRIFT: Drift = Drift {
    translation_m: 0.05,
    yaw_deg: 0.1,
    step_m: 0.0,
};

fn params(points: usize, seed: u64) -> ScanParams {
    ScanParams {
        points,
        seed,
        ..Default::default()
    }
}

/// Dents from their `CLASS:X,Y,Z,RADIUS,DEPTH` specs (as `tankseg generate --dent` takes them).
fn dents(specs: &[&str]) -> Vec<Dent> {
    specs.iter().map(|s| s.parse().unwrap()).collect()
}

/// Where a point `position_m` along `plate`'s numbering axis stands among its longitudinals in
/// the truth, in a location's words ("between L8 and L9"; "at L8" within 0.06 m of one).
fn among_longitudinals(truth: &Truth, plate: &str, position_m: f64) -> String {
    let on: Vec<_> = (truth.stiffeners.iter())
        .filter(|s| s.plate == plate)
        .collect();
    if let Some(s) = on
        .iter()
        .find(|s| (s.position_m - position_m).abs() <= 0.06)
    {
        return format!("at L{}", s.number);
    }
    let before = on.iter().rev().find(|s| s.position_m < position_m);
    let after = on.iter().find(|s| s.position_m > position_m);
    match (before, after) {
        (Some(a), Some(b)) => format!("between L{} and L{}", a.number, b.number),
        _ => panic!("{position_m} m is not between two of the {plate}'s longitudinals"),
    }
}

/// `location` says `parts` in that order, then the height above a member (`(words, metres)`)
/// within 0.1 m.
fn assert_said(location: &str, parts: &[&str], (above, metres): (&str, f64)) {
    let mut words: Vec<&str> = location.split(", ").collect();
    let last = words.pop().unwrap_or_default();
    assert_eq!(words, parts, "{location}");
    let said: f64 = (last.strip_suffix(&format!(" m {above}")))
        .and_then(|m| m.parse().ok())
        .unwrap_or_else(|| panic!("{location}: no height {above}"));
    assert!(
        (said - metres).abs() < 0.1,
        "{location}: {metres:.2} m {above}"
    );
}

/// A tank-frame point of the truth in the report's input coordinates.
fn to_input(truth: &Truth, p: [f32; 3]) -> DVec3 {
    let [x, y, z] = p.map(|c| c as f64);
    DVec3::from(truth.origin)
        + DVec3::from(truth.x_axis) * x
        + DVec3::from(truth.y_axis) * y
        + DVec3::Z * z
        + OFFSET
}

fn deepest_false<'a>(case: &'a Case, dents: &[Dent]) -> Option<&'a DeformationInfo> {
    let truth = &case.scan.truth;
    case.report
        .deformations
        .iter()
        .filter(|d| {
            dents.iter().all(|t| {
                (DVec3::from(d.centre) - to_input(truth, t.centre_m)).length()
                    > t.radius_m as f64 + 0.5
            })
        })
        .max_by(|a, b| a.depth_m.abs().total_cmp(&b.depth_m.abs()))
}

/// The deformation nearest `dent` on its plate, printed, its centre within `centre_m` and its
/// depth within `depth_m` of the truth.
fn nearest_on_its_plate<'a>(
    case: &'a Case,
    dent: &Dent,
    centre_m: f64,
    depth_m: f64,
) -> &'a DeformationInfo {
    let at = to_input(&case.scan.truth, dent.centre_m);
    let found = case
        .report
        .deformations
        .iter()
        .filter(|d| d.surface == dent.class)
        .min_by(|a, b| {
            let da = (DVec3::from(a.centre) - at).length();
            let db = (DVec3::from(b.centre) - at).length();
            da.total_cmp(&db)
        })
        .unwrap_or_else(|| panic!("no deformation on the {}", dent.class));
    let off = (DVec3::from(found.centre) - at).length();
    let err = found.depth_m - dent.depth_m as f64;
    println!(
        "{:<16} depth {:+.3} found {:+.4} ({:+.1} mm), centre {off:.2} m off, {}",
        dent.class,
        dent.depth_m,
        found.depth_m,
        err * 1000.0,
        found.location
    );
    assert!(off <= centre_m, "{}: centre {off:.2} m off", dent.class);
    assert!(
        err.abs() <= depth_m,
        "{}: depth {err:+.4} m off",
        dent.class
    );
    found
}

#[test]
fn the_demo_tanks_dents_are_found_in_its_sparse_million_points() {
    // 1 M points over ~3000 m² of structure: a 0.2 m deformation cell holds a handful of points,
    // and stiffener flanges make stray two-layer cells that must not hide a dent.
    for side in [Side::Starboard, Side::Port] {
        let dents = Dent::demo(side);
        let p = ScanParams {
            dents: dents.clone(),
            ..params(1_000_000, 1)
        };
        let case = run(&TankLayout::default(), &p, side);
        for dent in &dents {
            // Seen: centres within 0.09 m, depths within 12 mm.
            nearest_on_its_plate(&case, dent, 0.2, 0.015);
        }
        if let Some(f) = deepest_false(&case, &dents) {
            assert!(
                f.depth_m.abs() < 0.035,
                "{side:?}: a false deformation: {f:?}"
            );
        }
    }
}

#[test]
fn every_dent_is_found_on_its_plate_with_its_depth_and_centre() {
    // Clear of the stringer decks (19.5, 13.97, 8.44, 5.24 m) and webframes (every 4.85 m).
    let dents = dents(&[
        "inner_side:2,9,7,0.8,-0.06",
        "bottom:-3,2,0,0.4,0.04",
        "webframe:0,8,11,0.6,0.05",
        "deck:5,-3,22,1.5,0.1",
        "outer_side_shell:-6,-9,11,0.5,-0.045",
        "fore_bulkhead:12.5,3,16,0.7,-0.05",
        "stringer_deck:-2,-8,8.44,0.6,-0.05",
    ]);
    let p = ScanParams {
        dents: dents.clone(),
        drift: MILD_DRIFT,
        ..params(3_000_000, 3)
    };
    // The inner side held to a 100 mm limit, beyond its 60 mm dent: that dent must then come
    // after the shallower ones beyond theirs.
    let mut cfg = Config::default();
    cfg.findings.limits.inner_side_m = 0.1;
    let case = run_with(&TankLayout::default(), &p, Side::Starboard, &cfg);
    for dent in &dents {
        // Seen: centres within 0.08 m, depths within 8.7 mm.
        let found = nearest_on_its_plate(&case, dent, 0.15, 0.01);
        // The limit of its kind of plate: 8 mm for the hull's, 7 mm for interior members.
        let limit = match dent.class.as_str() {
            "inner_side" => 0.1,
            "webframe" | "stringer_deck" => 0.007,
            _ => 0.008,
        };
        assert!(
            (found.limit_m - limit).abs() < 1e-6,
            "{}: limit {} m",
            dent.class,
            found.limit_m
        );
        assert_eq!(found.exceeds_limit, dent.class != "inner_side", "{found:?}");
    }
    let webframe = case
        .report
        .deformations
        .iter()
        .find(|d| d.surface == "webframe");
    assert_eq!(
        webframe.and_then(|d| d.instance),
        Some(3),
        "the dent is on the middle webframe"
    );
    let inner = case
        .report
        .deformations
        .iter()
        .find(|d| d.surface == "inner_side");
    // Its longitudinals and its height as the truth has them (the dent's centre 7 m up).
    let inner = inner.expect("the inner side's dent");
    let height = inner.from_datum.z_from_bottom_m.expect("the bottom found");
    assert!((height - 7.0).abs() < 0.1, "{height} m above the bottom");
    assert_said(
        &inner.location,
        &[
            "inner side",
            "bay between webframes 3 and 4",
            &among_longitudinals(&case.scan.truth, "inner_side", height),
            "between stringer decks 3 and 4",
        ],
        ("above stringer deck 4", height - 5.24),
    );
    if let Some(f) = deepest_false(&case, &dents) {
        assert!(f.depth_m.abs() < 0.035, "a false deformation: {f:?}");
    }
    // The limits order the list: beyond first, then deepest first.
    let order: Vec<(bool, f64)> = case
        .report
        .deformations
        .iter()
        .map(|d| (d.exceeds_limit, d.depth_m.abs()))
        .collect();
    assert!(
        order
            .windows(2)
            .all(|w| (w[0].0 && !w[1].0) || (w[0].0 == w[1].0 && w[0].1 >= w[1].1)),
        "{order:?}"
    );
    let inner = order.iter().position(|&(beyond, _)| !beyond);
    assert!(
        inner.is_some_and(|i| order[..i].iter().any(|&(_, d)| d < 0.06)),
        "the inner side's dent, below its limit, is not after shallower ones beyond theirs: {order:?}"
    );
    // Regraded against the default limits (what the page does when its limits change), the
    // inner side's dent is beyond its 8 mm too, and the list is the depth order.
    let mut regraded = case.report.clone();
    regraded.regrade(&Default::default());
    let inner = regraded
        .deformations
        .iter()
        .find(|d| d.surface == "inner_side")
        .unwrap();
    assert!(
        inner.exceeds_limit && (inner.limit_m - 0.008).abs() < 1e-9,
        "{inner:?}"
    );
    assert!(regraded.deformations.iter().all(|d| d.exceeds_limit));
    let depths: Vec<f64> = regraded
        .deformations
        .iter()
        .map(|d| d.depth_m.abs())
        .collect();
    assert!(depths.windows(2).all(|w| w[0] >= w[1]), "{depths:?}");
}

/// Damage is not always the smooth bell of the other tests: flat-floored, lopsided and creased
/// dents, where those clear of the structure above stand in the every-dent test, each found on its
/// plate with its depth (the deepest point's) and centre, beyond its limit; nothing else.
#[test]
fn dents_of_other_shapes_are_found_with_their_depth_and_centre() {
    let dents = dents(&[
        "inner_side:2,9,7,0.9,-0.06,flat",
        "bottom:-3,2,0,1.0,0.05,skewed",
        "deck:7.3,-3,22,1.2,0.08,crease",
        "outer_side_shell:-6,-9,11,0.6,-0.05,flat",
        "webframe:0,8,11,0.7,0.05,skewed",
        "fore_bulkhead:12.5,3,16,0.9,-0.06,crease",
    ]);
    let p = ScanParams {
        dents: dents.clone(),
        drift: MILD_DRIFT,
        ..params(3_000_000, 6)
    };
    let case = run(&TankLayout::default(), &p, Side::Starboard);
    for dent in &dents {
        // Seen: centres within 0.10 m, depths within 11 mm (a crease's sharp floor reads 7–11 mm
        // shallow: the fit of a 0.2 m cell averages across its V).
        let found = nearest_on_its_plate(&case, dent, 0.2, 0.02);
        assert!(found.exceeds_limit, "{found:?}");
    }
    if let Some(f) = deepest_false(&case, &dents) {
        assert!(f.depth_m.abs() < 0.035, "a false deformation: {f:?}");
    }
}

#[test]
fn wavy_drifted_plates_without_dents_show_no_deformation() {
    for seed in [5, 8] {
        let p = ScanParams {
            waviness_m: 0.01,
            drift: MILD_DRIFT,
            ..params(2_000_000, seed)
        };
        let case = run(&TankLayout::default(), &p, Side::Starboard);
        if let Some(f) = deepest_false(&case, &[]) {
            println!("seed {seed}: deepest {:+.4} m at {}", f.depth_m, f.location);
            assert!(f.depth_m.abs() < 0.035, "a false deformation: {f:?}");
        }
        assert!(
            case.report.scan_quality.is_empty(),
            "{:?}",
            case.report.scan_quality
        );
        // The deviation map: plate points carry one, small on a plate without dents.
        let dev: Vec<f32> = case
            .seg
            .findings
            .deviation
            .iter()
            .copied()
            .filter(|d| d.is_finite())
            .collect();
        assert!(
            dev.len() > case.seg.points_used / 2,
            "{} of {}",
            dev.len(),
            case.seg.points_used
        );
        let rms = (dev.iter().map(|d| (d * d) as f64).sum::<f64>() / dev.len() as f64).sqrt();
        println!("seed {seed}: rms deviation {rms:.4} m");
        assert!(rms < 0.03, "rms deviation {rms:.4} m");
    }
}

#[test]
fn an_unscanned_patch_is_a_hole_with_its_area_and_place() {
    // π · 1.26² = 5.0 m² of the inner side, between decks and webframes.
    let p = ScanParams {
        unscanned: vec!["inner_side:-2,9,11,1.26".parse().unwrap()],
        waviness_m: 0.01,
        ..params(2_000_000, 5)
    };
    let case = run(&TankLayout::default(), &p, Side::Starboard);
    let at = to_input(&case.scan.truth, [-2.0, 9.0, 11.0]);
    let coverage = &case.report.coverage["inner_side"];
    let hole = coverage
        .holes
        .iter()
        .min_by(|a, b| {
            let da = (DVec3::from(a.centre) - at).length();
            let db = (DVec3::from(b.centre) - at).length();
            da.total_cmp(&db)
        })
        .expect("a hole");
    let off = (DVec3::from(hole.centre) - at).length();
    println!(
        "hole {:.2} m² {off:.2} m off: {}",
        hole.area_m2, hole.location
    );
    assert!(off <= 0.5, "hole centre {off:.2} m off");
    assert!(
        // 4.94 m² seen (3.81 m² before the rim cells counted).
        (hole.area_m2 / 5.0 - 1.0).abs() <= 0.1,
        "hole of {:.2} m²",
        hole.area_m2
    );
    let height = hole.from_datum.z_from_bottom_m.expect("the bottom found");
    assert!((height - 11.0).abs() < 0.5, "{height} m above the bottom");
    assert_said(
        &hole.location,
        &[
            "inner side",
            "bay between webframes 2 and 3",
            &among_longitudinals(&case.scan.truth, "inner_side", height),
            "between stringer decks 2 and 3",
        ],
        ("above stringer deck 3", height - 8.44),
    );
    assert!(coverage.covered_fraction < 1.0 && coverage.covered_fraction > 0.9);
    assert_eq!(
        case.report.coverage.len(),
        7,
        "one entry per hull surface found"
    );
}

#[test]
fn a_failed_loop_closure_is_a_double_surface_not_dents() {
    let p = ScanParams {
        drift: Drift {
            translation_m: 0.0,
            yaw_deg: 0.0,
            step_m: 0.25,
        },
        ..params(2_000_000, 6)
    };
    let case = run(&TankLayout::default(), &p, Side::Starboard);
    let q = &case.report.scan_quality;
    assert!(!q.is_empty(), "no double surface reported");
    for d in q {
        assert!(
            (0.05..=0.26).contains(&d.separation_m),
            "{} layers {:.3} m apart",
            d.surface,
            d.separation_m
        );
    }
    assert!(case
        .report
        .warnings
        .iter()
        .any(|w| w.contains("two layers")));
    if let Some(f) = deepest_false(&case, &[]) {
        assert!(
            f.depth_m.abs() < 0.035,
            "a false deformation from the drift: {f:?}"
        );
    }
}

/// The reproducers: without dents, 2 cm range noise with 1 cm waviness and 0.1 m / 0.2°
/// of drift (3 false deformations on the outer side shell under stringer deck 2 before, +46 mm
/// the deepest: that bay is seen only through the slot between the deck and a longitudinal, from
/// the first half of the flight, ~4 cm off the plate seen from the rest of it), and 5 cm with
/// 0.25 m / 0.5° (42 before, up to 164 mm, on the free edges of webframes and stringer decks where
/// their face plates' points pass for the plate's). No deformation is reported: one that did not
/// clear its level of detection is not reported at all, verifiable or not.
#[test]
fn noisy_drifted_tanks_without_dents_show_no_deformation() {
    for (noise, translation_m, yaw_deg) in [(0.02, 0.1, 0.2), (0.05, 0.25, 0.5)] {
        let p = ScanParams {
            range_noise_m: noise,
            waviness_m: 0.01,
            drift: Drift {
                translation_m,
                yaw_deg,
                step_m: 0.0,
            },
            ..params(3_000_000, 4)
        };
        let case = run(&TankLayout::default(), &p, Side::Port);
        let found = &case.report.deformations;
        println!(
            "{noise} m noise, {translation_m} m drift: {} deformations",
            found.len()
        );
        assert!(
            found.is_empty(),
            "{} false deformations at {noise} m noise, the deepest {:?}",
            found.len(),
            found.first()
        );
    }
}

/// Dents at least three times the level of detection the report states at them, on six kinds of
/// plate of a wavy, mildly drifted tank, flown three times: each found, beyond its limit, nothing
/// else; and their depths within the ± they state as a 95 % interval is: of the 18, at most one
/// outside it (a calibrated interval leaves one in twenty out), none beyond 1.5 times it.
#[test]
fn dents_beyond_three_levels_of_detection_are_found_within_their_uncertainty() {
    // Clear of the stringer decks, webframes and longitudinals.
    let dents = dents(&[
        "inner_side:3,9,10,0.9,-0.1",
        "bottom:-7,-1.9,0,1.0,0.08",
        "deck:-2.4,4.2,22,1.2,-0.09",
        "aft_bulkhead:-12.5,-1.4,12,0.8,0.07",
        "webframe:-4.85,7.9,16.5,0.6,0.07",
        "outer_side_shell:6,-9,16.7,0.8,-0.1",
    ]);
    let mut ratios = Vec::new();
    for seed in [11, 12, 13] {
        let p = ScanParams {
            dents: dents.clone(),
            waviness_m: 0.01,
            drift: MILD_DRIFT,
            ..params(3_000_000, seed)
        };
        let case = run(&TankLayout::default(), &p, Side::Starboard);
        for dent in &dents {
            let found = nearest_on_its_plate(&case, dent, 0.2, f64::INFINITY);
            let (lod, u) = (found.level_of_detection_m, found.depth_uncertainty_m);
            let err = found.depth_m - dent.depth_m as f64;
            println!(
                "  level of detection {:.1} mm ({:.1}x), depth {:+.1} mm of ± {:.1} mm",
                lod * 1000.0,
                dent.depth_m.abs() as f64 / lod,
                err * 1000.0,
                u * 1000.0
            );
            assert!(
                lod > 0.0 && 3.0 * lod <= dent.depth_m.abs() as f64,
                "{}: the dent is not three levels of detection deep ({lod:.4} m)",
                dent.class
            );
            assert!(found.exceeds_limit && found.verifiable, "{found:?}");
            ratios.push((err.abs() / u, format!("seed {seed}, {}", dent.class)));
        }
        if let Some(f) = deepest_false(&case, &dents) {
            panic!("seed {seed}: a false deformation: {f:?}");
        }
    }
    let outside: Vec<_> = ratios.iter().filter(|(r, _)| *r > 1.0).collect();
    println!("outside their ±: {outside:?}");
    assert!(
        outside.len() <= 1 && outside.iter().all(|(r, _)| *r <= 1.5),
        "depths outside their ± (error / ±): {outside:?}"
    );
}

/// 5 cm range noise: the plates' level of detection (~3–4 cm) is above a 2 cm limit on the bottom
/// and the new-construction 7–8 mm elsewhere, and the report says they cannot be verified there;
/// a 100 mm dent on an inner side whose limit is 100 mm is found, and its grade cannot be
/// verified either way (the limit lies within its depth's ±), not "exceeded".
#[test]
fn a_plate_too_noisy_for_its_limit_cannot_be_verified() {
    let dent: Dent = "inner_side:3,9,10,1.0,-0.1".parse().unwrap();
    let p = ScanParams {
        range_noise_m: 0.05,
        dents: vec![dent.clone()],
        ..params(2_000_000, 13)
    };
    let mut cfg = Config::default();
    cfg.findings.limits.inner_side_m = 0.1;
    cfg.findings.limits.bottom_m = 0.02;
    let case = run_with(&TankLayout::default(), &p, Side::Starboard, &cfg);
    let found = nearest_on_its_plate(&case, &dent, 0.3, f64::INFINITY);
    let u = found.depth_uncertainty_m;
    assert!(
        !found.verifiable && !found.exceeds_limit,
        "graded against a limit within its ± {u:.3} m: {found:?}"
    );
    assert!((found.depth_m.abs() - found.limit_m).abs() <= u);
    let warning = case
        .report
        .warnings
        .iter()
        .find(|w| w.contains("cannot be verified"))
        .expect("a warning that the grades cannot be verified");
    println!("{warning}");
    assert!(warning.contains("bottom ") && warning.contains("(limit 20 mm)"));
    assert!(
        !warning.contains("inner side"),
        "the inner side can be graded at 100 mm"
    );
}

/// Where a hull plate can be: inside every other hull plate's true plane. The holes were cut by
/// the convex hull of the scanned cells alone, whose half-cell corners reach past a plate's true
/// edge: before, on the shallow-stiffener tank an aft bulkhead hole of 4.4 m² lay 0.09 m behind
/// the inner side, and on the demo tank a bottom hole of 1.3 m² behind the fore bulkhead.
#[test]
fn holes_lie_within_the_plates_true_outlines() {
    let shallow = TankLayout {
        stiffener_depth_m: 0.15,
        stiffener_spacing_m: 1.1,
        ..Default::default()
    };
    let demo = ScanParams {
        dents: Dent::demo(Side::Starboard),
        ..params(1_000_000, 1)
    };
    for (layout, p) in [
        (shallow, params(1_200_000, 38)),
        (TankLayout::default(), demo),
    ] {
        let case = run(&layout, &p, Side::Starboard);
        let truth = &case.scan.truth;
        let inside = |key: &str, c: DVec3| {
            truth
                .hull
                .iter()
                .filter(|(k, _)| k != key)
                .map(|(k, pl)| {
                    let q = c - OFFSET;
                    (k, pl[0] * q.x + pl[1] * q.y + pl[2] * q.z + pl[3])
                })
                .min_by(|a, b| a.1.total_cmp(&b.1))
                .unwrap()
        };
        let mut holes = 0;
        for (key, coverage) in &case.report.coverage {
            for h in &coverage.holes {
                let (by, d) = inside(key.key(), DVec3::from(h.centre));
                assert!(
                    d >= -0.03,
                    "a {:.2} m² hole of the {key} lies {:.2} m behind the {by}: {}",
                    h.area_m2,
                    -d,
                    h.location
                );
                holes += 1;
            }
        }
        println!("{holes} holes, all within the true outlines");
    }
}

/// A wall's longitudinals run parallel to the stringer decks at whatever height a deck meets
/// them: with 0.45 m deep T-profiles every 0.6 m, one stands 6 cm above the bottom deck along the
/// outer side shell and hides the deck behind its web. Before, that read as two "+64 mm" bulges
/// 0.3 m from the wall, each "exceeded" (found by a helper hunting false findings). No
/// deformation is read there, and the dents clear of the walls are still found.
#[test]
fn a_longitudinal_just_above_a_stringer_deck_is_not_a_bulge() {
    let layout = TankLayout {
        webframes: 7,
        webframe_spacing_m: 3.8,
        width_m: 16.0,
        stiffener_spacing_m: 0.6,
        stiffener_depth_m: 0.45,
        ..Default::default()
    };
    let dents = dents(&["inner_side:1.9,8,17,0.9,-0.08", "deck:-1.9,-3,22,1.0,-0.06"]);
    for dents in [Vec::new(), dents] {
        let p = ScanParams {
            dents: dents.clone(),
            waviness_m: 0.005,
            drift: Drift {
                translation_m: 0.1,
                yaw_deg: 0.2,
                step_m: 0.0,
            },
            ..params(2_500_000, 24)
        };
        let case = run(&layout, &p, Side::Starboard);
        for dent in &dents {
            let found = nearest_on_its_plate(&case, dent, 0.3, f64::INFINITY);
            assert!(
                (found.depth_m - dent.depth_m as f64).abs() <= found.depth_uncertainty_m,
                "{found:?}"
            );
        }
        if let Some(f) = deepest_false(&case, &dents) {
            panic!("a false deformation: {f:?}");
        }
    }
}

/// A deck transverse's face plate a few centimetres above the top stringer deck is labelled the
/// deck's (within the labels' distance of its plane) and runs across the tank: on the paper's tank
/// with the top deck at 19.95 m instead of 19.5 (5 cm under the face plate), it read as 4 bulges of
/// +29 to +34 mm beyond the deck's free edge, each "exceeded", and with 1 cm noise at 19.96 m as
/// 11 (found by a helper trying such heights). No deformation is read on a strip of the deck's
/// points narrower than a deck.
#[test]
fn a_face_plate_just_above_the_top_stringer_deck_is_not_a_bulge() {
    for (top_m, noise_m, seed) in [(19.95, 0.02, 1), (19.96, 0.01, 1), (19.95, 0.02, 2)] {
        let layout = TankLayout {
            stringer_heights_m: vec![top_m, 13.97, 8.44, 5.24],
            ..Default::default()
        };
        let p = ScanParams {
            range_noise_m: noise_m,
            ..params(2_000_000, seed)
        };
        let case = run(&layout, &p, Side::Starboard);
        assert_eq!(case.report.stringer_decks.len(), 4);
        if let Some(f) = case.report.deformations.first() {
            panic!("top deck at {top_m} m: a false deformation: {f:?}");
        }
    }
}

/// On the paper's tank a longitudinal of the outer side shell runs 7 cm under stringer deck 2
/// (13.97 m): the cells along the wall read as two layers, and the 1.5 m masked around any
/// doubled patch blinded the 2.5 m deck across most of its width: 50–80 mm dents 1–2.3 m from the
/// wall were missed without a word. Now they are found within their ±, or, where a dent runs on
/// into where nothing is read, its depth is said to be of the part measured.
#[test]
fn a_dent_on_a_deck_beside_a_longitudinal_is_found() {
    let dents = dents(&[
        "stringer_deck:-2,-8,13.97,0.6,-0.05",
        "stringer_deck:6.5,-7.3,13.97,0.4,-0.06",
        "stringer_deck:2.5,-7.75,13.97,0.4,0.06",
    ]);
    let p = ScanParams {
        dents: dents.clone(),
        ..params(2_000_000, 1)
    };
    let case = run(&TankLayout::default(), &p, Side::Starboard);
    for dent in &dents {
        let found = nearest_on_its_plate(&case, dent, 0.2, f64::INFINITY);
        assert!(
            (found.depth_m - dent.depth_m as f64).abs() <= found.depth_uncertainty_m,
            "{found:?}"
        );
    }
    // Crossing the deck's free edge (2.5 m from the wall) it is cut off where the free edge's face
    // plate stands: measured shallower, and said so.
    let across: Dent = "stringer_deck:-1,-7,13.97,0.8,-0.08".parse().unwrap();
    let p = ScanParams {
        dents: vec![across.clone()],
        ..params(2_000_000, 1)
    };
    let case = run(&TankLayout::default(), &p, Side::Starboard);
    let found = nearest_on_its_plate(&case, &across, 0.3, f64::INFINITY);
    let within = (found.depth_m - across.depth_m as f64).abs() <= found.depth_uncertainty_m;
    let doubted = case
        .report
        .warnings
        .iter()
        .any(|w| w.contains("may be deeper") && w.contains(&found.location));
    assert!(within || doubted, "{found:?}: wrong and not doubted");
    if doubted {
        assert!(
            !found.verifiable || found.exceeds_limit,
            "cut off, yet within: {found:?}"
        );
    }
}

/// Dent-free tanks drawn at random (`perturb::random_layout`: other widths, heights, hoppers,
/// ring depths, face plates, stiffener depths and spacings, deck heights wherever they fall among
/// the longitudinals), at a random pose, 1–5 cm range noise, some waviness and drift: found
/// whole, with no deformation on any. Seeds 115 and 130 put a deck transverse's face plate 4–7 cm
/// above the top stringer deck, which read as a +32 mm and a +34 mm bulge beyond the deck's free
/// edge before `findings.stringer_deck_open_area_m2`. `TANKSEG_FINDINGS_CASES` runs more than the
/// suite's four from seed 100, or from `TANKSEG_FINDINGS_FIRST` (70 seeds from 100 pass).
#[test]
fn random_dent_free_tanks_show_no_deformation() {
    let var = |name: &str, default: u64| {
        std::env::var(name)
            .ok()
            .and_then(|v| v.parse().ok())
            .unwrap_or(default)
    };
    let (first, cases) = (
        var("TANKSEG_FINDINGS_FIRST", 100),
        var("TANKSEG_FINDINGS_CASES", 4),
    );
    let mut wrong = Vec::new();
    for seed in [115, 130].into_iter().chain(first..first + cases) {
        let p = ScanParams {
            range_noise_m: 0.01 + 0.01 * (seed % 5) as f32,
            waviness_m: 0.005 * (seed % 3) as f32,
            drift: Drift {
                translation_m: 0.05 * (seed % 3) as f32,
                yaw_deg: 0.1 * (seed % 3) as f32,
                step_m: 0.0,
            },
            random_pose: true,
            ..params(1_500_000, seed)
        };
        let side = if seed % 2 == 0 {
            Side::Port
        } else {
            Side::Starboard
        };
        let case = run(&random_layout(seed), &p, side);
        // "No deformation" means something only on a tank found whole.
        let missing: Vec<_> = case
            .report
            .hull
            .iter()
            .filter(|(_, h)| h.is_none())
            .collect();
        assert!(missing.is_empty(), "seed {seed}: {missing:?} not found");
        assert_eq!(
            case.report.coverage.len(),
            7,
            "seed {seed}: every surface graded"
        );
        assert_eq!(
            (
                case.report.webframes.len(),
                case.report.stringer_decks.len()
            ),
            (
                case.scan.truth.webframe_x.len(),
                case.scan.truth.stringer_z.len()
            ),
            "seed {seed}: members found"
        );
        let found = &case.report.deformations;
        println!(
            "seed {seed}: {:.0} mm noise, {:.2} m drift: {} deformations",
            1000.0 * p.range_noise_m,
            p.drift.translation_m,
            found.len()
        );
        if let Some(f) = found.first() {
            // Where it is in the generator's own frame, and on what layout: enough to rebuild it.
            let t = &case.scan.truth;
            let c = DVec3::from(f.centre) - OFFSET - DVec3::from(t.origin);
            wrong.push(format!(
                "seed {seed}: {} of them, the first at x {:.2} y {:.2} z {:.2} m (truth frame): \
                 {f:?}\n  {:?}",
                found.len(),
                c.dot(DVec3::from(t.x_axis)),
                c.dot(DVec3::from(t.y_axis)),
                c.z,
                t.layout
            ));
        }
    }
    assert!(wrong.is_empty(), "{}", wrong.join("\n"));
}

/// Positions from the structure (issue 30 §1, the contract's datum): two flights of one tank —
/// other seeds (trajectory, noise), the second drifted and missing its fore end — give each dent,
/// webframe and stringer deck the same `x_from_aft_m` / `y_from_inner_m` / `z_from_bottom_m`, and
/// the truth's, though the cloud's middle (and so `x`, `z` and the tank frame's origin) moves.
#[test]
fn two_flights_give_the_same_positions_from_the_structure() {
    let side = Side::Port;
    let dents = Dent::demo(side);
    let layout = TankLayout::default();
    let first = run(
        &layout,
        &ScanParams {
            dents: dents.clone(),
            ..params(1_000_000, 1)
        },
        side,
    );
    let mut second = tankseg_synth::generate(
        &layout,
        &ScanParams {
            dents: dents.clone(),
            drift: MILD_DRIFT,
            ..params(1_000_000, 5)
        },
        side,
    )
    .unwrap();
    // The fore bulkhead unseen: every point more than 11 m fore of the tank's middle left out.
    let t = second.truth.clone();
    let along = |p: &glam::Vec3| (p.as_dvec3() - DVec3::from(t.origin)).dot(DVec3::from(t.x_axis));
    second.points.retain(|p| along(p) < 11.0);
    let second = tankseg_tests::run_scan(second, side, &Config::default());
    assert!(second.report.hull[&tankseg_core::HullSurface::ForeBulkhead].is_none());
    let datum = |f: &tankseg_core::report::FromDatum| {
        [f.x_from_aft_m, f.y_from_inner_m, f.z_from_bottom_m].map(|v| v.expect("every datum found"))
    };
    // The truth's: the dent's centre from the truth's hull planes (normals into the tank).
    let plane = |key: &str| t.hull.iter().find(|(k, _)| k == key).unwrap().1;
    for dent in &dents {
        let at = to_input(&t, dent.centre_m) - OFFSET;
        let truth = ["aft_bulkhead", "inner_side", "bottom"].map(|k| {
            let [a, b, c, d] = plane(k);
            DVec3::new(a, b, c).dot(at) + d
        });
        let a = datum(&nearest_on_its_plate(&first, dent, 0.3, 0.02).from_datum);
        let b = datum(&nearest_on_its_plate(&second, dent, 0.3, 0.02).from_datum);
        println!("{}: first {a:?}, second {b:?}, truth {truth:?}", dent.class);
        for k in 0..3 {
            assert!(
                (a[k] - b[k]).abs() < 0.15,
                "{}: {a:?} against {b:?}",
                dent.class
            );
            // The deepest point lies off the plate by the dent's depth.
            assert!(
                (a[k] - truth[k]).abs() < 0.2,
                "{}: {a:?} against the truth {truth:?}",
                dent.class
            );
        }
    }
    let aft = plane("aft_bulkhead");
    let truth_aft_x = -aft[3] - DVec3::new(aft[0], aft[1], aft[2]).dot(DVec3::from(t.origin));
    for (i, (a, b)) in first
        .report
        .webframes
        .iter()
        .zip(&second.report.webframes)
        .enumerate()
    {
        let (a, b) = (a.x_from_aft_m.unwrap(), b.x_from_aft_m.unwrap());
        let truth = t.webframe_x[i] - truth_aft_x;
        assert!(
            (a - b).abs() < 0.01 && (a - truth).abs() < 0.01,
            "webframe {}: {a} {b} {truth}",
            i + 1
        );
    }
    for (i, (a, b)) in first
        .report
        .stringer_decks
        .iter()
        .zip(&second.report.stringer_decks)
        .enumerate()
    {
        let (a, b) = (a.z_from_bottom_m.unwrap(), b.z_from_bottom_m.unwrap());
        assert!(
            (a - b).abs() < 0.01 && (a - t.stringer_z[i]).abs() < 0.01,
            "deck {}: {a} {b}",
            i + 1
        );
    }
    let moved = DVec3::from(first.report.frame.origin) - DVec3::from(second.report.frame.origin);
    println!(
        "the tank frame's origin moved {:.2} m between the flights",
        moved.length()
    );
    // The second flight's missing fore bulkhead: its warning names it, and the close-up survey
    // counts it not seen rather than leaving it out.
    let r = &second.report;
    let about: Vec<&str> = (r.member_warnings.iter())
        .filter(|w| w.member == "fore_bulkhead")
        .map(|w| r.warnings[w.warning].as_str())
        .collect();
    assert!(
        about
            .iter()
            .any(|w| w.contains("fore_bulkhead") && w.contains("not found")),
        "{about:?}"
    );
    let survey = r.close_up_survey.as_ref().unwrap();
    let bulkheads = survey
        .kinds
        .iter()
        .find(|k| k.kind == "transverse_bulkhead")
        .unwrap();
    assert_eq!(
        (bulkheads.seen, bulkheads.of, bulkheads.covers.as_str()),
        (1, 2, "30 %")
    );
    let fore = &bulkheads.members[1];
    assert_eq!(
        (fore.member.as_deref(), fore.status.as_str()),
        (None, "not_seen")
    );
}

#[test]
fn every_member_is_listed_with_what_was_seen_and_the_close_up_survey_counts_them() {
    // A 4 m wide patch of webframe 3 (x 0) just under the deck (z 22) not scanned: its deck
    // transverse is seen over ~(18 − 3.9) / 18 of its run, its ring as a whole over ~95 %.
    let p = ScanParams {
        unscanned: vec!["webframe:0,0,21.5,2".parse().unwrap()],
        ..params(1_000_000, 4)
    };
    let layout = TankLayout::default();
    let case = run(&layout, &p, Side::Starboard);
    let r = &case.report;
    let truth = &case.scan.truth;
    let ids: std::collections::BTreeSet<&str> = r.members.iter().map(|m| m.id.as_str()).collect();
    assert_eq!(ids.len(), r.members.len(), "member ids are unique");
    assert_eq!(
        r.members.len(),
        7 + r.webframes.len() + r.stringer_decks.len() + r.stiffeners.len()
    );
    for named in (r.deformations.iter().map(|d| &d.member))
        .chain(
            r.coverage
                .values()
                .flat_map(|c| c.holes.iter().map(|h| &h.member)),
        )
        .chain(r.scan_quality.iter().map(|q| &q.member))
    {
        assert!(ids.contains(named.as_str()), "{named} is not a member");
    }
    let member = |id: &str| r.members.iter().find(|m| m.id == id).unwrap();
    // Where each stands from the datum, against the truth.
    let near = |v: Option<f64>, t: f64, what: &str| {
        let v = v.unwrap_or_else(|| panic!("{what}: no position"));
        assert!((v - t).abs() < 0.03, "{what}: {v} m, truth {t} m");
    };
    near(
        member("deck").from_datum.z_from_bottom_m,
        layout.height_m as f64,
        "deck",
    );
    near(
        member("outer_side_shell").from_datum.y_from_inner_m,
        layout.width_m as f64,
        "outer side shell",
    );
    near(
        member("fore_bulkhead").from_datum.x_from_aft_m,
        layout.length() as f64,
        "fore bulkhead",
    );
    for (k, x) in truth.webframe_x.iter().enumerate() {
        let x_from_aft = x + layout.length() as f64 / 2.0;
        near(
            member(&format!("webframe:{}", k + 1))
                .from_datum
                .x_from_aft_m,
            x_from_aft,
            "webframe",
        );
    }
    for (k, z) in truth.stringer_z.iter().enumerate() {
        near(
            member(&format!("stringer_deck:{}", k + 1))
                .from_datum
                .z_from_bottom_m,
            *z,
            "stringer deck",
        );
    }
    // The ring with the patch: its deck part and the gap there.
    let ring = member("webframe:3");
    let deck = ring
        .parts
        .iter()
        .find(|p| p.along.key() == "deck")
        .expect("a deck transverse");
    let seen = (18.0 - 3.9) / 18.0;
    assert!(
        (deck.seen_fraction - seen).abs() < 0.06,
        "deck transverse {} seen",
        deck.seen_fraction
    );
    let gap = ring.unseen.first().expect("the gap");
    println!(
        "webframe 3: {:.3} seen; gap {:?} m: {}",
        ring.seen_fraction.unwrap(),
        gap.length_m,
        gap.location
    );
    assert!(
        (gap.length_m.unwrap() - 3.9).abs() < 0.6,
        "gap {:?} m",
        gap.length_m
    );
    near(
        gap.from_datum.y_from_inner_m,
        layout.width_m as f64 / 2.0,
        "the gap across the tank",
    );
    assert!(gap.location.ends_with("along the deck"), "{}", gap.location);
    for k in [1, 2, 4, 5] {
        let f = member(&format!("webframe:{k}")).seen_fraction.unwrap();
        assert!(f > 0.95, "webframe {k}: {f} seen");
    }
    // The close-up survey: the third ring, 95 % seen as a whole, is not seen whole for its deck
    // part (its deck transverse partly seen), which is said; the other rings are.
    let survey = r.close_up_survey.as_ref().expect("the close-up survey");
    assert_eq!(survey.seen_share, 0.9);
    let kind = |k: &str| survey.kinds.iter().find(|x| x.kind == k).unwrap();
    let said = |k: &str| (kind(k).seen, kind(k).of, kind(k).covers.as_str());
    assert_eq!(said("web_frame_ring"), (4, 5, "30 %"));
    let third = &kind("web_frame_ring").members[2];
    assert_eq!(third.status, "partly_seen");
    let short = third
        .least_seen_part
        .as_ref()
        .expect("the part short of seen");
    assert_eq!(short.along, HullSurface::Deck);
    assert!(short.seen_fraction < 0.9, "{short:?}");
    assert_eq!(said("deck_transverse"), (4, 5, "30 %"));
    assert_eq!(said("bottom_transverse"), (5, 5, "all"));
    assert_eq!(said("transverse_bulkhead"), (2, 2, "all"));
    let partly = &kind("deck_transverse").members[2];
    assert_eq!(
        (partly.member.as_deref(), partly.status.as_str()),
        (Some("webframe:3"), "partly_seen")
    );
}

/// `CLASS:X,Y,Z,R` balls not scanned along one ring's deck transverse (x), or all round it.
fn unscanned_ring(x: f32, whole: bool) -> Vec<tankseg_synth::Unscanned> {
    let mut balls: Vec<String> = [-8, -4, 0, 4, 8]
        .iter()
        .map(|y| format!("webframe:{x},{y},21,2.2"))
        .collect();
    if whole {
        // Up both walls and along the bottom and hopper.
        for z in [3, 7, 11, 15, 19] {
            balls.push(format!("webframe:{x},8,{z},3.2"));
            balls.push(format!("webframe:{x},-8,{z},3.2"));
        }
        for y in [-7, -4, 0, 4] {
            balls.push(format!("webframe:{x},{y},1.5,3.2"));
        }
    }
    balls.iter().map(|b| b.parse().unwrap()).collect()
}

/// The class the paper's seeding misses (webframes are seeded under the deck's middle): a ring
/// whose deck transverse was not scanned is still found, from the bottom or from the others'
/// spacing, and the close-up survey says its deck transverse unseen; a ring not scanned at all
/// at either end of the tank is expected from the end bay's length, counted not seen, and the
/// frame numbering said to be in doubt where it would count from the wrong webframe.
#[test]
fn a_ring_unseen_in_part_is_found_and_one_unseen_at_an_end_is_expected() {
    let layout = TankLayout::default();
    let truth_x = [-9.7f32, -4.85, 0.0, 4.85, 9.7];
    for (k, &x) in truth_x.iter().enumerate() {
        let p = ScanParams {
            unscanned: unscanned_ring(x, false),
            ..params(600_000, 11 + k as u64)
        };
        let case = run(&layout, &p, Side::Starboard);
        let r = &case.report;
        assert_eq!(r.webframes.len(), 5, "ring {}: {:?}", k + 1, r.warnings);
        let deck = (r.close_up_survey.as_ref().unwrap().kinds.iter())
            .find(|c| c.kind == "deck_transverse")
            .unwrap();
        let unseen = &deck.members[k];
        println!(
            "ring {}: deck transverse {:.2} seen",
            k + 1,
            unseen.seen_fraction
        );
        assert!(
            unseen.seen_fraction < 0.3 && unseen.status != "seen",
            "{unseen:?}"
        );
        assert_eq!(deck.seen, 4);
        // Its ring is not seen whole either, however much of the rest was: the deck part says why.
        let ring = &r.close_up_survey.as_ref().unwrap().kinds[0].members[k];
        let least = ring.least_seen_part.as_ref();
        assert_eq!(ring.status, "partly_seen", "{ring:?}");
        assert_eq!(least.map(|p| p.along), Some(HullSurface::Deck), "{ring:?}");
    }
    for (end, x) in [("aft", -9.7f32), ("fore", 9.7)] {
        let p = ScanParams {
            unscanned: unscanned_ring(x, true),
            ..params(600_000, 21)
        };
        let mut case = run(&layout, &p, Side::Starboard);
        let r = &case.report;
        assert_eq!(r.webframes.len(), 4, "{end}");
        let rings = &r.close_up_survey.as_ref().unwrap().kinds[0];
        assert_eq!(
            (rings.seen, rings.of, rings.covers.as_str()),
            (4, 5, "30 %"),
            "{end}"
        );
        let missing = rings.members.iter().find(|m| m.member.is_none()).unwrap();
        let truth_from_aft = x as f64 + layout.length() as f64 / 2.0;
        let at = missing.x_from_aft_m.unwrap();
        assert!((at - truth_from_aft).abs() < 0.1, "{end}: expected at {at}");
        // Counted from webframe 2 as if it were the first, the frames would all be off by one
        // webframe spacing: said.
        case.report.number_frames(Some(&"62,0.97".parse().unwrap()));
        let said = case
            .report
            .warnings
            .iter()
            .any(|w| w.starts_with("frame numbers count from"));
        assert_eq!(said, end == "aft", "{end}: {:?}", case.report.warnings);
    }
}
