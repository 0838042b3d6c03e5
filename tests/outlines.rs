//! Plate outlines (drawn by the browser's "plane outlines"): each fitted structure's rectangle must
//! match the plate's true size.

use glam::DVec3;
use tankseg_core::{Class, Side};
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

    // Every corner against the truth (0.07 m seen): the outline's extent, in the truth's tank frame, against the
    // true structure's along the plate's two in-plane axes (x, y for decks; y, z for webframes).
    let t = &case.scan.truth;
    let plates = layout.plates(Side::Starboard);
    let to_tank = |c: DVec3| {
        let q = c - DVec3::from(t.origin);
        DVec3::new(
            q.dot(DVec3::from(t.x_axis)),
            q.dot(DVec3::from(t.y_axis)),
            q.z,
        )
    };
    let mut worst = 0f64;
    for o in &outlines {
        let (class, instance) = (o.member.class, o.member.instance);
        let axes: [usize; 2] = match class {
            Class::Deck | Class::StringerDeck => [0, 1],
            Class::Webframe => [1, 2],
            _ => continue,
        };
        let (lo, hi) = extent(
            plates
                .iter()
                .filter(|p| p.class == class && p.instance == instance)
                .flat_map(|p| {
                    let (u, v) = (p.u * p.size.x, p.v * p.size.y);
                    [p.origin, p.origin + u, p.origin + v, p.origin + u + v].map(|c| c.as_dvec3())
                }),
        );
        let (olo, ohi) = extent(o.corners.iter().map(|c| to_tank(c.as_dvec3())));
        for a in axes {
            let off = (olo[a] - lo[a]).abs().max((ohi[a] - hi[a]).abs());
            worst = worst.max(off);
            assert!(
                off <= 0.15,
                "{} {instance}: outline {:.2}..{:.2} against the true {:.2}..{:.2} along axis {a}",
                class.key(),
                olo[a],
                ohi[a],
                lo[a],
                hi[a]
            );
        }
    }
    eprintln!("outline edges within {worst:.3} m of the true structures'");
}

/// The smallest box holding `points`.
fn extent(points: impl Iterator<Item = DVec3>) -> (DVec3, DVec3) {
    points.fold((DVec3::INFINITY, DVec3::NEG_INFINITY), |(lo, hi), p| {
        (lo.min(p), hi.max(p))
    })
}
