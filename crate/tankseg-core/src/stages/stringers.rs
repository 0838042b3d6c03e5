//! Stage 6 — Stringer decks (paper, Sec. II-F): what is left of the internals after the webframes,
//! with vertical normals, near the one vertical hull wall that holds most such candidates, is binned
//! along z; peaks at least 3 m apart seed RANSAC fits on the candidates within 0.5 m of them.
//!
//! Beyond the paper, because tanks are full of horizontal faces that are not decks (face plates of
//! the bottom and deck transverses, brackets, knuckles, longitudinals), and decks differ:
//! - every vertical wall is searched, not only the fullest: decks may run along one wall only, or
//!   at other heights on each wall; levels found on several walls are one deck;
//! - the horizontal faces in the walls' removal band join each peak's fit and the deck's extent
//!   (the band would take all of a 1 m deck); the peaks still come from the internals;
//! - the fit scores a plane by the area it covers (cells holding an inlier), not by its point count,
//!   so a sparsely seen deck beats the dense flanges a few decimetres from it (the paper's 0.34 m
//!   miss on a sparse top deck);
//! - a peak only becomes a deck if its plate runs along most of the wall, is wide along most of
//!   it, and stands out of the slabs just above and below it (a plate, not scattered returns);
//! - the minimum distance (2 m, the paper's 3 m would merge decks 2.5 m apart) is applied among
//!   verified decks, so a rejected flange cannot suppress a real deck next to it;
//! - each deck's height is read in the middle of the wall it was found on.

use crate::error::Result;
use crate::geometry::{quantile, Moments, Plane};
use crate::histogram::{scaled_min_height, suppress_close, Histogram};
use crate::progress::Stage;
use crate::ransac::{fit_plane, inliers_of, NormalConstraint, Scoring};
use crate::stages::webframes::{self, WebframeResult};
use crate::stages::{hull, Along, Context};
use crate::tank::{Hull, HullSurface, StringerDeck, Surface, TankBox, TankCloud};
use crate::Class;
use glam::Vec3;
use rayon::prelude::*;

/// Every stringer deck, top first, among `remaining` (the internals without the webframes).
pub fn run(
    ctx: &mut Context,
    tank: &TankCloud,
    hull: &Hull,
    webframes: &WebframeResult,
) -> Result<Vec<StringerDeck>> {
    let cfg = ctx.cfg;
    let s = &cfg.stringers;
    let pts = &tank.points;
    let candidates: Vec<u32> = webframes
        .remaining
        .par_iter()
        .copied()
        .filter(|&i| tank.normals[i as usize].z.abs() > s.min_abs_nz)
        .collect();
    // The hull's removal band (0.8 m) also takes the inner part of every deck, and nearly all of
    // a narrow one: the horizontal faces in the walls' bands, off the wall plates themselves, are
    // kept to fit, measure and paint the decks (not to seed the peaks: the webs of the
    // longitudinals are there, every 0.8 m up the walls).
    let members = webframes.webframes.iter().map(|w| &w.surface);
    let min_abs_nz = s.min_abs_nz;
    let near_walls = hull::in_band(tank, hull, cfg, HullSurface::is_wall, |n| {
        n.z.abs() > min_abs_nz
    });
    let in_band = webframes::remove_members(tank, &near_walls, members, cfg);

    // Each found wall with its candidates (and the band's faces) near it.
    let bounds = TankBox::new(tank, hull);
    let walls: Vec<Wall> = HullSurface::WALLS
        .iter()
        .filter_map(|&w| {
            hull.get(w).map(|surf| {
                let band = s.wall_band_m;
                let near = (&candidates[..], &in_band[..]);
                Wall::new(pts, &bounds, surf.plane, near, band, s.length_bin_m)
            })
        })
        .collect();
    if walls.is_empty() {
        ctx.warn("stringer decks not searched: no vertical hull wall was found");
        ctx.warn(NONE_FOUND);
        return Ok(Vec::new());
    }

    // Decks are searched along every wall: a deck may run along one wall only, or at other
    // heights on the other wall. Walls are taken fullest first, so where two walls' decks share a
    // level the better-seen wall's plane is kept, and the level's height is read there.
    let mut order: Vec<usize> = (0..walls.len()).collect();
    order.sort_by_key(|&k| std::cmp::Reverse(walls[k].candidates.len()));
    // (the wall it was found on first, its plate, whether another wall's fit joined it)
    let mut levels: Vec<(usize, Surface, bool)> = Vec::new();
    let mut rejected: Vec<Rejected> = Vec::new();
    for (n, &k) in order.iter().enumerate() {
        let (found, not_decks) =
            decks_along(ctx, tank, &bounds, &walls[k], n as u64, (n, order.len()))?;
        rejected.extend(not_decks);
        // Each plane is read at its own wall: a deck seen on one wall says little of its tilt
        // across the tank.
        let height = |wall: usize, deck: &Surface| {
            let (x, y) = walls[wall].middle;
            height_at(&deck.plane, x, y)
        };
        for deck in found {
            let z = height(k, &deck);
            match levels
                .iter_mut()
                .find(|(w, l, _)| (height(*w, l) - z).abs() < 2.0 * s.window_m)
            {
                Some((_, level, joined)) => {
                    *joined = true;
                    // Seen on two walls: the plane through both, its tilt across the tank now
                    // measured (from the points close to each wall's fit: a longitudinal's web a
                    // few centimetres off the deck would pull a plain least-squares plane).
                    let close = |s: &Surface| -> Vec<u32> {
                        let d = 0.5 * cfg.ransac.inlier_distance_m;
                        inliers_of(pts, &s.inliers, &s.plane, d)
                    };
                    let mut both = close(level);
                    both.extend(close(&deck));
                    if let Some(plane) = Moments::of(pts, &both).plane() {
                        level.plane = plane.oriented_towards(Vec3::Z);
                    }
                    level.inliers.extend(deck.inliers);
                }
                None => levels.push((k, deck, false)),
            }
        }
    }

    // A deck level runs along the other walls too: add its plate there wherever it is deck-like.
    for (_, deck, _) in &mut levels {
        for other in &walls {
            let d = cfg.ransac.inlier_distance_m;
            let mut on_plane = inliers_of(pts, &other.candidates, &deck.plane, d);
            on_plane.extend(inliers_of(pts, &other.in_band, &deck.plane, d));
            let (length_fraction, width) = other.deck_extent(pts, &on_plane);
            if length_fraction >= s.min_length_fraction && width >= s.min_width_m {
                deck.inliers.extend(on_plane);
            }
        }
        deck.inliers.sort_unstable();
        deck.inliers.dedup(); // the walls' bands overlap in the corners, and walls share levels
    }

    // Heights are read in the middle of the wall each deck was found on: one place for all decks
    // of a wall (their spacings share its small tilts), and not across the tank for a deck along
    // one wall only.
    let mut decks: Vec<StringerDeck> = levels
        .into_iter()
        .map(|(k, mut surface, joined)| {
            let (x, y) = walls[k].middle;
            if !joined {
                surface.plane = level_across(&surface.plane, &walls[k].plane, x, y);
            }
            StringerDeck {
                z: height_at(&surface.plane, x, y),
                surface,
            }
        })
        .collect();
    decks.sort_by(|a, b| b.z.total_cmp(&a.z)); // top first (contract)
    if decks.is_empty() {
        ctx.warn(NONE_FOUND);
    }
    say_unconfirmed(ctx, rejected, &decks);
    Ok(decks)
}

/// The verified decks along one wall, lowest first, and the peaks that did not verify.
fn decks_along(
    ctx: &mut Context,
    tank: &TankCloud,
    bounds: &TankBox,
    wall: &Wall,
    wall_index: u64,
    (done, walls): (usize, usize),
) -> Result<(Vec<Surface>, Vec<Rejected>)> {
    let cfg = ctx.cfg;
    let s = &cfg.stringers;
    let pts = &tank.points;
    // Every peak's window reads the wall's candidates' and band's heights.
    let (cands_z, band_z) = (
        Along::new(&wall.candidates, |i| pts[i].z),
        Along::new(&wall.in_band, |i| pts[i].z),
    );
    let hist = Histogram::new(
        cands_z.values().iter().copied(),
        bounds.min.z,
        bounds.max.z,
        s.bins,
    );
    let threshold = scaled_min_height(s.min_peak_points, tank.len(), &cfg.peaks);
    let peaks = hist.local_maxima(threshold * s.weak_peak_share);

    let mut verified: Vec<(f32, f32, (f32, Surface))> = Vec::new();
    let mut rejected = Vec::new();
    for (k, &bin) in peaks.iter().enumerate() {
        ctx.progress(
            Stage::Stringers,
            (done as f32 + k as f32 / peaks.len() as f32) / walls as f32,
        )?;
        let zp = hist.centre(bin);
        let window = cands_z.window(zp, s.window_m);
        let con = [NormalConstraint::within(Vec3::Z, s.max_tilt_deg)];
        let scoring = Scoring::Coverage {
            cell_m: s.coverage_cell_m,
        };
        let seed = cfg.seed ^ cfg.streams.stringers ^ ((k as u64) << 24) ^ (wall_index << 40);
        // The fit sees the plate's part in the band too: all that is there of a narrow deck.
        let mut fit_window = window.clone();
        fit_window.extend(band_z.window(zp, s.window_m));
        let mut reject =
            |why: String, points: usize| rejected.push(Rejected { z: zp, points, why });
        // Beyond the longitudinals' webs where the window has enough there, else all of it.
        let clear: Vec<u32> = fit_window
            .iter()
            .copied()
            .filter(|&i| wall.plane.signed_distance(pts[i as usize]) >= s.clear_of_wall_m)
            .collect();
        let fit_on = match clear.len() >= s.clear_min_points {
            true => &clear,
            false => &fit_window,
        };
        let Some(fit) = fit_plane(pts, fit_on, &cfg.ransac, &con, scoring, seed) else {
            reject("no level plane fits the points around it".into(), 0);
            continue;
        };
        let d = cfg.ransac.inlier_distance_m;
        // All of the plate in the band, beyond the fit's window.
        let mut plate = fit.inliers.clone();
        plate.extend(inliers_of(pts, &wall.in_band, &fit.plane, d));
        plate.sort_unstable();
        plate.dedup();
        let (length_fraction, width) = wall.deck_extent(pts, &plate);
        // Too narrow for a deck whatever its length: a face plate or a web, not deck-like, so
        // not said as an unconfirmed deck (the bottom transverses' face plates would be, in
        // every tank).
        if width < s.min_width_m {
            continue;
        }
        if length_fraction < s.min_length_fraction {
            reject(
                format!(
                    "its plate runs along {:.0} % of the wall's length (a deck runs along at \
                     least {:.0} %)",
                    100.0 * length_fraction,
                    100.0 * s.min_length_fraction
                ),
                plate.len(),
            );
            continue;
        }

        // A plate stands out of its surroundings: far more candidates on it than in the slabs a
        // little above and below (not right next to it: drift and waves blur a deck over ±0.15 m).
        // Scattered returns (outliers, noisy normals) that happen to line up pass the length and
        // width tests, not this one.
        let beside = window
            .iter()
            .filter(|&&i| {
                (2.0 * d..=4.0 * d).contains(&fit.plane.signed_distance(pts[i as usize]).abs())
            })
            .count();
        let contrast =
            (fit.inliers.len() as f32 / (2.0 * d)) / ((beside.max(1)) as f32 / (4.0 * d));
        if contrast < s.min_contrast {
            reject(
                format!(
                    "its plane is only {contrast:.1}× as dense as the slabs just above and below \
                     it (a plate stands out {:.0}×): scattered returns",
                    s.min_contrast
                ),
                plate.len(),
            );
            continue;
        }
        let plane = fit.plane.oriented_towards(Vec3::Z);
        let z = height_at(&plane, wall.middle.0, wall.middle.1);
        // Keyed by the peak's position: the paper's 3 m rule is about histogram peaks.
        let score = length_fraction * fit.inliers.len() as f32;
        let deck = Surface {
            plane,
            inliers: plate,
        };
        verified.push((zp, score, (z, deck)));
    }
    let by_peak = suppress_close(verified, s.min_peak_distance_m);
    // Two peaks may still have found the same plate.
    let planes: Vec<(f32, f32, Surface)> = by_peak
        .into_iter()
        .map(|(_, score, (z, deck))| (z, score, deck))
        .collect();
    let decks = suppress_close(planes, 2.0 * s.window_m);
    Ok((
        decks.into_iter().map(|(_, _, deck)| deck).collect(),
        rejected,
    ))
}

/// A peak along a wall that did not verify as a deck.
struct Rejected {
    z: f32,
    /// The points of its best plate (0 when none fitted).
    points: usize,
    why: String,
}

/// The peaks no deck stands at (a wall's peak at a level another wall confirmed is that deck),
/// one per level, strongest first: each says why it was not confirmed and what share of a
/// confirmed deck's points its plate holds.
fn say_unconfirmed(ctx: &mut Context, mut rejected: Vec<Rejected>, decks: &[StringerDeck]) {
    let near = 2.0 * ctx.cfg.stringers.window_m;
    let mut counts: Vec<f32> = decks
        .iter()
        .map(|d| d.surface.inliers.len() as f32)
        .collect();
    let typical = crate::geometry::quantile(&mut counts, 0.5);
    // A plate of a few stray points is no deck missed; without a confirmed deck, any peak is said.
    let enough = |r: &Rejected| {
        !typical.is_finite() || r.points as f32 >= ctx.cfg.stringers.unconfirmed_min_share * typical
    };
    rejected.retain(|r| enough(r) && decks.iter().all(|d| (d.z - r.z).abs() > near));
    rejected.sort_by_key(|r| std::cmp::Reverse(r.points));
    let mut said: Vec<f32> = Vec::new();
    for r in rejected {
        if said.iter().any(|&z| (z - r.z).abs() <= near) {
            continue;
        }
        said.push(r.z);
        let share = match typical.is_finite() && r.points > 0 {
            true => format!(
                ", {:.0} % of a confirmed deck's points",
                100.0 * r.points as f32 / typical
            ),
            false => String::new(),
        };
        ctx.unconfirmed(
            Class::StringerDeck,
            r.z,
            format!("a deck-like peak was not confirmed{share}: {}", r.why),
        );
    }
}

/// A deck plane found along one wall only, made level across that wall (keeping its height at
/// (x, y) and its slope along the wall): a 1–3 m plate measures its own tilt across poorly, and
/// the error grows with every metre the plane is carried across the tank; decks are level.
fn level_across(deck: &Plane, wall: &Plane, x: f32, y: f32) -> Plane {
    let across = Vec3::new(wall.normal.x, wall.normal.y, 0.0).normalize_or_zero();
    let normal = (deck.normal - across * deck.normal.dot(across)).normalize_or_zero();
    if normal == Vec3::ZERO {
        return *deck;
    }
    Plane::from_point_normal(Vec3::new(x, y, height_at(deck, x, y)), normal)
}

/// The height of a (near-horizontal) plane above (x, y).
fn height_at(plane: &Plane, x: f32, y: f32) -> f32 {
    -(plane.d + plane.normal.x * x + plane.normal.y * y) / plane.normal.z
}

const NONE_FOUND: &str = "no stringer decks found";

/// A vertical hull wall and the stringer candidates near it.
struct Wall {
    plane: Plane,
    /// Horizontal direction along the wall.
    along: Vec3,
    /// The wall's extent along `along`, m.
    span: (f32, f32),
    /// Bin size along the wall for the length check, m.
    length_bin_m: f32,
    candidates: Vec<u32>,
    /// Horizontal faces in the wall's removal band, off its plate.
    in_band: Vec<u32>,
    /// The middle (x, y) of the candidates, where heights are read.
    middle: (f32, f32),
}

impl Wall {
    fn new(
        pts: &[Vec3],
        b: &TankBox,
        plane: Plane,
        (candidates, in_band): (&[u32], &[u32]),
        band_m: f32,
        length_bin_m: f32,
    ) -> Wall {
        let within = |list: &[u32], band_m: f32| -> Vec<u32> {
            list.par_iter()
                .copied()
                .filter(|&i| (0.0..=band_m).contains(&plane.signed_distance(pts[i as usize])))
                .collect()
        };
        let near = within(candidates, band_m);
        let along = Vec3::Z.cross(plane.normal).normalize();
        let corners = [
            b.min,
            Vec3::new(b.max.x, b.min.y, 0.0),
            Vec3::new(b.min.x, b.max.y, 0.0),
            b.max,
        ];
        let proj = corners.map(|c| Vec3::new(c.x, c.y, 0.0).dot(along));
        let span = (
            proj.iter().copied().fold(f32::INFINITY, f32::min),
            proj.iter().copied().fold(f32::NEG_INFINITY, f32::max),
        );
        let (mut cx, mut cy) = (0f64, 0f64);
        for &i in &near {
            cx += pts[i as usize].x as f64;
            cy += pts[i as usize].y as f64;
        }
        let n = near.len().max(1) as f64;
        Wall {
            plane,
            along,
            span,
            length_bin_m,
            middle: ((cx / n) as f32, (cy / n) as f32),
            in_band: within(in_band, band_m),
            candidates: near,
        }
    }

    /// For a plate's points: the share of the wall's length they cover, and how wide it is along
    /// most of it (the median over the covered length of the span between its nearest and farthest
    /// point from the wall), m. A deck reaches out all along its wall; the webs of longitudinals
    /// are narrow, and so is a webframe's face plate parallel to a bulkhead, however long.
    fn deck_extent(&self, pts: &[Vec3], inliers: &[u32]) -> (f32, f32) {
        let bins = (((self.span.1 - self.span.0) / self.length_bin_m).ceil() as usize).max(1);
        let mut reach = vec![(f32::INFINITY, f32::NEG_INFINITY); bins];
        for &i in inliers {
            let p = pts[i as usize];
            let b = ((p.dot(self.along) - self.span.0) / self.length_bin_m).floor();
            if b >= 0.0 && (b as usize) < bins {
                let d = self.plane.signed_distance(p);
                let r = &mut reach[b as usize];
                *r = (r.0.min(d), r.1.max(d));
            }
        }
        let mut widths: Vec<f32> = reach
            .into_iter()
            .filter(|r| r.1 >= r.0)
            .map(|r| r.1 - r.0)
            .collect();
        let fraction = widths.len() as f32 / bins as f32;
        let width = if widths.is_empty() {
            0.0
        } else {
            quantile(&mut widths, 0.5)
        };
        (fraction, width)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::Config;
    use crate::progress::Silent;
    use crate::stages::{hull, webframes};
    use crate::testing::BoxTank;

    fn decks(tank: &BoxTank) -> Vec<f32> {
        let cloud = tank.cloud();
        let cfg = Config::default();
        let mut ctx = Context::new(&cfg, tank.side, &Silent);
        let hull = hull::run(&mut ctx, &cloud).unwrap();
        let wf = webframes::run(&mut ctx, &cloud, &hull).unwrap();
        run(&mut ctx, &cloud, &hull, &wf)
            .unwrap()
            .iter()
            .map(|d| d.z)
            .collect()
    }

    #[test]
    fn finds_every_deck_top_first() {
        let z = decks(&BoxTank::default());
        assert_eq!(z.len(), 3, "{z:?}");
        for (g, e) in z.iter().zip([6.0, 1.0, -3.0]) {
            assert!((g - e).abs() < 1e-3, "{z:?}");
        }
    }

    #[test]
    fn short_horizontal_faces_are_not_decks() {
        // A deck that covers only a fifth of the tank's length (a landing, a bracket top) is rejected.
        let mut tank = BoxTank {
            stringer_z: vec![4.0],
            ..Default::default()
        };
        tank.length = 24.0;
        let cloud_with_short = {
            let mut c = tank.cloud();
            for i in 0..30 {
                for j in 0..15 {
                    c.points.push(Vec3::new(
                        i as f32 * 0.15,
                        -tank.width / 2.0 + 0.9 + j as f32 * 0.15,
                        -4.0,
                    ));
                    c.normals.push(Vec3::Z);
                }
            }
            c
        };
        let cfg = Config::default();
        let mut ctx = Context::new(&cfg, tank.side, &Silent);
        let hull = hull::run(&mut ctx, &cloud_with_short).unwrap();
        let none = webframes::WebframeResult {
            webframes: Vec::new(),
            remaining: hull::internals(&cloud_with_short, &hull, &cfg),
        };
        let found = run(&mut ctx, &cloud_with_short, &hull, &none).unwrap();
        let z: Vec<f32> = found.iter().map(|d| d.z).collect();
        assert_eq!(z.len(), 1, "{z:?}");
        assert!((z[0] - 4.0).abs() < 1e-3);
    }
}
