//! Query: the points of one grid cell searched together. The cell's candidates are the points
//! within a radius R of the box around its points (R from the density around the cell), copied
//! once into small arrays that every point of the cell then scans. For each point the k nearest
//! are found without sorting, by counting candidates up to trial distances until exactly k lie
//! within one; their sums ([`super::sums`]) give its statistics.

use super::grid::Grid;
use super::sums::{Columns, Sums};
use super::{Neighbourhood, Query};
use crate::geometry::smallest_eigenvectors;
use glam::{IVec3, Vec3, Vec3A, Vec4};

/// A cell's search radius is this factor × the k-th distance its density suggests: large enough
/// that few points need a second, wider search, small enough to keep the candidates few (measured
/// on 10 M points: 1.0 is ~2 % faster than 1.1, 0.9 ~4 % slower).
const RADIUS_MARGIN: f32 = 1.0;
/// Counting passes allowed to find the k-th distance before the rest is ordered explicitly.
const MAX_COUNTS: usize = 12;

/// The points in grid order as flat coordinates, 12 bytes a point, with one point's padding after
/// the last: the gather loads each as one unaligned 16-byte SIMD vector (its fourth lane the next
/// point's x, which no 3-D operation reads).
pub struct Points<'a>(&'a [f32]);

impl<'a> Points<'a> {
    /// `padded` holds one point more than are searched.
    pub fn new(padded: &'a [Vec3]) -> Points<'a> {
        Points(bytemuck::cast_slice(padded))
    }

    #[inline]
    pub fn at(&self, i: usize) -> Vec3 {
        Vec3::from_slice(&self.0[3 * i..3 * i + 3])
    }

    #[inline]
    fn simd(&self, i: usize) -> Vec3A {
        Vec3A::from_vec4(Vec4::from_slice(&self.0[3 * i..3 * i + 4]))
    }
}

/// One chunk's share of the per-point results (entry 0 is grid position `first`).
pub struct Out<'a> {
    pub first: usize,
    pub mean: &'a mut [f32],
    pub normal: &'a mut [Vec3],
    pub on_surface: &'a mut [bool],
}

/// Reused state of one thread's searches.
#[derive(Default)]
pub struct Scratch {
    /// The current cell's candidates, relative to its centre.
    x: Vec<f32>,
    y: Vec<f32>,
    z: Vec<f32>,
    /// Squared distance of each candidate to the current point.
    d2: Vec<f32>,
    /// Candidates near the k-th distance, to be ordered, packed as `squared distance bits << 32 |
    /// candidate`: non-negative floats order like their bits, so one integer compare orders them
    /// (ties by index).
    edge: Vec<u64>,
    /// Points of the current cell still without an answer (grid positions).
    pending: Vec<usize>,
    /// Runs of grid positions the current cell's candidates come from.
    runs: Vec<(usize, usize)>,
    /// Points of the current cell answered (grid position, what was found), their normals still
    /// to find.
    answered: Vec<(usize, Answered)>,
}

impl Scratch {
    fn columns(&self) -> Columns<'_> {
        Columns {
            x: &self.x,
            y: &self.y,
            z: &self.z,
            d2: &self.d2,
        }
    }
}

/// Answers every point of cell `c` (grid positions `points`), writing into `out`.
///
/// The cell's candidates are the points within the search radius R of the box around the cell's
/// points: for each of them that holds every point within R. A point with at least k neighbours
/// within R therefore has its exact k nearest among them; the others (rare) are searched again with
/// a larger R, up to the query's reach. (Inlined into its caller, which is compiled for two
/// instruction sets.)
#[inline(always)]
pub fn search_cell(
    grid: &Grid,
    pts: &Points,
    c: IVec3,
    points: std::ops::Range<usize>,
    query: &Query,
    s: &mut Scratch,
    out: &mut Out,
) {
    let (k, reach) = (query.k, query.reach_m);
    let centre = grid.origin + (c.as_vec3() + 0.5) * grid.cell;
    s.pending.clear();
    s.pending.extend(points.clone());
    let mut radius = grid.local_kth(c, k, reach) * RADIUS_MARGIN;
    loop {
        // The box around the points still to answer: a wider search for a few needs no more.
        let (mut lo, mut hi) = (Vec3::INFINITY, Vec3::NEG_INFINITY);
        for &i in &s.pending {
            let p = pts.at(i) - centre;
            lo = lo.min(p);
            hi = hi.max(p);
        }
        let (box_centre, box_half) = ((lo + hi) * 0.5, (hi - lo) * 0.5);
        let base = gather(
            grid,
            pts,
            &points,
            centre,
            (box_centre, box_half),
            radius,
            s,
        );
        let isolated = radius >= reach;
        let mut fewest = usize::MAX;
        let mut still = 0;
        for t in 0..s.pending.len() {
            let i = s.pending[t];
            let p = pts.at(i) - centre;
            match answer(s, p, base + i - points.start, radius, query, isolated) {
                Ok(answered) => s.answered.push((i, answered)),
                Err(found) => {
                    fewest = fewest.min(found);
                    s.pending[still] = i;
                    still += 1;
                }
            }
        }
        s.pending.truncate(still);
        finish(s, query, out);
        if s.pending.is_empty() {
            break;
        }
        // On a surface the count grows with the radius squared.
        let grow = if fewest * 4 < k {
            2.0
        } else {
            ((k as f32 / fewest as f32).sqrt() * RADIUS_MARGIN).max(1.2)
        };
        radius = (radius * grow).min(reach);
    }
}

/// Collects into `s` the cell's own points and the points within `radius` of the box (centre and
/// half size, relative to the cell's centre); returns where the cell's own points start among them.
#[inline(always)]
fn gather(
    grid: &Grid,
    pts: &Points,
    own: &std::ops::Range<usize>,
    centre: Vec3,
    (box_centre, box_half): (Vec3, Vec3),
    radius: f32,
    s: &mut Scratch,
) -> usize {
    // The cells that can hold a point within the radius of the box (with a margin for rounding).
    let reach = box_half + radius + 1e-4;
    let lo = grid.cell_of(box_centre - reach + centre).max(IVec3::ZERO);
    let hi = grid.cell_of(box_centre + reach + centre).min(grid.dims - 1);
    s.runs.clear();
    let mut total = 0;
    for z in lo.z..=hi.z {
        for y in lo.y..=hi.y {
            let row = grid.row(lo.x, hi.x, y, z);
            let (from, to) = (row.start, row.end);
            if row.contains(&own.start) {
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
        for i in from..to {
            let q = pts.simd(i) - centre_a;
            let d = ((q - box_centre_a).abs() - box_half_a).max(Vec3A::ZERO);
            debug_assert!(m < s.x.len() && m < s.y.len() && m < s.z.len());
            // SAFETY: m counts the candidates kept so far, at most those visited, fewer than
            // `total + 1`, the arrays' length (checked bounds here cost 5 % of the whole search).
            #[allow(unsafe_code)]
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

/// What the k nearest of point `p` (relative to the cell's centre; candidate `me`) say; or, if
/// fewer than k candidates lie within `radius` and it is not yet `isolated`, how many do. An
/// isolated point's missing neighbours count as lying at the query's reach: a lower bound that
/// still marks it an outlier.
///
/// No sorting: the k nearest are the candidates up to a squared distance at which exactly k lie,
/// found by counting (on a surface the count grows about linearly with it, so interpolation homes
/// in quickly); the last few, between two counts, are ordered explicitly. Every pass over the
/// candidates is a plain loop over flat arrays, four or eight candidates at a time.
#[inline(always)]
fn answer(
    s: &mut Scratch,
    p: Vec3,
    me: usize,
    radius: f32,
    query: &Query,
    isolated: bool,
) -> Result<Answered, usize> {
    let k = query.k;
    let n = s.x.len();
    s.d2.resize(n, 0.0);
    let r2 = radius * radius;
    let mut within = 0u32;
    let columns = s.x[..n].iter().zip(&s.y[..n]).zip(&s.z[..n]);
    for (d2, ((&x, &y), &z)) in s.d2[..n].iter_mut().zip(columns) {
        let (dx, dy, dz) = (x - p.x, y - p.y, z - p.z);
        *d2 = dx * dx + dy * dy + dz * dz;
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
        Sums::within(s.columns(), hi)
    } else {
        // Rare (ties, or a count that would not settle): order those between the two counts.
        s.edge.clear();
        for (j, &d) in s.d2[..n].iter().enumerate() {
            if d > lo && d <= hi {
                s.edge.push(((d.to_bits() as u64) << 32) | j as u64);
            }
        }
        let need = take - below;
        if need < s.edge.len() {
            s.edge.select_nth_unstable(need - 1);
        }
        let mut sums = Sums::within(s.columns(), lo);
        for &e in &s.edge[..need] {
            sums.add_one(s.columns(), (e & 0xffff_ffff) as usize);
        }
        sums
    };
    let (sum_d, sum, sq) = sums.total();
    let mean_distance = (sum_d + (k - take) as f32 * query.reach_m) / k as f32;
    if take < 3 {
        return Ok(Answered {
            mean_distance,
            moments: None,
        });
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
    Ok(Answered {
        mean_distance,
        moments: Some((cov, m - p)),
    })
}

/// A point's k nearest measured, all but its normal.
#[derive(Clone, Copy)]
pub struct Answered {
    mean_distance: f32,
    /// Their covariance ([xx, xy, xz, yy, yz, zz]) and their centroid relative to the point;
    /// `None` for fewer than three.
    moments: Option<([f32; 6], Vec3)>,
}

/// Points answered at a time in [`finish`]: their normals' solvers interleaved.
const BATCH: usize = 4;

/// The normals of the points answered in `s`, [`BATCH`] at a time, and so their
/// neighbourhoods, written into `out`.
#[inline(always)]
fn finish(s: &mut Scratch, query: &Query, out: &mut Out) {
    for batch in s.answered.chunks(BATCH) {
        let mut covs = [[0f32; 6]; BATCH];
        for (c, a) in covs.iter_mut().zip(batch) {
            if let Some((cov, _)) = a.1.moments {
                *c = cov;
            }
        }
        let normals = smallest_eigenvectors(covs);
        for (&(at, a), normal) in batch.iter().zip(normals) {
            let mut found = Neighbourhood {
                mean_distance: a.mean_distance,
                normal: Vec3::NAN,
                surface_variation: f32::NAN,
                plane_offset_m: f32::NAN,
            };
            if let (Some((_, offset)), Some((normal, variation))) = (a.moments, normal) {
                found.normal = normal;
                found.surface_variation = variation;
                // The neighbours' centroid relative to the point: its normal component is the
                // point's distance to their plane.
                found.plane_offset_m = normal.dot(offset).abs();
            }
            let j = at - out.first;
            out.mean[j] = found.mean_distance;
            out.normal[j] = found.normal;
            out.on_surface[j] = (query.on_surface)(&found);
        }
    }
    s.answered.clear();
}
