//! The plate's undeformed reference: cell medians, the detection threshold, two layers told from
//! one, and the bridge across the cells left out (see the parent module's doc).

use super::super::grid::{Buckets, Grid};
use crate::config::FindingsConfig;
use crate::geometry::{quantile, sort_total};
use glam::Vec2;

/// `detection_sigmas` σ of `residuals` (from their median absolute deviation), never below
/// `min_detection_m`.
pub(super) fn threshold(mut residuals: Vec<f32>, cfg: &FindingsConfig) -> f32 {
    if residuals.is_empty() {
        return cfg.min_detection_m;
    }
    let centre = quantile(&mut residuals, 0.5);
    let mut spread: Vec<f32> = residuals.iter().map(|r| (r - centre).abs()).collect();
    let sigma = 1.4826 * quantile(&mut spread, 0.5);
    (cfg.detection_sigmas * sigma).max(cfg.min_detection_m)
}

/// The separation of two layers in a cell's distances, if they are two: the split of the sorted
/// values with the largest between-layer variance (Otsu's), each side holding at least
/// `statistics.min_layer_share`, the means far enough apart in metres and in the layers' own σ.
/// Leaves `values` sorted (by `total_cmp`).
pub(super) fn two_layers(values: &mut [f32], cfg: &FindingsConfig) -> Option<f32> {
    sort_total(values);
    let n = values.len();
    let total: f64 = values.iter().map(|&v| v as f64).sum();
    let total_sq: f64 = values.iter().map(|&v| (v as f64).powi(2)).sum();
    let min_side = ((n as f32 * cfg.statistics.min_layer_share).ceil() as usize).max(1);
    let mut below = 0.0f64;
    let mut best: Option<(f64, f64, f64)> = None; // (between-layer variance, mean low, mean high)
    for k in 1..n {
        below += values[k - 1] as f64;
        if k < min_side || n - k < min_side {
            continue;
        }
        let (lo, hi) = (below / k as f64, (total - below) / (n - k) as f64);
        let between = (k * (n - k)) as f64 * (hi - lo).powi(2);
        if best.is_none_or(|b| between > b.0) {
            best = Some((between, lo, hi));
        }
    }
    let (between, lo, hi) = best?;
    let within_var = ((total_sq - total * total / n as f64) - between / n as f64) / n as f64;
    let separation = (hi - lo) as f32;
    let sigma = within_var.max(0.0).sqrt() as f32;
    (separation >= cfg.double_min_separation_m
        && separation >= cfg.double_separation_sigmas * sigma)
        .then_some(separation)
}

/// The reference grid: `reference_cell_m`, coarser where the plate is so sparsely seen that its
/// cells would hold fewer than `reference_min_points` on average (cells without a median only
/// cost: at 5 cm a 40 k-point scan's findings took 30 s, bridging empty cells), with the plate's
/// points bucketed on it.
pub(super) fn coarse_grid(uv: &[Vec2], cfg: &FindingsConfig) -> (Grid, Buckets) {
    let grid = Grid::covering(uv.iter().copied(), cfg.reference_cell_m);
    let buckets = grid.bucket(uv);
    let scanned = (0..grid.len())
        .filter(|&k| !buckets.of(k).is_empty())
        .count();
    let density = uv.len() as f32 / (scanned as f32 * grid.cell_area()).max(1e-6);
    let cell = (cfg.statistics.reference_min_points as f32 / density).sqrt();
    if cell <= cfg.reference_cell_m {
        return (grid, buckets);
    }
    let grid = Grid::covering(uv.iter().copied(), cell);
    let buckets = grid.bucket(uv);
    (grid, buckets)
}

/// The deformation grid: `cell_m`, coarser where the scan is sparse, so that a cell holds
/// `min_cell_points` points on average.
pub(super) fn fine_grid(
    coarse: &Grid,
    buckets: &Buckets,
    points: usize,
    cfg: &FindingsConfig,
) -> Grid {
    let scanned = (0..coarse.len())
        .filter(|&k| !buckets.of(k).is_empty())
        .count();
    let density = points as f32 / (scanned as f32 * coarse.cell_area()).max(1e-6);
    coarse.with_cell(
        cfg.cell_m
            .max((cfg.min_cell_points as f32 / density).sqrt()),
    )
}

/// `statistic` of `values` per cell of `grid` (`none` where a cell holds too few, or `masked`).
pub(super) fn per_cell<T: Copy>(
    (grid, buckets): (&Grid, &Buckets),
    values: &[f32],
    masked: impl Fn(usize) -> bool,
    cfg: &FindingsConfig,
    (none, statistic): (T, impl Fn(&mut [f32]) -> T),
) -> Vec<T> {
    let mut v = Vec::new();
    (0..grid.len())
        .map(|k| {
            let b = buckets.of(k);
            if b.len() < cfg.min_cell_points.min(cfg.statistics.reference_min_points) || masked(k) {
                return none;
            }
            v.clear();
            v.extend(b.iter().map(|&i| values[i as usize]));
            statistic(&mut v)
        })
        .collect()
}

/// Fills the finite cells of `values` that are not `known` with the smooth continuation of the
/// known ones: Gauss–Seidel on the biharmonic equation (the shape of a thin plate bent through
/// the known cells), the membrane (mean of the neighbours) where the 13-cell stencil leaves the
/// plate.
pub(super) fn bridge(grid: &Grid, known: &[bool], values: &mut [f32], iterations: usize) {
    let unknown: Vec<usize> = (0..grid.len())
        .filter(|&k| !known[k] && values[k].is_finite())
        .collect();
    let (nx, ny) = (grid.nx as i64, grid.ny as i64);
    let at = |v: &[f32], x: i64, y: i64| -> Option<f32> {
        (x >= 0 && y >= 0 && x < nx && y < ny)
            .then(|| v[(y * nx + x) as usize])
            .filter(|v| v.is_finite())
    };
    for _ in 0..iterations {
        for &k in &unknown {
            let (x, y) = ((k % grid.nx) as i64, (k / grid.nx) as i64);
            let ring = |offsets: [(i64, i64); 4]| -> Option<f32> {
                offsets
                    .iter()
                    .map(|&(dx, dy)| at(values, x + dx, y + dy))
                    .sum::<Option<f32>>()
            };
            let near = ring([(1, 0), (-1, 0), (0, 1), (0, -1)]);
            let diagonal = ring([(1, 1), (1, -1), (-1, 1), (-1, -1)]);
            let far = ring([(2, 0), (-2, 0), (0, 2), (0, -2)]);
            values[k] = match (near, diagonal, far) {
                (Some(n), Some(d), Some(f)) => (8.0 * n - 2.0 * d - f) / 20.0,
                _ => {
                    let n: Vec<f32> = [(1, 0), (-1, 0), (0, 1), (0, -1)]
                        .iter()
                        .filter_map(|&(dx, dy)| at(values, x + dx, y + dy))
                        .collect();
                    if n.is_empty() {
                        values[k]
                    } else {
                        n.iter().sum::<f32>() / n.len() as f32
                    }
                }
            };
        }
    }
}

/// Per reference cell, the median of the `usable` cells' medians within `radius_m`: wide enough
/// that a dent of half its radius does not pull it (NaN where none is usable).
pub(super) fn wide_median(
    coarse: &Grid,
    median: &[f32],
    usable: impl Fn(usize) -> bool,
    radius_m: f32,
) -> Vec<f32> {
    (0..coarse.len())
        .map(|k| {
            let mut near: Vec<f32> = coarse
                .within(k, radius_m)
                .filter(|&n| usable(n))
                .map(|n| median[n])
                .collect();
            if near.is_empty() {
                f32::NAN
            } else {
                quantile(&mut near, 0.5)
            }
        })
        .collect()
}
