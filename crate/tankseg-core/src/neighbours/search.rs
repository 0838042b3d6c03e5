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

/// The points in grid order as flat coordinates, 12 bytes a point, with [`PADDING`] points after
/// the last: the gather loads each as one unaligned 16-byte SIMD vector (its fourth lane the next
/// point's x, which no 3-D operation reads), or eight at a time in the AVX2 build and four in the
/// page's (SIMD128), the lanes past a run's end unused.
pub struct Points<'a>(&'a [f32]);

/// Points after the last that [`Points`] holds.
pub const PADDING: usize = 8;

impl<'a> Points<'a> {
    /// `padded` holds [`PADDING`] points more than are searched.
    pub fn new(padded: &'a [Vec3]) -> Points<'a> {
        Points(bytemuck::cast_slice(padded))
    }

    #[inline]
    pub fn at(&self, i: usize) -> Vec3 {
        Vec3::from_slice(&self.0[3 * i..3 * i + 3])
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
    /// Whether the candidates are tested eight at a time (AVX2; off x86-64 never).
    #[cfg_attr(not(target_arch = "x86_64"), allow(dead_code))]
    wide: Option<Avx2>,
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
    /// Scratch for searches whose candidates are tested eight at a time with `wide`.
    pub fn new(wide: Option<Avx2>) -> Scratch {
        Scratch {
            wide,
            ..Scratch::default()
        }
    }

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
pub fn search_cell<const WIDE: bool>(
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
        let base = gather::<WIDE>(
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
/// `WIDE` (the copy inlined into the AVX2 build) with [`Scratch::wide`]'s token: eight points are
/// tested at a time. (A copy of its own, so that the AVX2 test's one call is inlined there.)
#[inline(always)]
fn gather<const WIDE: bool>(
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
    // Room past the last for a store of eight (the wide build) or one.
    s.x.resize(total + 8, 0.0);
    s.y.resize(total + 8, 0.0);
    s.z.resize(total + 8, 0.0);
    let test = BoxTest {
        centre,
        box_centre,
        box_half,
        r2: radius * radius,
    };
    let (mut m, mut base) = (0, 0);
    #[cfg(target_arch = "x86_64")]
    let avx2 = s.wide;
    let (xs, ys, zs) = (&mut s.x[..], &mut s.y[..], &mut s.z[..]);
    for &(from, to) in &s.runs {
        if from == own.start && to == own.end {
            base = m;
            for i in from..to {
                let q = pts.at(i) - centre;
                (xs[m], ys[m], zs[m]) = (q.x, q.y, q.z);
                m += 1;
            }
            continue;
        }
        let columns = (&mut *xs, &mut *ys, &mut *zs);
        #[cfg(target_arch = "x86_64")]
        if WIDE && avx2.is_some() {
            // SAFETY: the token exists, so the processor has AVX2.
            #[allow(unsafe_code)]
            unsafe {
                m = wide::keep_within(&test, pts.0, from..to, columns, m);
            }
            continue;
        }
        m = keep_within_baseline(&test, pts.0, from..to, columns, m);
    }
    s.x.truncate(m);
    s.y.truncate(m);
    s.z.truncate(m);
    base
}

/// Proof that this processor has AVX2, which the search's wide build needs: only
/// [`Avx2::detect`] makes one, so code holding one may run AVX2 instructions.
#[derive(Clone, Copy)]
pub struct Avx2(Detected);

#[cfg(target_arch = "x86_64")]
#[derive(Clone, Copy)]
struct Detected;

/// Off x86-64 there is no such processor: no token can be made.
#[cfg(not(target_arch = "x86_64"))]
#[derive(Clone, Copy)]
enum Detected {}

impl Avx2 {
    /// The token, where the processor has AVX2 (the check is cached).
    pub fn detect() -> Option<Avx2> {
        #[cfg(target_arch = "x86_64")]
        return std::is_x86_feature_detected!("avx2").then_some(Avx2(Detected));
        #[cfg(not(target_arch = "x86_64"))]
        None
    }
}

/// Which candidates [`gather`] keeps: those within `r2` (squared) of the box (centre and half
/// size relative to the cell's `centre`).
struct BoxTest {
    centre: Vec3,
    box_centre: Vec3,
    box_half: Vec3,
    r2: f32,
}

impl BoxTest {
    /// The test's vectors and squared radius, each number broadcast to a SIMD vector by `splat`
    /// (the wide candidate tests).
    #[cfg(any(
        target_arch = "x86_64",
        all(target_arch = "wasm32", target_feature = "simd128")
    ))]
    #[inline(always)]
    fn broadcast<V>(&self, splat: impl Fn(f32) -> V) -> ([[V; 3]; 3], V) {
        let vector = |v: Vec3| [v.x, v.y, v.z].map(&splat);
        (
            [self.centre, self.box_centre, self.box_half].map(vector),
            splat(self.r2),
        )
    }

    /// The points of `run` and their blocks of `LANES`, checked: every block's coordinates lie
    /// in `points` (the last one's past the run included), and columns of `lengths` have room
    /// for a block's store past every point of the run from candidate `m`.
    #[cfg(any(
        target_arch = "x86_64",
        all(target_arch = "wasm32", target_feature = "simd128")
    ))]
    #[inline(always)]
    fn blocks<const LANES: usize>(
        points: &[f32],
        run: &std::ops::Range<usize>,
        lengths: [usize; 3],
        m: usize,
    ) -> (usize, usize) {
        let blocks = run.len().div_ceil(LANES);
        assert!(3 * (run.start + LANES * blocks) <= points.len());
        assert!(m + run.len() + LANES <= lengths.into_iter().min().unwrap_or(0));
        (run.len(), blocks)
    }
}

/// Tests points `run` of `points` (flat coordinates, at least one float after the last), writing
/// those kept, relative to the cell's centre, into the columns from candidate `m` on; returns
/// the new `m`. Panics unless the columns have room for one past every point of the run from
/// `m`.
#[inline(always)]
// The page's build uses its own (`simd128`).
#[cfg_attr(
    all(target_arch = "wasm32", target_feature = "simd128"),
    allow(dead_code)
)]
fn keep_within(
    test: &BoxTest,
    points: &[f32],
    run: std::ops::Range<usize>,
    (xs, ys, zs): (&mut [f32], &mut [f32], &mut [f32]),
    mut m: usize,
) -> usize {
    let (centre, box_centre, box_half) = (
        Vec3A::from(test.centre),
        Vec3A::from(test.box_centre),
        Vec3A::from(test.box_half),
    );
    let len = run.len();
    // The run's coordinates, with the padding a 16-byte load of its last point reads.
    let run = &points[3 * run.start..3 * run.end + 1];
    assert!(m + len < xs.len().min(ys.len()).min(zs.len()));
    for i in 0..len {
        // SAFETY: 3 i + 4 ≤ 3 len + 1, the run's length; m counts the candidates kept so far, at
        // most those visited, so stays below the columns' length (asserted; checked bounds here
        // cost 5 % of the whole search).
        #[allow(unsafe_code)]
        unsafe {
            let q =
                Vec3A::from_vec4(Vec4::from_slice(run.get_unchecked(3 * i..3 * i + 4))) - centre;
            let d = ((q - box_centre).abs() - box_half).max(Vec3A::ZERO);
            *xs.get_unchecked_mut(m) = q.x;
            *ys.get_unchecked_mut(m) = q.y;
            *zs.get_unchecked_mut(m) = q.z;
            m += (d.length_squared() <= test.r2) as usize;
        }
    }
    m
}

/// For each mask of eight lanes, the lanes set in it in order, then zeros: the permutation that
/// packs them to the front (the wide candidate tests' compaction).
#[cfg(any(
    target_arch = "x86_64",
    all(target_arch = "wasm32", target_feature = "simd128")
))]
const PACKING: [[u8; 8]; 256] = {
    let mut table = [[0u8; 8]; 256];
    let mut mask = 0;
    while mask < 256 {
        let (mut lane, mut to) = (0, 0);
        while lane < 8 {
            if mask & (1 << lane) != 0 {
                table[mask][to] = lane as u8;
                to += 1;
            }
            lane += 1;
        }
        mask += 1;
    }
    table
};

// The baseline build's candidate test: four points at a time in the page's (SIMD128, which can
// pack lanes), one at a time elsewhere.
#[cfg(not(all(target_arch = "wasm32", target_feature = "simd128")))]
use keep_within as keep_within_baseline;
#[cfg(all(target_arch = "wasm32", target_feature = "simd128"))]
use simd128::keep_within as keep_within_baseline;

/// [`keep_within`] four points at a time in SIMD128, with the operations glam's `Vec3A` does
/// there in the same order per point (so the same candidates, to the bit).
#[cfg(all(target_arch = "wasm32", target_feature = "simd128"))]
mod simd128 {
    use super::BoxTest;
    use std::arch::wasm32::*;

    /// [`super::PACKING`]'s first sixteen as byte indices, for a byte shuffle.
    const PACK: [[u8; 16]; 16] = {
        let mut table = [[0u8; 16]; 16];
        let mut byte = 0;
        while byte < 16 * 16 {
            let (mask, at) = (byte / 16, byte % 16);
            table[mask][at] = 4 * super::PACKING[mask][at / 4] + (at % 4) as u8;
            byte += 1;
        }
        table
    };

    /// [`super::keep_within`] four points at a time: `points` has [`super::PADDING`] points
    /// after the last, and the columns room for eight past every point of the run from `m`
    /// (both asserted).
    #[inline(always)]
    pub fn keep_within(
        test: &BoxTest,
        points: &[f32],
        run: std::ops::Range<usize>,
        (xs, ys, zs): (&mut [f32], &mut [f32], &mut [f32]),
        mut m: usize,
    ) -> usize {
        let (len, blocks) = BoxTest::blocks::<4>(points, &run, [xs.len(), ys.len(), zs.len()], m);
        let ([centre, box_centre, box_half], r2) = test.broadcast(|c| f32x4_splat(c));
        let zero = f32x4_splat(0.0);
        for b in 0..blocks {
            // SAFETY: block b's 12 floats lie in `points`; each store writes four floats from
            // candidate m, at most the run's points before it past the first m (both asserted).
            #[allow(unsafe_code)]
            unsafe {
                let p = points.as_ptr().add(3 * (run.start + 4 * b));
                let load = |j: usize| v128_load(p.add(4 * j).cast());
                // x0 y0 z0 x1 | y1 z1 x2 y2 | z2 x3 y3 z3
                let (a, bc, c) = (load(0), load(1), load(2));
                let q = [
                    i32x4_shuffle::<0, 1, 2, 5>(i32x4_shuffle::<0, 3, 6, 0>(a, bc), c),
                    i32x4_shuffle::<0, 1, 2, 6>(i32x4_shuffle::<1, 4, 7, 0>(a, bc), c),
                    i32x4_shuffle::<0, 1, 4, 7>(i32x4_shuffle::<2, 5, 0, 0>(a, bc), c),
                ];
                let mut d = [zero; 3];
                let mut q_rel = [zero; 3];
                for a in 0..3 {
                    q_rel[a] = f32x4_sub(q[a], centre[a]);
                    let off = f32x4_abs(f32x4_sub(q_rel[a], box_centre[a]));
                    let gap = f32x4_pmax(f32x4_sub(off, box_half[a]), zero);
                    d[a] = f32x4_mul(gap, gap);
                }
                let d2 = f32x4_add(f32x4_add(d[0], d[1]), d[2]);
                let within = i32x4_bitmask(f32x4_le(d2, r2)) as usize;
                // Lanes past the run's end are not its points.
                let kept = within & (0xf >> (4 * (b + 1)).saturating_sub(len));
                let pack = v128_load(PACK[kept].as_ptr().cast());
                for (a, column) in [&mut *xs, &mut *ys, &mut *zs].into_iter().enumerate() {
                    v128_store(
                        column.as_mut_ptr().add(m).cast(),
                        i8x16_swizzle(q_rel[a], pack),
                    );
                }
                m += kept.count_ones() as usize;
            }
        }
        m
    }
}

/// [`keep_within`] in AVX2, eight points at a time, with the same operations in the same order
/// per point as the scalar loop (so the same candidates, to the bit).
#[cfg(target_arch = "x86_64")]
mod wide {
    use super::BoxTest;
    use std::arch::x86_64::*;

    use super::PACKING;

    /// [`super::keep_within`] eight points at a time: `points` has [`super::PADDING`] points
    /// after the last, and the columns room for eight past every point of the run from `m`
    /// (both asserted).
    ///
    /// # Safety
    /// The processor has AVX2.
    #[target_feature(enable = "avx2")]
    #[allow(unsafe_code)]
    pub unsafe fn keep_within(
        test: &BoxTest,
        points: &[f32],
        run: std::ops::Range<usize>,
        (xs, ys, zs): (&mut [f32], &mut [f32], &mut [f32]),
        mut m: usize,
    ) -> usize {
        let (len, blocks) = BoxTest::blocks::<8>(points, &run, [xs.len(), ys.len(), zs.len()], m);
        let ([centre, box_centre, box_half], r2) = test.broadcast(|c| _mm256_set1_ps(c));
        let magnitude = _mm256_castsi256_ps(_mm256_set1_epi32(0x7fff_ffff));
        for b in 0..blocks {
            // SAFETY: block b's 24 floats lie in `points`; each store writes eight floats from
            // candidate m, at most the run's points before it past the first m (both asserted).
            #[allow(unsafe_code)]
            unsafe {
                let p = points.as_ptr().add(3 * (run.start + 8 * b));
                let half = |j: usize| _mm_loadu_ps(p.add(4 * j));
                // Points 0-3 in the low halves, 4-7 in the high halves.
                let m03 = _mm256_set_m128(half(3), half(0));
                let m14 = _mm256_set_m128(half(4), half(1));
                let m25 = _mm256_set_m128(half(5), half(2));
                let xy = _mm256_shuffle_ps::<0b10_01_11_10>(m14, m25);
                let yz = _mm256_shuffle_ps::<0b01_00_10_01>(m03, m14);
                let q = [
                    _mm256_shuffle_ps::<0b10_00_11_00>(m03, xy),
                    _mm256_shuffle_ps::<0b11_01_10_00>(yz, xy),
                    _mm256_shuffle_ps::<0b11_00_11_01>(yz, m25),
                ];
                let mut d = [_mm256_setzero_ps(); 3];
                let mut q_rel = [_mm256_setzero_ps(); 3];
                for a in 0..3 {
                    q_rel[a] = _mm256_sub_ps(q[a], centre[a]);
                    let off = _mm256_and_ps(_mm256_sub_ps(q_rel[a], box_centre[a]), magnitude);
                    let gap = _mm256_max_ps(_mm256_sub_ps(off, box_half[a]), _mm256_setzero_ps());
                    d[a] = _mm256_mul_ps(gap, gap);
                }
                let d2 = _mm256_add_ps(_mm256_add_ps(d[0], d[1]), d[2]);
                let within = _mm256_movemask_ps(_mm256_cmp_ps::<_CMP_LE_OQ>(d2, r2)) as usize;
                // Lanes past the run's end are not its points.
                let kept = within & (0xff >> (8 * (b + 1)).saturating_sub(len));
                let pack = _mm256_cvtepu8_epi32(_mm_loadl_epi64(PACKING[kept].as_ptr().cast()));
                for (a, column) in [&mut *xs, &mut *ys, &mut *zs].into_iter().enumerate() {
                    let packed = _mm256_permutevar8x32_ps(q_rel[a], pack);
                    _mm256_storeu_ps(column.as_mut_ptr().add(m), packed);
                }
                m += kept.count_ones() as usize;
            }
        }
        m
    }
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    #[cfg(target_arch = "x86_64")]
    fn the_wide_candidate_test_keeps_what_the_narrow_one_keeps_bit_for_bit() {
        if Avx2::detect().is_none() {
            eprintln!("no AVX2 here: one build only");
            return;
        }
        // Runs of every length up to 40, from points 0 to 49 or ending at the last point (the
        // padding read), boxes of several sizes, and radii exactly at some point's distance (a
        // tie the two must break alike).
        let mut seed = 7u64;
        let mut rnd = move || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (seed >> 40) as f32 / (1u64 << 24) as f32
        };
        let n = 200;
        let points: Vec<f32> = (0..3 * (n + PADDING)).map(|_| rnd() * 2.0 - 1.0).collect();
        let mut kept_any = 0;
        for trial in 0..400 {
            let len = trial % 41;
            let from = if trial % 4 == 1 { n - len } else { trial % 50 };
            let to = from + len;
            let centre = Vec3::new(rnd() - 0.5, rnd() - 0.5, rnd() - 0.5) * 0.2;
            let box_centre = Vec3::new(rnd() - 0.5, rnd() - 0.5, rnd() - 0.5) * 0.3;
            let box_half = Vec3::new(rnd(), rnd(), rnd()) * 0.3;
            let mut test = BoxTest {
                centre,
                box_centre,
                box_half,
                r2: (rnd() * 0.8).powi(2),
            };
            if trial % 3 == 0 && to > from {
                // The radius exactly at the distance of one of the run's points, as the
                // narrow loop computes it.
                let q = Vec3A::from(Vec3::from_slice(
                    &points[3 * (from + trial % (to - from))..],
                )) - Vec3A::from(centre);
                let d =
                    ((q - Vec3A::from(box_centre)).abs() - Vec3A::from(box_half)).max(Vec3A::ZERO);
                test.r2 = d.length_squared();
            }
            let start = trial % 5;
            let columns = || std::array::from_fn(|_| vec![f32::NAN; start + 48]);
            let ([mut x1, mut y1, mut z1], [mut x2, mut y2, mut z2]): (
                [Vec<f32>; 3],
                [Vec<f32>; 3],
            ) = (columns(), columns());
            let narrow = keep_within(&test, &points, from..to, (&mut x1, &mut y1, &mut z1), start);
            // SAFETY: the processor has AVX2 (checked above).
            #[allow(unsafe_code)]
            let wide = unsafe {
                wide::keep_within(&test, &points, from..to, (&mut x2, &mut y2, &mut z2), start)
            };
            assert_eq!(narrow, wide, "trial {trial}");
            let bits = |v: &[f32]| v[..narrow].iter().map(|f| f.to_bits()).collect::<Vec<_>>();
            for (a, b) in [(&x1, &x2), (&y1, &y2), (&z1, &z2)] {
                assert_eq!(bits(a), bits(b), "trial {trial}");
            }
            kept_any += narrow - start;
        }
        assert!(kept_any > 1000, "the trials keep points ({kept_any})");
    }
}
