//! Inspection findings, after the segmentation (not in the paper, which stops at the structure):
//! how far each plate point deviates from its plate's undeformed shape, the deformations that
//! exceed the detection threshold graded against the permissible distortion, the regions of each
//! hull surface the drone did not see, and where drift has left a plate as two layers — each
//! located in the tank's own structure (which bay between webframes, which band between stringer
//! decks).
//!
//! The plate points are those the labels stage gave to the plate whose normals agree with it
//! (face plates and stiffener webs stand square to it): a dent deeper than `labels.distance_m`
//! (0.15 m) from the global plane is measured only as deep as its labelled points reach.
//! Deviations are signed + towards the tank's interior (hull plates), the bow (webframes) or up
//! (stringer decks). [`plate`] says what the reference surface removes and keeps.

mod grid;
mod lod;
mod plate;
pub mod ring;

use crate::class::Class;
use crate::config::FindingsConfig;
use crate::datum::Datum;
use crate::error::{Result, TanksegError};
use crate::geometry::Plane;
use crate::member::{Member, MemberIndex};
use crate::progress::{Stage, WorkCounter};
use crate::scatter::scatter_u32;
use crate::stages::labels::{Found, Labeller};
use crate::stages::preprocess::Preprocessed;
use crate::stages::Context;
use crate::tank::{HullSurface, TankCloud};
use glam::Vec3;
use plate::{Ends, HalfPlane, Open, PlatePoints};
use rayon::prelude::*;

/// Everything found, tank frame.
#[derive(Clone, Debug, Default)]
pub struct Findings {
    /// Per input point, in input order: the signed deviation from its plate's undeformed shape,
    /// m; NaN for points not on a plate.
    pub deviation: Vec<f32>,
    /// Beyond the limit first, then deepest first.
    pub deformations: Vec<Deformation>,
    /// One per hull surface found, in [`HullSurface::ALL`] order.
    pub coverage: Vec<Coverage>,
    pub double_surfaces: Vec<DoubleSurface>,
    /// What was seen of each webframe's ring ([`ring`]), by webframe.
    pub rings: Vec<(Member, ring::Ring)>,
    /// Each stringer deck's covered share of its outline and its holes, by deck.
    pub decks_seen: Vec<(Member, f32, Vec<Hole>)>,
    /// The middle of each plate's points, tank frame.
    pub centres: Vec<(Member, Vec3)>,
    /// A member is seen for the close-up survey from the first share of it seen, not seen below
    /// the second (`FindingsConfig::close_up_seen_share`).
    pub close_up_shares: (f32, f32),
}

#[derive(Clone, Debug)]
pub struct Deformation {
    pub member: Member,
    /// The deepest point, tank frame.
    pub centre: Vec3,
    pub depth_m: f32,
    pub area_m2: f32,
    /// Along the plate's two in-plane axes (x then y for horizontal plates, horizontal then up
    /// for the others).
    pub extent_m: [f32; 2],
    pub location: String,
    pub limit_m: f32,
    /// Beyond the limit at 95 %: |depth| − its uncertainty exceeds it.
    pub exceeds_limit: bool,
    /// Whether the measurement grades it: false where the limit lies within its depth ± the
    /// uncertainty (neither beyond nor within can be said at 95 %).
    pub verifiable: bool,
    /// The plate's detection threshold, m.
    pub threshold_m: f32,
    /// The 95 % level of detection at the deepest point, m: the deformation is reported because
    /// its cells' medians clear it (and the threshold).
    pub level_of_detection_m: f32,
    /// ± of `depth_m` at 95 %, m.
    pub depth_uncertainty_m: f32,
    /// It runs on to where no deformation is read: it may be deeper than measured.
    pub cut_off: bool,
}

/// A deformation graded against its limit at 95 %: the one rule, for the pipeline and for a
/// report regraded against other limits (the page's limits inputs).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Grade {
    /// Beyond the limit even less its ±.
    pub exceeds_limit: bool,
    /// Beyond, or within even with its ± (a cut-off one, which may be deeper than measured,
    /// only beyond): otherwise the limit lies within its ± and it "cannot be verified".
    pub verifiable: bool,
}

impl Grade {
    pub fn of(depth_m: f64, uncertainty_m: f64, cut_off: bool, limit_m: f64) -> Grade {
        let depth = depth_m.abs();
        let exceeds_limit = depth - uncertainty_m > limit_m;
        Grade {
            exceeds_limit,
            verifiable: exceeds_limit || (!cut_off && depth + uncertainty_m <= limit_m),
        }
    }

    /// The findings' order, (beyond the limit, depth) each: beyond first, then the deepest.
    pub fn order(a: (bool, f64), b: (bool, f64)) -> std::cmp::Ordering {
        b.0.cmp(&a.0).then(b.1.abs().total_cmp(&a.1.abs()))
    }
}

#[derive(Clone, Debug)]
pub struct Coverage {
    pub surface: HullSurface,
    pub covered_fraction: f32,
    /// Largest first.
    pub holes: Vec<Hole>,
}

#[derive(Clone, Debug)]
pub struct Hole {
    pub centre: Vec3,
    pub area_m2: f32,
    pub location: String,
}

#[derive(Clone, Debug)]
pub struct DoubleSurface {
    pub member: Member,
    pub centre: Vec3,
    pub separation_m: f32,
    pub area_m2: f32,
    pub location: String,
}

/// The findings of every plate `found`, from the labels stage's (class code, instance) of each
/// tank-cloud point, `in_tank_order`; `n_input` points were read.
pub fn run(
    ctx: &mut Context,
    tank: &TankCloud,
    pre: &Preprocessed,
    (n_input, in_tank_order): (usize, &[(u8, u16)]),
    labeller: &Labeller,
    found: Found,
) -> Result<Findings> {
    let config = ctx.cfg;
    let cfg = &config.findings;
    let members = members(&found);
    let datum = Datum::of(found.hull, ctx.side);
    let where_is = Locator::new(&found, &datum, labeller);

    let plates = plate_points(tank, in_tank_order, &members, cfg);
    let hull: Vec<(HullSurface, Plane)> = found.hull.found().map(|(h, s)| (h, s.plane)).collect();

    let counter = WorkCounter::new(ctx.progress_sink(), Stage::Findings, plates.len());
    // Each plate's findings, the centre of its points, and a webframe's ring.
    type Analysed = (plate::PlateFindings, Vec3, Option<ring::Ring>);
    let results: Vec<Option<Analysed>> = plates
        .par_iter()
        .map(|(member, p)| {
            let out = (!p.points.is_empty()).then(|| {
                let sum: Vec3 = p.points.iter().map(|&i| tank.points[i as usize]).sum();
                let centre = sum / p.points.len() as f32;
                // A ring's outline is mostly its opening: its coverage is read along its plating.
                let ring = (member.class == Class::Webframe)
                    .then(|| {
                        let points = (p.points.iter().chain(&p.facing_away))
                            .map(|&i| tank.points[i as usize]);
                        ring::of_webframe(&p.plane, points, &hull, cfg)
                    })
                    .flatten();
                (plate::analyse(p, &tank.points, cfg), centre, ring)
            });
            counter.add(1);
            out
        })
        .collect();
    if counter.cancelled() {
        return Err(TanksegError::Cancelled);
    }

    // Each plate's deviations at its points' input positions (plates share no point).
    let writes = (plates.par_iter().zip(&results))
        .filter_map(|((_, p), r)| Some((p, &r.as_ref()?.0)))
        .flat_map_iter(|(p, r)| {
            (p.points.iter().zip(&r.deviation))
                .map(|(&i, &dev)| (pre.used[i as usize], dev.to_bits()))
        });
    let deviation = scatter_u32(n_input, f32::NAN.to_bits(), writes);
    let mut findings = Findings {
        deviation: deviation.into_iter().map(f32::from_bits).collect(),
        close_up_shares: (cfg.close_up_seen_share, cfg.close_up_not_seen_share),
        ..Default::default()
    };
    // The plates whose level of detection is above their limit, each said once (with the member).
    let mut too_noisy: Vec<(Member, String)> = Vec::new();
    let mut cut_off: Vec<(Member, String)> = Vec::new();
    for ((member, _), r) in plates.iter().zip(results) {
        let Some((r, centre, ring)) = r else { continue };
        findings.centres.push((*member, centre));
        let limit_m = cfg.limits.of(member.class);
        findings.deformations.extend(r.regions.iter().map(|g| {
            let u = g.depth_uncertainty_m;
            let grade = Grade::of(g.depth_m as f64, u as f64, g.cut_off, limit_m as f64);
            if g.cut_off {
                let at = format!(
                    "{:+.0} mm at {}",
                    g.depth_m * 1000.0,
                    where_is.words(*member, g.centre)
                );
                cut_off.push((*member, at));
            }
            Deformation {
                member: *member,
                centre: g.centre,
                depth_m: g.depth_m,
                area_m2: g.area_m2,
                extent_m: g.extent_m,
                location: where_is.words(*member, g.centre),
                limit_m,
                exceeds_limit: grade.exceeds_limit,
                verifiable: grade.verifiable,
                cut_off: g.cut_off,
                threshold_m: r.threshold_m,
                level_of_detection_m: g.level_of_detection_m,
                depth_uncertainty_m: u,
            }
        }));
        if r.level_of_detection_m > limit_m {
            let said = format!(
                "{} {:.0} mm (limit {:.0} mm)",
                where_is.name(*member),
                r.level_of_detection_m * 1000.0,
                limit_m * 1000.0
            );
            too_noisy.push((*member, said));
        }
        findings
            .double_surfaces
            .extend(r.double_layers.iter().map(|l| DoubleSurface {
                member: *member,
                centre: l.centre,
                separation_m: l.separation_m,
                area_m2: l.area_m2,
                location: where_is.words(*member, l.centre),
            }));
        let mut holes: Vec<Hole> = r
            .holes
            .iter()
            .map(|h| Hole {
                centre: h.centre,
                area_m2: h.area_m2,
                location: where_is.words(*member, h.centre),
            })
            .collect();
        holes.sort_by(|a, b| b.area_m2.total_cmp(&a.area_m2));
        match (member.class.hull_surface(), member.class) {
            (Some(surface), _) => findings.coverage.push(Coverage {
                surface,
                covered_fraction: r.covered_fraction,
                holes,
            }),
            (None, Class::StringerDeck) => {
                findings
                    .decks_seen
                    .push((*member, r.covered_fraction, holes))
            }
            _ => {
                if let Some(mut ring) = ring {
                    for g in &mut ring.gaps {
                        g.location = format!(
                            "{}, along the {}",
                            where_is.words(*member, g.centre),
                            g.along.class().name().to_lowercase()
                        );
                    }
                    findings.rings.push((*member, ring));
                }
            }
        }
    }
    for &(copy, of) in &pre.copies {
        findings.deviation[copy as usize] = findings.deviation[of as usize];
    }
    findings.deformations.sort_by(|a, b| {
        Grade::order(
            (a.exceeds_limit, a.depth_m as f64),
            (b.exceeds_limit, b.depth_m as f64),
        )
    });
    warn(ctx, &members, &findings, &cut_off, &too_noisy, &where_is);
    Ok(findings)
}

/// The points of each plate, in one pass (the plate of a point by its label code and instance):
/// those facing the plate's way and those facing another, with where the plate ends.
fn plate_points(
    tank: &TankCloud,
    in_tank_order: &[(u8, u16)],
    members: &[(Member, Plane)],
    cfg: &FindingsConfig,
) -> Vec<(Member, PlatePoints)> {
    let min_cos = cfg.normal_angle_deg.to_radians().cos();
    let slots = MemberIndex::new(members.iter().enumerate().map(|(s, (m, _))| (*m, s)));
    // Per chunk and plate: the points facing the plate's way, and those facing another.
    type Split = Vec<(Vec<u32>, Vec<u32>)>;
    let chunks: Vec<Split> = (0..tank.len())
        .into_par_iter()
        .chunks(1 << 16)
        .map(|chunk| {
            let mut out = vec![(Vec::new(), Vec::new()); members.len()];
            for i in chunk {
                let (label, instance) = in_tank_order[i];
                if let Some(&s) = slots.get(label, instance) {
                    if tank.normals[i].dot(members[s].1.normal).abs() >= min_cos {
                        out[s].0.push(i as u32);
                    } else {
                        out[s].1.push(i as u32);
                    }
                }
            }
            out
        })
        .collect();
    let plates: Vec<(Member, PlatePoints)> = members
        .par_iter()
        .enumerate()
        .map(|(s, &(member, plane))| {
            let (u, v) = crate::outline::in_plane_axes(plane.normal);
            let points = chunks.iter().flat_map(|c| c[s].0.iter().copied()).collect();
            let facing_away = chunks.iter().flat_map(|c| c[s].1.iter().copied()).collect();
            // A hull plate ends where its neighbours' planes cut it (the hopper cuts the bottom
            // and the outer side shell; bulkheads, deck and bottom the walls).
            let outline = if member.class.hull_surface().is_some() {
                members
                    .iter()
                    .filter(|(m, _)| *m != member && m.class.hull_surface().is_some())
                    .filter_map(|(_, other)| HalfPlane::of(other, &plane, u, v))
                    .collect()
            } else {
                Vec::new()
            };
            (
                member,
                PlatePoints {
                    plane,
                    u,
                    v,
                    points,
                    facing_away,
                    outline,
                    ends: if member.class == Class::StringerDeck {
                        Ends {
                            margin_m: cfg.stringer_deck_wall_margin_m,
                            open: Some(Open {
                                area_m2: cfg.stringer_deck_open_area_m2,
                                min_width_m: cfg.stringer_deck_min_width_m,
                            }),
                        }
                    } else {
                        Ends {
                            margin_m: cfg.edge_margin_m,
                            open: None,
                        }
                    },
                },
            )
        })
        .collect();
    plates
}

/// The findings' warnings: deformations cut off, plates too noisy for their limit, and one per
/// plate scanned as two layers (drift doubles whole plates, in many pieces).
fn warn(
    ctx: &mut Context,
    members: &[(Member, Plane)],
    findings: &Findings,
    cut_off: &[(Member, String)],
    too_noisy: &[(Member, String)],
    where_is: &Locator,
) {
    let cfg = &ctx.cfg.findings;
    let ids = |said: &[(Member, String)]| {
        let mut ids: Vec<String> = said.iter().map(|(m, _)| m.id()).collect();
        ids.dedup();
        ids
    };
    let words = |said: &[(Member, String)]| -> Vec<String> {
        said.iter().map(|(_, w)| w.clone()).collect()
    };
    if !cut_off.is_empty() {
        ctx.warn_about(
            ids(cut_off),
            format!(
            "deformations that run on to where no deformation is read (next to another structure \
             standing on the plate, within {:.1} m of a stringer deck's wall), so they may be \
             deeper and larger than measured, and 'within the limit' cannot be said: {}",
            cfg.stringer_deck_wall_margin_m,
            words(cut_off).join("; ")
        ),
        );
    }
    if !too_noisy.is_empty() {
        ctx.warn_about(
            ids(too_noisy),
            format!(
            "level of detection (95 %) above the permissible distortion: that these plates are \
             within their limits cannot be verified here, and deformations shallower than their \
             level are not seen: {}",
            words(too_noisy).join(", ")
        ),
        );
    }
    for (member, _) in members {
        let on: Vec<&DoubleSurface> = findings
            .double_surfaces
            .iter()
            .filter(|d| d.member == *member)
            .collect();
        let Some(largest) = on.iter().max_by(|a, b| a.area_m2.total_cmp(&b.area_m2)) else {
            continue;
        };
        let area: f32 = on.iter().map(|d| d.area_m2).sum();
        ctx.warn_about(
            [member.id()],
            format!(
                "scan quality: the {} is scanned as two layers {:.0} mm apart over {:.1} m² in {} \
             region(s), the largest at {}: registration drift (a failed loop closure?); no \
             deformations are reported there",
                where_is.name(*member),
                largest.separation_m * 1000.0,
                area,
                on.len(),
                largest.location
            ),
        );
    }
}

/// Every plate found, with its plane signed as the deviations are.
pub(crate) fn members(found: &Found) -> Vec<(Member, Plane)> {
    let oriented = |p: &Plane, towards: Vec3| {
        if p.normal.dot(towards) >= 0.0 {
            *p
        } else {
            Plane {
                normal: -p.normal,
                d: -p.d,
            }
        }
    };
    let hull = found
        .hull
        .found()
        .map(|(h, s)| (Member::hull(h.class()), s.plane));
    let webframes = found.webframes.iter().enumerate().map(|(k, w)| {
        let m = Member::numbered(Class::Webframe, k);
        (m, oriented(&w.surface.plane, Vec3::X))
    });
    let decks = found.decks.iter().enumerate().map(|(k, d)| {
        let m = Member::numbered(Class::StringerDeck, k);
        (m, oriented(&d.surface.plane, Vec3::Z))
    });
    hull.chain(webframes).chain(decks).collect()
}

/// Metres to the centimetre, as a location says them ("0.00", never "-0.00").
fn cm(v: f32) -> String {
    format!("{:.2}", (v * 100.0).round() / 100.0 + 0.0)
}

/// Says where a point is in the tank's structure, as a surveyor does: the bay between webframes,
/// the stiffeners either side ("between L12 and L13"), the band between stringer decks and the
/// height above the one below, the distance from the inner side.
struct Locator<'a> {
    webframe_x: Vec<f32>,
    deck_z: Vec<f32>,
    datum: &'a Datum,
    stiffeners: Option<&'a Labeller>,
}

impl<'a> Locator<'a> {
    fn new(found: &Found, datum: &'a Datum, labeller: &'a Labeller) -> Locator<'a> {
        Locator {
            webframe_x: found.webframes.iter().map(|w| w.x).collect(),
            deck_z: found.decks.iter().map(|d| d.z).collect(),
            datum,
            stiffeners: Some(labeller),
        }
    }

    /// "inner side", "webframe 2".
    fn name(&self, member: Member) -> String {
        match member.class {
            Class::Webframe => format!("webframe {}", member.instance),
            Class::StringerDeck => format!("stringer deck {}", member.instance),
            c => c.name().to_lowercase(),
        }
    }

    /// "inner side, bay between webframes 1 and 2, between L12 and L13, between stringer decks 2
    /// and 3, 0.40 m above stringer deck 3".
    fn words(&self, member: Member, p: Vec3) -> String {
        let mut words = vec![self.name(member)];
        let across_tank = matches!(
            member.class,
            Class::Webframe | Class::ForeBulkhead | Class::AftBulkhead
        );
        let horizontal = matches!(
            member.class,
            Class::Bottom | Class::Deck | Class::StringerDeck
        );
        if !across_tank {
            words.push(self.bay(p.x));
        }
        let stiffeners = (self.stiffeners)
            .filter(|_| member.class.hull_surface().is_some())
            .and_then(|l| l.among_stiffeners(member.class, p));
        if let Some((among, longitudinal)) = stiffeners {
            words.push(among.words(longitudinal));
        }
        if !horizontal {
            words.extend(self.band(p.z));
        }
        // Across the tank, where no stiffener says it already.
        let sides = matches!(member.class, Class::InnerSide | Class::OuterSideShell);
        if !sides && (horizontal || stiffeners.is_none()) {
            words.push(self.across(p));
        }
        words.join(", ")
    }

    fn bay(&self, x: f32) -> String {
        let w = &self.webframe_x;
        match w.iter().position(|&wx| wx > x) {
            _ if w.is_empty() => match Datum::along(&self.datum.aft, 0, Vec3::new(x, 0.0, 0.0)) {
                Some(d) => format!("{} m from the aft bulkhead", cm(d)),
                None => format!("x {x:+.2} m"),
            },
            Some(0) => "aft of webframe 1".into(),
            None => format!("fore of webframe {}", w.len()),
            Some(k) => format!("bay between webframes {k} and {}", k + 1),
        }
    }

    /// The band between stringer decks (numbered top first), and the height above the deck below
    /// or the bottom.
    fn band(&self, z: f32) -> Vec<String> {
        let d = &self.deck_z;
        let mut words = Vec::new();
        let below = d.iter().position(|&dz| dz < z);
        match below {
            None if !d.is_empty() => words.push(format!("below stringer deck {}", d.len())),
            Some(k) if k > 0 => words.push(format!("between stringer decks {k} and {}", k + 1)),
            _ => {}
        }
        let bottom = Datum::along(&self.datum.bottom, 2, Vec3::new(0.0, 0.0, z));
        match (below, bottom) {
            (Some(k), _) => words.push(format!("{} m above stringer deck {}", cm(z - d[k]), k + 1)),
            (None, Some(h)) => words.push(format!("{} m above the bottom", cm(h))),
            (None, None) => words.push(format!("z {z:.2} m")),
        }
        words
    }

    fn across(&self, p: Vec3) -> String {
        match Datum::along(&self.datum.inner, 1, p) {
            Some(v) => format!("{} m from the inner side", cm(v * self.datum.outward)),
            None => format!("y {:+.2} m", p.y),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Beyond at 95 %, within at 95 %, and neither (the limit inside the ±); cut off, a
    /// deformation may be deeper: never "within", still "beyond".
    #[test]
    fn a_grade_holds_at_95_percent() {
        let g = |depth, u, cut_off| Grade::of(depth, u, cut_off, 0.008);
        let grade = |exceeds_limit, verifiable| Grade {
            exceeds_limit,
            verifiable,
        };
        assert_eq!(g(-0.02, 0.005, false), grade(true, true));
        assert_eq!(g(0.004, 0.003, false), grade(false, true));
        assert_eq!(g(0.007, 0.003, false), grade(false, false));
        assert_eq!(g(0.004, 0.003, true), grade(false, false));
        assert_eq!(g(0.02, 0.005, true), grade(true, true));
        let mut v = [(false, -0.05), (true, 0.01), (true, -0.03), (false, 0.06)];
        v.sort_by(|&a, &b| Grade::order(a, b));
        assert_eq!(
            v,
            [(true, -0.03), (true, 0.01), (false, 0.06), (false, -0.05)]
        );
    }

    #[test]
    fn locations_name_the_bay_the_band_and_the_heights() {
        let flat = |normal: Vec3, d: f32| Some(Plane { normal, d });
        // Bottom at z 0, inner side at y 2 (a starboard tank: outward is −y), aft bulkhead at x −10.
        let datum = Datum {
            aft: flat(Vec3::X, 10.0),
            inner: flat(-Vec3::Y, 2.0),
            bottom: flat(Vec3::Z, 0.0),
            outward: -1.0,
        };
        let at = Locator {
            webframe_x: vec![-5.0, 0.0, 5.0],
            deck_z: vec![15.0, 10.0],
            datum: &datum,
            stiffeners: None,
        };
        let m = |class, instance| Member { class, instance };
        let p = Vec3::new(2.0, -9.0, 12.0);
        assert_eq!(
            at.words(m(Class::InnerSide, 0), p),
            "inner side, bay between webframes 2 and 3, between stringer decks 1 and 2, 2.00 m \
             above stringer deck 2"
        );
        assert_eq!(
            at.words(m(Class::Webframe, 2), Vec3::new(0.0, 1.0, 16.0)),
            "webframe 2, 1.00 m above stringer deck 1, 1.00 m from the inner side"
        );
        assert_eq!(
            at.words(m(Class::Bottom, 0), Vec3::new(7.0, -1.5, 0.0)),
            "bottom, fore of webframe 3, 3.50 m from the inner side"
        );
        assert_eq!(
            at.words(m(Class::AftBulkhead, 0), Vec3::new(-10.0, 0.0, 2.0)),
            "aft bulkhead, below stringer deck 2, 2.00 m above the bottom, 2.00 m from the inner \
             side"
        );
        let none = Datum {
            aft: None,
            inner: None,
            bottom: None,
            outward: 1.0,
        };
        let bare = Locator {
            webframe_x: Vec::new(),
            deck_z: Vec::new(),
            datum: &none,
            stiffeners: None,
        };
        assert_eq!(
            bare.words(m(Class::Deck, 0), Vec3::new(1.0, 2.0, 20.0)),
            "deck, x +1.00 m, y +2.00 m"
        );
        assert_eq!(
            bare.words(m(Class::OuterSideShell, 0), Vec3::new(1.0, 2.0, 3.0)),
            "outer side shell, x +1.00 m, z 3.00 m"
        );
    }

    #[test]
    fn stiffeners_either_side_are_said_as_drawings_name_them() {
        use crate::stiffeners::AmongStiffeners::*;
        use crate::tank::HullSurface;
        assert_eq!(Between(12, 13).words(true), "between L12 and L13");
        assert_eq!(Between(3, 4).words(false), "between stiffeners 3 and 4");
        assert_eq!(At(7).words(true), "at L7");
        assert_eq!(
            BeforeFirst(HullSurface::InnerSide, 1).words(true),
            "between the inner side and L1"
        );
        assert_eq!(Beyond(24).words(false), "beyond stiffener 24");
        assert_eq!(BeforeFirst(HullSurface::Bottom, 1).words(true), "below L1");
    }
}
