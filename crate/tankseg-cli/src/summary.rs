//! The human summary printed after a segmentation.

use crate::text::printable;
use tankseg_core::{HullSurface, Report, Stage};

pub fn print(r: &Report) {
    println!(
        "{} ({} tank): {} points read, {} used",
        printable(&r.input.name),
        r.input.side,
        r.input.points_read,
        r.input.points_used
    );
    if r.input.sampled {
        println!(
            "  above the point budget: segmented an even sample of {} points, then labelled every point",
            r.input.points_segmented
        );
    }
    let found = r.hull.values().filter(|v| v.is_some()).count();
    println!("hull surfaces: {found}/7 found");
    for key in HullSurface::ALL.map(HullSurface::key) {
        match r.hull.get(key).and_then(|v| v.as_ref()) {
            Some(p) => println!(
                "  {key:<17} normal ({:+.3}, {:+.3}, {:+.3})  d {:+.3}  {} inliers",
                p.plane[0], p.plane[1], p.plane[2], p.plane[3], p.inliers
            ),
            None => println!("  {key:<17} NOT FOUND"),
        }
    }
    let list = |v: &mut dyn Iterator<Item = f64>| {
        v.map(|x| format!("{x:.2}")).collect::<Vec<_>>().join(", ")
    };
    println!("webframes: {}", r.webframes.len());
    println!(
        "  x (m):        {}",
        list(&mut r.webframes.iter().map(|w| w.x))
    );
    if r.webframes.iter().any(|w| w.x_from_aft_m.is_some()) {
        println!(
            "  from aft (m): {}",
            list(&mut r.webframes.iter().filter_map(|w| w.x_from_aft_m))
        );
    }
    if r.webframes.iter().any(|w| w.frame_number.is_some()) {
        let frames: Vec<&str> = r
            .webframes
            .iter()
            .filter_map(|w| w.frame_number.as_deref())
            .collect();
        println!("  frames:       {}", frames.join(", "));
    }
    println!(
        "  spacings (m): {}",
        list(&mut r.webframe_spacings.iter().copied())
    );
    println!("stringer decks: {}", r.stringer_decks.len());
    println!(
        "  z (m):        {}",
        list(&mut r.stringer_decks.iter().map(|s| s.z))
    );
    if r.stringer_decks.iter().any(|d| d.z_from_bottom_m.is_some()) {
        println!(
            "  above bottom: {}",
            list(&mut r.stringer_decks.iter().filter_map(|d| d.z_from_bottom_m))
        );
    }
    println!(
        "  spacings (m): {}",
        list(&mut r.stringer_spacings.iter().copied())
    );
    stiffeners(r);
    doubts(r);
    findings(r);
    for w in &r.warnings {
        println!("warning: {}", printable(w));
    }
    let times: Vec<String> = Stage::ALL
        .iter()
        .map(|s| s.key())
        .filter_map(|k| r.timings_ms.get(k).map(|t| format!("{k} {t:.0}")))
        .collect();
    let total: f64 = r.timings_ms.values().sum();
    println!("time (ms): {}; total {total:.0}", times.join(", "));
}

/// Each hull plate's stiffeners: how many, where from its datum, their typical spacing, and how
/// many are doubtful (report.json lists each with its doubts).
fn stiffeners(r: &Report) {
    let doubtful = r
        .stiffeners
        .iter()
        .filter(|s| s.confidence.value < 0.5)
        .count();
    println!(
        "stiffeners: {} ({doubtful} doubtful: see report.json)",
        r.stiffeners.len()
    );
    for plate in HullSurface::ALL {
        let on: Vec<_> = r.stiffeners.iter().filter(|s| s.plate == plate).collect();
        let (Some(first), Some(last)) = (on.first(), on.last()) else {
            continue;
        };
        let from = match first.measured_from {
            // The hopper's are placed along its slope.
            Some(HullSurface::Bottom) if plate == HullSurface::Hopper => {
                "along the slope from the bottom"
            }
            Some(HullSurface::Bottom) => "above the bottom",
            Some(HullSurface::InnerSide) => "from the inner side",
            Some(_) => "from the aft bulkhead",
            None => "from the first",
        };
        let mut spacings: Vec<f64> = on.iter().filter_map(|s| s.spacing_to_next_m).collect();
        spacings.sort_by(f64::total_cmp);
        let spacing = spacings
            .get(spacings.len() / 2)
            .map_or(String::new(), |m| format!(", spacing {m:.3} m (median)"));
        println!(
            "  {:<17} {} ({}–{}), {:.2}–{:.2} m {from}{spacing}",
            plate.key(),
            on.len(),
            first.number,
            last.number,
            first.position_m,
            last.position_m
        );
    }
}

/// Every member with a doubt, the doubtful ones (confidence below 0.5) marked, and what was
/// considered and not confirmed.
fn doubts(r: &Report) {
    let hull = HullSurface::ALL.iter().filter_map(|h| {
        let p = r.hull.get(h.key())?.as_ref()?;
        Some((h.key().to_string(), &p.confidence))
    });
    let webframes = r.webframes.iter().map(|w| (w.id.clone(), &w.confidence));
    let decks = r
        .stringer_decks
        .iter()
        .map(|d| (d.id.clone(), &d.confidence));
    let doubted: Vec<_> = hull
        .chain(webframes)
        .chain(decks)
        .filter(|(_, c)| !c.doubts.is_empty())
        .collect();
    if !doubted.is_empty() {
        println!("doubts (below 0.5: do not rely on it without looking):");
    }
    for (id, c) in doubted {
        let mark = if c.value < 0.5 { "DOUBTFUL " } else { "" };
        println!(
            "  {mark}{id} (confidence {:.2}): {}",
            c.value,
            printable(&c.doubts.join("; "))
        );
    }
    for u in &r.unconfirmed {
        let at = match (u.x_from_aft_m, u.x, u.z_from_bottom_m, u.z) {
            (Some(x), _, _, _) => format!("{x:.2} m from the aft bulkhead"),
            (None, Some(x), _, _) => format!("x {x:.2} m"),
            (_, _, Some(z), _) => format!("{z:.2} m above the bottom"),
            (_, _, None, Some(z)) => format!("z {z:.2} m"),
            _ => String::new(),
        };
        println!("  not confirmed: {} at {at}: {}", u.kind, printable(&u.why));
    }
}

/// The findings in a few lines: how many deformations, how many beyond their limit and how many
/// the measurement cannot grade, the worst three with their depth ± at 95 % and location; the
/// largest unscanned holes.
fn findings(r: &Report) {
    let beyond = r.deformations.iter().filter(|d| d.exceeds_limit).count();
    let unverified = r.deformations.iter().filter(|d| !d.verifiable).count();
    println!(
        "deformations: {} found, {beyond} beyond the permissible limit{}",
        r.deformations.len(),
        if unverified > 0 {
            format!(", {unverified} that cannot be verified against it")
        } else {
            String::new()
        }
    );
    for d in r.deformations.iter().take(3) {
        let grade = if d.exceeds_limit {
            ", EXCEEDED"
        } else if !d.verifiable {
            ", cannot be verified"
        } else {
            ""
        };
        println!(
            "  {:+.0} ± {:.0} mm over {:.2} m² (limit {:.0} mm{grade}): {}",
            d.depth_m * 1000.0,
            d.depth_uncertainty_m * 1000.0,
            d.area_m2,
            d.limit_m * 1000.0,
            printable(&d.location)
        );
    }
    let mut holes: Vec<(&str, &tankseg_core::report::HoleInfo)> = r
        .coverage
        .iter()
        .flat_map(|(k, c)| c.holes.iter().map(move |h| (k.key(), h)))
        .collect();
    holes.sort_by(|a, b| b.1.area_m2.total_cmp(&a.1.area_m2));
    let covered: Vec<String> = HullSurface::ALL
        .iter()
        .filter_map(|h| {
            let c = r.coverage.get(h.key())?;
            Some(format!("{} {:.0} %", h.key(), c.covered_fraction * 100.0))
        })
        .collect();
    println!(
        "coverage: {}; {} unscanned holes of 0.5 m² or more",
        covered.join(", "),
        holes.len()
    );
    for (_, h) in holes.iter().take(3) {
        println!("  {:.1} m²: {}", h.area_m2, printable(&h.location));
    }
    close_up(r);
}

/// The close-up survey's answer in a line: of each kind of member, how many seen, and whether
/// that is all of them or 30 %; the ones not fully seen below it.
fn close_up(r: &Report) {
    let Some(survey) = &r.close_up_survey else {
        return;
    };
    let kinds: Vec<String> = (survey.kinds.iter())
        .map(|k| {
            format!(
                "{} {}/{} ({})",
                k.name.to_lowercase(),
                k.seen,
                k.of,
                k.covers
            )
        })
        .collect();
    println!(
        "close-up survey (seen from {:.0} %): {}",
        survey.seen_share * 100.0,
        kinds.join(", ")
    );
    for k in &survey.kinds {
        for m in k.members.iter().filter(|m| m.status != "seen") {
            let frame = m
                .frame_number
                .as_ref()
                .map_or(String::new(), |f| format!(" ({f})"));
            println!(
                "  {}: {}{frame} {:.0} % seen",
                k.name.to_lowercase(),
                printable(&m.name),
                m.seen_fraction * 100.0
            );
        }
    }
}
