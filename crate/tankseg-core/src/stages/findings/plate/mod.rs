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

mod coverage;
mod depth;
mod edges;
mod reference;

use super::grid::Grid;
use super::lod::{self, Uncertainty};
use crate::config::FindingsConfig;
use crate::geometry::{quantile, quantile_of_sorted, Plane};
use depth::Around;
use edges::edges;
use glam::{Vec2, Vec3};
use reference::{bridge, fine_grid, per_cell, threshold, two_layers};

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

    /// The point at `(a, b)` in the plate's coordinates, `off` along its normal (tank frame).
    fn on_plane(&self, a: f32, b: f32, off: f32) -> Vec3 {
        -self.plane.d * self.plane.normal + self.u * a + self.v * b + self.plane.normal * off
    }
}

/// A plate's maps once its reference is known, what its deformations and coverage are read
/// from: per point (of [`PlatePoints::points`]) its in-plane position, distance from the plane and
/// deviation from the reference; per reference cell (`coarse`) the reference and whether it is the
/// plate's own; per deformation cell (`fine`) the median deviation and whether it is next to
/// another structure.
struct Maps<'a> {
    coarse: &'a Grid,
    fine: &'a Grid,
    uv: &'a [Vec2],
    d: &'a [f32],
    reference: &'a [f32],
    deviation: &'a [f32],
    cell_deviation: &'a [f32],
    edge: &'a [bool],
    known: &'a [bool],
    threshold_m: f32,
    around: Around<'a>,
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
    let (coarse, buckets) = reference::coarse_grid(&uv, cfg);
    let values = |k: usize| -> Vec<f32> { buckets.of(k).iter().map(|&i| d[i as usize]).collect() };

    let mut median = vec![f32::NAN; coarse.len()];
    let mut layers: Vec<Option<f32>> = vec![None; coarse.len()];
    for (k, m) in median.iter_mut().enumerate() {
        let n = buckets.of(k).len();
        if n < cfg.statistics.reference_min_points {
            continue;
        }
        let mut v = values(k);
        if n >= cfg.statistics.layer_test_min_points {
            // The layer test sorts them: the median is then read off.
            layers[k] = two_layers(&mut v, cfg);
            *m = quantile_of_sorted(&v, 0.5);
        } else {
            *m = quantile(&mut v, 0.5);
        }
    }
    let double: Vec<bool> = layers.iter().map(Option::is_some).collect();
    let usable = |k: usize| median[k].is_finite() && !double[k];

    // Pass 1: a wide median.
    let first = reference::wide_median(&coarse, &median, usable, cfg.reference_radius_m);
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
    let (double_regions, masked_double) = doubled(&coarse, &double, explained, cfg);
    // Per point, the distance from a reference (per coarse cell); per fine cell, its median.
    let deviation_from = |reference: &[f32]| -> Vec<f32> {
        uv.iter()
            .zip(&d)
            .map(|(&p, &dk)| dk - coarse.interpolate(reference, p))
            .collect()
    };
    let masked = |k: usize| masked_double[coarse.cell_of(fine.centre(k))];
    let first_cells = per_cell(
        (&fine, &fine_buckets),
        &deviation_from(&first),
        masked,
        cfg,
        (f32::NAN, |v: &mut [f32]| quantile(v, 0.5)),
    );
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
    bridge(
        &coarse,
        &known,
        &mut reference,
        cfg.statistics.bridge_iterations,
    );
    let deviation = deviation_from(&reference);
    // (With their spread, which the level of detection needs.)
    let (cell_deviation, cell_spread): (Vec<f32>, Vec<f32>) = per_cell(
        (&fine, &fine_buckets),
        &deviation,
        masked,
        cfg,
        ((f32::NAN, f32::NAN), lod::cell_median_and_spread),
    )
    .into_iter()
    .unzip();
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
        cell_spread: &cell_spread,
        cfg: &cfg.statistics,
    });
    let maps = Maps {
        coarse: &coarse,
        fine: &fine,
        uv: &uv,
        d: &d,
        reference: &reference,
        deviation: &deviation,
        cell_deviation: &cell_deviation,
        edge: &edge,
        known: &known,
        threshold_m,
        around: Around {
            buckets: &fine_buckets,
            grid: &fine,
            uv: &uv,
            deviation: &deviation,
            min_points: cfg.statistics.depth_fit_min_points,
        },
    };
    let regions = depth::deformations(&maps, &unc, plate, cfg);

    let double_layers = double_layers(&double_regions, &layers, &coarse, &median, plate);

    let (covered_fraction, holes) = coverage::seen(&maps, plate, (&away_uv, &away_d), cfg);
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

/// The plate's doubled patches (reference cells with two layers, `double`, not `explained` by a
/// structure standing there): those to report (from `double_min_area_m2`, broader than a strip),
/// and per reference cell whether no deformation is read there, 1.5 m around any patch bigger
/// than a stray cell.
fn doubled(
    coarse: &Grid,
    double: &[bool],
    explained: impl Fn(usize) -> bool,
    cfg: &FindingsConfig,
) -> (Vec<Vec<usize>>, Vec<bool>) {
    let patches = coarse.regions(|k| double[k] && !explained(k), true);
    let mut doubled = vec![false; coarse.len()];
    for &k in patches
        .iter()
        .filter(|c| c.len() >= cfg.statistics.double_min_patch_cells)
        .flatten()
    {
        doubled[k] = true;
    }
    let broad = coarse.erode(double);
    let double_regions: Vec<Vec<usize>> = patches
        .into_iter()
        .filter(|cells| {
            cells.len() as f32 * coarse.cell_area() >= cfg.double_min_area_m2
                && cells.iter().any(|&k| broad[k])
        })
        .collect();
    let masked_double = coarse.dilate(&doubled, 3);
    (double_regions, masked_double)
}

/// Each reported doubled region as a double layer: its centre, on the plate, and the median
/// separation of its layers.
fn double_layers(
    regions: &[Vec<usize>],
    layers: &[Option<f32>],
    coarse: &Grid,
    median: &[f32],
    plate: &PlatePoints,
) -> Vec<DoubleLayer> {
    regions
        .iter()
        .map(|cells| {
            let mut sep: Vec<f32> = cells.iter().filter_map(|&k| layers[k]).collect();
            let centre = cells.iter().map(|&k| coarse.centre(k)).sum::<Vec2>() / cells.len() as f32;
            DoubleLayer {
                centre: plate.on_plane(centre.x, centre.y, median[cells[0]]),
                separation_m: quantile(&mut sep, 0.5),
                area_m2: cells.len() as f32 * coarse.cell_area(),
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::coverage::{contains, convex_hull};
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
