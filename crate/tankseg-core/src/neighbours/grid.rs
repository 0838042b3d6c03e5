//! Construction: the dense voxel grid the search reads. Points are counting-sorted by cell with x
//! running fastest, so a block of cells is a few contiguous runs of points and a search reads
//! flat arrays with no hashing. Cells are about the typical k-th neighbour distance.

use crate::geometry::{floor_i32, robust_box, Tails};
use crate::scatter::scatter_u32;
use glam::{IVec3, Vec3};
use rayon::prelude::*;
use rustc_hash::FxHashMap as HashMap;

/// Cell size as a share of the typical k-th neighbour distance: smaller cells gather candidates for
/// fewer points at a time, larger ones gather more candidates per point (measured on 10 M points:
/// 0.8, 1.2 and 1.5 equally fast).
const CELL_FACTOR: f32 = 0.8;
/// Upper bound on the grid's cells (4 bytes each), for clouds spread over a large volume.
const MAX_CELLS: usize = 32_000_000;

/// The dense grid: `starts[c]..starts[c + 1]` are cell c's points in grid order.
pub struct Grid {
    pub origin: Vec3,
    pub cell: f32,
    pub dims: IVec3,
    starts: Vec<u32>,
}

/// The grid and the order it puts the points in.
pub struct Binned {
    pub grid: Grid,
    /// Input index of the point at each grid position.
    pub order: Vec<u32>,
    /// Points at grid positions `..inside` are in the grid; the rest lie far outside the cloud's
    /// bulk.
    pub inside: usize,
    /// The cells holding more than the `dense` points asked for (cell indices, in order).
    pub dense: Vec<usize>,
}

impl Grid {
    /// Sorts `points` into a grid over their bulk, with a margin of `reach_m` (the farthest a
    /// search looks); `k` sets the cell size. Cells holding more than `dense` points are listed.
    pub fn sort(points: &[Vec3], k: usize, reach_m: f32, dense: usize) -> Binned {
        let n = points.len();
        // The grid spans the cloud's robust span (a stray return a kilometre away must not blow
        // it up).
        let (lo, hi) = robust_box(points, Tails::Span);
        let (lo, hi) = (lo - reach_m, hi + reach_m);
        // Finite even for points at ±f32::MAX.
        let extent = (hi - lo).clamp(Vec3::splat(0.01), Vec3::splat(1e30));
        let cell = grid_cell(
            CELL_FACTOR * typical_kth_distance(points, lo, k, reach_m),
            extent,
        );
        let dims = (extent / cell).ceil().as_ivec3().max(IVec3::ONE);
        let mut grid = Grid {
            origin: lo,
            cell,
            dims,
            starts: Vec::new(),
        };
        let cells = grid.index(dims - 1) + 1;

        // Counting sort by cell, in two levels so that every count array stays in cache: first by
        // z slab (few buckets), then each slab by its cells, slabs in parallel. Points outside the
        // grid go last, as isolated.
        let slab_cells = (dims.x * dims.y) as usize;
        let slabs = dims.z as usize;
        // Each point's cell and z slab (points outside the grid: cell u32::MAX, slab `slabs`).
        let (cell_of, slab_of): (Vec<u32>, Vec<u32>) = points
            .par_iter()
            .map(|p| match grid.coords(*p) {
                Some(c) => (grid.index(c) as u32, c.z as u32),
                None => (u32::MAX, slabs as u32),
            })
            .unzip();
        // Each point's index and cell, by slab (the slabs' sort then reads its points' cells in a
        // run: by index they lie all over the input). Counted and placed by parts of the input in
        // parallel, each part's points after the parts before it in every slab: a stable sort.
        // Parts of at least 64 k points, few enough that their counts by slab stay small (a tall,
        // thin cloud has many slabs): at most 4 M counts.
        let part_len = n
            .div_ceil(((1usize << 22) / (slabs + 1)).max(1))
            .max(1 << 16);
        let mut part_next: Vec<Vec<u32>> = slab_of
            .par_chunks(part_len)
            .map(|part| {
                let mut count = vec![0u32; slabs + 1];
                for &z in part {
                    count[z as usize] += 1;
                }
                count
            })
            .collect();
        let mut slab_start = vec![0usize; slabs + 2];
        for z in 0..=slabs {
            let mut at = slab_start[z];
            for next in &mut part_next {
                (at, next[z]) = (at + next[z] as usize, at as u32);
            }
            slab_start[z + 1] = at;
        }
        let placed = |value: &(dyn Fn(usize) -> u32 + Sync)| {
            let writes = slab_of.par_chunks(part_len).zip(&part_next).enumerate();
            scatter_u32(
                n,
                0,
                writes.flat_map_iter(|(p, (part, next))| {
                    let mut next = next.clone();
                    part.iter().enumerate().map(move |(j, &z)| {
                        let slot = &mut next[z as usize];
                        *slot += 1;
                        (*slot - 1, value(p * part_len + j))
                    })
                }),
            )
        };
        let by_slab = placed(&|i| i as u32);
        let cell_by_slab = placed(&|i| cell_of[i]);
        drop((cell_of, slab_of, part_next));
        let inside = slab_start[slabs];
        let mut order = vec![0u32; n];
        order[inside..].copy_from_slice(&by_slab[inside..]);
        let mut starts = vec![0u32; cells + 1];
        starts[cells] = inside as u32;
        // Each slab: its run of `order` and its cells' starts, disjoint slices, sorted in parallel.
        let mut order_parts: Vec<&mut [u32]> = Vec::with_capacity(slabs);
        let mut rest = &mut order[..inside];
        for z in 0..slabs {
            let (part, tail) = rest.split_at_mut(slab_start[z + 1] - slab_start[z]);
            order_parts.push(part);
            rest = tail;
        }
        let dense_cells: Vec<Vec<usize>> = starts[..cells]
            .par_chunks_mut(slab_cells)
            .zip(order_parts)
            .enumerate()
            .map(|(z, (st, out))| {
                let run = slab_start[z]..slab_start[z + 1];
                let (members, cells_of) = (&by_slab[run.clone()], &cell_by_slab[run]);
                let base = z * slab_cells;
                let first = slab_start[z] as u32;
                if members.is_empty() {
                    st.fill(first);
                    return Vec::new();
                }
                let mut count = vec![0u32; slab_cells];
                for &c in cells_of {
                    count[c as usize - base] += 1;
                }
                // One pass over the slab's cells (most of them empty): each cell's start, the
                // dense ones, and each count turned into the cell's next free slot.
                let (mut full, mut running) = (Vec::new(), 0u32);
                for (c, (s, n)) in st.iter_mut().zip(&mut count).enumerate() {
                    if *n as usize > dense {
                        full.push(base + c);
                    }
                    *s = first + running;
                    (running, *n) = (running + *n, running);
                }
                for (&i, &c) in members.iter().zip(cells_of) {
                    let slot = &mut count[c as usize - base];
                    out[*slot as usize] = i;
                    *slot += 1;
                }
                full
            })
            .collect();
        grid.starts = starts;
        Binned {
            grid,
            order,
            inside,
            dense: dense_cells.into_iter().flatten().collect(),
        }
    }

    /// Grid positions of cell `c`'s points, by its index.
    pub fn points_of_cell(&self, c: usize) -> std::ops::Range<usize> {
        self.starts[c] as usize..self.starts[c + 1] as usize
    }

    /// The cell holding `p`, if the grid does.
    pub fn coords(&self, p: Vec3) -> Option<IVec3> {
        let q = (p - self.origin) / self.cell;
        let c = IVec3::new(floor_i32(q.x), floor_i32(q.y), floor_i32(q.z));
        let inside = c.cmpge(IVec3::ZERO).all() && c.cmplt(self.dims).all();
        inside.then_some(c)
    }

    /// The cell of a point relative to the grid's origin, unclamped.
    pub fn cell_of(&self, p: Vec3) -> IVec3 {
        ((p - self.origin) / self.cell).floor().as_ivec3()
    }

    #[inline]
    pub fn index(&self, c: IVec3) -> usize {
        ((c.z as usize * self.dims.y as usize) + c.y as usize) * self.dims.x as usize + c.x as usize
    }

    /// Grid positions of the points of the cells from `lo.x` to `hi.x` on row (y, z): one run.
    #[inline]
    pub fn row(&self, lo_x: i32, hi_x: i32, y: i32, z: i32) -> std::ops::Range<usize> {
        let from = self.starts[self.index(IVec3::new(lo_x, y, z))] as usize;
        let to = self.starts[self.index(IVec3::new(hi_x, y, z)) + 1] as usize;
        from..to
    }

    /// Grid positions of cell `c`'s points.
    pub fn cell_points(&self, c: IVec3) -> std::ops::Range<usize> {
        self.row(c.x, c.x, c.y, c.z)
    }

    /// The grid position of the point of `sorted` (the points in grid order) nearest to `p`, with
    /// its squared distance, searched ring by ring of cells around `p` up to `rings` rings: exact
    /// where that point lies within `rings` cells' width of `p`. A ring is searched only while it
    /// can hold a point nearer than the nearest yet, and a cell only if it can.
    pub fn nearest(&self, sorted: &[Vec3], p: Vec3, rings: i32) -> Option<(f32, usize)> {
        let q = (p - self.origin) / self.cell;
        let c = IVec3::new(floor_i32(q.x), floor_i32(q.y), floor_i32(q.z));
        let f = q - c.as_vec3();
        // How far `p` is from cell c + d along one axis.
        let gap = |d: i32, f: f32| match d.signum() {
            -1 => (f + (-d - 1) as f32) * self.cell,
            1 => (1.0 - f + (d - 1) as f32) * self.cell,
            _ => 0.0,
        };
        let mut best: Option<(f32, usize)> = None;
        for ring in 0..=rings.max(0) {
            let reach = (ring - 1).max(0) as f32 * self.cell;
            if best.is_some_and(|(d2, _)| d2 <= reach * reach) {
                break;
            }
            for dz in -ring..=ring {
                for dy in -ring..=ring {
                    for dx in -ring..=ring {
                        if dx.abs().max(dy.abs()).max(dz.abs()) != ring {
                            continue;
                        }
                        let near2 =
                            gap(dx, f.x).powi(2) + gap(dy, f.y).powi(2) + gap(dz, f.z).powi(2);
                        if best.is_some_and(|(d2, _)| near2 >= d2) {
                            continue;
                        }
                        let cell = c + IVec3::new(dx, dy, dz);
                        if cell.cmplt(IVec3::ZERO).any() || cell.cmpge(self.dims).any() {
                            continue;
                        }
                        for j in self.cell_points(cell) {
                            let d2 = sorted[j].distance_squared(p);
                            if best.is_none_or(|(b2, _)| d2 < b2) {
                                best = Some((d2, j));
                            }
                        }
                    }
                }
            }
        }
        best
    }

    /// The k-th neighbour distance the density around cell `c` suggests: its points and its
    /// neighbours' spread over a surface crossing them.
    pub fn local_kth(&self, c: IVec3, k: usize, reach_m: f32) -> f32 {
        let lo = (c - 1).max(IVec3::ZERO);
        let hi = (c + 1).min(self.dims - 1);
        let mut count = 0;
        for z in lo.z..=hi.z {
            for y in lo.y..=hi.y {
                count += self.row(lo.x, hi.x, y, z).len();
            }
        }
        kth_distance_on_surface(count as f32, 3.0 * self.cell, k, reach_m)
    }
}

/// The cell edge: `wanted`, or larger where that many cells would exceed [`MAX_CELLS`]. Counted
/// per axis in f64: a thin extent (1e12 m × 20 m × 1 cm) passes a volume bound while one axis
/// alone would need more cells than an i32 holds.
fn grid_cell(wanted: f32, extent: Vec3) -> f32 {
    let e = extent.as_dvec3();
    let mut cell = (wanted as f64).max((e.x * e.y * e.z / MAX_CELLS as f64).cbrt());
    while (e / cell).ceil().max(glam::DVec3::ONE).element_product() > MAX_CELLS as f64 {
        cell *= 1.25;
    }
    cell as f32
}

/// Picks the typical k-th neighbour distance: the points-weighted median density, measured on a
/// trial grid (drone scans vary a lot in density), turned into the radius holding about k points.
fn typical_kth_distance(points: &[Vec3], origin: Vec3, k: usize, reach_m: f32) -> f32 {
    const TRIAL_CELL_M: f32 = 0.25;
    let mut counts: HashMap<IVec3, u32> = HashMap::default();
    let stride = (points.len() / 500_000).max(1);
    for p in points.iter().step_by(stride) {
        *counts
            .entry(((*p - origin) / TRIAL_CELL_M).floor().as_ivec3())
            .or_default() += 1;
    }
    let mut occupancy: Vec<u32> = counts.into_values().collect();
    occupancy.sort_unstable();
    // Points-weighted median: the occupancy the middle point sits in.
    let total: u64 = occupancy.iter().map(|&c| c as u64).sum();
    let mut acc = 0u64;
    let mut median = 1u32;
    for &c in &occupancy {
        acc += c as u64;
        if acc * 2 >= total {
            median = c;
            break;
        }
    }
    kth_distance_on_surface(median as f32 * stride as f32, TRIAL_CELL_M, k, reach_m).max(0.005)
}

/// The k-th neighbour distance on a surface that puts `count` points in a cube of `edge_m`: the
/// radius of the disc holding k + 1 of them (a surface crossing a cube covers ~1.3 of its face
/// area on average), at most `reach_m`.
fn kth_distance_on_surface(count: f32, edge_m: f32, k: usize, reach_m: f32) -> f32 {
    let density_per_m2 = count / (1.3 * edge_m * edge_m);
    (((k + 1) as f32) / (std::f32::consts::PI * density_per_m2))
        .sqrt()
        .min(reach_m)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Strays at ±1e12 m along one axis of a flat patch: the cell count is capped per axis, not
    /// only by volume (the volume bound let one axis ask for more cells than an i32 holds, and the
    /// grid then asked for 8.4 GB).
    #[test]
    fn a_thin_extent_with_far_strays_stays_within_the_cell_cap() {
        let mut points: Vec<Vec3> = (0..20_000)
            .map(|i| Vec3::new((i % 200) as f32 * 0.1, (i / 200) as f32 * 0.1, 0.0))
            .collect();
        for i in 0..40 {
            let far = if i % 2 == 0 { 1e12 } else { -1e12 };
            points.push(Vec3::new(far, 5.0, 0.0));
        }
        let binned = Grid::sort(&points, 10, 0.75, usize::MAX);
        let d = binned.grid.dims.as_dvec3();
        assert!(
            d.x * d.y * d.z <= MAX_CELLS as f64 * 1.01,
            "{}",
            binned.grid.dims
        );
        assert_eq!(binned.order.len(), points.len());
    }

    #[test]
    fn the_cell_grows_until_every_axis_fits() {
        let extent = Vec3::new(2e12, 20.0, 0.01);
        let cell = grid_cell(0.05, extent);
        let d = (extent.as_dvec3() / cell as f64).ceil();
        assert!(d.x * d.y.max(1.0) * d.z.max(1.0) <= MAX_CELLS as f64);
        // An ordinary tank keeps the cell asked for.
        assert_eq!(grid_cell(0.3, Vec3::new(40.0, 20.0, 25.0)), 0.3);
    }
}
