//! Stage 1 — Preprocessing (paper, Sec. II-A): drop invalid points, statistical outlier removal
//! (k = 50, 3σ) and surface normals oriented toward the cloud's middle (the paper's centroid; here
//! a trimmed mean, which a far outlier cannot move), so that they point inward;
//! points without a valid normal are dropped too.
//!
//! One change to SOR: a point it flags is kept when it lies on the plane its neighbours form
//! ([`on_sparse_surface`]). A plate the drone saw from afar or at a grazing angle is sparse, so its
//! points have long neighbour distances; they are a surface, not noise, and removing them is how
//! a sparsely seen top stringer deck gets lost.

use crate::config::PreprocessConfig;
use crate::error::{Result, TanksegError};
use crate::geometry::{sampled_trimmed_mean, Bulk};
use crate::neighbours::{neighbour_stats, NeighbourStats, Neighbourhood, Query};
use crate::stages::Context;
use crate::tank::Cloud;
use glam::Vec3;
use rayon::prelude::*;

pub struct Preprocessed {
    /// Input index of each kept point.
    pub used: Vec<u32>,
    /// Points that only repeat others (within `preprocess.coincident_m`, beyond k + 1 of them),
    /// each with the point it repeats (input indices): not used, labelled as that point.
    pub copies: Vec<(u32, u32)>,
    /// The kept points, in grid order (with `normals`: moved into the tank cloud, turned to the
    /// tank's frame, once the frame stage has found it).
    pub points: Vec<Vec3>,
    /// Unit normals, pointing into the tank.
    pub normals: Vec<Vec3>,
    /// Mean distance to the k nearest neighbours, m (the SOR statistic).
    pub mean_distance: Vec<f32>,
    pub dropped_invalid: usize,
    /// Finite points far outside the cloud's bulk (see `preprocess.stray_margin`).
    pub dropped_strays: usize,
    pub dropped_outliers: usize,
    pub dropped_no_normal: usize,
}

pub fn run(ctx: &mut Context, cloud: &Cloud) -> Result<Preprocessed> {
    let cfg = &ctx.cfg.preprocess;
    let too_few = |found: usize| TanksegError::TooFewPoints {
        found,
        needed: cfg.min_points,
        coincident: 0,
    };
    let Some(bulk) = Bulk::of(&cloud.points) else {
        return Err(too_few(0));
    };
    let (valid, margin_m) = usable_points(cloud, &bulk, cfg);
    let valid_len = valid.as_ref().map_or(cloud.points.len(), Vec::len);
    let dropped_invalid = cloud.points.par_iter().filter(|p| !p.is_finite()).count();
    let dropped_strays = cloud.points.len() - valid_len - dropped_invalid;
    if valid_len < cfg.min_points {
        return Err(too_few(valid_len));
    }
    let copied: Vec<Vec3>;
    let searched_points: &[Vec3] = match &valid {
        None => &cloud.points,
        Some(valid) => {
            copied = valid
                .par_iter()
                .map(|&i| cloud.points[i as usize])
                .collect();
            &copied
        }
    };
    if dropped_strays > 0 {
        let farthest = cloud
            .points
            .par_iter()
            .filter(|p| p.is_finite())
            .map(|&p| (bulk.lo - p).max(p - bulk.hi).max_element())
            .reduce(|| 0.0, f32::max);
        ctx.warn(format!(
            "{dropped_strays} points lie far outside the scan (more than {margin_m:.0} m beyond its \
             bulk, the farthest {}): left out as strays, labelled noise",
            distance_words(farthest)
        ));
    }

    let on_surface = |n: &Neighbourhood| on_sparse_surface(n, cfg);
    let query = Query {
        k: cfg.neighbours,
        reach_m: cfg.max_neighbour_distance_m,
        on_surface: &on_surface,
        quantum_m: cfg.coincident_m,
    };
    let stats = neighbour_stats(searched_points, &query, ctx.progress_sink())
        .ok_or(TanksegError::Cancelled)?;
    let limit = sor_limit(&stats.mean_distance, cfg.outlier_std_ratio);

    // Entry j of the statistics is about point `order[j]` (grid order, which the kept points keep).
    // Paper's SOR, except that points on a sparsely seen plate are not noise. The kept entries
    // are moved down in place (entry t comes from at or after t): the search's own arrays become
    // the output, in grid order, rather than a copy gathered from the input all over memory.
    let NeighbourStats {
        order: mut used,
        points: mut kept_points,
        mut mean_distance,
        mut normals,
        on_surface,
        copies,
    } = stats;
    let searched = used.len();
    let (mut kept, mut dropped_outliers) = (0, 0);
    for j in 0..searched {
        if mean_distance[j] > limit && !on_surface[j] {
            dropped_outliers += 1;
        } else if normals[j].is_finite() {
            (used[kept], kept_points[kept]) = (used[j], kept_points[j]);
            (mean_distance[kept], normals[kept]) = (mean_distance[j], normals[j]);
            kept += 1;
        }
    }
    drop(on_surface);
    let dropped_no_normal = searched - dropped_outliers - kept;
    if kept < cfg.min_points {
        return Err(TanksegError::TooFewPoints {
            found: kept,
            needed: cfg.min_points,
            coincident: copies.len(),
        });
    }
    used.truncate(kept);
    kept_points.truncate(kept);
    mean_distance.truncate(kept);
    normals.truncate(kept);
    let input = |i: u32| valid.as_ref().map_or(i, |v| v[i as usize]);
    let copies: Vec<(u32, u32)> = copies
        .iter()
        .map(|&(c, of)| (input(c), input(of)))
        .collect();
    if !copies.is_empty() {
        ctx.warn(format!(
            "{} points only repeat others (more than {} within {} mm of one another): each is \
             labelled as the point it repeats",
            copies.len(),
            cfg.neighbours + 1,
            cfg.coincident_m * 1000.0
        ));
    }
    if dropped_invalid > 0 {
        ctx.warn(format!(
            "{dropped_invalid} points with NaN or infinite coordinates were dropped"
        ));
    }
    // Normals point toward the middle of the cloud: inside a tank that is the inward side of every
    // wall. A trimmed mean, not the mean: one return kilometres away must not move it.
    let centroid = Vec3::from(
        [0, 1, 2].map(|axis| sampled_trimmed_mean(searched_points, 500_000, |p| p[axis], 0.01)),
    );
    const PART: usize = 1 << 16;
    normals
        .par_chunks_mut(PART)
        .zip(kept_points.par_chunks(PART))
        .zip(used.par_chunks_mut(PART))
        .for_each(|((nrm, pts), used)| {
            for ((n, &p), u) in nrm.iter_mut().zip(pts).zip(used) {
                if n.dot(centroid - p) < 0.0 {
                    *n = -*n;
                }
                *u = input(*u);
            }
        });
    Ok(Preprocessed {
        used,
        copies,
        points: kept_points,
        normals,
        mean_distance,
        dropped_invalid,
        dropped_strays,
        dropped_outliers,
        dropped_no_normal,
    })
}

/// The points the neighbour search is given, by input index (`None` when all are, the usual
/// case: no copy), and the margin beyond the bulk past which a point is a stray. Strays far
/// outside the bulk (a reflection kilometres away, an exporter's bad points) are left out before
/// the search: its grid spans what it is given, and a few points 10 km off would make its cells
/// tens of metres wide and the search quadratic.
fn usable_points(cloud: &Cloud, bulk: &Bulk, cfg: &PreprocessConfig) -> (Option<Vec<u32>>, f32) {
    let margin_m = cfg.stray_margin * bulk.extent() + cfg.max_neighbour_distance_m;
    let usable = |p: Vec3| p.is_finite() && bulk.holds(p, margin_m);
    let valid: Option<Vec<u32>> = if cloud.points.par_iter().all(|&p| usable(p)) {
        None
    } else {
        Some(
            (0..cloud.points.len() as u32)
                .into_par_iter()
                .filter(|&i| usable(cloud.points[i as usize]))
                .collect(),
        )
    };
    (valid, margin_m)
}

/// Statistical outlier removal's limit (the paper's): the mean of the points' mean neighbour
/// distances plus `std_ratio` of their σ, over the finite ones (the others are far outside the
/// cloud). Partial sums over fixed chunks, added in order: the same whatever the thread count.
fn sor_limit(mean_distance: &[f32], std_ratio: f32) -> f32 {
    let partial: Vec<(usize, f64, f64)> = mean_distance
        .par_chunks(1 << 16)
        .map(|chunk| {
            chunk
                .iter()
                .filter(|d| d.is_finite())
                .fold((0, 0.0, 0.0), |(c, s, q), &d| {
                    (c + 1, s + d as f64, q + (d as f64).powi(2))
                })
        })
        .collect();
    let (count, sum, sum_sq) = partial
        .iter()
        .fold((0, 0.0, 0.0), |a, b| (a.0 + b.0, a.1 + b.1, a.2 + b.2));
    let n = count.max(1) as f64;
    let mean = sum / n;
    let var = (sum_sq / n - mean * mean).max(0.0);
    (mean + std_ratio as f64 * var.sqrt()) as f32
}

/// A point whose neighbours are planar and that sits on their plane: a sparse stretch of a real
/// surface rather than an isolated return.
fn on_sparse_surface(n: &Neighbourhood, cfg: &PreprocessConfig) -> bool {
    n.surface_variation < cfg.sparse_surface_max_variation
        && n.plane_offset_m < cfg.sparse_surface_max_offset * n.mean_distance
}

/// "1.2 km", "350 m".
fn distance_words(m: f32) -> String {
    if m >= 1000.0 {
        format!("{:.1} km", m / 1000.0)
    } else {
        format!("{m:.0} m")
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::Config;
    use crate::progress::Silent;
    use crate::tank::Side;

    fn preprocess(cloud: &Cloud, cfg: PreprocessConfig) -> Result<Preprocessed> {
        let cfg = Config {
            preprocess: cfg,
            ..Default::default()
        };
        run(&mut Context::new(&cfg, Side::Port, &Silent), cloud)
    }

    fn box_walls(scale: f32) -> Cloud {
        let mut points = Vec::new();
        for i in 0..120 {
            for j in 0..120 {
                let (u, v) = (i as f32 * 0.1 * scale, j as f32 * 0.1 * scale);
                points.push(Vec3::new(u, v, 0.0));
                points.push(Vec3::new(u, v, 12.0 * scale));
            }
        }
        Cloud::new(Default::default(), points)
    }

    #[test]
    fn drops_nan_and_isolated_points_and_orients_normals() {
        let mut cloud = box_walls(1.0);
        cloud.points.push(Vec3::new(f32::NAN, 0.0, 0.0));
        cloud.points.push(Vec3::new(0.0, f32::INFINITY, 0.0));
        cloud.points.push(Vec3::new(6.0, 6.0, 6.0)); // isolated, mid-air
        let cfg = PreprocessConfig {
            min_points: 100,
            ..Default::default()
        };
        let out = preprocess(&cloud, cfg).unwrap();
        assert_eq!(out.dropped_invalid, 2);
        assert!(out.dropped_outliers >= 1);
        assert!(!out.points.iter().any(|p| (p.z - 6.0).abs() < 1.0));
        for (p, n) in out.points.iter().zip(&out.normals) {
            let inward = if p.z < 6.0 { 1.0 } else { -1.0 };
            assert!((n.z - inward).abs() < 1e-3);
        }
    }

    #[test]
    fn normals_point_to_the_centroid() {
        // Two parallel walls facing each other.
        let mut pts = Vec::new();
        for i in 0..60 {
            for j in 0..60 {
                let (u, v) = (i as f32 * 0.05, j as f32 * 0.05);
                pts.push(Vec3::new(0.0, u, v));
                pts.push(Vec3::new(5.0, u, v));
            }
        }
        let cfg = PreprocessConfig {
            neighbours: 10,
            min_points: 100,
            ..Default::default()
        };
        let out = preprocess(&Cloud::new(Default::default(), pts), cfg).unwrap();
        assert!(out.points.len() > 7000);
        for (p, n) in out.points.iter().zip(&out.normals) {
            let expect = if p.x < 1.0 { 1.0 } else { -1.0 };
            assert!((n.x - expect).abs() < 1e-3, "{p} {n}");
        }
    }

    /// 0.3 % of the points 9–10 km away on each side leave the bulk the box's, and are left out
    /// before the neighbour search: its grid spans the box alone (they once stretched it to 63 m
    /// cells, and the search went quadratic: 1.9 s → 196 s).
    #[test]
    fn far_strays_are_left_out_and_said() {
        let mut cloud = box_walls(1.0);
        let n = cloud.points.len();
        let strays = n * 3 / 1000;
        for i in 0..strays {
            let d = 9000.0 + 1000.0 * i as f32 / (strays - 1) as f32;
            let axis = i % 3;
            let mut p = Vec3::splat(6.0);
            p[axis] = if i % 2 == 0 { d } else { -d };
            cloud.points.push(p);
        }
        let cfg = PreprocessConfig {
            min_points: 100,
            ..Default::default()
        };
        let config = Config {
            preprocess: cfg,
            ..Default::default()
        };
        let mut ctx = Context::new(&config, Side::Port, &Silent);
        let out = run(&mut ctx, &cloud).unwrap();
        assert_eq!(out.dropped_strays, strays);
        assert_eq!(
            out.points.len() + out.dropped_outliers + out.dropped_no_normal,
            n
        );
        let warnings = ctx.into_warnings();
        assert!(
            warnings.iter().any(
                |w| w.starts_with(&format!("{strays} points lie far outside"))
                    && w.contains("the farthest 10.0 km")
            ),
            "{warnings:?}"
        );
    }

    #[test]
    fn too_few_points() {
        let cloud = Cloud::new(Default::default(), vec![Vec3::ZERO; 10]);
        let err = preprocess(&cloud, PreprocessConfig::default())
            .err()
            .unwrap();
        assert!(
            matches!(err, TanksegError::TooFewPoints { found: 10, .. }),
            "{err}"
        );
    }
}
