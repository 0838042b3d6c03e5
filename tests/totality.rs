//! Every cloud gets a result or a clear error: no panic, no hang, no runaway memory. The inputs
//! are drawn from the space real flights and exporters hand over (`tankseg_synth::perturb`):
//! random tanks with harmless and harmful changes, clouds that are not tanks, and the decoder of
//! the pipeline's fuzz target (`fuzz/fuzz_targets/segment.rs`) on pseudo-random bytes, a short
//! pass of it.

use glam::Vec3;
use std::panic::{catch_unwind, AssertUnwindSafe};
use tankseg_core::{Cloud, Config, Segmentation, Side, TanksegError};
use tankseg_synth::perturb::{degenerate, random_layout, Degenerate, FuzzCase, Perturbation};
use tankseg_synth::ScanParams;
use tankseg_tests::OFFSET;

/// The pipeline's answer, or the message of its panic.
fn segment(points: Vec<Vec3>, side: Side) -> Result<tankseg_core::Result<Segmentation>, String> {
    let cloud = Cloud::new(OFFSET, points);
    catch_unwind(AssertUnwindSafe(|| {
        tankseg_tests::segment(&cloud, side, &Config::default())
    }))
    .map_err(|e| {
        e.downcast_ref::<String>()
            .cloned()
            .or_else(|| e.downcast_ref::<&str>().map(|s| s.to_string()))
            .unwrap_or_default()
    })
}

/// A one-line account of an answer, for failure lists.
fn describe(r: &Result<tankseg_core::Result<Segmentation>, String>) -> String {
    match r {
        Err(panic) => format!("PANIC: {panic}"),
        Ok(Err(e)) => format!("error: {e}"),
        Ok(Ok(s)) => format!(
            "{}/7 hull surfaces, {} webframes, {} stringer decks",
            s.hull.found().count(),
            s.webframes.len(),
            s.stringer_decks.len()
        ),
    }
}

/// Deterministic pseudo-random bytes (xorshift), for the fuzz target's decoder.
fn bytes(seed: u64, n: usize) -> Vec<u8> {
    let mut x = seed.wrapping_mul(0x9e37_79b9_7f4a_7c15) | 1;
    (0..n)
        .map(|_| {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            x as u8
        })
        .collect()
}

#[test]
fn clouds_that_are_not_tanks_get_a_clear_error() {
    let mut wrong = Vec::new();
    for shape in Degenerate::ALL {
        for n in [0, 1, 50, 5_000, 40_000] {
            let r = segment(degenerate(shape, n, 1), Side::Port);
            let refused = matches!(
                &r,
                Ok(Err(TanksegError::TooFewPoints { .. }
                    | TanksegError::NotATank { .. }
                    | TanksegError::WrongUnits { .. }))
            );
            if !refused {
                wrong.push(format!("{shape:?} of {n} points: {}", describe(&r)));
            }
        }
    }
    assert!(wrong.is_empty(), "{wrong:#?}");
}

/// Tanks drawn at random, each with changes that leave the tank as it is (a yaw, strays from
/// 100 m to 10¹² m, NaN points, a stuck return, thinning, a shuffled order): every member the
/// truth has is found.
#[test]
fn random_tanks_with_harmless_changes_are_found_whole() {
    let mut wrong = Vec::new();
    for seed in 0..6u64 {
        let (scan, side) = random_tank(seed, seed, 700_000);
        let far = 10f32.powi(2 + 2 * seed as i32);
        let change = Perturbation {
            yaw_deg: 47.0 * seed as f32,
            strays: vec![(scan.points.len() / 300, far), (3, 1e12)],
            nan_share: 0.02 * (seed % 3) as f32,
            copies: 5_000 * (seed % 2) as usize,
            thin: 1 + (seed % 2) as usize,
            shuffle: seed % 3 == 1,
            ..Default::default()
        };
        assert!(change.keeps_the_tank());
        let r = segment(change.apply(&scan.points, seed), side);
        let t = &scan.truth;
        let whole = matches!(&r, Ok(Ok(s)) if s.hull.found().count() == 7
            && s.webframes.len() == t.webframe_x.len()
            && s.stringer_decks.len() == t.stringer_z.len());
        if !whole {
            wrong.push(format!(
                "seed {seed} ({} webframes, {} decks; {change:?}): {}",
                t.webframe_x.len(),
                t.stringer_z.len(),
                describe(&r)
            ));
        }
    }
    assert!(wrong.is_empty(), "{wrong:#?}");
}

/// A random layout (`random_layout(layout_seed)`) scanned at a random pose with `points` from
/// `seed`, port for even seeds, starboard for odd ones.
fn random_tank(layout_seed: u64, seed: u64, points: usize) -> (tankseg_synth::SynthScan, Side) {
    let params = ScanParams {
        points,
        seed,
        random_pose: true,
        ..Default::default()
    };
    let side = if seed.is_multiple_of(2) {
        Side::Port
    } else {
        Side::Starboard
    };
    let scan = tankseg_synth::generate(&random_layout(layout_seed), &params, side).unwrap();
    (scan, side)
}

/// A short pass of the pipeline's fuzz target: small tanks tilted, in other units, cropped,
/// thinned, with strays, NaN points and copies, and raw coordinates. Any answer but a panic.
/// `TANKSEG_FUZZ_CASES=N` runs N tank cases (24 by default) for a longer hunt.
#[test]
fn the_fuzz_targets_inputs_never_panic() {
    let cases: u64 = std::env::var("TANKSEG_FUZZ_CASES")
        .ok()
        .and_then(|n| n.parse().ok())
        .unwrap_or(24);
    let mut panics = Vec::new();
    for seed in 0..cases {
        let case = FuzzCase::from_bytes(&bytes(seed, 96));
        let Ok((points, side)) = case.cloud() else {
            continue;
        };
        let r = segment(points, side);
        if r.is_err() {
            panics.push(format!("bytes of seed {seed}: {}", describe(&r)));
        }
    }
    for seed in 0..8u64 {
        // Raw coordinates: any f32 bit pattern, NaN and ±infinity included.
        let mut raw = bytes(seed, 1 + 12 * 12_000);
        raw[0] = 1;
        let (points, side) = FuzzCase::from_bytes(&raw).cloud().unwrap();
        let r = segment(points, side);
        if r.is_err() {
            panics.push(format!("raw of seed {seed}: {}", describe(&r)));
        }
    }
    assert!(panics.is_empty(), "{panics:#?}");
}

/// Small ordinary scans (50–150 k points, the paper's tank): the findings' sparse cells once made
/// a clamp's bounds cross (4 of 9 panicked, "min > max"). Each gives a result.
#[test]
fn small_scans_give_a_result() {
    let mut wrong = Vec::new();
    for seed in 1..=9u64 {
        let params = ScanParams {
            points: 50_000 + 12_500 * (seed as usize - 1),
            seed,
            random_pose: true,
            ..Default::default()
        };
        let scan = tankseg_synth::generate(&Default::default(), &params, Side::Port).unwrap();
        let r = segment(scan.points, Side::Port);
        if !matches!(r, Ok(Ok(_))) {
            wrong.push(format!(
                "seed {seed}, {} points: {}",
                params.points,
                describe(&r)
            ));
        }
    }
    assert!(wrong.is_empty(), "{wrong:#?}");
}

/// The paper's tank, starboard, scanned with `points` points from `seed`.
fn paper_tank(points: usize, seed: u64) -> tankseg_synth::SynthScan {
    let params = ScanParams {
        points,
        seed,
        ..Default::default()
    };
    tankseg_synth::generate(
        &tankseg_synth::TankLayout::default(),
        &params,
        Side::Starboard,
    )
    .unwrap()
}

/// `r` found the tank whole (7/7 hull surfaces) with `level`'s spacings, within 0.002 m.
fn assert_whole_as(r: &tankseg_core::Report, level: &tankseg_core::Report, name: &str) {
    assert_eq!(
        r.hull.values().filter(|v| v.is_some()).count(),
        7,
        "{name}: {:?}",
        r.warnings
    );
    for (what, got, want) in [
        ("webframe", &r.webframe_spacings, &level.webframe_spacings),
        ("stringer", &r.stringer_spacings, &level.stringer_spacings),
    ] {
        assert_eq!(
            got.len(),
            want.len(),
            "{name}: {what} {got:?} against {want:?}"
        );
        for (a, b) in got.iter().zip(want) {
            assert!(
                (a - b).abs() <= 0.002,
                "{name}: {what} {got:?} against {want:?}"
            );
        }
    }
}

/// A scan not levelled (the bad-input table's row): tilted up to 12° about any horizontal axis,
/// it is levelled on its decks and bottom and gives the level scan's structures and spacings,
/// saying how far it was tilted; tilted 20°, it is refused naming the angle. (Before, a 5° tilt
/// gave webframe spacings 13 mm long and eight stringer decks for four, with exit 0.)
#[test]
fn a_scan_not_levelled_is_levelled_or_refused_naming_the_tilt() {
    let scan = paper_tank(400_000, 31);
    let report = |points: Vec<Vec3>| {
        segment(points, Side::Starboard)
            .expect("no panic")
            .map(|seg| seg.report("tilted", &[]))
    };
    let level = report(scan.points.clone()).unwrap();
    for tilt in [
        [3.0, 0.0],
        [0.0, 5.0],
        [12.0, 0.0],
        [0.0, -12.0],
        [6.0, 6.0],
        [20.0, 0.0],
        [60.0, 0.0],
    ] {
        let tilted = Perturbation {
            tilt_deg: tilt,
            ..Default::default()
        }
        .apply(&scan.points, 1);
        let r = glam::Mat3::from_rotation_y(tilt[1].to_radians())
            * glam::Mat3::from_rotation_x(tilt[0].to_radians());
        let angle = (r * Vec3::Z).angle_between(Vec3::Z).to_degrees();
        match report(tilted) {
            Ok(r) => {
                eprintln!(
                    "tilt {tilt:?}: levelled {:.3}° of {angle:.3}°",
                    r.input.levelled_deg
                );
                assert!(angle <= 15.0, "tilt {tilt:?} ({angle:.1}°) was not refused");
                assert!(
                    (r.input.levelled_deg - angle as f64).abs() < 0.1,
                    "tilt {tilt:?}: levelled {}° of {angle}°",
                    r.input.levelled_deg
                );
                // The warning names the angle (to a tenth, as estimated).
                let said = r.warnings.iter().find_map(|w| {
                    let rest =
                        w.strip_prefix("the scan was not level: its decks and bottom stood ")?;
                    rest.split('°').next()?.parse::<f32>().ok()
                });
                assert!(
                    said.is_some_and(|a| (a - angle).abs() <= 0.15),
                    "tilt {tilt:?}: {:?}",
                    r.warnings
                );
                assert_whole_as(&r, &level, &format!("tilt {tilt:?}"));
            }
            Err(e) => {
                assert!(angle > 15.0, "tilt {tilt:?} ({angle:.1}°): {e}");
                // Tilted far, the flattest large plate may be a wall or the hopper: the message
                // says how far that one stands off (over 15°), and where the decks are still the
                // flattest, the tilt itself.
                let e = e.to_string();
                let said: f32 = e
                    .split("the flattest of its large plates stands ")
                    .nth(1)
                    .and_then(|rest| rest.split('°').next())
                    .and_then(|a| a.parse().ok())
                    .unwrap_or_else(|| panic!("{e}"));
                assert!(
                    e.contains("off the horizontal, more than the 15° tankseg levels"),
                    "{e}"
                );
                assert!(said > 15.0 && said <= angle + 0.15, "{e}");
                if angle < 30.0 {
                    assert!((said - angle).abs() <= 0.15, "{e}");
                }
            }
        }
    }
}

/// Every parameter declared with a range, at either end of it, gives an answer or a clear error
/// in bounded time and memory (a helper's hunt: a 1 µm hull coverage cell, which its old bound
/// "positive" allowed, asked for 553 TB and aborted; a 1 km exclusion margin ran for minutes).
/// The watchdog of `tankseg_tests::segment` bounds each run.
#[test]
fn every_ranged_parameter_at_its_ends_gives_an_answer() {
    use tankseg_core::config::Bound;
    let scan = paper_tank(40_000, 7);
    let cloud = Cloud::new(OFFSET, scan.points);
    let mut failed = Vec::new();
    let mut runs = 0;
    for p in Config::parameters() {
        let Bound::Between(lo, hi) = p.bound else {
            continue;
        };
        for v in [lo, hi] {
            let mut json = serde_json::to_value(Config::default()).unwrap();
            let mut at = &mut json;
            for k in p.key.split('.') {
                at = &mut at[k];
            }
            *at = if at.is_u64() {
                serde_json::json!(v as u64)
            } else {
                serde_json::json!(v)
            };
            let cfg: Config = serde_json::from_value(json).unwrap();
            // Inside its own range; an end that contradicts another parameter's default is
            // refused as such, an answer too.
            if let Err(e) = cfg.validate() {
                assert!(!e.must_be.starts_with("a number"), "{} = {v}: {e}", p.key);
                continue;
            }
            runs += 1;
            let r = catch_unwind(AssertUnwindSafe(|| {
                tankseg_tests::segment(&cloud, Side::Starboard, &cfg)
            }));
            if r.is_err() {
                failed.push(format!("{} = {v}: panic", p.key));
            }
        }
    }
    assert!(runs >= 30, "{runs} runs");
    assert!(failed.is_empty(), "{failed:#?}");
}

/// A scan another way up (a Y-up export, one upside down, one on its end) is turned +z up and
/// says so, and gives the spacings the scan gives the right way up (issue 29 §2: taken +z up, a
/// Y-up tank gave 3/7 hull surfaces and an upside-down one no hopper, with exit 0). Also tilted
/// 5° off its other axis, as an export seldom is exactly square.
#[test]
fn a_scan_another_way_up_is_turned_and_says_so() {
    let scan = paper_tank(400_000, 31);
    let report = |points: Vec<Vec3>| {
        segment(points, Side::Starboard)
            .expect("no panic")
            .map(|seg| seg.report("turned", &[]))
            .expect("a result")
    };
    let level = report(scan.points.clone());
    assert_eq!(level.input.up, tankseg_core::Axis::Z);
    assert!(!level.warnings.iter().any(|w| w.contains("not +z up")));
    let d = |deg: f32| deg.to_radians();
    for (name, turn, up) in [
        ("Y-up", glam::Mat3::from_rotation_x(d(-90.0)), "y"),
        ("-Y up", glam::Mat3::from_rotation_x(d(90.0)), "-y"),
        ("upside down", glam::Mat3::from_rotation_x(d(180.0)), "-z"),
        ("X-up", glam::Mat3::from_rotation_y(d(90.0)), "x"),
        (
            "Y-up, 5° off",
            glam::Mat3::from_rotation_z(d(5.0)) * glam::Mat3::from_rotation_x(d(-90.0)),
            "y",
        ),
    ] {
        let turned: Vec<Vec3> = scan.points.iter().map(|&p| turn * p).collect();
        let r = report(turned);
        assert_eq!(r.input.up.key(), up, "{name}: {:?}", r.warnings);
        assert!(
            r.warnings
                .iter()
                .any(|w| w.starts_with("the scan is not +z up")),
            "{name}: {:?}",
            r.warnings
        );
        assert_whole_as(&r, &level, name);
        // The report's up is the input's: the frame's z axis is the turned +z.
        let z = glam::DVec3::from(r.frame.z_axis).as_vec3();
        assert!(z.dot(turn * Vec3::Z) > 0.999, "{name}: z axis {z}");
    }
}

/// A scan in another unit (the bad-input table's row: in feet it panicked, in millimetres it was
/// refused): feet, millimetres and inches, also Y-up in feet, are read in their unit, converted,
/// said, and give the metre scan's spacings. Its coordinates come back in metres.
#[test]
fn a_scan_in_another_unit_is_converted_and_says_so() {
    let scan = paper_tank(400_000, 31);
    let report = |points: Vec<Vec3>, factor: f64| {
        let cloud = Cloud::new(OFFSET * factor, points);
        catch_unwind(AssertUnwindSafe(|| {
            tankseg_tests::segment(&cloud, Side::Starboard, &Config::default())
        }))
        .expect("no panic")
        .map(|seg| seg.report("units", &[]))
        .expect("a result")
    };
    let level = report(scan.points.clone(), 1.0);
    assert_eq!(level.input.units, tankseg_core::Units::Metres);
    assert!(
        !level.warnings.iter().any(|w| w.contains("unit")),
        "{:?}",
        level.warnings
    );
    let y_up = glam::Mat3::from_rotation_x(-90f32.to_radians());
    for (name, units, turn, said) in [
        ("feet", "ft", glam::Mat3::IDENTITY, "the scan is in feet"),
        (
            "millimetres",
            "mm",
            glam::Mat3::IDENTITY,
            "only in millimetres",
        ),
        (
            "inches",
            "in",
            glam::Mat3::IDENTITY,
            "the scan is in inches",
        ),
        (
            "centimetres",
            "cm",
            glam::Mat3::IDENTITY,
            "the scan is in centimetres",
        ),
        ("feet, Y-up", "ft", y_up, "the scan is in feet"),
    ] {
        let factor = 1.0 / tankseg_core::Units::from_key(units).unwrap().metres();
        let points = scan
            .points
            .iter()
            .map(|&p| turn * p * factor as f32)
            .collect();
        let r = report(points, factor);
        assert_eq!(r.input.units.key(), units, "{name}: {:?}", r.warnings);
        assert!(
            r.warnings.iter().any(|w| w.contains(said)),
            "{name}: {:?}",
            r.warnings
        );
        assert_whole_as(&r, &level, name);
        // Back in metres where the scan was: the frame's origin is the metre scan's.
        let o = |r: &tankseg_core::Report| glam::DVec3::from(r.frame.origin);
        let want = (turn.as_dmat3() * (o(&level) - OFFSET)) + OFFSET;
        assert!(
            (o(&r) - want).length() < 0.01,
            "{name}: origin {:?} against {want:?}",
            r.frame.origin
        );
    }
}

/// The same over random tanks (other sizes and spacings, random poses): in feet, millimetres,
/// inches or centimetres every member the truth has is found, in the unit it was written in.
#[test]
fn random_tanks_in_other_units_are_found_whole() {
    let mut wrong = Vec::new();
    for seed in 0..4u64 {
        let (scan, side) = random_tank(seed + 20, seed, 400_000);
        let units = [
            tankseg_core::Units::Feet,
            tankseg_core::Units::Millimetres,
            tankseg_core::Units::Inches,
            tankseg_core::Units::Centimetres,
        ][seed as usize];
        let change = Perturbation {
            scale: (1.0 / units.metres()) as f32,
            ..Default::default()
        };
        let r = segment(change.apply(&scan.points, seed), side);
        let t = &scan.truth;
        let whole = matches!(&r, Ok(Ok(s)) if s.hull.found().count() == 7
            && s.units == units
            && s.webframes.len() == t.webframe_x.len()
            && s.stringer_decks.len() == t.stringer_z.len());
        if !whole {
            let got = match &r {
                Ok(Ok(s)) => format!("{} ({:?})", s.units, s.warnings),
                _ => String::new(),
            };
            wrong.push(format!(
                "seed {seed} in {units} ({} webframes, {} decks): {} {got}",
                t.webframe_x.len(),
                t.stringer_z.len(),
                describe(&r)
            ));
        }
    }
    assert!(wrong.is_empty(), "{wrong:#?}");
}

/// A wall at an angle (the bad-input table's row): the inner side's points turned 20° about a
/// vertical axis through the wall. That surface is null, saying how far off square the best plane
/// found stands; the rest of the tank is found.
#[test]
fn a_wall_at_an_angle_is_null_saying_how_far_off_square() {
    let scan = paper_tank(400_000, 32);
    let inner = tankseg_core::Class::InnerSide.code();
    let wall: Vec<Vec3> = (0..scan.points.len())
        .filter(|&i| scan.labels[i] == inner)
        .map(|i| scan.points[i])
        .collect();
    let centre = wall.iter().sum::<Vec3>() / wall.len() as f32;
    let turn = glam::Mat3::from_rotation_z(20f32.to_radians());
    let points: Vec<Vec3> = (0..scan.points.len())
        .map(|i| {
            let p = scan.points[i];
            if scan.labels[i] == inner {
                centre + turn * (p - centre)
            } else {
                p
            }
        })
        .collect();
    let report = segment(points, Side::Starboard)
        .expect("no panic")
        .expect("a result")
        .report("turned wall", &[]);
    assert!(
        report.hull["inner_side"].is_none(),
        "{:?}",
        report.hull["inner_side"]
    );
    let why = report
        .warnings
        .iter()
        .find(|w| w.contains("inner_side"))
        .unwrap_or_else(|| panic!("{:?}", report.warnings));
    assert!(why.contains("off square to the tank"), "{why}");
    assert!(
        report.hull.values().filter(|v| v.is_some()).count() >= 5,
        "{:?}",
        report.warnings
    );
}
