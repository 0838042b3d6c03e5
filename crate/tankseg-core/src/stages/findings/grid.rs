//! A regular grid over a plate's own 2-D coordinates: the cells the reference surface, the
//! deformations, the double surfaces and the coverage are measured on.

use crate::geometry::floor_i32;
use glam::Vec2;

/// No grid holds more cells than this (a plate of 200 m × 200 m at 0.1 m): a degenerate cloud
/// coarsens the grid instead of exhausting memory.
const MAX_CELLS: f32 = 4.0e6;

#[derive(Clone, Copy, Debug)]
pub struct Grid {
    pub min: Vec2,
    pub cell: f32,
    pub nx: usize,
    pub ny: usize,
}

/// The points of a grid sorted by cell: cell `k` holds `order[start[k]..start[k + 1]]`.
pub struct Buckets {
    pub order: Vec<u32>,
    pub start: Vec<u32>,
}

impl Buckets {
    pub fn of(&self, k: usize) -> &[u32] {
        &self.order[self.start[k] as usize..self.start[k + 1] as usize]
    }
}

impl Grid {
    /// The grid of `cell` (or coarser, see [`MAX_CELLS`]) over the bounds of `uv`.
    pub fn covering(uv: impl IntoIterator<Item = Vec2>, cell: f32) -> Grid {
        let (lo, hi) = uv.into_iter().fold(
            (Vec2::splat(f32::MAX), Vec2::splat(f32::MIN)),
            |(lo, hi), p| (lo.min(p), hi.max(p)),
        );
        let size = (hi - lo).max(Vec2::splat(0.0));
        let cell = cell.max(((size.x + cell) * (size.y + cell) / MAX_CELLS).sqrt());
        Grid {
            min: lo,
            cell,
            nx: (size.x / cell) as usize + 1,
            ny: (size.y / cell) as usize + 1,
        }
    }

    /// The grid of cells `cell` over the same extent as `self`.
    pub fn with_cell(&self, cell: f32) -> Grid {
        let size = Vec2::new(self.nx as f32, self.ny as f32) * self.cell;
        let cell = cell.max((size.x * size.y / MAX_CELLS).sqrt());
        Grid {
            min: self.min,
            cell,
            nx: (size.x / cell).ceil().max(1.0) as usize,
            ny: (size.y / cell).ceil().max(1.0) as usize,
        }
    }

    pub fn len(&self) -> usize {
        self.nx * self.ny
    }

    pub fn cell_area(&self) -> f32 {
        self.cell * self.cell
    }

    /// The cell holding `p` (points outside go to the nearest edge cell).
    #[inline]
    pub fn cell_of(&self, p: Vec2) -> usize {
        let q = (p - self.min) / self.cell;
        let x = floor_i32(q.x).clamp(0, self.nx as i32 - 1) as usize;
        let y = floor_i32(q.y).clamp(0, self.ny as i32 - 1) as usize;
        y * self.nx + x
    }

    #[inline]
    pub fn centre(&self, k: usize) -> Vec2 {
        let (x, y) = (k % self.nx, k / self.nx);
        self.min + (Vec2::new(x as f32, y as f32) + 0.5) * self.cell
    }

    /// Sorts point indices `0..uv.len()` by cell (counting sort, stable).
    pub fn bucket(&self, uv: &[Vec2]) -> Buckets {
        let cells: Vec<u32> = uv.iter().map(|&p| self.cell_of(p) as u32).collect();
        let mut start = vec![0u32; self.len() + 1];
        for &c in &cells {
            start[c as usize + 1] += 1;
        }
        for k in 0..self.len() {
            start[k + 1] += start[k];
        }
        let mut next = start.clone();
        let mut order = vec![0u32; uv.len()];
        for (i, &c) in cells.iter().enumerate() {
            order[next[c as usize] as usize] = i as u32;
            next[c as usize] += 1;
        }
        Buckets { order, start }
    }

    /// The cells whose centres are within `radius` of cell `k`'s centre (`k` included).
    pub fn within(&self, k: usize, radius: f32) -> impl Iterator<Item = usize> + '_ {
        let r = (radius / self.cell) as i64;
        let r2 = (radius / self.cell).powi(2);
        let (x, y) = ((k % self.nx) as i64, (k / self.nx) as i64);
        let (nx, ny) = (self.nx as i64, self.ny as i64);
        (-r..=r).flat_map(move |dy| {
            (-r..=r).filter_map(move |dx| {
                let (cx, cy) = (x + dx, y + dy);
                let inside = cx >= 0 && cy >= 0 && cx < nx && cy < ny;
                (inside && (dx * dx + dy * dy) as f32 <= r2).then(|| (cy * nx + cx) as usize)
            })
        })
    }

    /// The neighbours of cell `k`: 4 or, with `diagonal`, 8.
    pub fn neighbours(&self, k: usize, diagonal: bool) -> impl Iterator<Item = usize> + '_ {
        const ALL: [(i64, i64); 8] = [
            (1, 0),
            (-1, 0),
            (0, 1),
            (0, -1),
            (1, 1),
            (1, -1),
            (-1, 1),
            (-1, -1),
        ];
        let (x, y) = ((k % self.nx) as i64, (k / self.nx) as i64);
        let n = if diagonal { 8 } else { 4 };
        ALL[..n].iter().filter_map(move |&(dx, dy)| {
            let (cx, cy) = (x + dx, y + dy);
            (cx >= 0 && cy >= 0 && cx < self.nx as i64 && cy < self.ny as i64)
                .then(|| (cy * self.nx as i64 + cx) as usize)
        })
    }

    /// Connected regions of the cells where `member` holds, each a list of cells in scan order;
    /// connected through edges, and with `diagonal` through corners too.
    pub fn regions(&self, member: impl Fn(usize) -> bool, diagonal: bool) -> Vec<Vec<usize>> {
        let mut seen = vec![false; self.len()];
        let mut out = Vec::new();
        for k in 0..self.len() {
            if seen[k] || !member(k) {
                continue;
            }
            seen[k] = true;
            let mut region = vec![k];
            let mut i = 0;
            while i < region.len() {
                for n in self.neighbours(region[i], diagonal) {
                    if !seen[n] && member(n) {
                        seen[n] = true;
                        region.push(n);
                    }
                }
                i += 1;
            }
            region.sort_unstable();
            out.push(region);
        }
        out
    }

    /// `mask` grown by `cells` cells in every direction.
    pub fn dilate(&self, mask: &[bool], cells: usize) -> Vec<bool> {
        let r = cells as f32 * self.cell + 1e-3;
        (0..self.len())
            .map(|k| self.within(k, r).any(|n| mask[n]))
            .collect()
    }

    /// The cells of `mask` whose eight neighbours are all in it too.
    pub fn erode(&self, mask: &[bool]) -> Vec<bool> {
        (0..self.len())
            .map(|k| {
                mask[k]
                    && self.within(k, 1.5 * self.cell).count() == 9
                    && self.within(k, 1.5 * self.cell).all(|n| mask[n])
            })
            .collect()
    }

    /// Bilinear interpolation of per-cell values (taken at the cell centres) at `p`; NaN cells
    /// are left out, NaN where all four are.
    // Inlined, and its NaN test a select rather than a branch: it runs twice for every plate
    // point (its deviations from the two references).
    #[inline(always)]
    pub fn interpolate(&self, values: &[f32], p: Vec2) -> f32 {
        let q = (p - self.min) / self.cell - 0.5;
        let (x0, y0) = (floor_i32(q.x), floor_i32(q.y));
        let (fx, fy) = (q.x - x0 as f32, q.y - y0 as f32);
        let (last_x, last_y) = (self.nx as i32 - 1, self.ny as i32 - 1);
        // `clamp`, without its check that the grid has cells.
        let (xa, xb) = (
            x0.max(0).min(last_x) as usize,
            (x0 + 1).max(0).min(last_x) as usize,
        );
        let ya = y0.max(0).min(last_y) as usize * self.nx;
        let yb = (y0 + 1).max(0).min(last_y) as usize * self.nx;
        let (mut sum, mut weight) = (0.0, 0.0);
        for (k, w) in [
            (ya + xa, (1.0 - fx) * (1.0 - fy)),
            (ya + xb, fx * (1.0 - fy)),
            (yb + xa, (1.0 - fx) * fy),
            (yb + xb, fx * fy),
        ] {
            let v = values[k];
            let finite = v.is_finite();
            sum = if finite { sum + w * v } else { sum };
            weight = if finite { weight + w } else { weight };
        }
        if weight > 0.0 {
            sum / weight
        } else {
            f32::NAN
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn regions_connect_through_edges_and_optionally_corners() {
        let uv = [Vec2::ZERO, Vec2::new(0.95, 0.95)];
        let g = Grid::covering(uv, 0.1);
        assert_eq!((g.nx, g.ny), (10, 10));
        let on = |k: usize| [0, 1, 11, 22, 99].contains(&k);
        assert_eq!(g.regions(on, false).len(), 3); // {0,1,11}, {22}, {99}
        assert_eq!(g.regions(on, true).len(), 2); // {0,1,11,22}, {99}
        let b = g.bucket(&uv);
        assert_eq!(b.of(0), &[0]);
        assert_eq!(b.of(99), &[1]);
        let values: Vec<f32> = (0..g.len()).map(|k| g.centre(k).x).collect();
        assert!((g.interpolate(&values, Vec2::new(0.42, 0.3)) - 0.42).abs() < 1e-5);
    }
}
