//! One k-nearest-neighbour pass over the whole cloud, giving both what statistical outlier removal
//! needs (the mean distance to the k nearest neighbours) and a surface normal (the smallest principal
//! axis of the same k neighbours).
//!
//! The index is a dense voxel grid, not a kd-tree: points are counting-sorted by cell with x running
//! fastest, so a cube of cells is a few contiguous runs of points and a search reads flat arrays
//! with no hashing and no copying. Cells are small (below the typical k-th neighbour distance),
//! and each point searches the cube of cells its previous neighbour in memory needed, so the cube
//! stays tight around its own neighbourhood whatever the density.
//!
//! The search is exact: every point within the distance from p to the cube's nearest face is in the
//! cube, so a k-th distance within it is the true one; otherwise the k-th distance found bounds the
//! true one, and one more search with a cube that large settles it.

use crate::geometry::{floor_i32, smallest_eigenvector};
use crate::progress::{Progress, Stage, WorkCounter};
use glam::{IVec3, Vec3};
use rayon::prelude::*;
use rustc_hash::FxHashMap as HashMap;

/// Farthest a search reaches, m. A point with fewer than k neighbours within it is isolated by any
/// standard; its missing neighbours count as lying at this distance.
const MAX_REACH_M: f32 = 0.75;
/// Cell size as a share of the typical k-th neighbour distance (measured: 0.7–1.0 are equally
/// fast; smaller cells mean more rows per cube, larger ones more candidates).
const CELL_FACTOR: f32 = 0.8;
/// Upper bound on the grid's cells (4 bytes each), for clouds spread over a large volume.
const MAX_CELLS: usize = 32_000_000;
/// See [`NeighbourStats::on_surface`]: a plane has variation 0, an isotropic blob 1/3.
const PLANAR_VARIATION: f32 = 0.05;
const PLANAR_OFFSET: f32 = 0.2;

/// Per point: mean distance to its k nearest neighbours (infinite for points far outside the cloud's
/// bulk), the neighbourhood's unit normal (NaN where the neighbourhood is degenerate), and whether
/// the point lies on the plane its neighbours form.
/// All per-point vectors are in grid order: entry j is about input point `order[j]` (grid order keeps
/// neighbours close in memory for every later stage too).
pub struct NeighbourStats {
    pub order: Vec<u32>,
    pub mean_distance: Vec<f32>,
    pub normals: Vec<Vec3>,
    /// The neighbours are planar (surface variation below `PLANAR_VARIATION`) and the point sits on
    /// their plane (off it by less than `PLANAR_OFFSET` of the mean neighbour distance): a sparse
    /// stretch of a real surface rather than an isolated return.
    pub on_surface: Vec<bool>,
}

/// Mean neighbour distance, normal, on-surface flag.
type Answer = (f32, Vec3, bool);

/// Picks the typical k-th neighbour distance: the points-weighted median density, measured on a
/// trial grid (drone scans vary a lot in density), turned into the radius holding about k points.
fn typical_kth_distance(points: &[Vec3], origin: Vec3, k: usize) -> f32 {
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
    // A surface crossing a cube covers ~1.3 of its face area on average.
    let density_per_m2 = (median as f32 * stride as f32) / (1.3 * TRIAL_CELL_M * TRIAL_CELL_M);
    (((k + 1) as f32) / (std::f32::consts::PI * density_per_m2))
        .sqrt()
        .clamp(0.005, MAX_REACH_M)
}

/// The dense grid: `starts[c]..starts[c + 1]` are cell c's points in the sorted arrays.
struct Grid {
    origin: Vec3,
    cell: f32,
    dims: IVec3,
    starts: Vec<u32>,
}

impl Grid {
    fn coords(&self, p: Vec3) -> Option<IVec3> {
        let q = (p - self.origin) / self.cell;
        let c = IVec3::new(floor_i32(q.x), floor_i32(q.y), floor_i32(q.z));
        let inside = c.cmpge(IVec3::ZERO).all() && c.cmplt(self.dims).all();
        inside.then_some(c)
    }

    #[inline]
    fn index(&self, c: IVec3) -> usize {
        ((c.z as usize * self.dims.y as usize) + c.y as usize) * self.dims.x as usize + c.x as usize
    }
}

/// Computes [`NeighbourStats`] for every point. Deterministic whatever the thread count.
pub fn neighbour_stats(
    points: &[Vec3],
    k: usize,
    progress: &dyn Progress,
) -> Option<NeighbourStats> {
    let n = points.len();
    let centroid =
        (points.par_iter().map(|p| p.as_dvec3()).sum::<glam::DVec3>() / n.max(1) as f64).as_vec3();
    // The grid spans the cloud's bulk (a stray return a kilometre away must not blow it up).
    let stride = (n / 500_000).max(1);
    let bound = |axis: usize, q: f32| {
        let mut v: Vec<f32> = points.iter().step_by(stride).map(|p| p[axis]).collect();
        crate::geometry::quantile(&mut v, q)
    };
    let lo = Vec3::new(bound(0, 0.0005), bound(1, 0.0005), bound(2, 0.0005)) - MAX_REACH_M;
    let hi = Vec3::new(bound(0, 0.9995), bound(1, 0.9995), bound(2, 0.9995)) + MAX_REACH_M;
    let extent = (hi - lo).max(Vec3::splat(0.01));
    let mut cell = CELL_FACTOR * typical_kth_distance(points, lo, k);
    cell = cell.max((extent.x * extent.y * extent.z / MAX_CELLS as f32).cbrt());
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
    let cell_of: Vec<u32> = points
        .par_iter()
        .map(|p| grid.coords(*p).map_or(u32::MAX, |c| grid.index(c) as u32))
        .collect();
    let slab_of = |c: u32| {
        if c == u32::MAX {
            slabs
        } else {
            c as usize / slab_cells
        }
    };
    let mut slab_start = vec![0usize; slabs + 2];
    for &c in &cell_of {
        slab_start[slab_of(c) + 1] += 1;
    }
    for z in 1..slab_start.len() {
        slab_start[z] += slab_start[z - 1];
    }
    let mut by_slab = vec![0u32; n];
    let mut next = slab_start.clone();
    for (i, &c) in cell_of.iter().enumerate() {
        let slot = &mut next[slab_of(c)];
        by_slab[*slot] = i as u32;
        *slot += 1;
    }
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
    starts[..cells]
        .par_chunks_mut(slab_cells)
        .zip(order_parts)
        .enumerate()
        .for_each(|(z, (st, out))| {
            let members = &by_slab[slab_start[z]..slab_start[z + 1]];
            let base = z * slab_cells;
            let mut count = vec![0u32; slab_cells + 1];
            for &i in members {
                count[cell_of[i as usize] as usize - base + 1] += 1;
            }
            for c in 1..count.len() {
                count[c] += count[c - 1];
            }
            for (c, s) in st.iter_mut().enumerate() {
                *s = (slab_start[z] as u32) + count[c];
            }
            for &i in members {
                let slot = &mut count[cell_of[i as usize] as usize - base];
                out[*slot as usize] = i;
                *slot += 1;
            }
        });
    drop((cell_of, by_slab));
    grid.starts = starts;
    let xs: Vec<f32> = order.par_iter().map(|&i| points[i as usize].x).collect();
    let ys: Vec<f32> = order.par_iter().map(|&i| points[i as usize].y).collect();
    let zs: Vec<f32> = order.par_iter().map(|&i| points[i as usize].z).collect();
    let sorted = Sorted {
        x: &xs,
        y: &ys,
        z: &zs,
    };

    let counter = WorkCounter::new(progress, Stage::Neighbours, n);
    let mut mean_distance = vec![f32::INFINITY; n];
    let mut normals = vec![Vec3::NAN; n];
    let mut on_surface = vec![false; n];
    const CHUNK: usize = 4096;
    mean_distance[..inside]
        .par_chunks_mut(CHUNK)
        .zip(normals[..inside].par_chunks_mut(CHUNK))
        .zip(on_surface[..inside].par_chunks_mut(CHUNK))
        .enumerate()
        .for_each(|(chunk, ((md, nrm), flat))| {
            if counter.cancelled() {
                return;
            }
            let mut scratch = Scratch {
                hint: 2.0 * cell,
                near: Vec::new(),
                cube: (IVec3::ONE, IVec3::ZERO),
                rows: Vec::new(),
            };
            for j in 0..md.len() {
                let i = chunk * CHUNK + j;
                let p = Vec3::new(xs[i], ys[i], zs[i]);
                let c = grid.coords(p).expect("sorted inside points are inside");
                let (mean, normal, planar) = search(&grid, &sorted, i, p, c, k, &mut scratch);
                md[j] = mean;
                flat[j] = planar;
                // Orient toward the centroid: inside a tank that is the inward side of every wall.
                nrm[j] = if normal.dot(centroid - p) < 0.0 {
                    -normal
                } else {
                    normal
                };
            }
            counter.add(md.len());
        });
    if counter.cancelled() {
        return None;
    }
    Some(NeighbourStats {
        order,
        mean_distance,
        normals,
        on_surface,
    })
}

/// The points in grid order, as flat arrays.
struct Sorted<'a> {
    x: &'a [f32],
    y: &'a [f32],
    z: &'a [f32],
}

/// Reused state of one thread's searches.
struct Scratch {
    /// The previous point's k-th distance: the next point, its neighbour in memory, needs about as
    /// large a cube.
    hint: f32,
    /// Candidates packed as `squared distance bits << 32 | sorted index`: non-negative floats order
    /// like their bits, so one integer compare orders them (ties by index).
    near: Vec<u64>,
    /// The current cube (lowest and highest cell) and its runs of points.
    cube: (IVec3, IVec3),
    rows: Vec<(u32, u32)>,
}

#[inline]
fn pack(d2: f32, index: usize) -> u64 {
    ((d2.to_bits() as u64) << 32) | index as u64
}

#[inline]
fn distance2(e: u64) -> f32 {
    f32::from_bits((e >> 32) as u32)
}

#[inline]
fn index(e: u64) -> usize {
    (e & 0xffff_ffff) as usize
}

/// The first cut is this factor × the previous point's k-th distance.
const HINT_MARGIN: f32 = 1.2;

/// The k nearest neighbours of sorted point `i` at `p` in cell `c`, and what they say.
fn search(
    grid: &Grid,
    pts: &Sorted,
    i: usize,
    p: Vec3,
    c: IVec3,
    k: usize,
    s: &mut Scratch,
) -> Answer {
    let f = grid.cell;
    let max_r = (MAX_REACH_M / f).ceil() as i32;
    let mut r = ((s.hint / f).ceil() as i32).clamp(1, max_r);
    loop {
        let lo = (c - r).max(IVec3::ZERO);
        let hi = (c + r).min(grid.dims - 1);
        // Every point within `reach` of p is in the cube (a side clamped at the grid's edge has none
        // beyond it).
        let lo_face = grid.origin + lo.as_vec3() * f;
        let hi_face = grid.origin + (hi + 1).as_vec3() * f;
        let mut reach = MAX_REACH_M.max(r as f32 * f) * 4.0;
        for a in 0..3 {
            if c[a] - r >= 0 {
                reach = reach.min(p[a] - lo_face[a]);
            }
            if c[a] + r < grid.dims[a] {
                reach = reach.min(hi_face[a] - p[a]);
            }
        }
        // The cube's rows of cells along x, each a contiguous run of points (the previous point,
        // usually in the same cell, often needed the very same cube).
        if s.cube != (lo, hi) {
            s.cube = (lo, hi);
            s.rows.clear();
            for z in lo.z..=hi.z {
                for y in lo.y..=hi.y {
                    let from = grid.starts[grid.index(IVec3::new(lo.x, y, z))] as usize;
                    let to = grid.starts[grid.index(IVec3::new(hi.x, y, z)) + 1] as usize;
                    if from < to {
                        s.rows.push((from as u32, to as u32));
                    }
                }
            }
        }
        let rows = &s.rows;
        let total: usize = rows.iter().map(|&(a, b)| (b - a) as usize).sum();
        s.near.resize(total.max(s.near.len()), 0);
        let near: &mut [u64] = &mut s.near;
        let reach2 = reach * reach;
        let isolated = r >= max_r;
        // First only the candidates a little beyond the previous point's k-th distance: few enough
        // to select from cheaply (selection is branchy and costs far more per element than this
        // pass); if the hint was off, or the point is isolated, everything within reach.
        let cut2 = (s.hint * HINT_MARGIN).powi(2).min(reach2);
        let mut m = within(rows, pts, p, i, cut2, near);
        if m < k && (cut2 < reach2 || isolated) {
            m = within(rows, pts, p, i, reach2, near);
        }
        if m >= k || isolated {
            let near = &mut near[..m];
            let count = k.min(m);
            if count > 0 && count < m {
                near.select_nth_unstable(count - 1);
                s.hint = distance2(near[count - 1]).sqrt(); // the selection put the k-th last
            } else if count > 0 {
                s.hint = near
                    .iter()
                    .map(|&e| distance2(e))
                    .fold(0.0, f32::max)
                    .sqrt();
            }
            let missing_at = if m >= k {
                reach
            } else {
                reach.min(MAX_REACH_M)
            };
            return describe(&near[..count], pts, p, k, missing_at);
        }
        // Fewer than k within reach: grow the cube (in big steps when nearly empty).
        r = if m * 4 < k { r * 2 } else { r + 1 }.min(max_r);
    }
}

/// Packs into `near` the candidates of `rows` within `cut2` (squared) of `p`, except `p` itself
/// (sorted index `me`); returns how many.
fn within(
    rows: &[(u32, u32)],
    pts: &Sorted,
    p: Vec3,
    me: usize,
    cut2: f32,
    near: &mut [u64],
) -> usize {
    let mut m = 0usize;
    for &(from, to) in rows {
        let (from, to) = (from as usize, to as usize);
        let (xs, ys, zs) = (&pts.x[from..to], &pts.y[from..to], &pts.z[from..to]);
        for t in 0..xs.len() {
            let (dx, dy, dz) = (xs[t] - p.x, ys[t] - p.y, zs[t] - p.z);
            let d2 = dx * dx + dy * dy + dz * dz;
            near[m] = pack(d2, from + t);
            m += (d2 <= cut2) as usize;
        }
    }
    // Never its own neighbour (it is within any cut: its distance is 0).
    if let Some(at) = near[..m].iter().position(|&e| index(e) == me) {
        near.swap(at, m - 1);
        m -= 1;
    }
    m
}

/// Mean distance, normal and on-surface flag from the (up to k) nearest; missing neighbours (an
/// isolated point) count as lying at `missing_at`: a lower bound that still marks it an outlier.
fn describe(nearest: &[u64], pts: &Sorted, p: Vec3, k: usize, missing_at: f32) -> Answer {
    let taken = nearest.len().min(k);
    let mut sum_d = 0f32;
    let mut sum = Vec3::ZERO;
    let mut sq = [0f32; 6];
    for &e in &nearest[..taken] {
        sum_d += distance2(e).sqrt();
        let j = index(e);
        let q = Vec3::new(pts.x[j], pts.y[j], pts.z[j]) - p;
        sum += q;
        sq[0] += q.x * q.x;
        sq[1] += q.x * q.y;
        sq[2] += q.x * q.z;
        sq[3] += q.y * q.y;
        sq[4] += q.y * q.z;
        sq[5] += q.z * q.z;
    }
    let mean = (sum_d + (k - taken) as f32 * missing_at) / k as f32;
    if taken < 3 {
        return (mean, Vec3::NAN, false);
    }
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
    match smallest_eigenvector(cov) {
        // m is the neighbours' centroid relative to p: n·m is p's distance to their plane.
        Some((n, variation)) => (
            mean,
            n,
            variation < PLANAR_VARIATION && n.dot(m).abs() < PLANAR_OFFSET * mean,
        ),
        None => (mean, Vec3::NAN, false),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::progress::Silent;

    /// Position in grid order of each input point.
    fn input_order(stats: &NeighbourStats) -> Vec<usize> {
        let mut at = vec![0; stats.order.len()];
        for (j, &i) in stats.order.iter().enumerate() {
            at[i as usize] = j;
        }
        at
    }

    fn brute_force_mean(points: &[Vec3], i: usize, k: usize) -> f32 {
        let mut d: Vec<f32> = points
            .iter()
            .enumerate()
            .filter(|&(j, _)| j != i)
            .map(|(_, q)| q.distance(points[i]))
            .collect();
        d.sort_by(f32::total_cmp);
        d[..k].iter().sum::<f32>() / k as f32
    }

    #[test]
    fn matches_brute_force_on_a_noisy_plane_with_outliers() {
        let mut pts = Vec::new();
        let mut s = 12345u64;
        let mut rnd = || {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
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
        let at = input_order(&stats);
        for i in (0..pts.len()).step_by(37) {
            let expect = brute_force_mean(&pts, i, k);
            let got = stats.mean_distance[at[i]];
            if i < 4000 {
                assert!((got - expect).abs() < 1e-4, "point {i}: {got} vs {expect}");
                let n = stats.normals[at[i]];
                assert!(n.z.abs() > 0.99, "normal {n}");
            } else {
                // Isolated points: a lower bound that still stands far above the surface points.
                assert!(
                    got <= expect + 1e-4 && got > 0.2,
                    "outlier {i}: {got} vs {expect}"
                );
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
        for (&i, n) in stats.order.iter().zip(&stats.normals) {
            let p = pts[i as usize];
            let expect = if p.x < 1.0 { 1.0 } else { -1.0 };
            assert!((n.x - expect).abs() < 1e-3, "{p} {n}");
        }
    }
}
