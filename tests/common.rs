//! Helpers for the end-to-end tests: run a synthetic tank through the pipeline and score the result
//! against its exact truth.

pub mod bound;

use bound::Deadline;
use glam::DVec3;
use tankseg_core::{Class, Cloud, Config, HullSurface, Report, Segmentation, Side, Silent};
use tankseg_synth::{ScanParams, SynthScan, TankLayout};

pub struct Case {
    pub scan: SynthScan,
    pub seg: Segmentation,
    pub report: Report,
}

/// Every case's cloud lies here, UTM-like (on top of the generator's own random yaw and shift): the
/// report's planes are checked in input coordinates far from the origin.
pub const OFFSET: DVec3 = DVec3::new(512_000.0, 6_199_000.0, 12.0);

pub fn run(layout: &TankLayout, params: &ScanParams, side: Side) -> Case {
    run_with(layout, params, side, &Config::default())
}

/// [`run`] with another configuration.
pub fn run_with(layout: &TankLayout, params: &ScanParams, side: Side, cfg: &Config) -> Case {
    let scan = tankseg_synth::generate(layout, params, side).expect("valid synthetic tank");
    run_scan(scan, side, cfg)
}

/// [`run_with`] on a scan generated already (one scan, segmented in two ways).
pub fn run_scan(scan: SynthScan, side: Side, cfg: &Config) -> Case {
    let cloud = tankseg_core::Cloud::new(OFFSET, scan.points.clone());
    let seg = segment(&cloud, side, cfg).expect("segmentation runs");
    let report = seg.report("synthetic", &[]);
    Case { scan, seg, report }
}

/// The pipeline on `cloud`, within the bound [`Deadline::for_points`] gives its size.
pub fn segment(cloud: &Cloud, side: Side, cfg: &Config) -> tankseg_core::Result<Segmentation> {
    let _bound = Deadline::for_points(
        format!("segmenting {} points", cloud.points.len()),
        cloud.points.len(),
    );
    tankseg_core::segment(cloud, side, cfg, &Silent, &|| std::time::Duration::ZERO)
}

/// Per hull surface: the angle between the fitted and the true normal in degrees, and how far the
/// fitted plane lies from the true plate, m: the largest distance from the fitted plane of the true
/// plate's corners, less what the scan's drift moved that corner (the fit sees drifted points).
/// Panics naming any surface not found.
pub fn hull_errors(case: &Case) -> Vec<(&'static str, f64, f64)> {
    let t = &case.scan.truth;
    let plates = t.layout.plates(t.side);
    HullSurface::ALL
        .iter()
        .map(|h| {
            let key = h.key();
            let truth = t.hull.iter().find(|(n, _)| n == key).unwrap().1;
            let fit = case.report.hull[key]
                .as_ref()
                .unwrap_or_else(|| panic!("{key} not found: {:?}", case.report.warnings))
                .plane;
            let cos = truth[0] * fit[0] + truth[1] * fit[1] + truth[2] * fit[2];
            let angle = cos.abs().min(1.0).acos().to_degrees();
            assert!(cos > 0.0, "{key}: fitted normal points out of the tank");
            let corners = plates
                .iter()
                .filter(|p| p.class == h.class())
                .flat_map(|p| {
                    let (u, v) = (p.u * p.size.x, p.v * p.size.y);
                    [p.origin, p.origin + u, p.origin + v, p.origin + u + v]
                });
            let n = DVec3::new(truth[0], truth[1], truth[2]);
            let worst = corners
                .map(|c| {
                    let c = c.as_dvec3();
                    // Onto the true plane: the face seen, where the plate has a thickness.
                    let mid = tank_to_input(t, c);
                    let at = OFFSET + mid - n * (n.dot(mid) + truth[3]);
                    let off = fit[0] * at.x + fit[1] * at.y + fit[2] * at.z + fit[3];
                    (off.abs() - drift_at(t, c)).max(0.0)
                })
                .fold(0.0, f64::max);
            (key, angle, worst)
        })
        .collect()
}

/// A point of the truth's tank frame in the scan's coordinates (before [`OFFSET`]).
pub fn tank_to_input(t: &tankseg_synth::Truth, p: DVec3) -> DVec3 {
    DVec3::from(t.origin)
        + p.x * DVec3::from(t.x_axis)
        + p.y * DVec3::from(t.y_axis)
        + p.z * DVec3::Z
}

/// The most the scan's odometry drift moved a point at `p` (tank frame): its translation and step,
/// and its yaw about the tank frame's vertical axis.
pub fn drift_at(t: &tankseg_synth::Truth, p: DVec3) -> f64 {
    let d = &t.scan.drift;
    (d.translation_m + d.step_m) as f64
        + (d.yaw_deg as f64).to_radians().abs() * p.truncate().length()
}

/// Largest |found − true| over the positions, in the truth's own tank frame, of the reported
/// webframes (along x, from mid-length) and stringer decks (up z, from the bottom): each reported
/// plane, in input coordinates, met with the truth frame's axis.
pub fn position_errors(case: &Case) -> (f64, f64) {
    let t = &case.scan.truth;
    let origin = OFFSET + DVec3::from(t.origin);
    let along = |plane: [f64; 4], axis: DVec3| {
        let n = DVec3::new(plane[0], plane[1], plane[2]);
        -(n.dot(origin) + plane[3]) / n.dot(axis)
    };
    let worst = |found: Vec<f64>, truth: &[f64]| {
        found
            .iter()
            .zip(truth)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max)
    };
    let x_axis = DVec3::from(t.x_axis);
    let wf = case.report.webframes.iter().map(|w| along(w.plane, x_axis));
    let st = case
        .report
        .stringer_decks
        .iter()
        .map(|d| along(d.plane, DVec3::Z));
    (
        worst(wf.collect(), &t.webframe_x),
        worst(st.collect(), &t.stringer_z),
    )
}

/// Checks that the labels' instance numbers follow the report's order: the points labelled
/// webframe (or stringer deck) i are mostly the truth's webframe (deck) i.
pub fn check_instances(case: &Case) {
    let (labels, truth) = (&case.seg.labels, &case.scan);
    for (class, count) in [
        (Class::Webframe, case.report.webframes.len()),
        (Class::StringerDeck, case.report.stringer_decks.len()),
    ] {
        for i in 1..=count as u16 {
            let mut votes = std::collections::BTreeMap::<u16, usize>::new();
            for k in 0..labels.label.len() {
                if labels.label[k] == class.code()
                    && labels.instance[k] == i
                    && truth.labels[k] == class.code()
                {
                    *votes.entry(truth.instances[k]).or_default() += 1;
                }
            }
            let majority = votes.iter().max_by_key(|(_, n)| **n).map(|(t, _)| *t);
            assert_eq!(
                majority,
                Some(i),
                "{} {i}: truth instances {votes:?}",
                class.key()
            );
        }
    }
}

/// Each hull plate's stiffeners against the truth, where the plate is found. Of the stiffeners the
/// scan sees (with 30 % of its plate's typical points, not lying against a stringer deck's plate):
/// `stiffeners_found` (80 %; all but one on a small plate) found with their number within 0.05 m,
/// `stiffeners_confident` (70 %) confidently (those beside a stringer deck are doubted). Each one
/// found with confidence ≥ 0.5 is a true one: its number, its position within `stiffener_m`
/// (0.02 m) and the scan's drift, its points' instance IoU ≥ 0.5, its spacing to the next within
/// twice `stiffener_spacing_m` (0.01 m) and 90 % of them within it (and half the drift). What is
/// found and matches nothing is doubted (below 0.5).
pub fn check_stiffeners(case: &Case, tol: &Tolerances) {
    use std::collections::HashMap;
    let (r, t, scan) = (&case.report, &case.scan.truth, &case.scan);
    let (labels, instances) = (&case.seg.labels.label, &case.seg.labels.instance);
    let code = Class::Stiffener.code();
    let (mut truth_n, mut found_n, mut both) = (HashMap::new(), HashMap::new(), HashMap::new());
    for k in 0..labels.len() {
        let ti = (scan.labels[k] == code).then_some(scan.instances[k]);
        let fi = (labels[k] == code).then_some(instances[k]);
        if let Some(i) = ti {
            *truth_n.entry(i).or_insert(0usize) += 1;
        }
        if let Some(i) = fi {
            *found_n.entry(i).or_insert(0usize) += 1;
        }
        if let (Some(a), Some(b)) = (ti, fi) {
            *both.entry((a, b)).or_insert(0usize) += 1;
        }
    }
    let levels = t.layout.stringer_levels();
    let mut stats = StiffenerStats {
        min_iou: 1.0,
        ..Default::default()
    };
    // The scan's drift moves a stiffener seen early against one seen late.
    let drift = t.scan.drift.translation_m as f64;
    let position_tol = tol.stiffener_m + drift;
    let spacing_tol = tol.stiffener_spacing_m + 0.5 * drift;
    for plate in HullSurface::ALL {
        let key = plate.key();
        if r.hull[&plate].is_none() {
            continue;
        }
        let truth: Vec<_> = t.stiffeners.iter().filter(|s| s.plate == key).collect();
        let instance = |n: u16| 1000 * plate.class().code() as u16 + n;
        let points = |n: u16| truth_n.get(&instance(n)).copied().unwrap_or(0);
        let mut counts: Vec<usize> = truth.iter().map(|s| points(s.number)).collect();
        counts.sort_unstable();
        let typical = counts.get(counts.len() / 2).copied().unwrap_or(0);
        let on_wall = matches!(plate, HullSurface::OuterSideShell | HullSurface::InnerSide);
        let seen = |s: &tankseg_synth::StiffenerTruth| {
            points(s.number) as f64 >= 0.3 * typical as f64
                && !(on_wall
                    && levels
                        .iter()
                        .any(|&z| (z as f64 - s.position_m).abs() < 0.15))
        };
        let found: Vec<_> = r.stiffeners.iter().filter(|s| s.plate == plate).collect();
        let listing = || {
            let f: Vec<_> = found
                .iter()
                .map(|s| (s.number, s.position_m, s.confidence.value))
                .collect();
            let tr: Vec<_> = truth
                .iter()
                .map(|s| (s.number, (s.position_m * 1e3).round() / 1e3))
                .collect();
            format!("{key}: found {f:?}\n truth {tr:?}")
        };
        // Numbers count from the first stiffener found: where the plate's first ones were not,
        // the truth's run ahead, by as many as the first one found says.
        let lead = found
            .iter()
            .find_map(|f| {
                let s = truth
                    .iter()
                    .find(|s| (f.position_m - s.position_m).abs() <= 0.05)?;
                Some(s.number.saturating_sub(f.number))
            })
            .unwrap_or(0);
        let matching = |f: &tankseg_core::report::StiffenerInfo, tol: f64| {
            truth
                .iter()
                .find(|s| s.number == f.number + lead && (s.position_m - f.position_m).abs() <= tol)
        };
        let (mut confident, mut matched) = (0, 0);
        let required: Vec<_> = truth.iter().filter(|s| seen(s)).collect();
        for s in &required {
            let f = found.iter().find(|f| {
                f.number + lead == s.number && (f.position_m - s.position_m).abs() <= 0.05
            });
            matched += f.is_some() as usize;
            confident += f.is_some_and(|f| f.confidence.value >= 0.5) as usize;
        }
        assert!(
            matched as f64
                >= (tol.stiffeners_found * required.len() as f64).min(required.len() as f64 - 1.0),
            "{matched} of {} stiffeners found with their number\n{}",
            required.len(),
            listing()
        );
        // Numbered from a first stiffener that is not the plate's, every number is off: each
        // says so (a number a surveyor must not rely on); otherwise most are confident.
        if lead > 0 {
            for f in &found {
                assert!(
                    f.confidence.value < 0.5,
                    "{} is numbered {lead} short of the truth, undoubted\n{}",
                    f.id,
                    listing()
                );
            }
        } else {
            assert!(
                confident as f64 >= tol.stiffeners_confident * required.len() as f64,
                "{confident} of {} stiffeners found confidently\n{}",
                required.len(),
                listing()
            );
        }
        let (mut spacings, mut within_cm) = (0, 0);
        for (k, f) in found.iter().enumerate() {
            if f.confidence.value < 0.5 {
                continue;
            }
            stats.confident += 1;
            let m = matching(f, position_tol);
            assert!(
                m.is_some(),
                "{} at {} m is none of the truth's (within {position_tol} m), confidence {:?}\n{}",
                f.id,
                f.position_m,
                f.confidence,
                listing()
            );
            let (ti, fi) = (instance(f.number + lead), instance(f.number));
            let (a, b, i) = (
                truth_n.get(&ti).copied().unwrap_or(0),
                found_n.get(&fi).copied().unwrap_or(0),
                both.get(&(ti, fi)).copied().unwrap_or(0),
            );
            let iou = i as f64 / (a + b - i).max(1) as f64;
            stats.min_iou = stats.min_iou.min(iou);
            let err = (m.unwrap().position_m - f.position_m).abs();
            stats.position_m = stats.position_m.max(err);
            assert!(
                iou >= 0.5,
                "{}: instance IoU {iou:.2} ({a} true, {b} found)",
                f.id
            );
            let next = found
                .get(k + 1)
                .filter(|n| n.number == f.number + 1 && n.confidence.value >= 0.5);
            if let (Some(n), Some(tn)) = (next, next.and_then(|n| matching(n, position_tol))) {
                let e = (n.position_m - f.position_m) - (tn.position_m - m.unwrap().position_m);
                spacings += 1;
                within_cm += (e.abs() <= spacing_tol) as usize;
                stats.spacing_m = stats.spacing_m.max(e.abs());
                assert!(
                    e.abs() <= 2.0 * spacing_tol,
                    "{} to {}: spacing off by {e:.4} m\n{}",
                    f.id,
                    n.id,
                    listing()
                );
            }
        }
        assert!(
            within_cm as f64 >= 0.9 * spacings as f64,
            "{key}: {within_cm} of {spacings} spacings within {spacing_tol} m\n{}",
            listing()
        );
        stats.spacings += spacings;
        stats.spacings_within += within_cm;
        stats.found += found.len();
        stats.seen += required.len();
    }
    println!(
        "stiffeners: {} found of {} seen, {} confident: positions within {:.4} m, spacings \
         within {:.4} m ({} of {} within {spacing_tol:.3} m), instance IoU ≥ {:.2}",
        stats.found,
        stats.seen,
        stats.confident,
        stats.position_m,
        stats.spacing_m,
        stats.spacings_within,
        stats.spacings,
        stats.min_iou
    );
}

/// What [`check_stiffeners`] saw, for the figures it prints.
#[derive(Default)]
struct StiffenerStats {
    found: usize,
    seen: usize,
    confident: usize,
    position_m: f64,
    spacing_m: f64,
    spacings: usize,
    spacings_within: usize,
    min_iou: f64,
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

/// IoU per class 1..=10 (hull surfaces, webframes, stringer decks, stiffeners) of the pipeline's
/// labels against the truth (all points count).
pub fn class_iou(case: &Case) -> Vec<f64> {
    let (pred, truth) = (&case.seg.labels.label, &case.scan.labels);
    (1u8..=10)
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

/// Where each true class's points went: for every true class with points, the share given to each
/// predicted class (largest first), as text for a failing assertion.
pub fn confusion(case: &Case) -> String {
    let (pred, truth) = (&case.seg.labels.label, &case.scan.labels);
    let mut counts = std::collections::BTreeMap::<u8, std::collections::BTreeMap<u8, usize>>::new();
    for (&p, &t) in pred.iter().zip(truth) {
        *counts.entry(t).or_default().entry(p).or_default() += 1;
    }
    let mut out = String::new();
    for (t, row) in counts {
        let total: usize = row.values().sum();
        let mut row: Vec<(u8, usize)> = row.into_iter().collect();
        row.sort_by_key(|r| std::cmp::Reverse(r.1));
        let cells: Vec<String> = row
            .iter()
            .take(5)
            .map(|(p, n)| format!("{p}: {:.3}", *n as f64 / total as f64))
            .collect();
        out += &format!("\n  true {t} ({total} points) -> {}", cells.join(", "));
    }
    out
}

pub fn miou(case: &Case) -> f64 {
    let iou = class_iou(case);
    iou.iter().sum::<f64>() / iou.len() as f64
}

/// Every member's id with its confidence and doubts, where it is doubtful (below 0.5).
pub fn doubtful(case: &Case) -> Vec<String> {
    let r = &case.report;
    let hull = r
        .hull
        .iter()
        .filter_map(|(k, v)| v.as_ref().map(|p| (k.key().to_string(), &p.confidence)));
    let webframes = r.webframes.iter().map(|w| (w.id.clone(), &w.confidence));
    let decks = r
        .stringer_decks
        .iter()
        .map(|d| (d.id.clone(), &d.confidence));
    hull.chain(webframes)
        .chain(decks)
        .filter(|(_, c)| c.value < 0.5)
        .map(|(id, c)| format!("{id} {:.2}: {:?}", c.value, c.doubts))
        .collect()
}

/// What the truth says must be doubted: a top deck seen with 5 % of its returns or fewer (with
/// 10 % it may be). Every other member found on a generated tank is where the truth has it, so
/// none may look doubtful (a doubt that fires on right answers tells the user nothing).
pub fn check_confidence(case: &Case) {
    let coverage = case.scan.truth.scan.top_stringer_coverage;
    let (top, others): (Vec<String>, Vec<String>) = doubtful(case)
        .into_iter()
        .partition(|d| coverage <= 0.1 && d.starts_with("stringer_deck:1 "));
    assert!(others.is_empty(), "doubted though right: {others:#?}");
    if coverage <= 0.05 {
        assert_eq!(top.len(), 1, "the sparse top deck must look doubtful");
    }
}

/// What a case must achieve against its truth. Each bound is about twice the worst seen on the
/// last run (the README's accuracy table has both), so a regression fails while the noise of
/// another seed does not; the paper's own figure (webframe spacing within 0.01 m) is far looser.
#[derive(Clone, Copy, Debug)]
pub struct Tolerances {
    /// Fitted hull normals against the true ones, beyond the scan's yaw drift, degrees.
    pub normal_deg: f64,
    /// Fitted hull planes at the true plates' corners, beyond what the drift moved them, m.
    pub plate_m: f64,
    /// Webframe and stringer deck spacings against the truth, m (positions also carry the drift).
    pub webframe_m: f64,
    pub stringer_m: f64,
    /// Labels: the mean IoU over classes 1–10, and a floor for each class: hull plates and
    /// webframes (1–8), stringer decks (9), stiffeners (10).
    pub miou: f64,
    pub plate_iou: f64,
    pub deck_iou: f64,
    pub stiffener_iou: f64,
    /// Stiffener positions and spacings against the truth (beyond the drift), m, and the share
    /// of the seen ones found (with their numbers), and found confidently ([`check_stiffeners`]).
    pub stiffener_m: f64,
    pub stiffener_spacing_m: f64,
    pub stiffeners_found: f64,
    pub stiffeners_confident: f64,
}

impl Tolerances {
    /// Realistic scans: 1–2 M points, 2–3 cm noise, outliers, drift to 0.1 m (seen on 21 tanks:
    /// normals within 0.16°, corners within 7 mm, spacings within 0.0009 / 0.0032 m, mIoU
    /// 0.952–0.967, classes 1–8 ≥ 0.945, decks ≥ 0.875, stiffeners ≥ 0.828).
    pub const REALISTIC: Tolerances = Tolerances {
        normal_deg: 0.3,
        plate_m: 0.015,
        webframe_m: 0.002,
        stringer_m: 0.006,
        miou: 0.95,
        plate_iou: 0.92,
        deck_iou: 0.85,
        stiffener_iou: 0.78,
        stiffener_m: 0.02,
        stiffener_spacing_m: 0.01,
        stiffeners_found: 0.8,
        stiffeners_confident: 0.7,
    };
}

/// All of the accuracy requirements for one case, with the tolerances given.
/// The members table holds every member once, as the report's own lists place them, and the
/// close-up survey counts every webframe found or expected.
pub fn check_members(case: &Case) {
    let r = &case.report;
    let ids: std::collections::BTreeSet<&str> = r.members.iter().map(|m| m.id.as_str()).collect();
    assert_eq!(ids.len(), r.members.len(), "member ids are unique");
    let hull = r.hull.values().filter(|h| h.is_some()).count();
    let listed = hull + r.webframes.len() + r.stringer_decks.len() + r.stiffeners.len();
    assert_eq!(r.members.len(), listed, "one row per member");
    for w in &r.webframes {
        let m = r
            .members
            .iter()
            .find(|m| m.id == w.id)
            .expect("a webframe's row");
        assert_eq!(m.from_datum.x_from_aft_m, w.x_from_aft_m, "{}", w.id);
        let seen = m.seen_fraction.unwrap_or(0.0);
        assert!((0.0..=1.0).contains(&seen), "{}: seen {seen}", w.id);
    }
    let named = (r.deformations.iter().map(|d| &d.member)).chain(
        r.coverage
            .values()
            .flat_map(|c| c.holes.iter().map(|h| &h.member)),
    );
    for id in named {
        assert!(ids.contains(id.as_str()), "{id} is not a member");
    }
    let survey = r.close_up_survey.as_ref().expect("the close-up survey");
    let expected = (r.unconfirmed.iter())
        .filter(|u| u.kind == tankseg_core::Class::Webframe)
        .count();
    assert_eq!(survey.kinds[0].of, r.webframes.len() + expected);
}

pub fn check(case: &Case, tol: Tolerances) {
    let r = &case.report;
    let t = &case.scan.truth;
    check_confidence(case);
    check_members(case);
    let hull = hull_errors(case);
    let yaw_drift = t.scan.drift.yaw_deg.abs() as f64;
    for &(key, angle, offset) in &hull {
        assert!(
            angle <= tol.normal_deg + yaw_drift,
            "{key}: normal off by {angle:.3}°"
        );
        assert!(
            offset <= tol.plate_m,
            "{key}: plate corners off by {offset:.4} m"
        );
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
        we <= tol.webframe_m,
        "webframe spacing error {we:.4} m: {:?} vs {:?}",
        r.webframe_spacings,
        t.webframe_spacings
    );
    let se = spacing_error(&r.stringer_spacings, &t.stringer_spacings, "stringers");
    assert!(
        se <= tol.stringer_m,
        "stringer spacing error {se:.4} m: {:?} vs {:?}",
        r.stringer_spacings,
        t.stringer_spacings
    );
    // Positions also carry the scan's drift (spacings do not): the odometry moved the whole cloud.
    let drift = t.scan.drift.translation_m as f64;
    let (wp, sp) = position_errors(case);
    assert!(
        wp <= tol.webframe_m + drift,
        "webframe position error {wp:.4} m"
    );
    assert!(
        sp <= tol.stringer_m + drift,
        "stringer deck position error {sp:.4} m"
    );
    check_instances(case);
    check_stiffeners(case, &tol);
    // The contract's other structure (brackets under the decks, the knuckle shelf) is not a
    // deck's face plate: the brackets stand square to the deck, but away from its free edge.
    let (pred, truth) = (&case.seg.labels.label, &case.scan.labels);
    let other = truth.iter().filter(|&&t| t == Class::Other.code()).count();
    let as_deck = (pred.iter().zip(truth))
        .filter(|(&p, &t)| t == Class::Other.code() && p == Class::StringerDeck.code())
        .count();
    assert!(
        as_deck as f64 <= 0.2 * other as f64,
        "{as_deck} of {other} points of other structure painted stringer deck"
    );
    let iou = class_iou(case);
    let m = miou(case);
    assert!(
        m >= tol.miou,
        "mIoU {m:.3} < {}: per class {iou:.3?}{}",
        tol.miou,
        confusion(case)
    );
    for (k, &v) in iou.iter().enumerate() {
        let class = Class::from_code(k as u8 + 1).unwrap();
        let floor = match class {
            Class::StringerDeck => tol.deck_iou,
            Class::Stiffener => tol.stiffener_iou,
            _ => tol.plate_iou,
        };
        assert!(
            v >= floor,
            "{} IoU {v:.3} < {floor}: per class {iou:.3?}{}",
            class.key(),
            confusion(case)
        );
    }
    let worst_angle = hull.iter().map(|h| h.1).fold(0.0, f64::max);
    let worst_corner = hull.iter().map(|h| h.2).fold(0.0, f64::max);
    eprintln!(
        "ok: hull normals within {worst_angle:.3}°, corners within {worst_corner:.4} m; webframe err {we:.4} m (position {wp:.4}), stringer err {se:.4} m (position {sp:.4}), mIoU {m:.3}, per class {iou:.3?}"
    );
}
