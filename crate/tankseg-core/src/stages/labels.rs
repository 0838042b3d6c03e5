//! Per-point labels from the fitted structures (contract codes), after the paper's six stages (it
//! labels the detected inliers; here every point gets the structure it lies on). The paper's 0.8 m hull band is for
//! detection only: here each point goes to the plate it lies on — within `labels.distance_m` of the
//! plane and inside the plate's footprint — so a webframe keeps its points next to the hull and the
//! labels match what a person would paint.

use crate::class::Class;
use crate::config::StiffenerWebConfig;
use crate::datum::Datum;
use crate::error::{Result, TanksegError};
use crate::footprint::Footprint;
use crate::geometry::Plane;
use crate::member::Member;
use crate::progress::{Stage, WorkCounter};
use crate::stages::preprocess::Preprocessed;
use crate::stages::Context;
use crate::stiffener_webs::{Level, Mergeable, StiffenerWebs, WebSamples};
use crate::stiffeners::{self, AmongStiffeners, PlateStiffeners, Stiffener};
use crate::tank::{Hull, StringerDeck, Surface, TankCloud, Webframe};
use glam::{Vec3, Vec4};
use rayon::prelude::*;

#[derive(Default)]
pub struct Labels {
    /// Per input point, in input order: [`Class`] codes.
    pub label: Vec<u8>,
    /// 1-based webframe or stringer index; a stiffener's 1000 × its plate's code + its number
    /// ([`Stiffener::instance`]); 0 elsewhere.
    pub instance: Vec<u16>,
}

struct Structure {
    class: Class,
    instance: u16,
    plane: Plane,
    footprint: Footprint,
    is_hull: bool,
    /// For a hull plate: points within this distance of its plane are its own (with a loosely
    /// agreeing normal); farther out they need a closely agreeing one.
    band_m: f32,
    /// For a hull plate: where its stiffeners' webs stand on it (empty until traced).
    webs: Option<StiffenerWebs>,
    /// For a hull plate: its stiffeners as members, to number their points (none until found).
    stiffeners: Option<PlateStiffeners>,
}

/// The structures found, as the labels stage takes them.
#[derive(Clone, Copy)]
pub struct Found<'a> {
    pub hull: &'a Hull,
    pub webframes: &'a [Webframe],
    pub decks: &'a [StringerDeck],
}

/// Labels for `n_input` points: tank-cloud point i is input point `pre.used[i]`; each of
/// `pre.copies` is labelled as the point it repeats; all other input points are noise. With them,
/// the tank cloud's own (class code, instance) in its order, as the findings read them.
pub fn run(
    ctx: &mut Context,
    tank: &TankCloud,
    pre: &Preprocessed,
    n_input: usize,
    labeller: &Labeller,
) -> Result<(Labels, Vec<(u8, u16)>)> {
    let counter = WorkCounter::new(ctx.progress_sink(), Stage::Labels, tank.len());
    let per_point: Vec<(u8, u16)> = tank
        .points
        .par_iter()
        .zip(&tank.normals)
        .enumerate()
        .map(|(i, (&p, &n))| {
            if i % 65536 == 0 && !counter.add(65536) {
                return (Class::Noise.code(), 0);
            }
            labeller.label(p, n)
        })
        .collect();
    if counter.cancelled() {
        return Err(TanksegError::Cancelled);
    }
    let mut label = vec![Class::Noise.code(); n_input];
    let mut instance = vec![0u16; n_input];
    for (&u, &(l, k)) in pre.used.iter().zip(&per_point) {
        label[u as usize] = l;
        instance[u as usize] = k;
    }
    for &(copy, of) in &pre.copies {
        label[copy as usize] = label[of as usize];
        instance[copy as usize] = instance[of as usize];
    }
    Ok((Labels { label, instance }, per_point))
}

/// The structures found, ready to label any point from its position and normal (tank frame):
/// built once from the segmented points, then asked point by point.
pub struct Labeller {
    structures: Vec<Structure>,
    /// The structures' planes four at a time, to find with a few products those near a point.
    planes: Vec<PlaneBlock>,
    /// Farthest from its plane a point can be to be labelled by a structure, m.
    reach_m: f32,
    /// Every hull plate's stiffeners, plate by plate ([`HullSurface::ALL`] order), by number.
    pub stiffeners: Vec<Stiffener>,
    distance_m: f32,
    stiffener_depth_m: f32,
    face_plate_reach_m: f32,
    face_plate_edge_probe_m: f32,
    flange_min_height_bands: f32,
    cos_hull: f32,
    cos_off_band: f32,
    cos_web_tilt: f32,
}

impl Labeller {
    /// Grows each member's footprint over the points of `tank` on its plane.
    pub fn new(ctx: &Context, tank: &TankCloud, found: Found) -> Labeller {
        let lc = &ctx.cfg.labels;
        let mut members: Vec<(Member, &Surface)> = found
            .hull
            .found()
            .map(|(h, s)| (Member::hull(h.class()), s))
            .collect();
        members.extend(
            found
                .webframes
                .iter()
                .enumerate()
                .map(|(k, w)| (Member::numbered(Class::Webframe, k), &w.surface)),
        );
        members.extend(
            found
                .decks
                .iter()
                .enumerate()
                .map(|(k, d)| (Member::numbered(Class::StringerDeck, k), &d.surface)),
        );

        // Support of each footprint: the cells of every point on its plane whose normal agrees,
        // in one pass. Points next to each other in the cloud's (grid) order mostly share a cell,
        // and a footprint takes its cells as a set: a cell is listed again only after another.
        let to_cell: Vec<_> = members
            .iter()
            .map(|m| Footprint::cells(&m.1.plane, lc.footprint_cell_m))
            .collect();
        let planes = PlaneBlock::of(&members.iter().map(|m| m.1.plane).collect::<Vec<_>>());
        let chunks: Vec<Vec<Vec<(i32, i32)>>> = tank
            .points
            .par_chunks(1 << 16)
            .zip(tank.normals.par_chunks(1 << 16))
            .map(|(pc, nc)| {
                let mut support = vec![Vec::new(); members.len()];
                for (p, n) in pc.iter().zip(nc) {
                    for k in PlaneBlock::near(&planes, *p, lc.distance_m) {
                        if n.dot(members[k].1.plane.normal).abs() > lc.support_min_abs_cos {
                            let c = to_cell[k](*p);
                            if support[k].last() != Some(&c) {
                                support[k].push(c);
                            }
                        }
                    }
                }
                support
            })
            .collect();
        let structures: Vec<Structure> = members
            .par_iter()
            .enumerate()
            .map(|(k, &(member, s))| {
                let Member { class, instance } = member;
                let is_hull = class.hull_surface().is_some();
                let mut seeds: Vec<(i32, i32)> = s
                    .inliers
                    .iter()
                    .map(|&i| to_cell[k](tank.points[i as usize]))
                    .collect();
                seeds.dedup();
                let support = chunks.iter().map(|c| c[k].as_slice());
                let footprint =
                    Footprint::grow_cells(&s.plane, lc.footprint_cell_m, &seeds, support);
                let band_m = if is_hull {
                    (lc.hull_band_sigmas * residual_sigma(tank, s)).max(lc.hull_band_min_m)
                } else {
                    lc.distance_m // unused: members take any point on their plane
                };
                Structure {
                    class,
                    instance,
                    plane: s.plane,
                    footprint,
                    is_hull,
                    band_m,
                    webs: None,
                    stiffeners: None,
                }
            })
            .collect();
        let planes = PlaneBlock::of(&structures.iter().map(|s| s.plane).collect::<Vec<_>>());
        let mut labeller = Labeller {
            structures,
            planes,
            reach_m: lc
                .distance_m
                .max(lc.face_plate_reach_m)
                .max(lc.stiffener_depth_m),
            stiffeners: Vec::new(),
            distance_m: lc.distance_m,
            stiffener_depth_m: lc.stiffener_depth_m,
            face_plate_reach_m: lc.face_plate_reach_m,
            face_plate_edge_probe_m: lc.face_plate_edge_probe_m,
            flange_min_height_bands: lc.flange_min_height_bands,
            cos_hull: lc.hull_normal_angle_deg.to_radians().cos(),
            cos_off_band: lc.hull_off_band_normal_angle_deg.to_radians().cos(),
            cos_web_tilt: lc.stiffener_web_min_tilt_deg.to_radians().cos(),
        };
        labeller.trace_stiffener_webs(tank, &lc.stiffener_webs);
        labeller.number_stiffeners(&Datum::of(found.hull, ctx.side), &lc.stiffener_webs);
        labeller
    }

    /// Each hull plate's stiffeners from its traced webs, numbered from the datum.
    fn number_stiffeners(&mut self, datum: &Datum, cfg: &StiffenerWebConfig) {
        let hull: Vec<(Class, Plane)> = (self.structures.iter())
            .filter(|s| s.is_hull)
            .map(|s| (s.class, s.plane))
            .collect();
        let members = |class: Class| -> Vec<Plane> {
            (self.structures.iter())
                .filter(|s| s.class == class)
                .map(|s| s.plane)
                .collect()
        };
        let (decks, webframes) = (members(Class::StringerDeck), members(Class::Webframe));
        for s in &mut self.structures {
            let (Some(plate), Some(webs)) = (s.class.hull_surface(), &s.webs) else {
                continue;
            };
            let others: Vec<Plane> = (hull.iter())
                .filter(|o| o.0 != s.class)
                .map(|o| o.1)
                .collect();
            let around = stiffeners::Around {
                hull: &others,
                decks: &decks,
                webframes: &webframes,
            };
            let (found, index) = stiffeners::of_plate(plate, &s.plane, webs, datum, &around, cfg);
            self.stiffeners.extend(found);
            s.stiffeners = Some(index);
        }
    }

    /// The instance of the stiffener a stiffener point at `p` belongs to, among those of the hull
    /// plates in `plates` (a bit per structure index): the nearest within reach; 0 for none.
    fn stiffener_instance(&self, p: Vec3, plates: u8) -> u16 {
        self.among(plates)
            .filter_map(|s| s.stiffeners.as_ref()?.nearest(p))
            .min_by(|a, b| a.0.total_cmp(&b.0))
            .map_or(0, |(_, instance)| instance)
    }

    /// Traces each hull plate's stiffener webs from the points above the plate's band that this
    /// labeller calls stiffener or the plate itself, with normals leaning off the plate's (a
    /// shallow web's normals, blended with its plate and flange, lean too little to call it
    /// stiffener, but point across it); and the plate's own level from its points with normals
    /// along its own, in two passes: a mean by cell, then a mean of the points within the band
    /// above it, which leaves out a shallow stiffener's flange (a dent lifts the first level with
    /// it, so its points stay in).
    fn trace_stiffener_webs(&mut self, tank: &TankCloud, cfg: &StiffenerWebConfig) {
        // With the webs' samples, each plate's own points (on its plane, normals along its own),
        // which the second pass then reads alone.
        let reach_m = self.stiffener_depth_m.max(self.distance_m);
        let visit = |part: &mut (WebSamples, Vec<u32>), s: &Structure, i: usize, d: f32| {
            let (p, n) = (tank.points[i], tank.normals[i]);
            if !s.footprint.contains(p) {
                return;
            }
            let cos = n.dot(s.plane.normal).abs();
            if cos >= self.cos_off_band && d.abs() <= self.distance_m {
                part.1.push(i as u32);
            }
            if d.abs() > self.stiffener_depth_m {
                return;
            }
            // Above the band, not on another member: a web, once its normal leans.
            if cos < self.cos_web_tilt && d > s.band_m {
                let l = self.label(p, n).0;
                if l == Class::Stiffener.code() || l == s.class.code() {
                    part.0.add(&s.plane, p, n, d);
                }
            }
        };
        let samples = self.per_hull_plate(tank, reach_m, visit);
        let traced: Vec<(usize, StiffenerWebs, Level)> = samples
            .into_par_iter()
            .map(|((part, own), k)| {
                let s = &self.structures[k];
                let own = || {
                    own.iter().map(|&i| {
                        let p = tank.points[i as usize];
                        (p, s.plane.signed_distance(p))
                    })
                };
                let first = Level::of(&s.plane, own(), cfg);
                let webs = part.finish(&s.plane, cfg, s.band_m, first);
                let at_level = |&(p, d): &(Vec3, f32)| d <= webs.level(p) + s.band_m;
                let level = Level::of(&s.plane, own().filter(at_level), cfg);
                (k, webs, level)
            })
            .collect();
        for (k, mut webs, level) in traced {
            webs.set_level(level);
            self.structures[k].webs = Some(webs);
        }
    }

    /// One parallel pass over `tank`: `visit(part, plate, i, d)` for every point i and hull plate
    /// within `reach_m` of each other, `d` the point's signed distance from it; the parts merged,
    /// with each plate's index.
    fn per_hull_plate<T: Mergeable>(
        &self,
        tank: &TankCloud,
        reach_m: f32,
        visit: impl Fn(&mut T, &Structure, usize, f32) + Sync,
    ) -> Vec<(T, usize)> {
        let hull: Vec<usize> = (0..self.structures.len())
            .filter(|&k| self.structures[k].is_hull)
            .collect();
        let planes: Vec<Plane> = hull.iter().map(|&k| self.structures[k].plane).collect();
        let planes = PlaneBlock::of(&planes);
        const CHUNK: usize = 1 << 16;
        let parts = (0..tank.len().div_ceil(CHUNK))
            .into_par_iter()
            .map(|c| {
                let mut parts = vec![T::default(); hull.len()];
                for i in c * CHUNK..((c + 1) * CHUNK).min(tank.len()) {
                    let p = tank.points[i];
                    for h in PlaneBlock::near(&planes, p, reach_m) {
                        let s = &self.structures[hull[h]];
                        visit(&mut parts[h], s, i, s.plane.signed_distance(p));
                    }
                }
                parts
            })
            .reduce(
                || vec![T::default(); hull.len()],
                |a, b| a.into_iter().zip(b).map(|(a, b)| a.merge(b)).collect(),
            );
        parts.into_iter().zip(hull).collect()
    }

    /// Whether a point at `p` with normal `n`, standing square to stringer deck `s`, is on its free
    /// edge, as the deck's face plate is: across the point, on one side, the deck ends. A bracket
    /// under the deck, or a webframe crossing it, has the deck on both sides. (Not asked of a
    /// webframe: near the corners of its opening, the footprint's coarse cells fill the opening
    /// as far as a probe reaches, and its face plates are told by distance alone.)
    fn on_free_edge(&self, s: &Structure, p: Vec3, n: Vec3) -> bool {
        if s.class != Class::StringerDeck {
            return true;
        }
        let across = (n - s.plane.normal * n.dot(s.plane.normal)).normalize_or_zero();
        let probe = across * self.face_plate_edge_probe_m;
        !s.footprint.contains(p + probe) || !s.footprint.contains(p - probe)
    }

    /// In-plane distance from `p` to the nearest stiffener web traced on the hull plates in
    /// `plates` (a bit per structure index).
    fn nearest_web_m(&self, p: Vec3, plates: u8) -> f32 {
        self.among(plates)
            .filter_map(|s| s.webs.as_ref()?.distance(p))
            .fold(f32::INFINITY, f32::min)
    }

    /// Where `p` (on hull plate `plate`) stands among that plate's stiffeners, and whether they
    /// are longitudinals; `None` where it has none.
    pub fn among_stiffeners(&self, plate: Class, p: Vec3) -> Option<(AmongStiffeners, bool)> {
        (self.structures.iter())
            .find(|s| s.class == plate)?
            .stiffeners
            .as_ref()?
            .among(p)
    }

    /// The structures in `plates` (a bit per structure index).
    fn among(&self, plates: u8) -> impl Iterator<Item = &Structure> {
        (self.structures.iter().take(u8::BITS as usize).enumerate())
            .filter(move |(k, _)| plates & (1 << k) != 0)
            .map(|(_, s)| s)
    }

    /// The indices of the structures whose planes lie within reach of `p`, in order: no other
    /// can label it.
    fn near(&self, p: Vec3) -> impl Iterator<Item = usize> + '_ {
        PlaneBlock::near(&self.planes, p, self.reach_m)
    }

    /// The class code and instance of a point at `p` with unit normal `n` (tank frame).
    pub fn label(&self, p: Vec3, n: Vec3) -> (u8, u16) {
        let mut best: Option<(f32, &Structure)> = None;
        let mut near_hull = false;
        // The hull plates this point stands in front of (a bit per index: the hull comes first).
        let mut in_front_of = 0u8;
        // The nearest member plate this point stands square to: its face plate, unless the
        // point is a stiffener on a hull plate passing through the member.
        let mut square_to: Option<(f32, &Structure)> = None;
        for k in self.near(p) {
            let s = &self.structures[k];
            let d = s.plane.signed_distance(p);
            let ad = d.abs();
            if s.is_hull && d > 0.0 && d <= self.stiffener_depth_m && s.footprint.contains(p) {
                near_hull = true;
                in_front_of |= 1 << k;
            }
            let cos = n.dot(s.plane.normal).abs();
            if !s.is_hull && cos < self.cos_hull {
                if ad <= self.face_plate_reach_m
                    && square_to.is_none_or(|(sd, _)| ad < sd)
                    && s.footprint.contains(p)
                    && self.on_free_edge(s, p, n)
                {
                    square_to = Some((ad, s));
                }
                continue;
            }
            if ad > self.distance_m || best.is_some_and(|(bd, _)| bd <= ad) {
                continue;
            }
            if s.is_hull && (cos < self.cos_hull || (ad > s.band_m && cos < self.cos_off_band)) {
                continue;
            }
            if s.footprint.contains(p) {
                best = Some((ad, s));
            }
        }
        match (best, square_to) {
            // Nearer a stiffener's web than the plate it was given: the web's root in front of a
            // hull plate (measured from the plate's own level there, which a dent lifts), or where
            // the stiffener passes through a webframe or stringer deck.
            (Some((bd, s)), _)
                if near_hull && {
                    let from_plate = match (&s.webs, s.is_hull) {
                        (Some(w), true) => bd.min(s.plane.signed_distance(p) - w.level(p)),
                        (None, true) => 0.0,
                        (_, false) => bd,
                    };
                    from_plate > 0.0 && self.nearest_web_m(p, in_front_of) < from_plate
                } =>
            {
                (
                    Class::Stiffener.code(),
                    self.stiffener_instance(p, in_front_of),
                )
            }
            // Standing proud of the plate's own level there, in front of it: a flange.
            (Some((_, s)), _)
                if near_hull
                    && s.webs.as_ref().is_some_and(|w| {
                        s.plane.signed_distance(p) - w.level(p)
                            > self.flange_min_height_bands * s.band_m
                    }) =>
            {
                (
                    Class::Stiffener.code(),
                    self.stiffener_instance(p, in_front_of),
                )
            }
            (Some((bd, _)), Some((sd, f))) if !near_hull && sd < bd => (f.class.code(), f.instance),
            (Some((_, s)), _) => (s.class.code(), s.instance),
            (None, _) if near_hull => (
                Class::Stiffener.code(),
                self.stiffener_instance(p, in_front_of),
            ),
            (None, Some((_, f))) => (f.class.code(), f.instance),
            (None, None) => (Class::Other.code(), 0),
        }
    }
}

/// Four structures' planes, lane by lane (NaN lanes past the last: near no point).
struct PlaneBlock {
    x: Vec4,
    y: Vec4,
    z: Vec4,
    d: Vec4,
}

impl PlaneBlock {
    fn of(planes: &[Plane]) -> Vec<PlaneBlock> {
        planes
            .chunks(4)
            .map(|four| {
                let lane = |f: fn(&Plane) -> f32| {
                    let mut v = [f32::NAN; 4];
                    for (v, plane) in v.iter_mut().zip(four) {
                        *v = f(plane);
                    }
                    Vec4::from_array(v)
                };
                PlaneBlock {
                    x: lane(|p| p.normal.x),
                    y: lane(|p| p.normal.y),
                    z: lane(|p| p.normal.z),
                    d: lane(|p| p.d),
                }
            })
            .collect()
    }

    /// The indices of the planes in `blocks` within `reach_m` of `p`, in order.
    fn near(blocks: &[PlaneBlock], p: Vec3, reach_m: f32) -> impl Iterator<Item = usize> + '_ {
        let (x, y, z) = (Vec4::splat(p.x), Vec4::splat(p.y), Vec4::splat(p.z));
        let reach = Vec4::splat(reach_m);
        blocks.iter().enumerate().flat_map(move |(b, planes)| {
            // As Plane::signed_distance, lane by lane (the same products in the same order).
            let d = planes.x * x + planes.y * y + planes.z * z + planes.d;
            let mut near = d.abs().cmple(reach).bitmask();
            std::iter::from_fn(move || {
                let j = near.trailing_zeros();
                near &= near.wrapping_sub(1);
                (j < 4).then_some(4 * b + j as usize)
            })
        })
    }
}

/// The spread σ of a surface's inliers about its plane, from their median absolute distance (which
/// the stiffener roots among them do not pull far).
fn residual_sigma(tank: &TankCloud, s: &Surface) -> f32 {
    const SAMPLE: usize = 20_000;
    let step = (s.inliers.len() / SAMPLE).max(1);
    let mut d: Vec<f32> = s
        .inliers
        .iter()
        .step_by(step)
        .map(|&i| s.plane.signed_distance(tank.points[i as usize]).abs())
        .collect();
    // 1.4826 · MAD is σ for Gaussian residuals.
    1.4826 * crate::geometry::quantile(&mut d, 0.5)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::Config;
    use crate::progress::Silent;
    use crate::stages::{hull, stringers, webframes};
    use crate::tank::Side;
    use crate::testing::BoxTank;

    /// The constructed box tank through the stages to its labeller, and the cloud it was made of.
    fn labeller() -> (Labeller, TankCloud) {
        let tank = BoxTank::default();
        let cloud = tank.cloud();
        let cfg = Config::default();
        let mut ctx = Context::new(&cfg, tank.side, &Silent);
        let hull = hull::run(&mut ctx, &cloud).unwrap();
        let wf = webframes::run(&mut ctx, &cloud, &hull).unwrap();
        let decks = stringers::run(&mut ctx, &cloud, &hull, &wf).unwrap();
        assert_eq!((wf.webframes.len(), decks.len()), (4, 3));
        let found = Found {
            hull: &hull,
            webframes: &wf.webframes,
            decks: &decks,
        };
        (Labeller::new(&ctx, &cloud, found), cloud)
    }

    /// Points on each kind of structure take it (members by their number: webframes aft to fore,
    /// decks top first); a stiffener's web in front of a plate, leaning off it, is a stiffener;
    /// what lies on none is other structure.
    #[test]
    fn a_point_takes_the_structure_it_lies_on() {
        let (l, _) = labeller();
        let cases = [
            ("bottom", Vec3::new(0.0, 0.0, -10.0), Vec3::Z, (1, 0)),
            ("deck", Vec3::new(0.0, 0.0, 10.0), -Vec3::Z, (2, 0)),
            (
                "webframe 1's deck transverse",
                Vec3::new(-6.0, 0.0, 8.5),
                Vec3::X,
                (8, 1),
            ),
            (
                "webframe 3's bottom transverse",
                Vec3::new(4.0, 0.0, -9.0),
                -Vec3::X,
                (8, 3),
            ),
            (
                "the middle stringer deck",
                Vec3::new(2.0, -7.0, 1.0),
                Vec3::Z,
                (9, 2),
            ),
            (
                "a web 0.1 m above the bottom",
                Vec3::new(1.5, 0.0, -9.9),
                Vec3::new(0.94, 0.0, 0.34),
                (10, 0),
            ),
            (
                "mid-air between webframes",
                Vec3::new(1.5, 0.0, 0.0),
                Vec3::X,
                (0, 0),
            ),
            (
                "outside the tank",
                Vec3::new(0.0, 0.0, -13.0),
                Vec3::Z,
                (0, 0),
            ),
        ];
        for (what, p, n, want) in cases {
            assert_eq!(l.label(p, n.normalize()), want, "{what}");
        }
    }

    /// Every point gets its label in input order; a copy left out of the neighbour search takes
    /// the label of the point it repeats, and what the search did not keep is noise.
    #[test]
    fn copies_take_the_label_of_the_point_they_repeat() {
        let (l, cloud) = labeller();
        let cfg = Config::default();
        let mut ctx = Context::new(&cfg, Side::Starboard, &Silent);
        // Input: the cloud's points at even indices, a copy of each of the first ten at odd
        // indices, and one point the search dropped at the end.
        let n = cloud.len();
        let used: Vec<u32> = (0..n as u32).map(|i| 2 * i).collect();
        let copies: Vec<(u32, u32)> = (0..10).map(|i| (2 * i + 1, 2 * i)).collect();
        let pre = Preprocessed {
            used,
            copies,
            points: Vec::new(),
            normals: Vec::new(),
            mean_distance: Vec::new(),
            dropped_invalid: 0,
            dropped_strays: 0,
            dropped_outliers: 1,
            dropped_no_normal: 0,
        };
        let n_input = 2 * n + 1;
        let (labels, in_tank_order) = run(&mut ctx, &cloud, &pre, n_input, &l).unwrap();
        assert_eq!(in_tank_order.len(), n);
        for (i, &in_tank) in in_tank_order.iter().enumerate() {
            let want = l.label(cloud.points[i], cloud.normals[i]);
            assert_eq!(
                (labels.label[2 * i], labels.instance[2 * i]),
                want,
                "point {i}"
            );
            assert_eq!(in_tank, want, "point {i}");
        }
        for (copy, of) in &pre.copies {
            let (c, o) = (*copy as usize, *of as usize);
            assert_eq!(
                (labels.label[c], labels.instance[c]),
                (labels.label[o], labels.instance[o])
            );
        }
        assert_eq!(labels.label[n_input - 1], Class::Noise.code());
        assert_eq!(
            labels.label[21],
            Class::Noise.code(),
            "neither kept nor a copy"
        );
    }
}
