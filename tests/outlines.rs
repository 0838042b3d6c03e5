//! Plate outlines (drawn by the browser's "plane outlines"): each fitted structure's rectangle must
//! match the plate's true size.

use tankseg_core::Side;
use tankseg_synth::{ScanParams, TankLayout};
use tankseg_tests::run;

/// The two side lengths of an outline, longer first.
fn sides(corners: &[glam::Vec3; 4]) -> (f32, f32) {
    let a = corners[0].distance(corners[1]);
    let b = corners[1].distance(corners[2]);
    (a.max(b), a.min(b))
}

#[test]
fn outlines_have_the_plates_sizes() {
    let layout = TankLayout::default();
    let p = ScanParams {
        points: 1_000_000,
        seed: 4,
        ..Default::default()
    };
    let case = run(&layout, &p, Side::Starboard);
    // As the viewer draws them: from the report and the labelled points.
    let labels = &case.seg.labels;
    let outlines = tankseg_core::outline::of_report(
        &case.report,
        tankseg_tests::OFFSET,
        &case.scan.points,
        &labels.label,
        &labels.instance,
    );
    let length = layout.length();
    let find = |label: u8, instance: u16| {
        outlines
            .iter()
            .find(|o| o.member.class.code() == label && o.member.instance == instance)
            .unwrap_or_else(|| panic!("no outline for {label}/{instance}"))
    };
    let (long, short) = sides(&find(2, 0).corners);
    eprintln!("deck {long:.2} × {short:.2}");
    assert!(
        (long - length).abs() < 0.6 && (short - layout.width_m).abs() < 0.6,
        "deck outline {long} × {short}"
    );
    for i in 1..=layout.webframes as u16 {
        let (long, short) = sides(&find(8, i).corners);
        eprintln!("webframe {i}: {long:.2} × {short:.2}");
        assert!(
            (long - layout.height_m).abs() < 0.8 && (short - layout.width_m).abs() < 0.8,
            "webframe {i} outline {long} × {short}"
        );
    }
    // Every corner lies on its structure's plane.
    for o in &outlines {
        let plane = match o.member.class.code() {
            8 => {
                &case.seg.webframes[o.member.instance as usize - 1]
                    .surface
                    .plane
            }
            9 => {
                &case.seg.stringer_decks[o.member.instance as usize - 1]
                    .surface
                    .plane
            }
            _ => {
                &case
                    .seg
                    .hull
                    .get(o.member.class.hull_surface().expect("a hull class"))
                    .expect("hull surface found")
                    .plane
            }
        };
        for c in o.corners {
            let t = case.seg.frame.to_tank(c);
            assert!(
                (plane.normal.dot(t) + plane.d).abs() < 1e-3,
                "corner off the plane of {}/{}",
                o.member.class.key(),
                o.member.instance
            );
        }
    }
    assert_eq!(
        outlines.len(),
        7 + layout.webframes + layout.stringer_heights_m.len()
    );
}
