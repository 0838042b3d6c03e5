//! Stage 6 — Stringer decks (paper, Sec. II-F): what is left of the internals after the webframes,
//! with vertical normals, near the one vertical hull wall that holds most such candidates, is binned
//! along z; peaks at least 3 m apart seed RANSAC fits on the candidates within 0.5 m of them.
//!
//! Beyond the paper, because tanks are full of horizontal faces that are not decks (face plates of
//! the bottom and deck transverses, brackets, knuckles, longitudinals):
//! - the fit scores a plane by the area it covers (cells holding an inlier), not by its point count,
//!   so a sparsely seen deck beats the dense flanges a few decimetres from it (the paper's 0.34 m
//!   miss on a sparse top deck);
//! - a peak only becomes a deck if its plate runs along most of the wall, reaches well out from it,
//!   and stands out of the slabs just above and below it (a plate, not scattered returns);
//! - the 3 m minimum distance is applied among verified decks, so a rejected flange cannot suppress a
//!   real deck next to it.

use crate::error::Result;
use crate::geometry::{quantile, Plane};
use crate::histogram::{scaled_min_height, suppress_close, Histogram};
use crate::progress::Stage;
use crate::ransac::{fit_plane, inliers_of, NormalConstraint, Scoring};
use crate::stages::Context;
use crate::tank::{Hull, HullSurface, StringerDeck, Surface, TankBox, TankCloud};
use glam::Vec3;
use rayon::prelude::*;

/// Every stringer deck, top first, among `remaining` (the internals without the webframes).
pub fn run(
    ctx: &mut Context,
    tank: &TankCloud,
    hull: &Hull,
    remaining: &[u32],
) -> Result<Vec<StringerDeck>> {
    let cfg = ctx.cfg;
    let s = &cfg.stringers;
    let pts = &tank.points;
    let candidates: Vec<u32> = remaining
        .par_iter()
        .copied()
        .filter(|&i| tank.normals[i as usize].z.abs() > s.min_abs_nz)
        .collect();

    // Each found wall with its candidates within the band; the one with the most is searched.
    let bounds = TankBox::new(tank, hull);
    let walls: Vec<Wall> = HullSurface::WALLS
        .iter()
        .filter_map(|&w| {
            hull.get(w).map(|surf| {
                let band = s.wall_band_m;
                Wall::new(pts, &bounds, surf.plane, &candidates, band, s.length_bin_m)
            })
        })
        .collect();
    let Some(wall) = walls.iter().max_by_key(|w| w.candidates.len()) else {
        ctx.warn("stringer decks not searched: no vertical hull wall was found");
        ctx.warn(NONE_FOUND);
        return Ok(Vec::new());
    };
    let wall_cands = &wall.candidates;

    let hist = Histogram::new(
        wall_cands.iter().map(|&i| pts[i as usize].z),
        bounds.min.z,
        bounds.max.z,
        s.bins,
    );
    let threshold = scaled_min_height(s.min_peak_points, tank.len(), &cfg.peaks);
    let peaks = hist.local_maxima(threshold);

    let mut verified: Vec<(f32, f32, (f32, Surface))> = Vec::new();
    for (k, &bin) in peaks.iter().enumerate() {
        ctx.progress(Stage::Stringers, k as f32 / peaks.len() as f32)?;
        let zp = hist.centre(bin);
        let window: Vec<u32> = wall_cands
            .iter()
            .copied()
            .filter(|&i| (pts[i as usize].z - zp).abs() <= s.window_m)
            .collect();
        let con = [NormalConstraint::within(Vec3::Z, s.max_tilt_deg)];
        let scoring = Scoring::Coverage {
            cell_m: s.coverage_cell_m,
        };
        let seed = cfg.seed ^ cfg.streams.stringers ^ ((k as u64) << 24);
        let Some(fit) = fit_plane(pts, &window, &cfg.ransac, &con, scoring, seed) else {
            continue;
        };
        let (length_fraction, width) = wall.deck_extent(pts, &fit.inliers);
        if length_fraction < s.min_length_fraction || width < s.min_width_m {
            continue;
        }
        // A plate stands out of its surroundings: far more candidates on it than in the slabs a
        // little above and below (not right next to it: drift and waves blur a deck over ±0.15 m).
        // Scattered returns (outliers, noisy normals) that happen to line up pass the length and
        // width tests, not this one.
        let d = cfg.ransac.inlier_distance_m;
        let beside = window
            .iter()
            .filter(|&&i| {
                (2.0 * d..=4.0 * d).contains(&fit.plane.signed_distance(pts[i as usize]).abs())
            })
            .count();
        let contrast =
            (fit.inliers.len() as f32 / (2.0 * d)) / ((beside.max(1)) as f32 / (4.0 * d));
        if contrast < s.min_contrast {
            continue;
        }
        let plane = fit.plane.oriented_towards(Vec3::Z);
        let z = -plane.d / plane.normal.z;
        // Keyed by the peak's position: the paper's 3 m rule is about histogram peaks.
        verified.push((
            zp,
            length_fraction * fit.inliers.len() as f32,
            (
                z,
                Surface {
                    plane,
                    inliers: fit.inliers,
                },
            ),
        ));
    }
    let by_peak = suppress_close(verified, s.min_peak_distance_m);
    // Two peaks may still have found the same plate.
    let planes: Vec<(f32, f32, Surface)> = by_peak
        .into_iter()
        .map(|(_, score, (z, deck))| (z, score, deck))
        .collect();
    let mut kept = suppress_close(planes, 2.0 * s.window_m);

    // A deck level runs along the other walls too: add its plate there wherever it is deck-like.
    for (_, _, deck) in &mut kept {
        for other in walls.iter().filter(|w| !std::ptr::eq(*w, wall)) {
            let on_plane = inliers_of(
                pts,
                &other.candidates,
                &deck.plane,
                cfg.ransac.inlier_distance_m,
            );
            let (length_fraction, width) = other.deck_extent(pts, &on_plane);
            if length_fraction >= s.min_length_fraction && width >= s.min_width_m {
                deck.inliers.extend(on_plane);
            }
        }
        deck.inliers.sort_unstable();
        deck.inliers.dedup(); // the walls' bands overlap in the corners
    }

    // Heights are read at one place for all decks: the middle of the chosen wall's candidates.
    let (mut cx, mut cy) = (0f64, 0f64);
    for &i in wall_cands {
        cx += pts[i as usize].x as f64;
        cy += pts[i as usize].y as f64;
    }
    let n = wall_cands.len().max(1) as f64;
    let (cx, cy) = ((cx / n) as f32, (cy / n) as f32);
    let decks: Vec<StringerDeck> = kept
        .into_iter()
        .map(|(_, _, surface)| {
            let p = surface.plane;
            StringerDeck {
                z: -(p.d + p.normal.x * cx + p.normal.y * cy) / p.normal.z,
                surface,
            }
        })
        .rev() // top first (contract)
        .collect();
    if decks.is_empty() {
        ctx.warn(NONE_FOUND);
    }
    Ok(decks)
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
}

impl Wall {
    fn new(
        pts: &[Vec3],
        b: &TankBox,
        plane: Plane,
        candidates: &[u32],
        band_m: f32,
        length_bin_m: f32,
    ) -> Wall {
        let near: Vec<u32> = candidates
            .par_iter()
            .copied()
            .filter(|&i| (0.0..=band_m).contains(&plane.signed_distance(pts[i as usize])))
            .collect();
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
        Wall {
            plane,
            along,
            span,
            length_bin_m,
            candidates: near,
        }
    }

    /// For a plate's points: the share of the wall's length they cover, and how far out from the
    /// wall they reach (90th percentile), m.
    fn deck_extent(&self, pts: &[Vec3], inliers: &[u32]) -> (f32, f32) {
        let bins = (((self.span.1 - self.span.0) / self.length_bin_m).ceil() as usize).max(1);
        let mut covered = vec![false; bins];
        let mut out_from_wall: Vec<f32> = Vec::with_capacity(inliers.len());
        for &i in inliers {
            let p = pts[i as usize];
            let b = ((p.dot(self.along) - self.span.0) / self.length_bin_m).floor();
            if b >= 0.0 && (b as usize) < bins {
                covered[b as usize] = true;
            }
            out_from_wall.push(self.plane.signed_distance(p));
        }
        let fraction = covered.iter().filter(|c| **c).count() as f32 / bins as f32;
        (
            fraction,
            if out_from_wall.is_empty() {
                0.0
            } else {
                quantile(&mut out_from_wall, 0.9)
            },
        )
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
        run(&mut ctx, &cloud, &hull, &wf.remaining)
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
        let internals = hull::internals(&cloud_with_short, &hull, &cfg);
        let found = run(&mut ctx, &cloud_with_short, &hull, &internals).unwrap();
        let z: Vec<f32> = found.iter().map(|d| d.z).collect();
        assert_eq!(z.len(), 1, "{z:?}");
        assert!((z[0] - 4.0).abs() < 1e-3);
    }
}
