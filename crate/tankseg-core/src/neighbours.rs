//! One k-nearest-neighbour pass over the whole cloud, giving both what statistical outlier removal
//! needs (the mean distance to the k nearest neighbours) and a surface normal (the smallest principal
//! axis of the same k neighbours).
//!
//! The index is a dense voxel grid, not a kd-tree: points are counting-sorted by cell with x running
//! fastest, so a block of cells is a few contiguous runs of points and a search reads flat arrays
//! with no hashing. Cells are about the typical k-th neighbour distance.
//!
//! The points of one cell are searched together: the cell's candidates are the points within a
//! radius R of the box around its points (R from the density around the cell), copied once into
//! small arrays that every point of the cell then scans. For each point the k nearest are found
//! without sorting, by counting candidates up to trial distances until exactly k lie within one;
//! their distances, centroid and covariance are then sums masked by that distance. Every pass is a
//! plain loop over a few hundred floats, four at a time.
//!
//! The search is exact: the candidates hold every point within R of each point of the cell, so a
//! point with at least k of them within R has its true k nearest among them. The few with fewer are
//! searched again with a larger R, up to [`MAX_REACH_M`].

use crate::geometry::{floor_i32, smallest_eigenvector};
use crate::progress::{Progress, Stage, WorkCounter};
use glam::{IVec3, Vec3, Vec3A, Vec4};
use rayon::prelude::*;
use rustc_hash::FxHashMap as HashMap;

/// Farthest a search reaches, m. A point with fewer than k neighbours within it is isolated by any
/// standard; its missing neighbours count as lying at this distance.
const MAX_REACH_M: f32 = 0.75;
/// Cell size as a share of the typical k-th neighbour distance: smaller cells gather candidates for
/// fewer points at a time, larger ones gather more candidates per point (measured on 10 M points:
/// 0.8, 1.2 and 1.5 equally fast).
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
    kth_distance_on_surface(median as f32 * stride as f32, TRIAL_CELL_M, k).max(0.005)
}

/// The k-th neighbour distance on a surface that puts `count` points in a cube of `edge_m`: the
/// radius of the disc holding k + 1 of them (a surface crossing a cube covers ~1.3 of its face
/// area on average), at most [`MAX_REACH_M`].
fn kth_distance_on_surface(count: f32, edge_m: f32, k: usize) -> f32 {
    let density_per_m2 = count / (1.3 * edge_m * edge_m);
    (((k + 1) as f32) / (std::f32::consts::PI * density_per_m2))
        .sqrt()
        .min(MAX_REACH_M)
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
    let bounds = [0, 1, 2].map(|axis| {
        let mut v: Vec<f32> = points.iter().step_by(stride).map(|p| p[axis]).collect();
        let lo = crate::geometry::quantile(&mut v, 0.0005);
        (lo, crate::geometry::quantile(&mut v, 0.9995))
    });
    let lo = Vec3::from(bounds.map(|b| b.0)) - MAX_REACH_M;
    let hi = Vec3::from(bounds.map(|b| b.1)) + MAX_REACH_M;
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
    // Each point's cell and z slab (points outside the grid: cell u32::MAX, slab `slabs`).
    let (cell_of, slab_of): (Vec<u32>, Vec<u32>) = points
        .par_iter()
        .map(|p| match grid.coords(*p) {
            Some(c) => (grid.index(c) as u32, c.z as u32),
            None => (u32::MAX, slabs as u32),
        })
        .unzip();
    let mut slab_start = vec![0usize; slabs + 2];
    for &z in &slab_of {
        slab_start[z as usize + 1] += 1;
    }
    for z in 1..slab_start.len() {
        slab_start[z] += slab_start[z - 1];
    }
    let mut by_slab = vec![0u32; n];
    let mut next = slab_start.clone();
    for (i, &z) in slab_of.iter().enumerate() {
        let slot = &mut next[z as usize];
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
    drop((cell_of, slab_of, by_slab));
    grid.starts = starts;
    let in_order: Vec<Vec3A> = order
        .par_iter()
        .map(|&i| points[i as usize].into())
        .collect();
    let sorted = Sorted(&in_order);

    let counter = WorkCounter::new(progress, Stage::Preprocess, n);
    let mut mean_distance = vec![f32::INFINITY; n];
    let mut normals = vec![Vec3::NAN; n];
    let mut on_surface = vec![false; n];
    // Work in chunks of whole cells (a cell's points are searched together), fixed by the data
    // alone so that the result does not depend on the thread count.
    let mut chunk_starts = vec![0];
    for nominal in (CHUNK..inside).step_by(CHUNK) {
        let c = grid.coords(sorted.at(nominal)).expect("inside");
        let start = grid.starts[grid.index(c)] as usize;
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
        parts.push((
            w[0],
            Out {
                mean: a,
                normal: c,
                planar: e,
            },
        ));
        (md, nrm, flat) = (b, d, f);
    }
    parts.into_par_iter().for_each(|(first, mut out)| {
        if counter.cancelled() {
            return;
        }
        let mut scratch = Scratch::default();
        let end = first + out.mean.len();
        let mut i = first;
        while i < end {
            let c = grid.coords(sorted.at(i)).expect("inside");
            let to = grid.starts[grid.index(c) + 1] as usize;
            search_cell(&grid, &sorted, c, i..to, k, &mut scratch, &mut out, first);
            i = to;
        }
        for (j, n) in out.normal.iter_mut().enumerate() {
            // Orient toward the centroid: inside a tank that is the inward side of every wall.
            if n.dot(centroid - sorted.at(first + j)) < 0.0 {
                *n = -*n;
            }
        }
        counter.add(out.mean.len());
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

/// Points per unit of parallel work.
const CHUNK: usize = 8192;

/// The points in grid order, as SIMD vectors (16 bytes each: one load per point in the gather).
struct Sorted<'a>(&'a [Vec3A]);

impl Sorted<'_> {
    #[inline]
    fn at(&self, i: usize) -> Vec3 {
        self.0[i].into()
    }
}

/// One chunk's share of the per-point results.
struct Out<'a> {
    mean: &'a mut [f32],
    normal: &'a mut [Vec3],
    planar: &'a mut [bool],
}

/// A cell's search radius is this factor × the k-th distance its density suggests: large enough
/// that few points need a second, wider search, small enough to keep the candidates few (measured
/// on 10 M points: 1.0 is ~2 % faster than 1.1, 0.9 ~4 % slower).
const RADIUS_MARGIN: f32 = 1.0;

/// Reused state of one thread's searches.
#[derive(Default)]
struct Scratch {
    /// The current cell's candidates, relative to its centre.
    x: Vec<f32>,
    y: Vec<f32>,
    z: Vec<f32>,
    /// Squared distance and distance of each candidate to the current point.
    d2: Vec<f32>,
    dist: Vec<f32>,
    /// Candidates near the k-th distance, to be ordered, packed as `squared distance bits << 32 |
    /// candidate`: non-negative floats order like their bits, so one integer compare orders them
    /// (ties by index).
    edge: Vec<u64>,
    /// Points of the current cell still without an answer (sorted indices).
    pending: Vec<usize>,
    /// Runs of sorted points the current cell's candidates come from.
    runs: Vec<(usize, usize)>,
}

/// Answers every point of cell `c` (sorted indices `points`), writing into `out` (whose first
/// entry is sorted index `first`).
///
/// The cell's candidates are the points within the search radius R of the box around the cell's
/// points: for each of them that holds every point within R. A point with at least k neighbours
/// within R therefore has its exact k nearest among them; the others (rare) are searched again with
/// a larger R, up to [`MAX_REACH_M`].
#[allow(clippy::too_many_arguments)]
fn search_cell(
    grid: &Grid,
    pts: &Sorted,
    c: IVec3,
    points: std::ops::Range<usize>,
    k: usize,
    s: &mut Scratch,
    out: &mut Out,
    first: usize,
) {
    let f = grid.cell;
    let centre = grid.origin + (c.as_vec3() + 0.5) * f;
    s.pending.clear();
    s.pending.extend(points.clone());
    let mut radius = local_kth(grid, c, k) * RADIUS_MARGIN;
    loop {
        // The box around the points still to answer: a wider search for a few needs no more.
        let (mut lo, mut hi) = (Vec3::INFINITY, Vec3::NEG_INFINITY);
        for &i in &s.pending {
            let p = pts.at(i) - centre;
            lo = lo.min(p);
            hi = hi.max(p);
        }
        let (box_centre, box_half) = ((lo + hi) * 0.5, (hi - lo) * 0.5);
        let base = gather(grid, pts, &points, centre, box_centre, box_half, radius, s);
        let isolated = radius >= MAX_REACH_M;
        let mut fewest = usize::MAX;
        let mut still = 0;
        for t in 0..s.pending.len() {
            let i = s.pending[t];
            let p = pts.at(i) - centre;
            match answer(s, p, base + i - points.start, radius, k, isolated) {
                Ok((mean, normal, planar)) => {
                    out.mean[i - first] = mean;
                    out.normal[i - first] = normal;
                    out.planar[i - first] = planar;
                }
                Err(found) => {
                    fewest = fewest.min(found);
                    s.pending[still] = i;
                    still += 1;
                }
            }
        }
        s.pending.truncate(still);
        if s.pending.is_empty() {
            break;
        }
        // On a surface the count grows with the radius squared.
        let grow = if fewest * 4 < k {
            2.0
        } else {
            ((k as f32 / fewest as f32).sqrt() * RADIUS_MARGIN).max(1.2)
        };
        radius = (radius * grow).min(MAX_REACH_M);
    }
}

/// The k-th neighbour distance the density around cell `c` suggests: its points and its neighbours'
/// spread over a surface crossing them.
fn local_kth(grid: &Grid, c: IVec3, k: usize) -> f32 {
    let lo = (c - 1).max(IVec3::ZERO);
    let hi = (c + 1).min(grid.dims - 1);
    let mut count = 0;
    for z in lo.z..=hi.z {
        for y in lo.y..=hi.y {
            count += grid.starts[grid.index(IVec3::new(hi.x, y, z)) + 1]
                - grid.starts[grid.index(IVec3::new(lo.x, y, z))];
        }
    }
    kth_distance_on_surface(count as f32, 3.0 * grid.cell, k)
}

/// Collects into `s` the cell's own points and the points within `radius` of the box (relative to
/// the cell's centre); returns where the cell's own points start among them.
#[allow(clippy::too_many_arguments)]
fn gather(
    grid: &Grid,
    pts: &Sorted,
    own: &std::ops::Range<usize>,
    centre: Vec3,
    box_centre: Vec3,
    box_half: Vec3,
    radius: f32,
    s: &mut Scratch,
) -> usize {
    // The cells that can hold a point within the radius of the box (with a margin for rounding).
    let reach = box_half + radius + 1e-4;
    let cell_of = |v: Vec3| ((v + centre - grid.origin) / grid.cell).floor().as_ivec3();
    let lo = cell_of(box_centre - reach).max(IVec3::ZERO);
    let hi = cell_of(box_centre + reach).min(grid.dims - 1);
    s.runs.clear();
    let mut total = 0;
    for z in lo.z..=hi.z {
        for y in lo.y..=hi.y {
            let from = grid.starts[grid.index(IVec3::new(lo.x, y, z))] as usize;
            let to = grid.starts[grid.index(IVec3::new(hi.x, y, z)) + 1] as usize;
            if (from..to).contains(&own.start) {
                // Split at the cell's own points, all kept, so that where they land is known.
                s.runs.push((from, own.start));
                s.runs.push((own.start, own.end));
                s.runs.push((own.end, to));
            } else if from < to {
                s.runs.push((from, to));
            }
            total += to - from;
        }
    }
    // Branch-free compaction: every candidate is written, the count moves on only for those kept.
    s.x.resize(total + 1, 0.0);
    s.y.resize(total + 1, 0.0);
    s.z.resize(total + 1, 0.0);
    let r2 = radius * radius;
    let (centre_a, box_centre_a, box_half_a) = (
        Vec3A::from(centre),
        Vec3A::from(box_centre),
        Vec3A::from(box_half),
    );
    let (mut m, mut base) = (0, 0);
    for &(from, to) in &s.runs {
        if from == own.start && to == own.end {
            base = m;
            for i in from..to {
                let q = pts.at(i) - centre;
                (s.x[m], s.y[m], s.z[m]) = (q.x, q.y, q.z);
                m += 1;
            }
            continue;
        }
        for &q in &pts.0[from..to] {
            let q = q - centre_a;
            let d = ((q - box_centre_a).abs() - box_half_a).max(Vec3A::ZERO);
            // SAFETY: m counts the candidates kept so far, at most those visited, fewer than
            // `total + 1`, the arrays' length (checked bounds here cost 5 % of the whole search).
            debug_assert!(m < s.x.len() && m < s.y.len() && m < s.z.len());
            unsafe {
                *s.x.get_unchecked_mut(m) = q.x;
                *s.y.get_unchecked_mut(m) = q.y;
                *s.z.get_unchecked_mut(m) = q.z;
            }
            m += (d.length_squared() <= r2) as usize;
        }
    }
    s.x.truncate(m);
    s.y.truncate(m);
    s.z.truncate(m);
    base
}

/// The answer for point `p` (relative to the cell's centre; candidate `me`): mean distance to its
/// k nearest, normal and on-surface flag; or, if fewer than k candidates lie within
/// `radius` and it is not yet `isolated`, how many do. An isolated point's missing neighbours count
/// as lying at [`MAX_REACH_M`]: a lower bound that still marks it an outlier.
///
/// No sorting: the k nearest are the candidates up to a squared distance at which exactly k lie,
/// found by counting (on a surface the count grows about linearly with it, so interpolation homes
/// in quickly); the last few, between two counts, are ordered explicitly. Every pass over the
/// candidates is a plain loop over flat arrays, four candidates at a time.
fn answer(
    s: &mut Scratch,
    p: Vec3,
    me: usize,
    radius: f32,
    k: usize,
    isolated: bool,
) -> Result<(f32, Vec3, bool), usize> {
    let n = s.x.len();
    s.d2.resize(n, 0.0);
    s.dist.resize(n, 0.0);
    let r2 = radius * radius;
    let mut within = 0u32;
    let columns = s.x[..n].iter().zip(&s.y[..n]).zip(&s.z[..n]);
    for ((d2, dist), ((&x, &y), &z)) in s.d2[..n].iter_mut().zip(&mut s.dist[..n]).zip(columns) {
        let (dx, dy, dz) = (x - p.x, y - p.y, z - p.z);
        *d2 = dx * dx + dy * dy + dz * dz;
        *dist = d2.sqrt();
        within += (*d2 <= r2) as u32;
    }
    // Never its own neighbour.
    s.d2[me] = f32::INFINITY;
    let within = within as usize - 1;
    let d2 = &s.d2[..n];
    let count = |t: f32| d2.iter().map(|&d| (d <= t) as u32).sum::<u32>() as usize;
    if within < k && !isolated {
        return Err(within);
    }
    // Bracket the k-th squared distance: up to `lo` lie fewer than k, up to `hi` at least k (or all
    // there are, for an isolated point).
    let take = k.min(within);
    // Below every distance, duplicates (distance 0) included.
    let (mut lo, mut below) = (-f32::MIN_POSITIVE, 0);
    let (mut hi, mut up_to_hi) = (r2, within);
    let mut counts = 0;
    while up_to_hi > take && counts < MAX_COUNTS {
        // Aim between the k-th and the next: the count is a staircase, its steps about evenly
        // spaced on a surface.
        let share = (take - below) as f32 + 0.5;
        let mut guess = lo + (hi - lo) * share / (up_to_hi - below) as f32;
        if !(guess > lo && guess < hi) {
            guess = lo + (hi - lo) * 0.5;
            if !(guess > lo && guess < hi) {
                break; // ties at the k-th distance
            }
        }
        let c = count(guess);
        counts += 1;
        if c < take {
            (lo, below) = (guess, c);
        } else {
            (hi, up_to_hi) = (guess, c);
        }
    }
    let sums = if up_to_hi == take {
        Sums::within(s, hi)
    } else {
        // Rare (ties, or a count that would not settle): order those between the two counts.
        s.edge.clear();
        for (j, &d) in d2.iter().enumerate() {
            if d > lo && d <= hi {
                s.edge.push(((d.to_bits() as u64) << 32) | j as u64);
            }
        }
        let need = take - below;
        if need < s.edge.len() {
            s.edge.select_nth_unstable(need - 1);
        }
        let mut sums = Sums::within(s, lo);
        for &e in &s.edge[..need] {
            sums.add_one(s, (e & 0xffff_ffff) as usize);
        }
        sums
    };
    let (sum_d, sum, sq) = sums.total();
    let mean = (sum_d + (k - take) as f32 * MAX_REACH_M) / k as f32;
    if take < 3 {
        return Ok((mean, Vec3::NAN, false));
    }
    let t = take as f32;
    let m = sum / t;
    let cov = [
        sq[0] / t - m.x * m.x,
        sq[1] / t - m.x * m.y,
        sq[2] / t - m.x * m.z,
        sq[3] / t - m.y * m.y,
        sq[4] / t - m.y * m.z,
        sq[5] / t - m.z * m.z,
    ];
    let (normal, planar) = match smallest_eigenvector(cov) {
        // m - p is the neighbours' centroid relative to p: its normal component is p's distance
        // to their plane.
        Some((n, variation)) => (
            n,
            variation < PLANAR_VARIATION && n.dot(m - p).abs() < PLANAR_OFFSET * mean,
        ),
        None => (Vec3::NAN, false),
    };
    Ok((mean, normal, planar))
}

/// Counting passes allowed to find the k-th distance before the rest is ordered explicitly.
const MAX_COUNTS: usize = 12;

/// Sums over the taken neighbours (coordinates relative to the cell's centre): distances,
/// coordinates and their products [xx, xy, xz, yy, yz, zz], four candidates at a time (glam's
/// `Vec4` is a SIMD register where the target has one).
#[derive(Default)]
struct Sums {
    d: Vec4,
    c: [Vec4; 3],
    sq: [Vec4; 6],
}

impl Sums {
    /// Sums over every candidate within squared distance `t`.
    fn within(s: &Scratch, t: f32) -> Sums {
        let mut acc = Sums::default();
        let n = s.x.len();
        let whole = n - n % 4;
        let t4 = Vec4::splat(t);
        fn fours(v: &[f32], whole: usize) -> impl Iterator<Item = Vec4> + '_ {
            v[..whole].chunks_exact(4).map(Vec4::from_slice)
        }
        let columns = fours(&s.d2, whole).zip(fours(&s.dist, whole)).zip(
            fours(&s.x, whole)
                .zip(fours(&s.y, whole))
                .zip(fours(&s.z, whole)),
        );
        for ((d2, dist), ((x, y), z)) in columns {
            let inside = d2.cmple(t4);
            let taken = |v: Vec4| Vec4::select(inside, v, Vec4::ZERO);
            acc.add(taken(dist), [taken(x), taken(y), taken(z)], [x, y, z]);
        }
        for j in whole..n {
            if s.d2[j] <= t {
                acc.add_one(s, j);
            }
        }
        acc
    }

    /// Adds four candidates: distances and coordinates `taken` (zero for those not taken), times
    /// the coordinates `q` for the products.
    #[inline]
    fn add(&mut self, dist: Vec4, taken: [Vec4; 3], q: [Vec4; 3]) {
        let [wx, wy, wz] = taken;
        let [x, y, z] = q;
        self.d += dist;
        self.c[0] += wx;
        self.c[1] += wy;
        self.c[2] += wz;
        self.sq[0] += wx * x;
        self.sq[1] += wx * y;
        self.sq[2] += wx * z;
        self.sq[3] += wy * y;
        self.sq[4] += wy * z;
        self.sq[5] += wz * z;
    }

    /// Adds candidate `j`.
    fn add_one(&mut self, s: &Scratch, j: usize) {
        let one = |v: f32| Vec4::new(v, 0.0, 0.0, 0.0);
        let q = [one(s.x[j]), one(s.y[j]), one(s.z[j])];
        self.add(one(s.dist[j]), q, q);
    }

    fn total(&self) -> (f32, Vec3, [f32; 6]) {
        (
            self.d.element_sum(),
            Vec3::new(
                self.c[0].element_sum(),
                self.c[1].element_sum(),
                self.c[2].element_sum(),
            ),
            self.sq.map(Vec4::element_sum),
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::Moments;
    use crate::progress::Silent;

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
        let stats = neighbour_stats(&pts, k, &Silent).unwrap();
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
