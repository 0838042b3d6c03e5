//! Every member of the tank, once (issue 30 §4; the contract's `members`): the hull surfaces, the
//! webframes, the stringer decks and the stiffeners, each with where it stands from the datum,
//! what the scan saw of it, its holes, deformations and confidence; and from them the close-up
//! survey's question — of the members the ESP Code names for a cargo tank (web frame rings, their
//! deck and bottom transverses, the transverse bulkheads), which were seen.

use crate::datum::{round_mm, Datum};
use crate::geometry::main_axis;
use crate::member::Member;
use crate::pipeline::Segmentation;
use crate::report::{
    CloseUpKindInfo, CloseUpMemberInfo, CloseUpSurveyInfo, ConfidenceInfo, FromDatum, MemberInfo,
    Report, RingPartInfo, UnseenInfo,
};
use crate::tank::HullSurface;
use crate::Class;
use glam::Vec3;

/// Only the datum axes in `keep` (x, y, z) of a position.
fn on_axes(mut at: FromDatum, keep: [bool; 3]) -> FromDatum {
    let [x, y, z] = keep;
    if !x {
        at.x_from_aft_m = None;
    }
    if !y {
        at.y_from_inner_m = None;
    }
    if !z {
        at.z_from_bottom_m = None;
    }
    at
}

/// The members of a segmentation whose report (so far) is `report`, its datum `datum`.
pub fn table(s: &Segmentation, report: &Report, datum: &Datum) -> Vec<MemberInfo> {
    let findings = &s.findings;
    let deformations = |id: &str| {
        (report.deformations.iter())
            .filter(|d| d.member == id)
            .count()
    };
    let middle = |m: Member| {
        let c = findings.centres.iter().find(|c| c.0 == m);
        s.to_input(c.map_or(Vec3::ZERO, |c| c.1))
    };
    let row = |id: String, kind: &str, name: String, at: FromDatum, confidence: ConfidenceInfo| {
        MemberInfo {
            deformations: deformations(&id),
            id,
            kind: kind.to_string(),
            name,
            centre: [0.0; 3],
            from_datum: at,
            seen_fraction: None,
            holes: 0,
            confidence,
            parts: Vec::new(),
            unseen: Vec::new(),
        }
    };
    let mut out = Vec::new();
    for (h, surface) in s.hull.found() {
        let n = surface.plane.normal;
        // A plate stands at its plane's nearest point to the frame's origin, on its normal's axis
        // (the hopper, sloping, on none).
        let mut at = datum.at(-surface.plane.d * n);
        // The datum plates themselves stand at 0, not −0.
        for v in [
            &mut at.x_from_aft_m,
            &mut at.y_from_inner_m,
            &mut at.z_from_bottom_m,
        ]
        .into_iter()
        .flatten()
        {
            *v += 0.0;
        }
        let keep = match h {
            HullSurface::Hopper => [false; 3],
            _ => {
                let k = main_axis(n);
                [k == 0, k == 1, k == 2]
            }
        };
        let confidence = report.hull.get(&h).cloned().flatten().map(|p| p.confidence);
        let mut m = row(
            h.key().to_string(),
            "hull_surface",
            h.class().name().to_lowercase(),
            on_axes(at, keep),
            confidence.unwrap_or_default(),
        );
        m.centre = middle(Member::hull(h.class()));
        if let Some(c) = report.coverage.get(&h) {
            m.seen_fraction = Some(round_mm(c.covered_fraction as f32));
            m.holes = c.holes.len();
        }
        out.push(m);
    }
    for (k, w) in report.webframes.iter().enumerate() {
        let member = Member::numbered(Class::Webframe, k);
        let at = FromDatum {
            x_from_aft_m: w.x_from_aft_m,
            frame_number: w.frame_number.clone(),
            ..Default::default()
        };
        let mut m = row(
            w.id.clone(),
            "webframe",
            format!("webframe {}", k + 1),
            at,
            w.confidence.clone(),
        );
        m.centre = middle(member);
        if let Some((_, ring)) = findings.rings.iter().find(|r| r.0 == member) {
            m.seen_fraction = Some(round_mm(ring.seen_fraction));
            m.holes = ring.gaps.len();
            m.parts = (ring.parts.iter())
                .map(|p| RingPartInfo {
                    along: p.along,
                    length_m: round_mm(p.length_m),
                    seen_fraction: round_mm(p.seen_fraction),
                })
                .collect();
            m.unseen = (ring.gaps.iter())
                .map(|g| UnseenInfo {
                    centre: s.to_input(g.centre),
                    from_datum: datum.at(g.centre),
                    length_m: Some(round_mm(g.length_m)),
                    area_m2: None,
                    location: g.location.clone(),
                })
                .collect();
        }
        out.push(m);
    }
    for (k, d) in report.stringer_decks.iter().enumerate() {
        let member = Member::numbered(Class::StringerDeck, k);
        let at = FromDatum {
            z_from_bottom_m: d.z_from_bottom_m,
            ..Default::default()
        };
        let mut m = row(
            d.id.clone(),
            "stringer_deck",
            format!("stringer deck {}", k + 1),
            at,
            d.confidence.clone(),
        );
        m.centre = middle(member);
        if let Some((_, covered, holes)) = findings.decks_seen.iter().find(|r| r.0 == member) {
            m.seen_fraction = Some(round_mm(*covered));
            m.holes = holes.len();
            m.unseen = (holes.iter())
                .map(|h| UnseenInfo {
                    centre: s.to_input(h.centre),
                    from_datum: datum.at(h.centre),
                    length_m: None,
                    area_m2: Some(round_mm(h.area_m2)),
                    location: h.location.clone(),
                })
                .collect();
        }
        out.push(m);
    }
    for (st, info) in s.stiffeners.iter().zip(&report.stiffeners) {
        // Placed across the way it runs: a longitudinal across and up, not along the tank.
        let runs = main_axis(st.along);
        let keep = [runs != 0, runs != 1, runs != 2];
        let mut m = row(
            info.id.clone(),
            "stiffener",
            st.name(),
            on_axes(datum.at(st.at), keep),
            info.confidence.clone(),
        );
        m.seen_fraction = Some(round_mm(st.seen_fraction));
        m.centre = s.to_input(st.at);
        out.push(m);
    }
    out
}

/// The close-up survey's table from a report's members: each web frame ring, its deck and bottom
/// transverse, and each transverse bulkhead, seen from `seen_share` of it, not seen below
/// `not_seen_share`; the webframes the others' spacing expects and that were not found count as
/// not seen, as a bulkhead not found does.
pub fn close_up_survey(report: &Report, seen_share: f64, not_seen_share: f64) -> CloseUpSurveyInfo {
    let status = |f: f64| match f {
        f if f >= seen_share => "seen",
        f if f < not_seen_share => "not_seen",
        _ => "partly_seen",
    };
    let webframes: Vec<&MemberInfo> = (report.members.iter())
        .filter(|m| m.kind == "webframe")
        .collect();
    // A peak that did not verify is no webframe; one the spacing expects is a webframe unseen.
    let expected: Vec<CloseUpMemberInfo> = (report.unconfirmed.iter())
        .filter(|u| u.expected_webframe())
        .map(|u| CloseUpMemberInfo {
            member: None,
            name: "webframe expected by the spacing, not found".to_string(),
            x_from_aft_m: u.x_from_aft_m,
            frame_number: None,
            seen_fraction: 0.0,
            status: "not_seen".to_string(),
            least_seen_part: None,
        })
        .collect();
    let unseen_end = [HullSurface::AftBulkhead, HullSurface::ForeBulkhead]
        .into_iter()
        .find(|h| report.hull.get(h).is_none_or(|p| p.is_none()))
        .map(|h| h.class().name().to_lowercase());
    let ring_part = |m: &MemberInfo, plates: Option<&[HullSurface]>| -> f64 {
        let Some(plates) = plates else {
            return m.seen_fraction.unwrap_or(0.0);
        };
        let parts = m.parts.iter().filter(|p| plates.contains(&p.along));
        let (seen, length) = parts.fold((0.0, 0.0), |(s, l), p| {
            (s + p.seen_fraction * p.length_m, l + p.length_m)
        });
        if length > 0.0 {
            seen / length
        } else {
            0.0
        }
    };
    let of_rings = |kind: &str, name: &str, plates: Option<&[HullSurface]>| {
        let mut members: Vec<CloseUpMemberInfo> = (webframes.iter())
            .map(|m| {
                let f = ring_part(m, plates);
                // A whole ring is seen where each of its parts is: a side web half unseen is not
                // made up for by the rest of the ring.
                let short = (m.parts.iter())
                    .filter(|p| plates.is_none_or(|on| on.contains(&p.along)))
                    .filter(|p| p.seen_fraction < seen_share)
                    .min_by(|a, b| a.seen_fraction.total_cmp(&b.seen_fraction));
                let status = match (status(f), short) {
                    ("seen", Some(_)) => "partly_seen",
                    (s, _) => s,
                };
                CloseUpMemberInfo {
                    member: Some(m.id.clone()),
                    name: m.name.clone(),
                    x_from_aft_m: m.from_datum.x_from_aft_m,
                    frame_number: m.from_datum.frame_number.clone(),
                    seen_fraction: round_mm(f as f32),
                    status: status.to_string(),
                    least_seen_part: short.filter(|_| status == "partly_seen").cloned(),
                }
            })
            .collect();
        members.extend(expected.iter().cloned());
        members.sort_by(|a, b| {
            let x = |m: &CloseUpMemberInfo| m.x_from_aft_m.unwrap_or(f64::INFINITY);
            x(a).total_cmp(&x(b))
        });
        let mut info = kind_info(kind, name, members);
        // Past a bulkhead not found the scan may stop short of the tank's end, and with rings the
        // count cannot be known there.
        if let Some(end) = &unseen_end {
            info.covers = NOT_KNOWN.to_string();
            info.note = Some(format!(
                "the {end} was not found: the scan may stop short of that end of the tank, and \
                 rings beyond what was seen are not counted"
            ));
        }
        info
    };
    let bulkheads = [HullSurface::AftBulkhead, HullSurface::ForeBulkhead].map(|h| {
        let found = report.members.iter().find(|m| m.id == h.key());
        let f = found.and_then(|m| m.seen_fraction).unwrap_or(0.0);
        CloseUpMemberInfo {
            member: found.map(|m| m.id.clone()),
            name: match found {
                Some(_) => h.class().name().to_lowercase(),
                None => format!("{} (not found)", h.class().name().to_lowercase()),
            },
            x_from_aft_m: found.and_then(|m| m.from_datum.x_from_aft_m),
            frame_number: found.and_then(|m| m.from_datum.frame_number.clone()),
            seen_fraction: f,
            status: status(f).to_string(),
            least_seen_part: None,
        }
    });
    CloseUpSurveyInfo {
        seen_share,
        not_seen_share,
        kinds: vec![
            of_rings("web_frame_ring", "Web frame rings", None),
            of_rings(
                "deck_transverse",
                "Deck transverses",
                Some(&[HullSurface::Deck]),
            ),
            of_rings(
                "bottom_transverse",
                "Bottom transverses",
                Some(&[HullSurface::Bottom, HullSurface::Hopper]),
            ),
            kind_info(
                "transverse_bulkhead",
                "Transverse bulkheads",
                bulkheads.to_vec(),
            ),
        ],
    }
}

fn kind_info(kind: &str, name: &str, members: Vec<CloseUpMemberInfo>) -> CloseUpKindInfo {
    let seen = members.iter().filter(|m| m.status == "seen").count();
    let of = members.len();
    // The Code asks for all of a kind, or for 30 % of them, at a survey.
    let covers = match seen {
        _ if of == 0 => NOT_KNOWN,
        s if s == of => "all",
        s if 10 * s >= 3 * of => "30 %",
        _ => "less than 30 %",
    };
    CloseUpKindInfo {
        kind: kind.to_string(),
        name: name.to_string(),
        members,
        seen,
        of,
        covers: covers.to_string(),
        note: (of == 0).then(|| "none of them was found".to_string()),
    }
}

/// What a kind's `covers` says where the scan cannot tell how many of the kind the tank has.
const NOT_KNOWN: &str = "not known";

/// The members table as CSV (every cell quoted, as the page's other CSVs): id, kind, name, the
/// datum position, frame, seen share (%), holes, deformations, confidence and its doubts.
pub fn csv(report: &Report) -> String {
    let cell = |v: &str| format!("\"{}\"", v.replace('"', "\"\""));
    let metres = |v: Option<f64>| v.map_or(String::new(), |v| format!("{:.3}", v + 0.0));
    let mut out = String::new();
    let mut line = |cells: Vec<String>| {
        out.push_str(&cells.iter().map(|c| cell(c)).collect::<Vec<_>>().join(","));
        out.push('\n');
    };
    line(
        [
            "id",
            "kind",
            "name",
            "x_from_aft_m",
            "y_from_inner_m",
            "z_from_bottom_m",
            "frame_number",
            "seen_percent",
            "holes",
            "deformations",
            "confidence",
            "doubts",
        ]
        .map(String::from)
        .to_vec(),
    );
    for m in &report.members {
        let d = &m.from_datum;
        line(vec![
            m.id.clone(),
            m.kind.clone(),
            m.name.clone(),
            metres(d.x_from_aft_m),
            metres(d.y_from_inner_m),
            metres(d.z_from_bottom_m),
            d.frame_number.clone().unwrap_or_default(),
            m.seen_fraction
                .map_or(String::new(), |f| format!("{:.1}", f * 100.0)),
            m.holes.to_string(),
            m.deformations.to_string(),
            format!("{:.2}", m.confidence.value),
            m.confidence.doubts.join("; "),
        ]);
    }
    out
}
