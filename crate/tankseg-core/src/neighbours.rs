//! One k-nearest-neighbour pass over the whole cloud, giving both what statistical outlier removal
//! needs (the mean distance to the k nearest neighbours) and a surface normal (the smallest principal
//! axis of the same k neighbours).
//!
//! The index is a hashed voxel grid, not a kd-tree: the points are sorted by cell so that every cell's
//! candidates are gathered once into a contiguous buffer and shared by all its points, and the
//! distance loop runs over flat arrays. The search is exact: a cell's block of (2r+1)³ cells holds
//! every point within r cell sizes of any of its points, so a k-th distance within that radius is the
//! true one; points for which it is not are searched again with a larger r (sparse regions, outliers).

use crate::geometry::smallest_eigenvector;
use crate::progress::{Progress, Stage, WorkCounter};
use glam::Vec3;
use rayon::prelude::*;
use rustc_hash::FxHashMap as HashMap;

/// The largest block radius searched, in cells. Points still short of k neighbours there are isolated
/// by any standard; their missing neighbours count as lying at that radius.
const MAX_RING: i32 = 3;
/// See [`NeighbourStats::on_surface`]: a plane has variation 0, an isotropic blob 1/3.
const PLANAR_VARIATION: f32 = 0.05;
const PLANAR_OFFSET: f32 = 0.2;

/// Per point: mean distance to its k nearest neighbours, the neighbourhood's unit normal (NaN where
/// the neighbourhood is degenerate), and whether the point lies on the plane its neighbours form.
pub struct NeighbourStats {
    pub mean_distance: Vec<f32>,
    pub normals: Vec<Vec3>,
    /// The neighbours are planar (surface variation below `PLANAR_VARIATION`) and the point sits on
    /// their plane (off it by less than `PLANAR_OFFSET` of the mean neighbour distance): a sparse
    /// stretch of a real surface rather than an isolated return.
    pub on_surface: Vec<bool>,
    /// The grid cell size used, metres (reported for diagnostics).
    pub cell_size_m: f32,
}

type CellKey = u64;

fn cell_coords(p: Vec3, origin: Vec3, inv_cell: f32) -> [i32; 3] {
    let q = (p - origin) * inv_cell;
    [q.x.floor() as i32, q.y.floor() as i32, q.z.floor() as i32]
}

fn key(c: [i32; 3]) -> CellKey {
    // 21 bits per axis; coordinates are non-negative and bounded by the caller.
    ((c[0] as u64) << 42) | ((c[1] as u64) << 21) | (c[2] as u64)
}

/// Picks a cell size so that a typical point has about k neighbours within one cell size: then most
/// points are answered from their 27-cell block. The typical density is measured, not assumed, on a
/// trial grid (points-weighted median occupancy), since drone scans vary a lot in density.
fn choose_cell_size(points: &[Vec3], origin: Vec3, k: usize) -> f32 {
    const TRIAL_CELL_M: f32 = 0.25;
    let mut counts: HashMap<CellKey, u32> = HashMap::default();
    let stride = (points.len() / 2_000_000).max(1);
    for p in points.iter().step_by(stride) {
        *counts.entry(key(cell_coords(*p, origin, 1.0 / TRIAL_CELL_M))).or_default() += 1;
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
    // A surface crossing a cube covers ~1.3 of its face area on average.
    let density_per_m2 = (median as f32 * stride as f32) / (1.3 * TRIAL_CELL_M * TRIAL_CELL_M);
    let radius = ((1.2 * (k + 1) as f32) / (std::f32::consts::PI * density_per_m2)).sqrt();
    radius.clamp(0.01, 2.0)
}

/// Computes [`NeighbourStats`] for every point. Deterministic whatever the thread count.
pub fn neighbour_stats(points: &[Vec3], k: usize, progress: &dyn Progress) -> Option<NeighbourStats> {
    let n = points.len();
    let (min, max) = points
        .par_iter()
        .fold(|| (Vec3::INFINITY, Vec3::NEG_INFINITY), |(a, b), p| (a.min(*p), b.max(*p)))
        .reduce(|| (Vec3::INFINITY, Vec3::NEG_INFINITY), |(a, b), (c, d)| (a.min(c), b.max(d)));
    let centroid = points.par_iter().map(|p| p.as_dvec3()).sum::<glam::DVec3>() / n.max(1) as f64;
    let centroid = centroid.as_vec3();
    let mut cell = choose_cell_size(points, min, k);
    // Keep cell coordinates within 21 bits (with room for the search ring).
    let extent = (max - min).max_element();
    cell = cell.max(extent / ((1 << 20) as f32));
    let origin = min - Vec3::splat(cell * (MAX_RING + 1) as f32);
    let inv = 1.0 / cell;

    // Sort points by cell.
    let mut order: Vec<(CellKey, u32)> =
        points.par_iter().enumerate().map(|(i, p)| (key(cell_coords(*p, origin, inv)), i as u32)).collect();
    order.par_sort_unstable();
    let sorted: Vec<Vec3> = order.par_iter().map(|&(_, i)| points[i as usize]).collect();
    let mut cells: Vec<(CellKey, u32, u32)> = Vec::new(); // key, start, end in `sorted`
    let mut start = 0usize;
    for i in 1..=n {
        if i == n || order[i].0 != order[start].0 {
            cells.push((order[start].0, start as u32, i as u32));
            start = i;
        }
    }
    let lookup: HashMap<CellKey, u32> = cells.iter().enumerate().map(|(ci, c)| (c.0, ci as u32)).collect();
    let counter = WorkCounter::new(progress, Stage::Neighbours, n);

    let per_cell: Vec<Vec<(f32, Vec3, bool)>> = cells
        .par_iter()
        .map(|&(ckey, s, e)| {
            if counter.cancelled() {
                return Vec::new();
            }
            let c = [(ckey >> 42) as i32, ((ckey >> 21) & 0x1f_ffff) as i32, (ckey & 0x1f_ffff) as i32];
            let mut out = vec![(f32::NAN, Vec3::NAN, false); (e - s) as usize];
            let mut pending: Vec<usize> = (0..(e - s) as usize).collect();
            let mut block = Block::default();
            let mut scratch = Scratch::default();
            let mut ring = 1;
            while !pending.is_empty() {
                block.gather(&sorted, &cells, &lookup, c, ring);
                let last = ring == MAX_RING;
                pending.retain(|&j| {
                    let p = sorted[s as usize + j];
                    // Every point within this distance of p is in the block: p's distance to the
                    // block's nearest face (at least ring × cell, as p is in the centre cell).
                    let cell_lo = Vec3::new(c[0] as f32, c[1] as f32, c[2] as f32);
                    let lo = (cell_lo - ring as f32) * cell + origin;
                    let hi = (cell_lo + (ring + 1) as f32) * cell + origin;
                    let radius = (p - lo).min(hi - p).min_element().max(ring as f32 * cell);
                    match block.query(j, p, k, radius, last, &mut scratch) {
                        Some(res) => {
                            out[j] = res;
                            false
                        }
                        None => true,
                    }
                });
                ring += 1;
            }
            counter.add((e - s) as usize);
            out
        })
        .collect();
    if counter.cancelled() {
        return None;
    }

    let mut mean_distance = vec![0f32; n];
    let mut normals = vec![Vec3::NAN; n];
    let mut on_surface = vec![false; n];
    for (sorted_i, (md, normal, planar)) in per_cell.into_iter().flatten().enumerate() {
        let orig = order[sorted_i].1 as usize;
        mean_distance[orig] = md;
        on_surface[orig] = planar;
        // Orient toward the centroid: inside a tank that is the inward side of every wall.
        normals[orig] = if normal.dot(centroid - points[orig]) < 0.0 { -normal } else { normal };
    }
    Some(NeighbourStats { mean_distance, normals, on_surface, cell_size_m: cell })
}

/// The candidate points of one block of cells, as flat arrays.
#[derive(Default)]
struct Block {
    x: Vec<f32>,
    y: Vec<f32>,
    z: Vec<f32>,
    /// Where the centre cell's points start in the block.
    centre_start: usize,
}

/// Reused buffers of one thread's queries.
#[derive(Default)]
struct Scratch {
    /// (squared distance bits, block index) of the candidates within the block's radius.
    near: Vec<(u32, u32)>,
}

impl Block {
    fn gather(
        &mut self,
        sorted: &[Vec3],
        cells: &[(CellKey, u32, u32)],
        lookup: &HashMap<CellKey, u32>,
        c: [i32; 3],
        ring: i32,
    ) {
        self.x.clear();
        self.y.clear();
        self.z.clear();
        for dx in -ring..=ring {
            for dy in -ring..=ring {
                for dz in -ring..=ring {
                    let Some(&ci) = lookup.get(&key([c[0] + dx, c[1] + dy, c[2] + dz])) else { continue };
                    if (dx, dy, dz) == (0, 0, 0) {
                        self.centre_start = self.x.len();
                    }
                    let (_, s, e) = cells[ci as usize];
                    for p in &sorted[s as usize..e as usize] {
                        self.x.push(p.x);
                        self.y.push(p.y);
                        self.z.push(p.z);
                    }
                }
            }
        }
    }

    /// The k nearest neighbours of the centre cell's `j`-th point `p` among the block. `None` when
    /// the k-th distance may exceed `radius` (the answer may not be exact) and this is not the last ring.
    fn query(&self, j: usize, p: Vec3, k: usize, radius: f32, last: bool, s: &mut Scratch) -> Option<(f32, Vec3, bool)> {
        let me = self.centre_start + j;
        let n = self.x.len();
        let found = k.min(n - 1);
        if found == 0 {
            return last.then_some((radius, Vec3::NAN, false));
        }
        // Only candidates within the block's radius can be exact answers: compact them, branch-free.
        let r2 = radius * radius;
        s.near.clear();
        s.near.resize(n, (0, 0));
        // A plain slice, so the loop keeps its pointer and length in registers.
        let near: &mut [(u32, u32)] = &mut s.near;
        let mut m = 0usize;
        for (i, ((x, y), z)) in self.x.iter().zip(&self.y).zip(&self.z).enumerate() {
            let d2 = (x - p.x) * (x - p.x) + (y - p.y) * (y - p.y) + (z - p.z) * (z - p.z);
            near[m] = (d2.to_bits(), i as u32);
            m += ((d2 <= r2) & (i != me)) as usize;
        }
        if m < found {
            if !last {
                return None;
            }
            // Last ring: take the nearest available wherever they are.
            m = 0;
            for (i, ((x, y), z)) in self.x.iter().zip(&self.y).zip(&self.z).enumerate() {
                let d2 = (x - p.x) * (x - p.x) + (y - p.y) * (y - p.y) + (z - p.z) * (z - p.z);
                near[m] = (d2.to_bits(), i as u32);
                m += (i != me) as usize;
            }
        }
        let near = &mut near[..m];
        // Non-negative floats order like their bits; ties broken by block order.
        if found < m {
            near.select_nth_unstable(found - 1);
        }
        let mut sum_d = 0f32;
        let mut sum = Vec3::ZERO;
        let mut sq = [0f32; 6];
        for &(d2, i) in &near[..found] {
            sum_d += f32::from_bits(d2).sqrt();
            let q = Vec3::new(self.x[i as usize], self.y[i as usize], self.z[i as usize]) - p;
            sum += q;
            sq[0] += q.x * q.x;
            sq[1] += q.x * q.y;
            sq[2] += q.x * q.z;
            sq[3] += q.y * q.y;
            sq[4] += q.y * q.z;
            sq[5] += q.z * q.z;
        }
        let taken = found;
        // Neighbours missing on the last ring count as lying at its radius: a lower bound that still
        // marks isolated points as outliers.
        let mean = (sum_d + (k - taken) as f32 * radius) / k as f32;
        let t = taken as f32;
        let m = sum / t;
        let cov = [
            sq[0] / t - m.x * m.x,
            sq[1] / t - m.x * m.y,
            sq[2] / t - m.x * m.z,
            sq[3] / t - m.y * m.y,
            sq[4] / t - m.y * m.z,
            sq[5] / t - m.z * m.z,
        ];
        let (normal, planar) = match smallest_eigenvector(cov).filter(|_| taken >= 3) {
            // m is the neighbours' centroid relative to p: n·m is p's distance to their plane.
            Some((n, variation)) => (n, variation < PLANAR_VARIATION && n.dot(m).abs() < PLANAR_OFFSET * mean),
            None => (Vec3::NAN, false),
        };
        Some((mean, normal, planar))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::progress::Silent;

    fn brute_force_mean(points: &[Vec3], i: usize, k: usize) -> f32 {
        let mut d: Vec<f32> =
            points.iter().enumerate().filter(|&(j, _)| j != i).map(|(_, q)| q.distance(points[i])).collect();
        d.sort_by(f32::total_cmp);
        d[..k].iter().sum::<f32>() / k as f32
    }

    #[test]
    fn matches_brute_force_on_a_noisy_plane_with_outliers() {
        let mut pts = Vec::new();
        let mut s = 12345u64;
        let mut rnd = || {
            s = s.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            (s >> 40) as f32 / (1u64 << 24) as f32
        };
        for _ in 0..4000 {
            pts.push(Vec3::new(rnd() * 4.0, rnd() * 4.0, rnd() * 0.01));
        }
        for _ in 0..20 {
            pts.push(Vec3::new(rnd() * 4.0, rnd() * 4.0, 1.0 + rnd() * 3.0));
        }
        let k = 20;
        let stats = neighbour_stats(&pts, k, &Silent).unwrap();
        for i in (0..pts.len()).step_by(37) {
            let expect = brute_force_mean(&pts, i, k);
            let got = stats.mean_distance[i];
            if i < 4000 {
                assert!((got - expect).abs() < 1e-4, "point {i}: {got} vs {expect}");
                let n = stats.normals[i];
                assert!(n.z.abs() > 0.99, "normal {n}");
            } else {
                // Isolated points: a lower bound that still stands far above the surface points.
                assert!(got <= expect + 1e-4 && got > 0.2, "outlier {i}: {got} vs {expect}");
            }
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
        let stats = neighbour_stats(&pts, 10, &Silent).unwrap();
        for (p, n) in pts.iter().zip(&stats.normals) {
            let expect = if p.x < 1.0 { 1.0 } else { -1.0 };
            assert!((n.x - expect).abs() < 1e-3, "{p} {n}");
        }
    }
}
