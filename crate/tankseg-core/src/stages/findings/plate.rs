//! One plate's deviation map, deformations, double layers and coverage, in its own 2-D
//! coordinates `(a, b)` along the axes `u`, `v` and its signed distance `d` along its normal.
//!
//! The undeformed reference is estimated on cells of `reference_cell_m` from their median
//! distance, in two passes. First, the median of the cells within `reference_radius_m` (3 m),
//! which a dent of radius ≤ 1.5 m does not pull; the points deviating from it beyond the
//! detection threshold (on the finer deformation grid) mark the cells to leave out, with
//! `exclusion_margin_m` around them. Second, the reference is every other cell's own median, and
//! across the left-out cells a thin plate bent through the cells around them (biharmonic
//! continuation). What it removes from the deviation: the plate's offset and tilt from the global
//! fit, scan drift, and whatever shape stays within the threshold (long-wave waviness of
//! centimetres over metres). What it keeps: local deformations beyond the threshold (up to ~1.5 m
//! in radius), and the noise. Waviness under a large deformation cannot be told from it: the
//! continuation bridges it, so its depth carries the waviness there (±1 cm for 1 cm waviness).

use super::grid::Grid;
use super::lod::{self, Uncertainty, MEDIAN_SE, Z95};
use crate::config::FindingsConfig;
use crate::geometry::{quantile, Plane};
use glam::{Vec2, Vec3};
use nalgebra::{Matrix6, Vector6};

/// A plate with the points that lie on it (tank-cloud indices, tank frame).
pub struct PlatePoints {
    pub plane: Plane,
    pub u: Vec3,
    pub v: Vec3,
    /// Labelled as the plate, with normals along its own.
    pub points: Vec<u32>,
    /// Labelled as the plate, with normals facing another way (a face plate's, a stiffener's, or
    /// the plate's own where its neighbours blend another surface into their normals).
    pub facing_away: Vec<u32>,
    /// Where the plate can be: its neighbouring plates' planes as half-planes in its own
    /// coordinates (empty for plates whose outline is not cut).
    pub outline: Vec<HalfPlane>,
    pub ends: Ends,
}

/// Where no deformation is read, besides next to another structure standing on the plate.
#[derive(Clone, Copy, Debug)]
pub struct Ends {
    /// Within this of the border of the plate's points (the structure it stands on), m; at least
    /// `edge_margin_m`.
    pub margin_m: f32,
    /// A stringer deck's: where it is narrower than a deck between where its points end. (A hull
    /// plate's holes are unscanned plating, measured up to their rims.)
    pub open: Option<Open>,
}

#[derive(Clone, Copy, Debug)]
pub struct Open {
    /// Empty regions of the plate's points of at least this area are where it ends, m².
    pub area_m2: f32,
    /// Parts narrower than this between its ends are not the plate, m.
    pub min_width_m: f32,
}

impl PlatePoints {
    /// The points `indices` in the plate's coordinates: in-plane (u, v), and signed distance from
    /// its plane.
    fn project(&self, indices: &[u32], tank_points: &[Vec3]) -> (Vec<Vec2>, Vec<f32>) {
        indices
            .iter()
            .map(|&i| {
                let p = tank_points[i as usize];
                (
                    Vec2::new(p.dot(self.u), p.dot(self.v)),
                    self.plane.signed_distance(p),
                )
            })
            .unzip()
    }
}

/// `normal · (a, b) + offset ≥ 0` in a plate's coordinates: the side of a neighbouring plate's
/// plane the plate lies on.
#[derive(Clone, Copy, Debug)]
pub struct HalfPlane {
    pub normal: Vec2,
    pub offset: f32,
}

impl HalfPlane {
    /// The half-plane of `plane` on `plate` (both tank frame; `u`, `v` the plate's axes),
    /// inside where `plane`'s signed distance is positive; `None` where the planes are parallel.
    pub fn of(plane: &Plane, on: &Plane, u: Vec3, v: Vec3) -> Option<HalfPlane> {
        let normal = Vec2::new(plane.normal.dot(u), plane.normal.dot(v));
        let length = normal.length();
        (length > 0.1).then(|| {
            let origin = -on.d * on.normal;
            HalfPlane {
                normal: normal / length,
                offset: plane.signed_distance(origin) / length,
            }
        })
    }

    fn distance(&self, p: Vec2) -> f32 {
        self.normal.dot(p) + self.offset
    }
}

/// A connected region deviating beyond the threshold.
pub struct Region {
    /// The deepest point, on the deformed plate (tank frame).
    pub centre: Vec3,
    pub depth_m: f32,
    pub area_m2: f32,
    pub extent_m: [f32; 2],
    /// The 95 % level of detection at the deepest point, m.
    pub level_of_detection_m: f32,
    /// ± of `depth_m` at 95 %, m.
    pub depth_uncertainty_m: f32,
    /// Whether it runs on into cells where no deformation is read (next to another structure, a
    /// deck's end): its depth and area are of the part measured, and it may be deeper.
    pub cut_off: bool,
}

/// Where a plate is scanned as two layers.
pub struct DoubleLayer {
    pub centre: Vec3,
    pub separation_m: f32,
    pub area_m2: f32,
}

pub struct Hole {
    pub centre: Vec3,
    pub area_m2: f32,
}

pub struct PlateFindings {
    /// Per point of [`PlatePoints::points`]: the signed deviation, m.
    pub deviation: Vec<f32>,
    pub regions: Vec<Region>,
    pub double_layers: Vec<DoubleLayer>,
    /// The fraction of the plate's outline (the convex hull of its scanned cells) with points.
    pub covered_fraction: f32,
    pub holes: Vec<Hole>,
    /// The detection threshold applied, m.
    pub threshold_m: f32,
    /// The plate's typical 95 % level of detection (the median over its cells), m; NaN without
    /// any cell to measure.
    pub level_of_detection_m: f32,
}

pub fn analyse(plate: &PlatePoints, tank_points: &[Vec3], cfg: &FindingsConfig) -> PlateFindings {
    let (uv, d) = plate.project(&plate.points, tank_points);
    let coarse = Grid::covering(&uv, cfg.reference_cell_m);
    let buckets = coarse.bucket(&uv);
    let values = |k: usize| -> Vec<f32> { buckets.of(k).iter().map(|&i| d[i as usize]).collect() };

    let mut median = vec![f32::NAN; coarse.len()];
    let mut layers: Vec<Option<f32>> = vec![None; coarse.len()];
    for (k, m) in median.iter_mut().enumerate() {
        let n = buckets.of(k).len();
        if n < cfg.statistics.reference_min_points {
            continue;
        }
        let mut v = values(k);
        *m = quantile(&mut v, 0.5);
        if n >= cfg.statistics.layer_test_min_points {
            layers[k] = two_layers(&mut v, cfg);
        }
    }
    let double: Vec<bool> = layers.iter().map(Option::is_some).collect();
    let usable = |k: usize| median[k].is_finite() && !double[k];

    // Pass 1: a wide median.
    let first: Vec<f32> = (0..coarse.len())
        .map(|k| {
            let mut near: Vec<f32> = coarse
                .within(k, cfg.reference_radius_m)
                .filter(|&n| usable(n))
                .map(|n| median[n])
                .collect();
            if near.is_empty() {
                f32::NAN
            } else {
                quantile(&mut near, 0.5)
            }
        })
        .collect();
    // Where the plate deviates from the wide median, on the fine grid: those cells, with a
    // margin, are left out of the reference and bridged.
    let fine = fine_grid(&coarse, &buckets, uv.len(), cfg);
    let fine_buckets = fine.bucket(&uv);
    let (away_uv, away_d) = plate.project(&plate.facing_away, tank_points);
    let edge = edges(&fine, &fine_buckets, &away_uv, plate.ends, cfg);
    // A layer along a wall (a stiffener's web under a deck) is a strip, drift doubles areas:
    // those are reported. Around any doubled patch bigger than a stray cell (a stiffener's flange
    // seen in one cell), 1.5 m wide, the median jumps between the layers where one thins out: no
    // deformation is read there.
    // On a stringer deck, a layer where no deformation is read anyway is the structure that
    // stands there (a wall's longitudinal a few centimetres off the deck), not drift: masking
    // 1.5 m around it would blind the deck across most of its width.
    let explained = |k: usize| plate.ends.open.is_some() && edge[fine.cell_of(coarse.centre(k))];
    let patches = coarse.regions(|k| double[k] && !explained(k), true);
    let mut doubled = vec![false; coarse.len()];
    for &k in patches
        .iter()
        .filter(|c| c.len() >= cfg.statistics.double_min_patch_cells)
        .flatten()
    {
        doubled[k] = true;
    }
    let broad = coarse.erode(&double);
    let double_regions: Vec<Vec<usize>> = patches
        .into_iter()
        .filter(|cells| {
            cells.len() as f32 * coarse.cell_area() >= cfg.double_min_area_m2
                && cells.iter().any(|&k| broad[k])
        })
        .collect();
    let masked_double = coarse.dilate(&doubled, 3);
    // Per point, the distance from a reference (per coarse cell); per fine cell, its median.
    let deviation_from = |reference: &[f32]| -> Vec<f32> {
        uv.iter()
            .zip(&d)
            .map(|(&p, &dk)| dk - coarse.interpolate(reference, p))
            .collect()
    };
    let medians_of = |deviation: &[f32]| {
        let masked = |k: usize| masked_double[coarse.cell_of(fine.centre(k))];
        cell_medians(&fine, &fine_buckets, deviation, masked, cfg)
    };
    let first_cells = medians_of(&deviation_from(&first));
    let first_threshold = threshold(
        first_cells
            .iter()
            .copied()
            .filter(|v| v.is_finite())
            .collect(),
        cfg,
    );
    // On a sparse scan a fine cell holds a handful of points and a broad dent barely clears its
    // threshold there, while each reference cell's median is ~10× steadier: a reference cell that
    // deviates from the wide median beyond its own noise is left out too, or the reference would
    // follow the dent.
    let coarse_residual = |k: usize| median[k] - first[k];
    let coarse_threshold = threshold(
        (0..coarse.len())
            .filter(|&k| usable(k) && first[k].is_finite())
            .map(coarse_residual)
            .collect(),
        cfg,
    );
    let mut deviating: Vec<bool> = (0..coarse.len())
        .map(|k| usable(k) && coarse_residual(k).abs() > coarse_threshold)
        .collect();
    for cells in fine.regions(|k| first_cells[k].abs() > first_threshold, true) {
        if cells.len() as f32 * fine.cell_area() >= cfg.min_area_m2 {
            for k in cells {
                deviating[coarse.cell_of(fine.centre(k))] = true;
            }
        }
    }
    let margin = (cfg.exclusion_margin_m / coarse.cell).ceil() as usize;
    let excluded = coarse.dilate(&deviating, margin);

    // Pass 2: the plate's own cells where it does not deviate, bridged smoothly (biharmonic)
    // across where it does.
    let known: Vec<bool> = (0..coarse.len())
        .map(|k| usable(k) && !excluded[k])
        .collect();
    let mut reference: Vec<f32> = (0..coarse.len())
        .map(|k| {
            if known[k] {
                median[k]
            } else if median[k].is_finite() {
                first[k]
            } else {
                f32::NAN
            }
        })
        .collect();
    bridge(&coarse, &known, &mut reference, cfg.statistics.bridge_iterations);
    let deviation = deviation_from(&reference);
    let cell_deviation = medians_of(&deviation);
    let threshold_m = cfg.detection_threshold_m.unwrap_or_else(|| {
        threshold(
            cell_deviation
                .iter()
                .copied()
                .filter(|v| v.is_finite())
                .collect(),
            cfg,
        )
    });
    let unc = Uncertainty::measure(&lod::Inputs {
        coarse: &coarse,
        buckets: &buckets,
        known: &known,
        median: &median,
        reference: &reference,
        fine: &fine,
        fine_buckets: &fine_buckets,
        deviation: &deviation,
        cell_deviation: &cell_deviation,
        cfg: &cfg.statistics,
    });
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
    let on_plane = |a: f32, b: f32, off: f32| {
        -plate.plane.d * plate.plane.normal + plate.u * a + plate.v * b + plate.plane.normal * off
    };
    let around = Around {
        buckets: &fine_buckets,
        grid: &fine,
        uv: &uv,
        deviation: &deviation,
        min_points: cfg.statistics.depth_fit_min_points,
    };
    let mut regions = Vec::new();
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
            let (at, depth, fit_se, radius) = deepest(&around, centre, area_m2, sign);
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
                (depth.abs() - cfg.statistics.detection_standard_errors * depth_se > level_of_detection_m).then_some(depth_se)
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
                    .filter_map(|&c| Some(local_fit(&around, c, radius)?.q[0] as f32))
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
                centre: on_plane(at.x, at.y, coarse.interpolate(&reference, at) + depth),
                depth_m: depth,
                area_m2,
                extent_m: [extent.x, extent.y],
                level_of_detection_m,
                depth_uncertainty_m,
                cut_off,
            });
        }
    }

    let double_layers = double_regions
        .into_iter()
        .map(|cells| {
            let mut sep: Vec<f32> = cells.iter().filter_map(|&k| layers[k]).collect();
            let centre = cells.iter().map(|&k| coarse.centre(k)).sum::<Vec2>() / cells.len() as f32;
            DoubleLayer {
                centre: on_plane(centre.x, centre.y, median[cells[0]]),
                separation_m: quantile(&mut sep, 0.5),
                area_m2: cells.len() as f32 * coarse.cell_area(),
            }
        })
        .collect();

    // What the scan saw of the plating: its points on the plate, facing its way or not (a
    // point's normal bends near a stiffener's root), but not those standing off it beyond the
    // plating band (a stiffener's flange).
    // (In front of the reference where there is one, of the plane where not.)
    let off = |deviation: f32, d: f32| if deviation.is_finite() { deviation } else { d };
    let facing = uv
        .iter()
        .zip(deviation.iter().zip(&d))
        .map(|(&p, (&dev, &d))| (p, off(dev, d)));
    let away = away_uv
        .iter()
        .zip(&away_d)
        .map(|(&p, &d)| (p, off(d - coarse.interpolate(&reference, p), d)));
    let seen: Vec<Vec2> = facing
        .chain(away)
        .filter(|&(_, off)| off <= cfg.plating_band_m)
        .map(|(p, _)| p)
        .collect();
    // The neighbours' planes, each signed so that the plate's points lie on its inner side.
    let outline: Vec<HalfPlane> = plate
        .outline
        .iter()
        .map(|h| {
            let step = (uv.len() / 4096).max(1);
            let mut inside: Vec<f32> = uv.iter().step_by(step).map(|&p| h.distance(p)).collect();
            if quantile(&mut inside, 0.5) < 0.0 {
                HalfPlane {
                    normal: -h.normal,
                    offset: -h.offset,
                }
            } else {
                *h
            }
        })
        .collect();
    let (covered_fraction, holes) = coverage(&seen, &outline, cfg);
    let holes = holes
        .into_iter()
        .map(|(c, area_m2)| Hole {
            // No cell of a large hole has a reference: its centre is on the fitted plane.
            centre: on_plane(
                c.x,
                c.y,
                Some(coarse.interpolate(&reference, c))
                    .filter(|v| v.is_finite())
                    .unwrap_or(0.0),
            ),
            area_m2,
        })
        .collect();
    PlateFindings {
        deviation,
        regions,
        double_layers,
        covered_fraction,
        holes,
        threshold_m,
        level_of_detection_m: unc.typical_m,
    }
}

/// `detection_sigmas` σ of `residuals` (from their median absolute deviation), never below
/// `min_detection_m`.
fn threshold(mut residuals: Vec<f32>, cfg: &FindingsConfig) -> f32 {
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
fn two_layers(values: &mut [f32], cfg: &FindingsConfig) -> Option<f32> {
    values.sort_unstable_by(f32::total_cmp);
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

/// The deformation grid: `cell_m`, coarser where the scan is sparse, so that a cell holds
/// `min_cell_points` points on average.
fn fine_grid(
    coarse: &Grid,
    buckets: &super::grid::Buckets,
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

/// The median of `values` per cell of `grid` (NaN where a cell holds too few, or `masked`).
fn cell_medians(
    grid: &Grid,
    buckets: &super::grid::Buckets,
    values: &[f32],
    masked: impl Fn(usize) -> bool,
    cfg: &FindingsConfig,
) -> Vec<f32> {
    (0..grid.len())
        .map(|k| {
            let b = buckets.of(k);
            if b.len() < cfg.min_cell_points.min(cfg.statistics.reference_min_points) || masked(k) {
                return f32::NAN;
            }
            let mut v: Vec<f32> = b.iter().map(|&i| values[i as usize]).collect();
            quantile(&mut v, 0.5)
        })
        .collect()
}

/// Fills the finite cells of `values` that are not `known` with the smooth continuation of the
/// known ones: Gauss–Seidel on the biharmonic equation (the shape of a thin plate bent through
/// the known cells), the membrane (mean of the neighbours) where the 13-cell stencil leaves the
/// plate.
fn bridge(grid: &Grid, known: &[bool], values: &mut [f32], iterations: usize) {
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
struct LocalFit {
    q: Vector6<f64>,
    inverse: Matrix6<f64>,
    sigma: f32,
}

/// What a local fit is made from: the deformation grid's points and their deviations.
#[derive(Clone, Copy)]
struct Around<'a> {
    buckets: &'a super::grid::Buckets,
    grid: &'a Grid,
    uv: &'a [Vec2],
    deviation: &'a [f32],
    /// A local fit takes at least this many points.
    min_points: usize,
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

/// Per deformation cell: whether it lies within `edge_margin_m` of the plate's edge where
/// another structure stands on it: a cell where more than `statistics.max_away_share` of the plate's
/// points face another way, next to where the plate's own points end (a free edge's face plate,
/// half its width off the plate; a neighbouring plate at a corner); or near where the plate's
/// points end, as `ends` says. The points there that face the plate's way are the other
/// structure's too, where range noise bends their normals or the structure is parallel: the
/// cells' medians are a mixture, not the plate. (A stiffener's web root within the plate mixes in
/// too, but the plate goes on around it.)
fn edges(
    fine: &Grid,
    buckets: &super::grid::Buckets,
    away: &[Vec2],
    ends: Ends,
    cfg: &FindingsConfig,
) -> Vec<bool> {
    let mut facing_away = vec![0u32; fine.len()];
    for &p in away {
        facing_away[fine.cell_of(p)] += 1;
    }
    // Where the plate's points end: cells without any, most of their neighbours without any
    // either (or beyond the grid); not the odd empty cell along a stiffener's shadow.
    let none = |x: i64, y: i64| {
        x < 0
            || y < 0
            || x >= fine.nx as i64
            || y >= fine.ny as i64
            || buckets.of(y as usize * fine.nx + x as usize).is_empty()
    };
    let empty: Vec<bool> = (0..fine.len())
        .map(|k| {
            let (x, y) = ((k % fine.nx) as i64, (k / fine.nx) as i64);
            let around = (-1..=1)
                .flat_map(|dy| (-1..=1).map(move |dx| (dx, dy)))
                .filter(|&(dx, dy)| (dx, dy) != (0, 0) && none(x + dx, y + dy))
                .count();
            none(x, y) && around >= 4
        })
        .collect();
    let to_empty = lod::distance_to(fine, &empty);
    let mixture: Vec<bool> = (0..fine.len())
        .map(|k| {
            let away = facing_away[k] as f32;
            away > cfg.statistics.max_away_share * (away + buckets.of(k).len() as f32)
        })
        .collect();
    // The grid's own border: beyond it the plate has no points.
    let border: Vec<f32> = (0..fine.len())
        .map(|k| {
            let (x, y) = ((k % fine.nx) as f32, (k / fine.nx) as f32);
            (x + 1.0)
                .min(y + 1.0)
                .min(fine.nx as f32 - x)
                .min(fine.ny as f32 - y)
        })
        .collect();
    // Where the plate's points end altogether it meets the structure it stands on.
    let at_border: Vec<bool> = border.iter().map(|&b| b <= 1.0).collect();
    // With `ends.open`, the parts narrower than the plate between where its points end (its
    // border, its open regions): an opening, erosion then dilation, by half that width.
    let narrow: Vec<bool> = match ends.open {
        None => vec![false; fine.len()],
        Some(open) => {
            let mut open_region = vec![false; fine.len()];
            let min_cells = (open.area_m2 / fine.cell_area()).ceil() as usize;
            for region in fine.regions(|k| empty[k], false) {
                if region.len() >= min_cells {
                    for k in region {
                        open_region[k] = true;
                    }
                }
            }
            let half = 0.5 * open.min_width_m / fine.cell;
            let core: Vec<bool> = lod::distance_to(fine, &open_region)
                .into_iter()
                .zip(&border)
                .zip(&empty)
                .map(|((d, &b), &e)| !e && d.min(b) > half)
                .collect();
            lod::distance_to(fine, &core)
                .into_iter()
                .map(|d| d > half)
                .collect()
        }
    };
    // Next to another structure or the border, within `edge_margin_m`; a wider margin at the
    // border (a stringer deck's) takes a second distance field.
    let next_to: Vec<bool> = (0..fine.len())
        .map(|k| at_border[k] || (mixture[k] && to_empty[k].min(border[k]) <= cfg.statistics.edge_reach_cells))
        .collect();
    let within = |seeds: &[bool], margin_m: f32| -> Vec<bool> {
        let margin = margin_m / fine.cell;
        lod::distance_to(fine, seeds)
            .into_iter()
            .map(|d| d <= margin)
            .collect()
    };
    let mut edge = within(&next_to, cfg.edge_margin_m);
    if ends.margin_m > cfg.edge_margin_m {
        for (e, w) in edge.iter_mut().zip(within(&at_border, ends.margin_m)) {
            *e |= w;
        }
    }
    for (e, n) in edge.iter_mut().zip(narrow) {
        *e |= n;
    }
    edge
}

/// The covered fraction of the plate's outline, and its holes (centre, area): the outline is the
/// convex hull of the cells holding points of `seen`, cut by the neighbouring plates' planes
/// (`outline`: no hole lies beyond where the plate can be, behind the hopper, say); a hole is a
/// connected region of empty cells inside it of at least `min_hole_area_m2`. Its rim cells hold
/// points, yet are on average half in the hole: each contributes half a cell per edge it shares
/// with the hole. (The empty cells alone fell 24 % short of a 5 m² patch's area.)
fn coverage(seen: &[Vec2], outline: &[HalfPlane], cfg: &FindingsConfig) -> (f32, Vec<(Vec2, f32)>) {
    let grid = Grid::covering(seen, cfg.coverage_cell_m);
    let mut occupied = vec![false; grid.len()];
    for &p in seen {
        occupied[grid.cell_of(p)] = true;
    }
    let corners: Vec<Vec2> = (0..grid.len())
        .filter(|&k| occupied[k])
        .flat_map(|k| {
            let c = grid.centre(k);
            let h = grid.cell * 0.5;
            [(-h, -h), (h, -h), (h, h), (-h, h)].map(|(x, y)| c + Vec2::new(x, y))
        })
        .collect();
    let hull = convex_hull(corners);
    let inside: Vec<bool> = (0..grid.len())
        .map(|k| {
            let c = grid.centre(k);
            contains(&hull, c) && outline.iter().all(|h| h.distance(c) >= 0.0)
        })
        .collect();
    let total = inside.iter().filter(|&&i| i).count();
    let covered = (0..grid.len())
        .filter(|&k| inside[k] && occupied[k])
        .count();
    let holes = grid
        .regions(|k| inside[k] && !occupied[k], false)
        .into_iter()
        .map(|cells| {
            let centre = cells.iter().map(|&k| grid.centre(k)).sum::<Vec2>() / cells.len() as f32;
            let rim_edges = cells
                .iter()
                .flat_map(|&k| grid.neighbours(k, false))
                .filter(|&n| inside[n] && occupied[n])
                .count();
            let empty = cells.len() as f32 * grid.cell_area();
            (
                centre,
                empty,
                empty + 0.5 * rim_edges as f32 * grid.cell_area(),
            )
        })
        // What is surely unseen must reach the minimum, not what the rim adds.
        .filter(|&(_, empty, _)| empty >= cfg.min_hole_area_m2)
        .map(|(centre, _, area)| (centre, area))
        .collect();
    (covered as f32 / total.max(1) as f32, holes)
}

/// Counter-clockwise convex hull (Andrew's monotone chain).
fn convex_hull(mut p: Vec<Vec2>) -> Vec<Vec2> {
    p.sort_unstable_by(|a, b| a.x.total_cmp(&b.x).then(a.y.total_cmp(&b.y)));
    p.dedup();
    if p.len() < 3 {
        return p;
    }
    let cross = |o: Vec2, a: Vec2, b: Vec2| (a - o).perp_dot(b - o);
    let mut hull: Vec<Vec2> = Vec::with_capacity(2 * p.len());
    for pass in 0..2 {
        let start = hull.len();
        let points: Box<dyn Iterator<Item = &Vec2>> = if pass == 0 {
            Box::new(p.iter())
        } else {
            Box::new(p.iter().rev())
        };
        for &q in points {
            while hull.len() >= start + 2
                && cross(hull[hull.len() - 2], hull[hull.len() - 1], q) <= 0.0
            {
                hull.pop();
            }
            hull.push(q);
        }
        hull.pop();
    }
    hull
}

fn contains(hull: &[Vec2], q: Vec2) -> bool {
    hull.len() >= 3
        && (0..hull.len())
            .all(|i| (hull[(i + 1) % hull.len()] - hull[i]).perp_dot(q - hull[i]) >= 0.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn two_layers_are_told_from_one_noisy_or_smeared_layer() {
        let cfg = FindingsConfig::default();
        let noise = |i: usize| ((i * 7919) % 1000) as f32 / 1000.0 - 0.5; // uniform ±0.5
        let mut double: Vec<f32> = (0..400)
            .map(|i| noise(i) * 0.05 + if i % 2 == 0 { 0.0 } else { 0.25 })
            .collect();
        let sep = two_layers(&mut double, &cfg).expect("two layers");
        assert!((sep - 0.25).abs() < 0.01, "{sep}");
        let mut single: Vec<f32> = (0..400).map(|i| noise(i) * 0.07).collect();
        assert_eq!(two_layers(&mut single, &cfg), None);
        let mut smear: Vec<f32> = (0..400).map(|i| noise(i) * 0.25).collect();
        assert_eq!(two_layers(&mut smear, &cfg), None);
    }

    /// A 10 × 8 m plate (z = 0, normal +z) sampled every 4 cm with 4 mm Gaussian-like noise, less
    /// the points within `gap` of a centre, with a bell dent of `depth` and 0.8 m radius at
    /// (3, 4) where `depth` is not 0.
    fn plate(depth: f32, gap: Option<(Vec2, f32)>) -> (PlatePoints, Vec<Vec3>, FindingsConfig) {
        let mut state = 0x2545_f491_4f6c_dd1du64;
        let mut uniform = move || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            (state >> 40) as f32 / (1u64 << 24) as f32
        };
        let mut points = Vec::new();
        for i in 0..250 {
            for j in 0..200 {
                let q = Vec2::new(i as f32 * 0.04, j as f32 * 0.04);
                if gap.is_some_and(|(c, r)| q.distance(c) < r) {
                    continue;
                }
                // The sum of four uniforms: near enough Gaussian, σ 4 mm.
                let noise = (0..4).map(|_| uniform() - 0.5).sum::<f32>() * 0.004 * 3f32.sqrt();
                let r = q.distance(Vec2::new(3.0, 4.0));
                let dent = if r < 0.8 {
                    depth * 0.5 * (1.0 + (std::f32::consts::PI * r / 0.8).cos())
                } else {
                    0.0
                };
                points.push(Vec3::new(q.x, q.y, dent + noise));
            }
        }
        let cfg = FindingsConfig::default();
        let p = PlatePoints {
            plane: Plane::from_point_normal(Vec3::ZERO, Vec3::Z),
            u: Vec3::X,
            v: Vec3::Y,
            points: (0..points.len() as u32).collect(),
            facing_away: Vec::new(),
            outline: Vec::new(),
            ends: Ends {
                margin_m: cfg.edge_margin_m,
                open: None,
            },
        };
        (p, points, cfg)
    }

    /// A flat plate: no deformation, the deviation the noise, the plate whole.
    #[test]
    fn a_flat_plate_shows_its_noise_and_nothing_else() {
        let (p, points, cfg) = plate(0.0, None);
        let f = analyse(&p, &points, &cfg);
        assert!(f.regions.is_empty() && f.double_layers.is_empty() && f.holes.is_empty());
        let dev: Vec<f32> = f
            .deviation
            .iter()
            .copied()
            .filter(|d| d.is_finite())
            .collect();
        assert!(dev.len() > points.len() * 9 / 10);
        let rms = (dev.iter().map(|d| d * d).sum::<f32>() / dev.len() as f32).sqrt();
        assert!((0.003..0.006).contains(&rms), "rms {rms}");
        assert!(f.covered_fraction > 0.99);
        assert!(f.level_of_detection_m > 0.0 && f.level_of_detection_m < 0.01);
    }

    /// A 30 mm dent: one region, its depth within its stated ±, its deepest point at the dent's
    /// centre, beyond the level of detection it states.
    #[test]
    fn a_dent_is_found_with_its_depth_and_centre() {
        let (p, points, cfg) = plate(-0.03, None);
        let f = analyse(&p, &points, &cfg);
        assert_eq!(
            f.regions.len(),
            1,
            "{:?}",
            f.regions.iter().map(|r| r.depth_m).collect::<Vec<_>>()
        );
        let r = &f.regions[0];
        assert!(
            (r.depth_m + 0.03).abs() <= r.depth_uncertainty_m,
            "depth {} ± {}",
            r.depth_m,
            r.depth_uncertainty_m
        );
        assert!(
            r.centre.truncate().distance(Vec2::new(3.0, 4.0)) < 0.1,
            "{}",
            r.centre
        );
        assert!(r.depth_m.abs() > r.level_of_detection_m && !r.cut_off);
    }

    /// An unscanned disk of 1 m radius: a hole of its area (π m², its rim cells counting half)
    /// at its place, and the covered fraction less that share of the plate.
    #[test]
    fn a_hole_is_measured_up_to_its_rim() {
        let c = Vec2::new(6.0, 3.0);
        let (p, points, cfg) = plate(0.0, Some((c, 1.0)));
        let f = analyse(&p, &points, &cfg);
        assert_eq!(f.holes.len(), 1);
        let h = &f.holes[0];
        assert!(
            (h.area_m2 / std::f32::consts::PI - 1.0).abs() < 0.08,
            "{} m²",
            h.area_m2
        );
        assert!(h.centre.truncate().distance(c) < 0.1, "{}", h.centre);
        let share = 1.0 - std::f32::consts::PI / 80.0;
        assert!(
            (f.covered_fraction - share).abs() < 0.02,
            "{}",
            f.covered_fraction
        );
        assert!(f.regions.is_empty());
    }

    #[test]
    fn the_convex_hull_bounds_the_outline() {
        let square = [
            (0.0, 0.0),
            (2.0, 0.0),
            (2.0, 2.0),
            (0.0, 2.0),
            (1.0, 1.0),
            (1.0, 0.0),
        ];
        let hull = convex_hull(square.iter().map(|&(x, y)| Vec2::new(x, y)).collect());
        assert_eq!(hull.len(), 4);
        assert!(contains(&hull, Vec2::new(1.5, 0.5)));
        assert!(!contains(&hull, Vec2::new(2.5, 0.5)));
    }
}
