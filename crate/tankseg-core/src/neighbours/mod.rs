//! One k-nearest-neighbour pass over the whole cloud, giving both what statistical outlier removal
//! needs (the mean distance to the k nearest neighbours) and a surface normal (the smallest principal
//! axis of the same k neighbours). What the numbers mean for a tank (which way a normal points,
//! which sparse points are a surface) is preprocessing's to say.
//!
//! In three parts, as a spatial index is usually split: [`grid`] builds the index (a dense voxel
//! grid, counting-sorted), [`search`] answers the points of one cell at a time, [`sums`] turns a
//! point's k nearest into its statistics. The same grid answers the other query the pipeline makes,
//! the nearest point to a point of another cloud ([`NearestIndex`], for labelling every point of a
//! scan from its segmented sample).
//!
//! The search is exact: a cell's candidates hold every point within R of each point of the cell,
//! so a point with at least k of them within R has its true k nearest among them. The few with
//! fewer are searched again with a larger R, up to the query's reach.
//!
//! Its work per point is bounded whatever the input: points that coincide (within the query's
//! quantum, far below any scanner's range noise) beyond k + 1 of them are not searched; each takes
//! the answer of the point it coincides with ([`NeighbourStats::copies`]). N copies of one point
//! would otherwise cost N² distances.

mod grid;
mod search;
mod sums;

use crate::geometry::floor_i32;
use crate::progress::{Progress, Stage, WorkCounter};
use glam::Vec3;
use grid::Grid;
use rayon::prelude::*;
use search::{search_cell, Avx2, Out, Points, Scratch};

/// What is asked of the search.
pub struct Query<'a> {
    /// Neighbours per point.
    pub k: usize,
    /// Farthest a neighbour is looked for, m: a point with fewer than k within it has its missing
    /// neighbours counted at this distance.
    pub reach_m: f32,
    /// The caller's test of a point's neighbourhood, kept per point as
    /// [`NeighbourStats::on_surface`].
    pub on_surface: &'a (dyn Fn(&Neighbourhood) -> bool + Sync),
    /// Points in one cube of this side are coincident: beyond k + 1 of them, they are copies.
    pub quantum_m: f32,
}

/// What the search measured about one point's k nearest neighbours.
#[derive(Clone, Copy, Debug)]
pub struct Neighbourhood {
    /// Mean distance to them, m.
    pub mean_distance: f32,
    /// Unit normal of their least-squares plane, either orientation (NaN where degenerate).
    pub normal: Vec3,
    /// λ_min / (λ0 + λ1 + λ2) of their covariance: 0 on a plane, 1/3 for an isotropic blob (NaN
    /// where degenerate).
    pub surface_variation: f32,
    /// The point's distance from their plane, m (NaN where degenerate).
    pub plane_offset_m: f32,
}

/// Per point: mean distance to its k nearest neighbours (infinite for points far outside the cloud's
/// bulk), the neighbourhood's unit normal (NaN where the neighbourhood is degenerate), and the
/// query's verdict on it. All per-point vectors are in grid order: entry j is about input point
/// `order[j]` (grid order keeps neighbours close in memory for every later stage too).
pub struct NeighbourStats {
    pub order: Vec<u32>,
    /// The points in grid order (input point `order[j]` at `j`), as the search read them: later
    /// stages take them from here in order rather than from the input by `order`, a gather
    /// scattered over all memory.
    pub points: Vec<Vec3>,
    pub mean_distance: Vec<f32>,
    pub normals: Vec<Vec3>,
    pub on_surface: Vec<bool>,
    /// The points not searched, each with the point it coincides with (input indices): a copy's
    /// neighbourhood is that point's.
    pub copies: Vec<(u32, u32)>,
}

/// Points indexed for nearest-point queries from anywhere (the points of another cloud): the
/// grid the k-nearest search reads, over the same cells, its points kept in grid order.
pub struct NearestIndex {
    grid: Grid,
    sorted: Vec<Vec3>,
    /// Input index of the point at each grid position.
    pub order: Vec<u32>,
}

impl NearestIndex {
    /// The index of `points`, its cells sized for the k-nearest search of `k` within `reach_m`
    /// (about ten points to a cell of a surface at k = 50).
    pub fn new(points: &[Vec3], k: usize, reach_m: f32) -> NearestIndex {
        let binned = Grid::sort(points, k, reach_m, usize::MAX);
        let sorted = binned
            .order
            .par_iter()
            .map(|&i| points[i as usize])
            .collect();
        NearestIndex {
            grid: binned.grid,
            sorted,
            order: binned.order,
        }
    }

    /// The grid position of the point nearest to `p` and its squared distance: exact for a point
    /// within `within_m` of `p` (searched at most [`NEAREST_RINGS`] cells out), else `None` or
    /// a farther one.
    pub fn nearest(&self, p: Vec3, within_m: f32) -> Option<(f32, usize)> {
        let rings = ((within_m / self.grid.cell).ceil() as i32).clamp(1, NEAREST_RINGS);
        self.grid.nearest(&self.sorted, p, rings)
    }

    /// Where `p` falls in the grid's order of cells (queries made in this order read the index's
    /// memory in runs).
    pub fn cell_order(&self, p: Vec3) -> usize {
        self.grid
            .coords(p)
            .map_or(usize::MAX, |c| self.grid.index(c))
    }

    /// The side of a cell, m: the distance within which a nearest point is found exactly.
    pub fn cell_m(&self) -> f32 {
        self.grid.cell
    }
}

/// The most rings of cells a nearest-point query searches: a cell is about the k-th neighbour
/// distance, and a point's neighbourhood reaches its mean neighbour distance, within a cell or two
/// where the scan is as dense as its typical parts and a few where it is sparser.
const NEAREST_RINGS: i32 = 4;

/// Points per unit of parallel work.
const CHUNK: usize = 8192;

/// Computes [`NeighbourStats`] for every point; `None` if cancelled. Deterministic whatever the
/// thread count.
pub fn neighbour_stats(
    points: &[Vec3],
    query: &Query,
    progress: &dyn Progress,
) -> Option<NeighbourStats> {
    stats_of(points, query, progress, true)
}

/// [`neighbour_stats`], searching with the wide build where `wide` (see [`search_chunk`]).
fn stats_of(
    points: &[Vec3],
    query: &Query,
    progress: &dyn Progress,
    wide: bool,
) -> Option<NeighbourStats> {
    let dense = DENSE_CELL * (query.k + 1);
    let mut binned = Grid::sort(points, query.k, query.reach_m, dense);
    let copies = coincident(points, &binned, query);
    if !copies.is_empty() {
        // The grid again, of the points that are not copies.
        let mut is_copy = vec![false; points.len()];
        for &(c, _) in &copies {
            is_copy[c as usize] = true;
        }
        let kept: Vec<u32> = (0..points.len() as u32)
            .filter(|&i| !is_copy[i as usize])
            .collect();
        let subset: Vec<Vec3> = kept.iter().map(|&i| points[i as usize]).collect();
        binned = Grid::sort(&subset, query.k, query.reach_m, dense);
        for j in &mut binned.order {
            *j = kept[*j as usize];
        }
    }
    let (grid, order, inside) = (binned.grid, binned.order, binned.inside);
    let n = order.len();
    let mut in_order: Vec<Vec3> = Vec::with_capacity(n + search::PADDING);
    in_order.par_extend(order.par_iter().map(|&i| points[i as usize]));
    in_order.extend([Vec3::ZERO; search::PADDING]);
    let sorted = Points::new(&in_order);

    let counter = WorkCounter::new(progress, Stage::Preprocess, n);
    let mut mean_distance = vec![f32::INFINITY; n];
    let mut normals = vec![Vec3::NAN; n];
    let mut on_surface = vec![false; n];
    // Work in chunks of whole cells (a cell's points are searched together), fixed by the data
    // alone so that the result does not depend on the thread count.
    let cell_at = |i: usize| grid.coords(sorted.at(i)).expect("inside");
    let mut chunk_starts = vec![0];
    for nominal in (CHUNK..inside).step_by(CHUNK) {
        let start = grid.cell_points(cell_at(nominal)).start;
        if start > *chunk_starts.last().unwrap() {
            chunk_starts.push(start);
        }
    }
    chunk_starts.push(inside);
    let mut parts = Vec::with_capacity(chunk_starts.len());
    let (mut md, mut nrm, mut flat) = (
        &mut mean_distance[..inside],
        &mut normals[..inside],
        &mut on_surface[..inside],
    );
    for w in chunk_starts.windows(2) {
        let len = w[1] - w[0];
        let (a, b) = std::mem::take(&mut md).split_at_mut(len);
        let (c, d) = std::mem::take(&mut nrm).split_at_mut(len);
        let (e, f) = std::mem::take(&mut flat).split_at_mut(len);
        parts.push(Out {
            first: w[0],
            mean: a,
            normal: c,
            on_surface: e,
        });
        (md, nrm, flat) = (b, d, f);
    }
    parts.into_par_iter().for_each(|mut out| {
        if counter.cancelled() {
            return;
        }
        let len = out.mean.len();
        search_chunk(&grid, &sorted, query, &mut out, wide);
        counter.add(len);
    });
    if counter.cancelled() {
        return None;
    }
    in_order.truncate(n);
    Some(NeighbourStats {
        order,
        points: in_order,
        mean_distance,
        normals,
        on_surface,
        copies,
    })
}

/// Searches the cells of one chunk (`out`'s grid positions, whole cells). The search is compiled
/// twice on x86-64, as the baseline (SSE2) and with AVX2, which `wide` takes where the processor
/// has it ([`Avx2::detect`]): the plain loops over
/// a cell's candidates (distances, counts) then run eight wide, and the gather tests eight points
/// at a time for candidates, packing those kept with a lane permutation (written with AVX2's
/// intrinsics: no compiler vectorises that compaction). The answers are the same bit for bit: the
/// same candidates in the same order, each candidate's distance and each count the same whatever
/// the width, and the sums four wide in the same order, as in the wasm build for the page
/// (SIMD128). Callees not inlined (the grid's lookups) stay baseline code: the same results
/// either way.
fn search_chunk(grid: &Grid, sorted: &Points, query: &Query, out: &mut Out, wide: bool) {
    #[inline(always)]
    fn cells<const WIDE: bool>(
        grid: &Grid,
        sorted: &Points,
        query: &Query,
        out: &mut Out,
        wide: Option<Avx2>,
    ) {
        let mut scratch = Scratch::new(wide);
        let end = out.first + out.mean.len();
        let mut i = out.first;
        while i < end {
            let c = grid.coords(sorted.at(i)).expect("inside");
            let to = grid.cell_points(c).end;
            search_cell::<WIDE>(grid, sorted, c, i..to, query, &mut scratch, out);
            i = to;
        }
    }
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    fn cells_avx2(grid: &Grid, sorted: &Points, query: &Query, out: &mut Out, avx2: Avx2) {
        cells::<true>(grid, sorted, query, out, Some(avx2))
    }
    match Avx2::detect().filter(|_| wide) {
        // SAFETY: the token exists, so the processor has AVX2.
        #[cfg(target_arch = "x86_64")]
        #[allow(unsafe_code)]
        Some(avx2) => unsafe { cells_avx2(grid, sorted, query, out, avx2) },
        _ => cells::<false>(grid, sorted, query, out, None),
    }
}

/// Cells holding more points than this many times k + 1 are looked through for coincident
/// points; below it a cell is searched as it is (the threshold only decides where to look: a cell
/// with fewer points cannot make the search slow).
const DENSE_CELL: usize = 2;

/// The copies among `points`: in a cube of the query's quantum holding more than k + 1 points,
/// every point after the first k + 1 (in input order), with the first (input indices). The k
/// nearest of any point are the same with or without them, for a point's k nearest hold at most
/// k of such a cube's points, all at one distance.
fn coincident(points: &[Vec3], binned: &grid::Binned, query: &Query) -> Vec<(u32, u32)> {
    let keep = query.k + 1;
    let q = query.quantum_m;
    let mut copies: Vec<(u32, u32)> = binned
        .dense
        .par_iter()
        .flat_map_iter(|&cell| {
            let run = binned.grid.points_of_cell(cell);
            let mut members: Vec<((i32, i32, i32), u32)> = binned.order[run]
                .iter()
                .map(|&i| {
                    let c = points[i as usize] / q;
                    let key = (floor_i32(c.x), floor_i32(c.y), floor_i32(c.z));
                    (key, i)
                })
                .collect();
            members.sort_unstable();
            let mut found = Vec::new();
            for group in members.chunk_by(|a, b| a.0 == b.0) {
                let first = group[0].1;
                found.extend(group.iter().skip(keep).map(|&(_, i)| (i, first)));
            }
            found
        })
        .collect();
    copies.sort_unstable();
    copies
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::Moments;
    use crate::progress::Silent;

    fn query(k: usize) -> Query<'static> {
        Query {
            k,
            reach_m: 0.75,
            on_surface: &|_| false,
            quantum_m: 0.001,
        }
    }

    /// Position in grid order of each input point.
    fn input_order(stats: &NeighbourStats) -> Vec<usize> {
        let mut at = vec![0; stats.order.len()];
        for (j, &i) in stats.order.iter().enumerate() {
            at[i as usize] = j;
        }
        at
    }

    /// The k nearest of point i (by index), by brute force.
    fn brute_force_nearest(points: &[Vec3], i: usize, k: usize) -> Vec<u32> {
        let mut near: Vec<u32> = (0..points.len() as u32)
            .filter(|&j| j as usize != i)
            .collect();
        near.sort_by(|&a, &b| {
            let d = |j: u32| points[j as usize].distance_squared(points[i]);
            d(a).total_cmp(&d(b))
        });
        near.truncate(k);
        near
    }

    fn brute_force_mean(points: &[Vec3], i: usize, k: usize) -> f32 {
        let near = brute_force_nearest(points, i, k);
        near.iter()
            .map(|&j| points[j as usize].distance(points[i]))
            .sum::<f32>()
            / k as f32
    }

    /// Uniform numbers in [0, 1) from a fixed seed.
    fn uniform(seed: u64) -> impl FnMut() -> f32 {
        let mut s = seed;
        move || {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (s >> 40) as f32 / (1u64 << 24) as f32
        }
    }

    #[test]
    fn matches_brute_force_on_a_noisy_plane_with_outliers() {
        let mut pts = Vec::new();
        let mut rnd = uniform(12345);
        for _ in 0..4000 {
            pts.push(Vec3::new(rnd() * 4.0, rnd() * 4.0, rnd() * 0.01));
        }
        for _ in 0..20 {
            pts.push(Vec3::new(rnd() * 4.0, rnd() * 4.0, 1.0 + rnd() * 3.0));
        }
        let k = 20;
        let stats = neighbour_stats(&pts, &query(k), &Silent).unwrap();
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
    fn the_wide_build_answers_as_the_baseline_bit_for_bit() {
        if Avx2::detect().is_none() {
            eprintln!("no AVX2 here: one build only");
            return;
        }
        // Two noisy plates at a corner, with strays, duplicates (ties at distance 0) and a point
        // repeated beyond k + 1 times (the copies, and the grid sorted again without them).
        let mut rnd = uniform(31);
        let mut pts = Vec::new();
        for i in 0..20_000 {
            let (u, v, w) = (rnd() * 3.0, rnd() * 3.0, (rnd() - 0.5) * 0.01);
            pts.push(if i % 2 == 0 {
                Vec3::new(u, v, w)
            } else {
                Vec3::new(u, w, v)
            });
            if i % 50 == 0 {
                pts.push(*pts.last().unwrap());
            }
        }
        pts.extend((0..30).map(|_| Vec3::new(rnd() * 3.0, rnd() * 3.0, 0.5 + rnd())));
        pts.extend(std::iter::repeat_n(pts[777], 150));
        // A verdict that reads the last bits of the statistics the outputs do not keep.
        let verdict = |n: &Neighbourhood| {
            (n.surface_variation.to_bits() ^ n.plane_offset_m.to_bits()) & 1 == 1
        };
        let q = Query {
            on_surface: &verdict,
            ..query(50)
        };
        let [narrow, wide] = [false, true].map(|w| stats_of(&pts, &q, &Silent, w).unwrap());
        assert_eq!(narrow.copies.len(), 151 - 51);
        assert_eq!(narrow.copies, wide.copies);
        assert_eq!(narrow.order, wide.order);
        let bits = |s: &NeighbourStats| -> Vec<u32> {
            (s.mean_distance.iter().map(|d| d.to_bits()))
                .chain(
                    s.normals
                        .iter()
                        .flat_map(|n| n.to_array().map(f32::to_bits)),
                )
                .collect()
        };
        assert_eq!(bits(&narrow), bits(&wide));
        assert!(narrow.normals.iter().filter(|n| n.is_finite()).count() > 19_000);
        assert!(narrow.on_surface.contains(&true) && narrow.on_surface.contains(&false));
        assert_eq!(narrow.on_surface, wide.on_surface);
    }

    #[test]
    fn copies_of_a_point_are_not_searched_and_change_no_answer() {
        // A noisy plate with 500 copies of one of its points: the copies beyond k + 1 are left
        // out of the search, and every point still gets its brute-force k nearest.
        let mut rnd = uniform(4242);
        let mut pts: Vec<Vec3> = (0..3000)
            .map(|_| Vec3::new(rnd() * 3.0, rnd() * 3.0, rnd() * 0.01))
            .collect();
        let copied = pts[1234];
        pts.extend(std::iter::repeat_n(copied, 500));
        let k = 20;
        let stats = neighbour_stats(&pts, &query(k), &Silent).unwrap();
        assert_eq!(stats.copies.len(), 501 - (k + 1));
        assert!(stats
            .copies
            .iter()
            .all(|&(_, of)| pts[of as usize] == copied));
        assert_eq!(stats.order.len() + stats.copies.len(), pts.len());
        let mut at = vec![usize::MAX; pts.len()];
        for (j, &i) in stats.order.iter().enumerate() {
            at[i as usize] = j;
        }
        for i in (0..3000).step_by(29) {
            let (expect, got) = (brute_force_mean(&pts, i, k), stats.mean_distance[at[i]]);
            assert!((got - expect).abs() < 1e-5, "point {i}: {got} vs {expect}");
        }
    }

    #[test]
    fn matches_brute_force_at_a_corner_with_duplicates() {
        // Two noisy plates meeting at a right angle, every tenth point scanned twice: the normals
        // come from the same k nearest as brute force finds (duplicates are ties at distance 0).
        let mut rnd = uniform(987);
        let mut pts = Vec::new();
        for i in 0..6000 {
            let (u, v, w) = (rnd() * 3.0, rnd() * 3.0, (rnd() - 0.5) * 0.01);
            let p = if i % 2 == 0 {
                Vec3::new(u, v, w)
            } else {
                Vec3::new(u, w, v)
            };
            pts.push(p);
            if i % 10 == 0 {
                pts.push(p);
            }
        }
        let k = 30;
        let stats = neighbour_stats(&pts, &query(k), &Silent).unwrap();
        let at = input_order(&stats);
        for i in (0..pts.len()).step_by(13) {
            let (mean, got) = (brute_force_mean(&pts, i, k), stats.mean_distance[at[i]]);
            assert!((got - mean).abs() < 1e-5, "point {i}: {got} vs {mean}");
            let near = brute_force_nearest(&pts, i, k);
            let expect = Moments::of(&pts, &near).plane().unwrap().normal;
            let n = stats.normals[at[i]];
            assert!(n.dot(expect).abs() > 0.9999, "point {i}: {n} vs {expect}");
        }
    }
}
