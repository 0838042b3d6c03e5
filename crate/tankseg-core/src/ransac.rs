//! Guided RANSAC plane fitting: hypotheses from random triples of a (pre-selected) candidate set,
//! scored on a sample, the winner refit by least squares on all its inliers.

use crate::config::RansacConfig;
use crate::geometry::{floor_i32, Moments, Plane};
use glam::Vec3;
use rand_core::{RngCore, SeedableRng};
use rand_pcg::Pcg64Mcg;
use rayon::prelude::*;
use rustc_hash::FxHashSet as HashSet;

/// What makes one hypothesis better than another.
#[derive(Clone, Copy, Debug)]
pub enum Scoring {
    /// Most inliers (classic RANSAC).
    Inliers,
    /// Most distinct square cells of this size, in the plane, holding an inlier; inlier count breaks
    /// ties. Prefers the surface with the largest extent over the one with the densest points.
    Coverage { cell_m: f32 },
}

/// Restricts hypotheses to normals whose angle to `axis` (either orientation) is within
/// `[min_angle_deg, max_angle_deg]`.
#[derive(Clone, Copy, Debug)]
pub struct NormalConstraint {
    pub axis: Vec3,
    pub min_angle_deg: f32,
    pub max_angle_deg: f32,
}

impl NormalConstraint {
    pub fn within(axis: Vec3, max_angle_deg: f32) -> Self {
        NormalConstraint {
            axis,
            min_angle_deg: 0.0,
            max_angle_deg,
        }
    }

    pub fn accepts(&self, normal: Vec3) -> bool {
        let angle = normal.dot(self.axis).abs().min(1.0).acos().to_degrees();
        angle >= self.min_angle_deg && angle <= self.max_angle_deg
    }
}

#[derive(Clone, Debug)]
pub struct PlaneFit {
    pub plane: Plane,
    /// Indices into the point array of the candidates within the inlier distance.
    pub inliers: Vec<u32>,
}

/// How a plane's candidates gather on it: a plate holds most of them within the inlier distance,
/// and stands far out of the slabs some way off it; a volume or a curved surface does neither.
#[derive(Clone, Copy, Debug)]
pub struct Concentration {
    /// Share of the candidates within the inlier distance `d`.
    pub share: f32,
    /// Their density per metre of thickness there, over that of the candidates 5 d to 10 d off the
    /// plane on either side.
    pub contrast: f32,
}

impl Concentration {
    pub fn of(points: &[Vec3], candidates: &[u32], plane: &Plane, d: f32) -> Concentration {
        let (on, off) = candidates
            .par_iter()
            .map(|&i| {
                let a = plane.signed_distance(points[i as usize]).abs();
                (
                    (a <= d) as usize,
                    (5.0 * d..=10.0 * d).contains(&a) as usize,
                )
            })
            .reduce(|| (0, 0), |a, b| (a.0 + b.0, a.1 + b.1));
        Concentration {
            share: on as f32 / candidates.len().max(1) as f32,
            contrast: (on as f32 / (2.0 * d)) / (off.max(1) as f32 / (10.0 * d)),
        }
    }

    /// Whether it is a plate's: most candidates on it, or a dense layer in sparse surroundings.
    pub fn is_plate(&self, min_share: f32, min_contrast: f32) -> bool {
        self.share >= min_share || self.contrast >= min_contrast
    }
}

pub fn rng(seed: u64, stream: u64) -> Pcg64Mcg {
    Pcg64Mcg::seed_from_u64(seed ^ stream.wrapping_mul(0x9e37_79b9_7f4a_7c15))
}

fn below(rng: &mut Pcg64Mcg, n: usize) -> usize {
    (rng.next_u64() % n as u64) as usize
}

/// Fits one plane to `points[candidates]`. `None` when there are too few candidates or no hypothesis
/// satisfies the constraint.
pub fn fit_plane(
    points: &[Vec3],
    candidates: &[u32],
    cfg: &RansacConfig,
    constraints: &[NormalConstraint],
    scoring: Scoring,
    seed: u64,
) -> Option<PlaneFit> {
    if candidates.len() < 3 {
        return None;
    }
    let mut rng = rng(seed, candidates.len() as u64);
    let pool: Vec<u32> = match scoring {
        Scoring::Inliers => candidates.to_vec(),
        // Hypotheses must come from the wide sparse surface too, not only from the dense one.
        Scoring::Coverage { cell_m } => spatially_even(points, candidates, cell_m),
    };
    let sample: Vec<Vec3> = if pool.len() <= cfg.score_sample {
        pool.iter().map(|&i| points[i as usize]).collect()
    } else {
        (0..cfg.score_sample)
            .map(|_| points[pool[below(&mut rng, pool.len())] as usize])
            .collect()
    };
    let hypotheses: Vec<Plane> = (0..cfg.iterations)
        .filter_map(|_| {
            let (a, b, c) = (
                below(&mut rng, sample.len()),
                below(&mut rng, sample.len()),
                below(&mut rng, sample.len()),
            );
            let plane = Plane::from_points(sample[a], sample[b], sample[c])?;
            constraints
                .iter()
                .all(|c| c.accepts(plane.normal))
                .then_some(plane)
        })
        .collect();
    let dist = cfg.inlier_distance_m;
    let columns = matches!(scoring, Scoring::Inliers).then(|| Columns::of(&sample));
    let best = hypotheses
        .par_iter()
        .enumerate()
        .map(|(h, plane)| {
            let score = match scoring {
                Scoring::Inliers => (columns.as_ref().expect("built").within(plane, dist), 0),
                Scoring::Coverage { cell_m } => coverage(plane, &sample, dist, cell_m),
            };
            (score, std::cmp::Reverse(h))
        })
        .max()?;
    let mut plane = hypotheses[best.1 .0];
    // The refits read the candidates' points again and again: gathered once into a run (by
    // index they lie all over the cloud), and the inliers found as positions in it.
    let gathered: Vec<Vec3> = candidates.par_iter().map(|&i| points[i as usize]).collect();
    let within = |plane: &Plane| -> Vec<u32> {
        (0..gathered.len() as u32)
            .into_par_iter()
            .filter(|&j| plane.signed_distance(gathered[j as usize]).abs() <= dist)
            .collect()
    };
    let mut inliers = within(&plane);
    for _ in 0..cfg.refits {
        match Moments::of(&gathered, &inliers).plane() {
            Some(refit) => plane = refit.oriented_towards(plane.normal),
            None => break,
        }
        inliers = within(&plane);
    }
    for i in &mut inliers {
        *i = candidates[*i as usize];
    }
    (!inliers.is_empty()).then_some(PlaneFit { plane, inliers })
}

/// At most a few candidates per cubic cell, so that every part of space is drawn from equally.
fn spatially_even(points: &[Vec3], candidates: &[u32], cell_m: f32) -> Vec<u32> {
    const PER_CELL: u8 = 4;
    let mut taken: rustc_hash::FxHashMap<(i32, i32, i32), u8> = Default::default();
    candidates
        .iter()
        .copied()
        .filter(|&i| {
            let c = (points[i as usize] / cell_m).floor().as_ivec3();
            let n = taken.entry((c.x, c.y, c.z)).or_default();
            *n = n.saturating_add(1);
            *n <= PER_CELL
        })
        .collect()
}

/// The scoring sample as coordinate columns: every hypothesis counts its inliers among them in a
/// plain loop, several points at a time (400 hypotheses × 20 000 points for each plane fitted).
struct Columns {
    x: Vec<f32>,
    y: Vec<f32>,
    z: Vec<f32>,
}

impl Columns {
    fn of(points: &[Vec3]) -> Columns {
        Columns {
            x: points.iter().map(|p| p.x).collect(),
            y: points.iter().map(|p| p.y).collect(),
            z: points.iter().map(|p| p.z).collect(),
        }
    }

    /// How many lie within `dist` of `plane`: [`Plane::signed_distance`]'s products and sums, in
    /// its order, so the same count.
    fn within(&self, plane: &Plane, dist: f32) -> usize {
        let (n, d) = (plane.normal, plane.d);
        let columns = self.x.iter().zip(&self.y).zip(&self.z);
        columns
            .map(|((&x, &y), &z)| ((n.x * x + n.y * y + n.z * z + d).abs() <= dist) as u32)
            .sum::<u32>() as usize
    }
}

/// The sample's cells that `plane`'s inliers fall in, and the inliers.
fn coverage(plane: &Plane, sample: &[Vec3], dist: f32, cell_m: f32) -> (usize, usize) {
    let (u, v) = plane.normal.any_orthonormal_pair();
    let mut cells = HashSet::default();
    let mut count = 0;
    for p in sample
        .iter()
        .filter(|p| plane.signed_distance(**p).abs() <= dist)
    {
        count += 1;
        cells.insert((floor_i32(p.dot(u) / cell_m), floor_i32(p.dot(v) / cell_m)));
    }
    (cells.len(), count)
}

/// The candidates within `dist` of `plane`.
pub fn inliers_of(points: &[Vec3], candidates: &[u32], plane: &Plane, dist: f32) -> Vec<u32> {
    candidates
        .par_iter()
        .copied()
        .filter(|&i| plane.signed_distance(points[i as usize]).abs() <= dist)
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn finds_the_dominant_plane_among_clutter() {
        let truth = Plane::from_point_normal(Vec3::new(0.0, 0.0, 2.0), Vec3::new(0.05, 0.0, 1.0));
        let mut pts = Vec::new();
        let mut r = rng(1, 2);
        let mut f = || (r.next_u32() as f32 / u32::MAX as f32) - 0.5;
        for _ in 0..3000 {
            let (x, y) = (f() * 10.0, f() * 10.0);
            let z =
                (-truth.d - truth.normal.x * x - truth.normal.y * y) / truth.normal.z + f() * 0.04;
            pts.push(Vec3::new(x, y, z));
        }
        for _ in 0..2000 {
            pts.push(Vec3::new(f() * 10.0, f() * 10.0, f() * 10.0));
        }
        let all: Vec<u32> = (0..pts.len() as u32).collect();
        let fit = fit_plane(
            &pts,
            &all,
            &RansacConfig::default(),
            &[],
            Scoring::Inliers,
            7,
        )
        .unwrap();
        let plane = fit.plane.oriented_towards(truth.normal);
        assert!(plane.angle_to_deg(truth.normal) < 0.3, "{plane:?}");
        assert!((plane.d - truth.d).abs() < 0.01);
        assert!(fit.inliers.len() >= 3000 && fit.inliers.len() < 3100);
    }

    #[test]
    fn coverage_scoring_prefers_the_wide_sparse_surface() {
        // A sparse 10 m × 10 m deck at z = 0 and a dense 0.3 m strip at z = 0.4.
        let mut pts = Vec::new();
        for i in 0..40 {
            for j in 0..40 {
                pts.push(Vec3::new(i as f32 * 0.25, j as f32 * 0.25, 0.0));
            }
        }
        for i in 0..400 {
            for j in 0..30 {
                pts.push(Vec3::new(i as f32 * 0.025, j as f32 * 0.01, 0.4));
            }
        }
        let all: Vec<u32> = (0..pts.len() as u32).collect();
        let con = &[NormalConstraint::within(Vec3::Z, 10.0)];
        let cfg = RansacConfig::default();
        let by_count = fit_plane(&pts, &all, &cfg, con, Scoring::Inliers, 1).unwrap();
        assert!((by_count.plane.point().z - 0.4).abs() < 0.01);
        let by_cover =
            fit_plane(&pts, &all, &cfg, con, Scoring::Coverage { cell_m: 0.5 }, 1).unwrap();
        assert!(
            by_cover.plane.point().z.abs() < 0.01,
            "{:?}",
            by_cover.plane
        );
    }

    #[test]
    fn same_seed_same_plane() {
        let pts: Vec<Vec3> = (0..5000)
            .map(|i| {
                Vec3::new(
                    (i % 71) as f32,
                    (i % 53) as f32,
                    ((i * 7) % 3) as f32 * 0.01,
                )
            })
            .collect();
        let all: Vec<u32> = (0..pts.len() as u32).collect();
        let cfg = RansacConfig::default();
        let a = fit_plane(&pts, &all, &cfg, &[], Scoring::Inliers, 3).unwrap();
        let b = fit_plane(&pts, &all, &cfg, &[], Scoring::Inliers, 3).unwrap();
        assert_eq!(a.plane, b.plane);
        assert_eq!(a.inliers, b.inliers);
    }
}
