//! The level of detail of a cloud larger than the GPU point budget: Potree's idea (even samples,
//! denser near the camera) flattened to one grid. The points are grouped by grid cell and
//! shuffled within each cell, so that the first k points of a cell are an even sample of it. At
//! rest the view draws from each cell a share that falls off as the square of the cell's distance
//! from the eye, which keeps the density on screen even, once the cells nearest the eye in view
//! have been taken whole (half the budget). Cells outside the view get a twentieth of their share.
//! The total stays within the budget.

use glam::Vec3;

/// About how many cells the cloud's box is divided into. With few cells, selecting the points is
/// quick at every rest; with many, each near cell is only a few metres across in a tank.
const TARGET_CELLS: f32 = 32_768.0;

/// The share of a cell outside the view, of what it would take in view. It is a sparse sample
/// where the camera does not look, so that turning shows the cloud before the next rest.
const OUTSIDE_VIEW_SHARE: f32 = 0.05;

/// The share of the budget that goes to the cells nearest the eye in view, each drawn whole.
const NEAREST_WHOLE_SHARE: f32 = 0.5;

/// Where the camera is and what it sees.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Eye {
    pub position: Vec3,
    /// Unit.
    pub forward: Vec3,
    /// Half the angle the view's diagonal spans.
    pub half_angle_rad: f32,
}

impl Eye {
    /// The weight of a cell's share: 1 / distance², less outside the view.
    fn weight(&self, c: &Cell) -> f32 {
        let to = c.centre - self.position;
        let d = to.length().max(c.radius);
        let off_axis = to
            .normalize_or_zero()
            .dot(self.forward)
            .clamp(-1.0, 1.0)
            .acos();
        let seen = off_axis <= self.half_angle_rad + (c.radius / d).atan();
        (if seen { 1.0 } else { OUTSIDE_VIEW_SHARE }) / (d * d)
    }
}

struct Cell {
    /// Where the cell's points start in [`Lod::order`], and how many there are.
    start: usize,
    len: usize,
    centre: Vec3,
    /// Half the cell's diagonal: the nearest a cell counts as being, so the camera's own cell is
    /// drawn whole.
    radius: f32,
}

pub struct Lod {
    /// Point indices (finite positions only), cell by cell, shuffled within each cell.
    order: Vec<u32>,
    cells: Vec<Cell>,
}

/// The box of all but the farthest 0.1 % of the points on each side of each axis (from a sample
/// of at most ~65 000): a far outlier would stretch the grid over empty space and leave the tank
/// in a few cells. Points outside go to the box's edge cells.
fn robust_bounds(positions: &[f32]) -> (Vec3, Vec3) {
    let n = positions.len() / 3;
    let step = (n / 65_536).max(1);
    let sample: Vec<Vec3> = positions
        .chunks_exact(3)
        .step_by(step)
        .map(Vec3::from_slice)
        .filter(|p| p.is_finite())
        .collect();
    if sample.is_empty() {
        return (Vec3::ZERO, Vec3::ONE);
    }
    let cut = sample.len() / 1000;
    let axis = |k: usize| {
        let mut v: Vec<f32> = sample.iter().map(|p| p[k]).collect();
        v.sort_unstable_by(f32::total_cmp);
        (v[cut], v[v.len() - 1 - cut])
    };
    let [(x0, x1), (y0, y1), (z0, z1)] = [0, 1, 2].map(axis);
    (Vec3::new(x0, y0, z0), Vec3::new(x1, y1, z1))
}

/// The cells' edge and how many there are along each axis, for a box of `extent`.
fn grid(extent: Vec3) -> (f32, glam::UVec3) {
    let extent = extent.max(Vec3::splat(1e-3));
    let mut edge = (extent.x * extent.y * extent.z / TARGET_CELLS).cbrt();
    // A flat or thin cloud has more cells across its box than its volume says: coarser cells
    // until the count is near the target.
    loop {
        let dims = (extent / edge).ceil().max(Vec3::ONE).as_uvec3();
        if dims.as_dvec3().element_product() <= 2.0 * TARGET_CELLS as f64 {
            return (edge, dims);
        }
        edge *= 1.25;
    }
}

impl Lod {
    /// `positions`: x, y, z per point.
    pub fn new(positions: &[f32]) -> Lod {
        let points = || positions.chunks_exact(3).map(Vec3::from_slice);
        let (lo, hi) = robust_bounds(positions);
        let (edge, dims) = grid(hi - lo);
        let per_edge = 1.0 / edge;
        let cell_of = |p: Vec3| -> Option<usize> {
            if !p.is_finite() {
                return None;
            }
            let c = ((p - lo) * per_edge).as_uvec3().min(dims - 1);
            Some(((c.z * dims.y + c.y) * dims.x + c.x) as usize)
        };
        // Counting sort by cell.
        let n_cells = (dims.x * dims.y * dims.z) as usize;
        let mut starts = vec![0usize; n_cells + 1];
        for c in points().filter_map(cell_of) {
            starts[c + 1] += 1;
        }
        for c in 0..n_cells {
            starts[c + 1] += starts[c];
        }
        let mut fill = starts.clone();
        let mut order = vec![0u32; starts[n_cells]];
        for (i, c) in points().enumerate() {
            if let Some(c) = cell_of(c) {
                order[fill[c]] = i as u32;
                fill[c] += 1;
            }
        }
        let mut rng = crate::order::Shuffler::default();
        let radius = 0.5 * edge * 3f32.sqrt();
        let mut cells = Vec::new();
        for c in 0..n_cells {
            let (start, end) = (starts[c], starts[c + 1]);
            if start == end {
                continue;
            }
            rng.shuffle(&mut order[start..end]);
            let xyz = Vec3::new(
                (c % dims.x as usize) as f32,
                (c / dims.x as usize % dims.y as usize) as f32,
                (c / (dims.x * dims.y) as usize) as f32,
            );
            cells.push(Cell {
                start,
                len: end - start,
                centre: lo + (xyz + 0.5) * edge,
                radius,
            });
        }
        Lod { order, cells }
    }

    /// Points with a finite position: all the view can draw.
    pub fn len(&self) -> usize {
        self.order.len()
    }

    pub fn is_empty(&self) -> bool {
        self.order.is_empty()
    }

    /// At most `budget` point indices to draw from `eye`: from each cell a share of its points
    /// proportional to its weight (1 / distance², less outside the view), all of it where that
    /// share reaches its size. They come in shuffled order, so that any prefix is an even sample
    /// of the selection (the view draws a prefix while the camera moves).
    pub fn select(&self, eye: &Eye, budget: usize) -> Vec<u32> {
        let mut weights: Vec<f32> = self.cells.iter().map(|c| eye.weight(c)).collect();
        // The nearest cells in view first, whole, up to a share of the budget (Potree's priority
        // by distance); weight +∞ marks them.
        let mut nearest: Vec<usize> = (0..self.cells.len()).collect();
        nearest.sort_unstable_by(|&a, &b| weights[b].total_cmp(&weights[a]));
        let mut whole = 0;
        for i in nearest {
            let len = self.cells[i].len;
            if whole + len > (budget as f32 * NEAREST_WHOLE_SHARE) as usize {
                break;
            }
            whole += len;
            weights[i] = f32::INFINITY;
        }
        // Any other cell takes len × min(1, s × weight): find the largest s whose total fits.
        let share = |s: f32, c: &Cell, w: f32| {
            if w.is_infinite() {
                c.len as f32
            } else {
                (c.len as f32 * s * w).min(c.len as f32)
            }
        };
        let total = |s: f32| -> f64 {
            self.cells
                .iter()
                .zip(&weights)
                .map(|(c, &w)| share(s, c, w) as f64)
                .sum()
        };
        // With s = 1 / the smallest weight, every cell is taken whole.
        let full = 1.0
            / weights
                .iter()
                .fold(f32::MAX, |a, &w| a.min(w))
                .max(f32::MIN_POSITIVE);
        let s = if total(full) <= budget as f64 {
            full
        } else {
            let (mut lo, mut hi) = (0f32, full);
            for _ in 0..40 {
                let mid = 0.5 * (lo + hi);
                if total(mid) <= budget as f64 {
                    lo = mid;
                } else {
                    hi = mid;
                }
            }
            lo
        };
        let mut chosen = Vec::with_capacity(budget.min(self.order.len()));
        // Fractions carried from cell to cell: far cells of a few points each still get their
        // share between them.
        let mut carry = 0f32;
        for (c, &w) in self.cells.iter().zip(&weights) {
            let want = share(s, c, w) + carry;
            let k = (want as usize).min(c.len);
            carry = want - k as f32;
            chosen.extend_from_slice(&self.order[c.start..c.start + k]);
        }
        chosen.truncate(budget);
        crate::order::Shuffler::default().shuffle(&mut chosen);
        chosen
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A 40 × 20 × 10 m box filled evenly: 8 points a cubic metre.
    fn box_cloud() -> Vec<f32> {
        let mut p = Vec::new();
        for i in 0..80 {
            for j in 0..40 {
                for k in 0..20 {
                    p.extend([i as f32 * 0.5, j as f32 * 0.5, k as f32 * 0.5]);
                }
            }
        }
        p
    }

    fn looking_along_x(position: Vec3) -> Eye {
        Eye {
            position,
            forward: Vec3::X,
            half_angle_rad: 0.5,
        }
    }

    fn within(positions: &[f32], chosen: &[u32], centre: Vec3, r: f32) -> usize {
        chosen
            .iter()
            .filter(|&&i| Vec3::from_slice(&positions[3 * i as usize..]).distance(centre) < r)
            .count()
    }

    #[test]
    fn every_point_once_and_all_of_them_within_a_large_budget() {
        let mut p = box_cloud();
        p[0] = f32::NAN; // never drawn
        let lod = Lod::new(&p);
        assert_eq!(lod.len(), p.len() / 3 - 1);
        let mut all = lod.select(&looking_along_x(Vec3::new(5.0, 5.0, 5.0)), usize::MAX);
        all.sort_unstable();
        assert_eq!(all, (1..(p.len() / 3) as u32).collect::<Vec<_>>());
    }

    #[test]
    fn a_flat_cloud_gets_no_more_cells_than_a_solid_one() {
        // A 10 km square, flat: by its volume alone, its cells would be 1.5 m and 47 M of them.
        for extent in [
            Vec3::new(1e4, 1e4, 0.0),
            Vec3::new(1e7, 20.0, 25.0),
            Vec3::new(40.0, 20.0, 25.0),
        ] {
            let (_, dims) = grid(extent);
            let cells = dims.as_dvec3().element_product();
            assert!(
                cells <= 2.0 * TARGET_CELLS as f64 && cells >= 0.3 * TARGET_CELLS as f64,
                "{extent}: {dims}"
            );
        }
    }

    #[test]
    fn a_far_outlier_does_not_stretch_the_grid() {
        let mut p = box_cloud();
        p.extend([1e7, 0.0, 0.0]);
        let (lo, hi) = robust_bounds(&p);
        assert!(hi.x < 41.0 && lo.x > -1.0, "{lo} {hi}");
        // The outlier is still drawn, from an edge cell.
        let lod = Lod::new(&p);
        assert_eq!(lod.len(), p.len() / 3);
    }

    #[test]
    fn full_density_near_the_eye_sparser_far_within_the_budget() {
        let p = box_cloud();
        let lod = Lod::new(&p);
        let eye = Vec3::new(20.0, 10.0, 5.0);
        let budget = 8000; // of 64 000
        let chosen = lod.select(&looking_along_x(eye), budget);
        assert!(
            chosen.len() <= budget && chosen.len() > budget * 9 / 10,
            "{}",
            chosen.len()
        );
        let mut sorted = chosen.clone();
        sorted.sort_unstable();
        sorted.dedup();
        assert_eq!(sorted.len(), chosen.len(), "no point twice");
        // In view 2 m ahead: every point (8 a cubic metre).
        let ahead = eye + 2.0 * Vec3::X;
        let near = within(&p, &chosen, ahead, 0.8);
        let near_all = within(&p, &(0..64_000).collect::<Vec<_>>(), ahead, 0.8);
        assert!(near_all > 10);
        assert_eq!(near, near_all);
        // A ball 16 m away in view keeps a fraction of its points.
        let far_centre = Vec3::new(36.0, 10.0, 5.0);
        let far = within(&p, &chosen, far_centre, 2.0);
        let far_all = within(&p, &(0..64_000).collect::<Vec<_>>(), far_centre, 2.0);
        assert!(far > 0 && far * 3 < far_all, "{far} of {far_all}");
        // Any prefix is an even sample of the selection: the first tenth holds about a tenth of
        // the near points.
        let prefix = within(&p, &chosen[..chosen.len() / 10], ahead, 0.8);
        assert!((prefix as f32 - near as f32 / 10.0).abs() < near as f32 / 10.0 * 0.5 + 5.0);
        // Turned around, the same place behind the camera keeps a twentieth as much.
        let behind = Eye {
            forward: Vec3::NEG_X,
            ..looking_along_x(eye)
        };
        let turned = lod.select(&behind, budget);
        let (far, far_behind) = (
            within(&p, &chosen, far_centre, 4.0),
            within(&p, &turned, far_centre, 4.0),
        );
        assert!(far_behind * 4 < far, "{far_behind} behind, {far} in view");
    }
}
