//! A deformation's depth: a quadratic fitted through the points around its deepest cell, its
//! standard error calibrated where the plate does not deviate.

use super::super::grid::{Buckets, Grid};
use super::super::lod::{Uncertainty, MEDIAN_SE, Z95};
use super::{Maps, PlatePoints, Region};
use crate::config::FindingsConfig;
use crate::geometry::quantile;
use glam::Vec2;
use nalgebra::{Matrix6, Vector6};

/// The plate's deformations: regions of cells beyond its threshold, each with the depth of a
/// local fit at its deepest point, kept where that depth clears the level of detection there.
pub(super) fn deformations(
    m: &Maps,
    unc: &Uncertainty,
    plate: &PlatePoints,
    cfg: &FindingsConfig,
) -> Vec<Region> {
    let Maps {
        coarse,
        fine,
        reference,
        cell_deviation,
        edge,
        known,
        threshold_m,
        ..
    } = *m;
    let around = &m.around;
    let mut regions = Vec::new();
    // A cell is beyond where its median clears the plate's threshold, clear of the plate's edges
    // where another structure stands; a region of them is a deformation where its depth clears
    // the level of detection there.
    let limit = |k: usize| {
        if edge[k] {
            f32::INFINITY
        } else {
            threshold_m
        }
    };
    // Where the fit that gives a region its depth is repeated to see how far it strays on the
    // plate where nothing deviates: cells of reference cells that are the reference themselves,
    // well inside their limit, spread evenly over the plate.
    let calm: Vec<Vec2> = {
        let all: Vec<usize> = (0..fine.len())
            .filter(|&k| {
                cell_deviation[k].abs() < threshold_m
                    && !edge[k]
                    && known[coarse.cell_of(fine.centre(k))]
            })
            .collect();
        let step = (all.len() / cfg.statistics.calibration_fits).max(1);
        all.iter().step_by(step).map(|&k| fine.centre(k)).collect()
    };
    // The calibration's scatter by fit radius (in quarter cells).
    let mut calibration: std::collections::HashMap<u32, f32> = Default::default();
    for sign in [1.0f32, -1.0] {
        let beyond = |k: usize| cell_deviation[k] * sign > limit(k);
        for cells in fine.regions(beyond, true) {
            let area_m2 = cells.len() as f32 * fine.cell_area();
            let (lo, hi) = cells.iter().fold(
                (Vec2::splat(f32::MAX), Vec2::splat(f32::MIN)),
                |(lo, hi), &k| (lo.min(fine.centre(k)), hi.max(fine.centre(k))),
            );
            let extent = hi - lo + fine.cell;
            // Broader than a stiffener's root, whose points can pull a row of cells: at least one
            // and a half cells thick on average across its longest extent (a small dent's five
            // cells in a cross, three across, are 1.67).
            if area_m2 < cfg.min_area_m2 || area_m2 / extent.max_element() < 1.5 * fine.cell {
                continue;
            }
            // The centre: the cells weighted by how far beyond the threshold they are.
            let (sum, weight) = cells.iter().fold((Vec2::ZERO, 0.0), |(s, w), &k| {
                let e = cell_deviation[k] * sign - limit(k);
                (s + fine.centre(k) * e, w + e)
            });
            let centre = sum / weight.max(1e-9);
            let (at, depth, fit_se, radius) = deepest(around, centre, area_m2, sign);
            // The level of detection where the deepest point is (the region's median where its
            // cell has none).
            let level_of_detection_m = Some(unc.lod[fine.cell_of(at)])
                .filter(|v| v.is_finite())
                .unwrap_or_else(|| {
                    let mut v: Vec<f32> = cells.iter().map(|&k| unc.lod[k]).collect();
                    quantile(&mut v, 0.5)
                });
            let reference_se = Some(unc.reference_se[coarse.cell_of(at)])
                .filter(|v| v.is_finite())
                .unwrap_or(0.0);
            // Reported only where its depth clears the level of detection there by
            // `statistics.detection_standard_errors` of its own standard errors (the registration term is in the level
            // once): a plate holds hundreds of candidate regions, and at 1.96 a few of them would
            // clear it by chance.
            let clears = |fit_se: f32| {
                let depth_se = (fit_se * fit_se + reference_se * reference_se).sqrt();
                (depth.abs() - cfg.statistics.detection_standard_errors * depth_se
                    > level_of_detection_m)
                    .then_some(depth_se)
            };
            if clears(fit_se).is_none() {
                continue;
            }
            // The fit's own standard error assumes independent residuals; where they are not
            // (passes offset by drift, stiffener roots, waviness at the fit's scale) the same fit
            // strays farther on the plate where nothing deviates.
            let key = (radius / fine.cell * 4.0).round() as u32;
            let strays = *calibration.entry(key).or_insert_with(|| {
                let mut s: Vec<f32> = calm
                    .iter()
                    .filter_map(|&c| Some(local_fit(around, c, radius)?.q[0] as f32))
                    .collect();
                if s.len() < cfg.statistics.min_calibration_fits {
                    return 0.0;
                }
                let m = quantile(&mut s, 0.5);
                for v in s.iter_mut() {
                    *v = (*v - m).abs();
                }
                1.4826 * quantile(&mut s, 0.5)
            });
            let Some(depth_se) = clears(fit_se.max(strays)) else {
                continue;
            };
            let depth_uncertainty_m = Z95 * depth_se + unc.registration_m;
            let cut_off = cells.iter().any(|&k| {
                fine.neighbours(k, true)
                    .any(|n| edge[n] && cell_deviation[n] * sign > threshold_m)
            });
            regions.push(Region {
                centre: plate.on_plane(at.x, at.y, coarse.interpolate(reference, at) + depth),
                depth_m: depth,
                area_m2,
                extent_m: [extent.x, extent.y],
                level_of_detection_m,
                depth_uncertainty_m,
                cut_off,
            });
        }
    }

    regions
}

/// Weighted least-squares quadratic through `(offset, value, weight)` samples: its coefficients
/// and the inverse of the normal matrix (the coefficients' covariance per unit variance).
fn fit_quadratic(
    samples: impl Iterator<Item = (Vec2, f32, f32)>,
) -> Option<(Vector6<f64>, Matrix6<f64>)> {
    let mut ata = Matrix6::<f64>::zeros();
    let mut atb = Vector6::<f64>::zeros();
    for (p, v, w) in samples {
        let (a, b) = (p.x as f64, p.y as f64);
        let row = Vector6::new(1.0, a, b, a * a, a * b, b * b);
        ata += row * row.transpose() * w as f64;
        atb += row * (v as f64 * w as f64);
    }
    ata.cholesky().map(|c| (c.solve(&atb), c.inverse()))
}

/// The quadratic's terms at `p`.
fn quadratic_row(p: Vec2) -> Vector6<f64> {
    let (a, b) = (p.x as f64, p.y as f64);
    Vector6::new(1.0, a, b, a * a, a * b, b * b)
}

/// A quadratic through the point deviations around a place: its coefficients (in offsets from
/// the place), their covariance per unit variance, the residuals' robust σ and the radius used.
pub(super) struct LocalFit {
    q: Vector6<f64>,
    inverse: Matrix6<f64>,
    sigma: f32,
}

/// What a local fit is made from: the deformation grid's points and their deviations.
#[derive(Clone, Copy)]
pub(super) struct Around<'a> {
    pub(super) buckets: &'a Buckets,
    pub(super) grid: &'a Grid,
    pub(super) uv: &'a [Vec2],
    pub(super) deviation: &'a [f32],
    /// A local fit takes at least this many points.
    pub(super) min_points: usize,
}

/// The points within `radius` of `c` (grown by a quarter at a time, up to 1 m, until there are
/// `statistics.depth_fit_min_points`), as offsets from `c` with their deviations; and the radius.
fn near_points(at: &Around, c: Vec2, mut radius: f32) -> (Vec<(Vec2, f32)>, f32) {
    let Around {
        buckets,
        grid,
        uv,
        deviation,
        ..
    } = *at;
    let cell = grid.cell_of(c);
    loop {
        let near: Vec<(Vec2, f32)> = grid
            .within(cell, radius + grid.cell)
            .flat_map(|k| buckets.of(k))
            .map(|&i| (uv[i as usize] - c, deviation[i as usize]))
            .filter(|(p, _)| p.length() <= radius)
            .collect();
        if near.len() >= at.min_points || radius >= 1.0 {
            return (near, radius);
        }
        radius *= 1.25;
    }
}

/// The quadratic through `near`, fitted twice, the second time without the points beyond 2.5σ
/// of the first fit (stiffener roots, stray returns).
fn fit_near(near: &[(Vec2, f32)]) -> Option<LocalFit> {
    let value = |q: &Vector6<f64>, p: Vec2| q.dot(&quadratic_row(p)) as f32;
    let mut weights = vec![1.0f32; near.len()];
    let mut fit = None;
    for _ in 0..2 {
        let used = weights.iter().filter(|&&w| w > 0.0).count();
        let (q, inverse) = (used >= 6)
            .then(|| fit_quadratic(near.iter().zip(&weights).map(|(&(p, v), &w)| (p, v, w))))
            .flatten()?;
        let r: Vec<f32> = near
            .iter()
            .map(|&(p, v)| (v - value(&q, p)).abs())
            .collect();
        let sigma = 1.4826 * quantile(&mut r.clone(), 0.5);
        for (w, r) in weights.iter_mut().zip(r) {
            *w = if r <= 2.5 * sigma { 1.0 } else { 0.0 };
        }
        // The residuals of a fit are smaller than the noise by its six terms' share.
        let dof = (used as f32 / (used as f32 - 6.0).max(1.0)).sqrt();
        fit = Some(LocalFit {
            q,
            inverse,
            sigma: sigma * dof,
        });
    }
    fit
}

/// [`fit_near`] of the points around `c` within `radius` (grown as [`near_points`] does).
fn local_fit(at: &Around, c: Vec2, radius: f32) -> Option<LocalFit> {
    fit_near(&near_points(at, c, radius).0)
}

/// The deepest point of a region around its `centre`, its deviation there, that value's
/// standard error and the radius fitted: the extreme of a quadratic through the point deviations
/// within a radius of half the region's (at least `statistics.depth_fit_min_points` of them), or its value at
/// the centre where the extreme falls farther out than half that radius. The standard error is
/// the fit's at that point (the residuals' robust σ through the inverse normal matrix), or the
/// median's where nothing could be fitted.
fn deepest(around: &Around, centre: Vec2, area_m2: f32, sign: f32) -> (Vec2, f32, f32, f32) {
    let c = centre;
    // At least a cell, at most 0.5 m: a sparse scan's cells can be coarser than that, and then
    // the cell wins.
    let radius = (0.5 * (area_m2 / std::f32::consts::PI).sqrt())
        .min(0.5)
        .max(around.grid.cell);
    let (near, radius) = near_points(around, c, radius);
    let Some(LocalFit { q, inverse, sigma }) = fit_near(&near) else {
        let mut v: Vec<f32> = near.iter().map(|&(_, v)| v).collect();
        if v.is_empty() {
            return (c, 0.0, f32::INFINITY, radius);
        }
        let n = v.len() as f32;
        let median = quantile(&mut v, 0.5);
        for x in v.iter_mut() {
            *x = (*x - median).abs();
        }
        let se = MEDIAN_SE * 1.4826 * quantile(&mut v, 0.5) / n.sqrt();
        return (c, median, se, radius);
    };
    let at = |p: Vec2| {
        let row = quadratic_row(p);
        let se = (sigma as f64) * row.dot(&(inverse * row)).max(0.0).sqrt();
        (c + p, q.dot(&row) as f32, se as f32, radius)
    };
    // The extreme: where the gradient vanishes, if the quadratic bends the region's way.
    let (h11, h12, h22) = (2.0 * q[3], q[4], 2.0 * q[5]);
    let det = h11 * h22 - h12 * h12;
    if det > 0.0 && h11 * (sign as f64) < 0.0 {
        let x = (-q[1] * h22 + q[2] * h12) / det;
        let y = (-q[2] * h11 + q[1] * h12) / det;
        let p = Vec2::new(x as f32, y as f32);
        if p.length() <= 0.5 * radius {
            return at(p);
        }
    }
    at(Vec2::ZERO)
}
