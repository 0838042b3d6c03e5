//! The extent of a fitted plate: which parts of its plane it actually covers, as an occupancy grid
//! in the plane's own 2-D coordinates. Labels are assigned from planes *within* their footprints, so
//! a webframe's plane does not paint the stringer decks it crosses, nor the bulkhead its own plane.

use crate::geometry::{floor_i32, Plane};
use glam::{Vec2, Vec3};
use rustc_hash::FxHashSet;

#[derive(Clone, Debug)]
pub struct Footprint {
    u: Vec3,
    v: Vec3,
    /// 1 / the cell's side: a point's cell is found by a product, not a division (asked several
    /// times for each of ten million points; exact for the default 0.5 m).
    per_m: f32,
    cells: Cells,
}

/// The occupied cells: a bitmap over their bounds, or, where the bounds are far larger than the
/// cells in them (coplanar points kilometres apart), the set of cells.
#[derive(Clone, Debug)]
enum Cells {
    Dense {
        min: (i32, i32),
        size: (i32, i32),
        occupied: Vec<bool>,
    },
    Sparse(FxHashSet<(i32, i32)>),
}

/// Most cells a footprint's bitmap spans (16 MB): a plate of 1000 m × 1000 m at 0.25 m.
const MAX_DENSE_CELLS: i64 = 16 << 20;

impl Footprint {
    /// In-plane axes of `plane` (fixed by its normal, so any caller gets the same coordinates).
    pub fn axes(plane: &Plane) -> (Vec3, Vec3) {
        plane.normal.any_orthonormal_pair()
    }

    pub fn project(plane: &Plane, p: Vec3) -> Vec2 {
        let (u, v) = Self::axes(plane);
        Vec2::new(p.dot(u), p.dot(v))
    }

    /// The cells holding `support` points that are connected (8-neighbourhood) to a cell holding a
    /// `seed` point, dilated by one cell. Seeds are a structure's verified inliers; support points are
    /// every point on its plane, so the footprint reaches into the bands where detection did not look
    /// (next to the hull) without jumping to unrelated coplanar parts.
    pub fn grow(plane: &Plane, cell: f32, seeds: &[Vec3], support: &[Vec3]) -> Footprint {
        let to_cell = Self::cells(plane, cell);
        let seeds: Vec<(i32, i32)> = seeds.iter().map(|&p| to_cell(p)).collect();
        let support: Vec<(i32, i32)> = support.iter().map(|&p| to_cell(p)).collect();
        Self::grow_cells(plane, cell, &seeds, [support.as_slice()])
    }

    /// The footprint cell of a point, for [`Footprint::grow_cells`].
    pub fn cells(plane: &Plane, cell: f32) -> impl Fn(Vec3) -> (i32, i32) {
        let (u, v) = Self::axes(plane);
        let per_m = 1.0 / cell;
        move |p| (floor_i32(p.dot(u) * per_m), floor_i32(p.dot(v) * per_m))
    }

    /// [`Footprint::grow`] from the cells of the seeds and of the support (in parts, as the
    /// threads that found them left them).
    pub fn grow_cells<'a>(
        plane: &Plane,
        cell: f32,
        seeds: &[(i32, i32)],
        support: impl IntoIterator<Item = &'a [(i32, i32)]> + Clone,
    ) -> Footprint {
        let (u, v) = Self::axes(plane);
        let support = || support.clone().into_iter().flatten().copied();
        let footprint = |cells| Footprint {
            u,
            v,
            per_m: 1.0 / cell,
            cells,
        };
        if seeds.is_empty() {
            return footprint(Cells::Sparse(FxHashSet::default()));
        }
        let (mut lo, mut hi) = ((i32::MAX, i32::MAX), (i32::MIN, i32::MIN));
        for c in seeds.iter().copied().chain(support()) {
            lo = (lo.0.min(c.0), lo.1.min(c.1));
            hi = (hi.0.max(c.0), hi.1.max(c.1));
        }
        // One cell of margin for the dilation; i64, as the bounds may span all of i32.
        let size = (hi.0 as i64 - lo.0 as i64 + 3, hi.1 as i64 - lo.1 as i64 + 3);
        // The bitmap's margin must not run past i32's ends either (cells of points a world away).
        let at_end = [lo.0, lo.1].contains(&i32::MIN) || [hi.0, hi.1].contains(&i32::MAX);
        if at_end || size.0.saturating_mul(size.1) > MAX_DENSE_CELLS {
            return footprint(Cells::Sparse(grow_sparse(seeds, support())));
        }
        let min = (lo.0 - 1, lo.1 - 1);
        let size = (size.0 as i32, size.1 as i32);
        let idx = |c: (i32, i32)| ((c.1 - min.1) * size.0 + (c.0 - min.0)) as usize;
        let mut support_cells = vec![false; (size.0 * size.1) as usize];
        for c in support().chain(seeds.iter().copied()) {
            support_cells[idx(c)] = true;
        }
        let mut reached = vec![false; support_cells.len()];
        let mut stack: Vec<(i32, i32)> = Vec::new();
        for &c in seeds {
            if !reached[idx(c)] {
                reached[idx(c)] = true;
                stack.push(c);
            }
        }
        while let Some(c) = stack.pop() {
            for n in around(c) {
                if n.0 < min.0 || n.1 < min.1 || n.0 >= min.0 + size.0 || n.1 >= min.1 + size.1 {
                    continue;
                }
                let i = idx(n);
                if support_cells[i] && !reached[i] {
                    reached[i] = true;
                    stack.push(n);
                }
            }
        }
        let mut occupied = reached.clone();
        for y in 0..size.1 {
            for x in 0..size.0 {
                if reached[(y * size.0 + x) as usize] {
                    for (nx, ny) in around((x, y)) {
                        if nx >= 0 && ny >= 0 && nx < size.0 && ny < size.1 {
                            occupied[(ny * size.0 + nx) as usize] = true;
                        }
                    }
                }
            }
        }
        footprint(Cells::Dense {
            min,
            size,
            occupied,
        })
    }

    #[inline]
    pub fn contains(&self, p: Vec3) -> bool {
        let c = (
            floor_i32(p.dot(self.u) * self.per_m),
            floor_i32(p.dot(self.v) * self.per_m),
        );
        match &self.cells {
            Cells::Dense {
                min,
                size,
                occupied,
            } => {
                let (x, y) = (c.0 as i64 - min.0 as i64, c.1 as i64 - min.1 as i64);
                x >= 0
                    && y >= 0
                    && x < size.0 as i64
                    && y < size.1 as i64
                    && occupied[(y * size.0 as i64 + x) as usize]
            }
            Cells::Sparse(cells) => cells.contains(&c),
        }
    }
}

/// A cell and its eight neighbours (saturating at i32's ends).
fn around(c: (i32, i32)) -> impl Iterator<Item = (i32, i32)> {
    (-1..=1).flat_map(move |dy| {
        (-1..=1).map(move |dx| (c.0.saturating_add(dx), c.1.saturating_add(dy)))
    })
}

/// [`Footprint::grow_cells`] on a set of cells: memory in the number of cells, not their bounds.
fn grow_sparse(
    seeds: &[(i32, i32)],
    support: impl Iterator<Item = (i32, i32)>,
) -> FxHashSet<(i32, i32)> {
    let support: FxHashSet<(i32, i32)> = support.chain(seeds.iter().copied()).collect();
    let mut reached: FxHashSet<(i32, i32)> = seeds.iter().copied().collect();
    let mut stack: Vec<(i32, i32)> = reached.iter().copied().collect();
    while let Some(c) = stack.pop() {
        for n in around(c) {
            if support.contains(&n) && reached.insert(n) {
                stack.push(n);
            }
        }
    }
    reached.iter().flat_map(|&c| around(c)).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn seeds_a_world_apart_neither_overflow_nor_merge() {
        let plane = Plane::from_point_normal(Vec3::ZERO, Vec3::Z);
        let seeds = [
            Vec3::new(-1e30, -1e30, 0.0),
            Vec3::new(1e30, 1e30, 0.0),
            Vec3::ZERO,
        ];
        let f = Footprint::grow(&plane, 0.5, &seeds, &seeds);
        for p in seeds {
            assert!(f.contains(p), "{p}");
        }
        assert!(!f.contains(Vec3::new(10.0, 10.0, 0.0)));
        let edge = [Vec3::new(1e30, 0.0, 0.0), Vec3::new(1e30, 0.5, 0.0)];
        let f = Footprint::grow(&plane, 0.5, &edge, &edge);
        assert!(edge.iter().all(|&p| f.contains(p)));
    }

    #[test]
    fn grows_from_seeds_only_into_connected_support() {
        let plane = Plane::from_point_normal(Vec3::ZERO, Vec3::Z);
        let seeds: Vec<Vec3> = (0..10)
            .map(|i| Vec3::new(i as f32 * 0.1, 0.0, 0.0))
            .collect();
        let mut support: Vec<Vec3> = (0..40)
            .map(|i| Vec3::new(0.0, i as f32 * 0.1, 0.0))
            .collect();
        support.push(Vec3::new(20.0, 20.0, 0.0)); // coplanar but not connected
        let f = Footprint::grow(&plane, 0.5, &seeds, &support);
        assert!(f.contains(Vec3::new(0.0, 3.5, 0.0)));
        assert!(f.contains(Vec3::new(0.5, 0.0, 0.0)));
        assert!(!f.contains(Vec3::new(20.0, 20.0, 0.0)));
        assert!(!f.contains(Vec3::new(5.0, 5.0, 0.0)));
    }

    /// Coplanar support 30 km away (or at i32's ends) spans more cells than memory holds: the
    /// footprint keeps the cells it reaches, not their bounds.
    #[test]
    fn far_coplanar_points_cost_no_more_than_their_cells() {
        let plane = Plane::from_point_normal(Vec3::ZERO, Vec3::Z);
        let seeds: Vec<Vec3> = (0..10)
            .map(|i| Vec3::new(i as f32 * 0.1, 0.0, 0.0))
            .collect();
        for far in [30_000.0, 1e12, -3e38] {
            let support = vec![Vec3::new(far, far, 0.0), Vec3::new(0.0, 0.3, 0.0)];
            let f = Footprint::grow(&plane, 0.25, &seeds, &support);
            assert!(f.contains(Vec3::new(0.5, 0.0, 0.0)), "{far}");
            assert!(f.contains(Vec3::new(0.0, 0.3, 0.0)), "{far}");
            assert!(!f.contains(Vec3::new(far, far, 0.0)), "{far}");
            assert!(matches!(f.cells, Cells::Sparse(_)), "{far}");
        }
    }
}
