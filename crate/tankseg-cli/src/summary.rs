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
    println!(
        "  spacings (m): {}",
        list(&mut r.webframe_spacings.iter().copied())
    );
    println!("stringer decks: {}", r.stringer_decks.len());
    println!(
        "  z (m):        {}",
        list(&mut r.stringer_decks.iter().map(|s| s.z))
    );
    println!(
        "  spacings (m): {}",
        list(&mut r.stringer_spacings.iter().copied())
    );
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
