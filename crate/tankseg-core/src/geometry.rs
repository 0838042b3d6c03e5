//! Planes, least-squares fits and the small linear algebra the stages share.

use glam::{DVec3, Vec3};
use nalgebra::{Matrix3, SymmetricEigen};

/// An oriented plane `normal · p + d = 0` with a unit normal.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Plane {
    pub normal: Vec3,
    pub d: f32,
}

impl Plane {
    pub fn from_point_normal(point: Vec3, normal: Vec3) -> Self {
        let normal = normal.normalize();
        Plane {
            normal,
            d: -normal.dot(point),
        }
    }

    /// Plane through three points, `None` when they are (nearly) collinear.
    pub fn from_points(a: Vec3, b: Vec3, c: Vec3) -> Option<Self> {
        let n = (b - a).cross(c - a);
        let len = n.length();
        if !(len > 1e-6) {
            return None;
        }
        Some(Plane::from_point_normal(a, n / len))
    }

    #[inline]
    pub fn signed_distance(&self, p: Vec3) -> f32 {
        self.normal.dot(p) + self.d
    }

    /// The same plane with its normal turned to point along `direction`'s side.
    pub fn oriented_towards(self, direction: Vec3) -> Self {
        if self.normal.dot(direction) < 0.0 {
            Plane {
                normal: -self.normal,
                d: -self.d,
            }
        } else {
            self
        }
    }

    /// A plane `[a, b, c, d]` in input coordinates (the report's) in a cloud's local coordinates
    /// (input minus `offset`).
    pub fn from_input(abcd: [f64; 4], offset: DVec3) -> Plane {
        let n = DVec3::new(abcd[0], abcd[1], abcd[2]);
        Plane {
            normal: n.as_vec3().normalize(),
            d: (abcd[3] + n.dot(offset)) as f32,
        }
    }

    /// The same plane with `point` on its positive side.
    pub fn oriented_towards_point(self, point: Vec3) -> Self {
        if self.signed_distance(point) < 0.0 {
            Plane {
                normal: -self.normal,
                d: -self.d,
            }
        } else {
            self
        }
    }

    /// A point on the plane (the foot of the origin).
    pub fn point(&self) -> Vec3 {
        -self.d * self.normal
    }

    /// The angle between the two planes' normals, ignoring orientation, in degrees.
    pub fn angle_to_deg(&self, normal: Vec3) -> f32 {
        self.normal
            .dot(normal.normalize())
            .abs()
            .min(1.0)
            .acos()
            .to_degrees()
    }
}

/// Running first and second moments of a point set, in f64 so millions of points sum exactly enough.
#[derive(Clone, Copy, Debug, Default)]
pub struct Moments {
    pub count: u64,
    sum: DVec3,
    /// xx, xy, xz, yy, yz, zz
    sum_sq: [f64; 6],
}

impl Moments {
    #[inline]
    pub fn add(&mut self, p: Vec3) {
        let p = p.as_dvec3();
        self.count += 1;
        self.sum += p;
        self.sum_sq[0] += p.x * p.x;
        self.sum_sq[1] += p.x * p.y;
        self.sum_sq[2] += p.x * p.z;
        self.sum_sq[3] += p.y * p.y;
        self.sum_sq[4] += p.y * p.z;
        self.sum_sq[5] += p.z * p.z;
    }

    pub fn merge(mut self, other: &Moments) -> Moments {
        self.count += other.count;
        self.sum += other.sum;
        for (a, b) in self.sum_sq.iter_mut().zip(other.sum_sq) {
            *a += b;
        }
        self
    }

    /// Moments of `points[indices]`, summed in fixed chunks so the result does not depend on the
    /// number of threads.
    pub fn of(points: &[Vec3], indices: &[u32]) -> Moments {
        use rayon::prelude::*;
        let parts: Vec<Moments> = indices
            .par_chunks(1 << 16)
            .map(|chunk| {
                let mut m = Moments::default();
                for &i in chunk {
                    m.add(points[i as usize]);
                }
                m
            })
            .collect();
        parts.iter().fold(Moments::default(), |acc, m| acc.merge(m))
    }

    pub fn centroid(&self) -> DVec3 {
        self.sum / self.count.max(1) as f64
    }

    /// The covariance matrix about the centroid.
    pub fn covariance(&self) -> Matrix3<f64> {
        let n = self.count.max(1) as f64;
        let c = self.centroid();
        let s = &self.sum_sq;
        let xx = s[0] / n - c.x * c.x;
        let xy = s[1] / n - c.x * c.y;
        let xz = s[2] / n - c.x * c.z;
        let yy = s[3] / n - c.y * c.y;
        let yz = s[4] / n - c.y * c.z;
        let zz = s[5] / n - c.z * c.z;
        Matrix3::new(xx, xy, xz, xy, yy, yz, xz, yz, zz)
    }

    /// The least-squares plane: through the centroid, normal along the smallest principal axis.
    pub fn plane(&self) -> Option<Plane> {
        if self.count < 3 {
            return None;
        }
        let (vectors, _) = sorted_eigen(self.covariance());
        let n = vectors[0];
        let c = self.centroid();
        let plane = Plane::from_point_normal(c.as_vec3(), n.as_vec3());
        plane.normal.is_finite().then_some(plane)
    }
}

/// Eigenvectors of a symmetric 3×3 matrix, sorted by ascending eigenvalue, with the eigenvalues.
pub fn sorted_eigen(m: Matrix3<f64>) -> ([DVec3; 3], [f64; 3]) {
    let eig = SymmetricEigen::new(m);
    let mut order = [0usize, 1, 2];
    order.sort_by(|&a, &b| eig.eigenvalues[a].total_cmp(&eig.eigenvalues[b]));
    let vec = |i: usize| {
        let c = eig.eigenvectors.column(i);
        DVec3::new(c[0], c[1], c[2])
    };
    (
        [vec(order[0]), vec(order[1]), vec(order[2])],
        [
            eig.eigenvalues[order[0]],
            eig.eigenvalues[order[1]],
            eig.eigenvalues[order[2]],
        ],
    )
}

/// Enough for any neighbourhood with a surface direction (quadratic convergence from the first
/// step); only near-isotropic blobs, whose normal means nothing, would take more.
const NEWTON_STEPS: usize = 24;

/// Unit normal of a local neighbourhood from its covariance (smallest eigenvector), with a
/// direct solver: this runs once per point, ten million times per scan.
///
/// Returns the eigenvector and the surface variation λ_min / (λ0 + λ1 + λ2) (0 on a perfect plane,
/// 1/3 for an isotropic blob), or `None` for degenerate neighbourhoods (a line or a single point).
pub fn smallest_eigenvector(cov: [f32; 6]) -> Option<(Vec3, f32)> {
    smallest_eigenvectors([cov])[0]
}

/// [`smallest_eigenvector`] of `N` covariances at once, with the same result for each: their
/// Newton iterations interleaved, so that one's divisions run while another's wait (each alone is
/// a chain of dependent divisions, most of the solver's time).
#[inline(always)]
pub fn smallest_eigenvectors<const N: usize>(covs: [[f32; 6]; N]) -> [Option<(Vec3, f32)>; N] {
    let cubics = covs.map(Cubic::of);
    let mut lambda = [0f64; N];
    let mut done = cubics.map(|c| c.is_none());
    for _ in 0..NEWTON_STEPS {
        if done.iter().all(|&d| d) {
            break;
        }
        for ((c, l), d) in cubics.iter().zip(&mut lambda).zip(&mut done) {
            if let (Some(c), false) = (c, *d) {
                *d = c.newton_step(l);
            }
        }
    }
    let mut out = [None; N];
    for ((o, c), &l) in out.iter_mut().zip(&cubics).zip(&lambda) {
        *o = c.as_ref().and_then(|c| c.eigenvector(l));
    }
    out
}

/// A covariance scaled to unit magnitude (for conditioning) and its characteristic cubic
/// λ³ − c2 λ² + c1 λ − c0.
#[derive(Clone, Copy)]
struct Cubic {
    /// [xx, xy, xz, yy, yz, zz].
    a: [f64; 6],
    c2: f64,
    c1: f64,
    c0: f64,
}

impl Cubic {
    /// `None` for a zero or isotropic covariance (no preferred direction).
    #[inline(always)]
    fn of(cov: [f32; 6]) -> Option<Cubic> {
        let a = cov.map(|v| v as f64);
        let scale = a.iter().fold(0f64, |m, v| m.max(v.abs()));
        if !(scale > 0.0) {
            return None;
        }
        let inv = 1.0 / scale;
        let [a00, a01, a02, a11, a12, a22] = a.map(|v| v * inv);
        let c2 = a00 + a11 + a22;
        let q = c2 / 3.0;
        let spread = (a00 - q).powi(2)
            + (a11 - q).powi(2)
            + (a22 - q).powi(2)
            + 2.0 * (a01 * a01 + a02 * a02 + a12 * a12);
        if spread < 1e-24 {
            return None;
        }
        Some(Cubic {
            a: [a00, a01, a02, a11, a12, a22],
            c2,
            c1: a00 * a11 + a00 * a22 + a11 * a22 - a01 * a01 - a02 * a02 - a12 * a12,
            c0: a00 * (a11 * a22 - a12 * a12) - a01 * (a01 * a22 - a12 * a02)
                + a02 * (a01 * a12 - a11 * a02),
        })
    }

    /// One step of Newton's method towards the smallest root, from `lambda` (0 to start); whether
    /// it has converged. The matrix is positive semi-definite, so 0 lies left of the smallest
    /// root, where the cubic rises and is concave: every step lands short of the root, never
    /// past it. On a planar neighbourhood the smallest root is far below the others and a few
    /// steps suffice; no trigonometry.
    #[inline(always)]
    fn newton_step(&self, lambda: &mut f64) -> bool {
        let (c2, c1, c0, l) = (self.c2, self.c1, self.c0, *lambda);
        let value = ((l - c2) * l + c1) * l - c0;
        let slope = (3.0 * l - 2.0 * c2) * l + c1;
        if !(slope > 1e-300) {
            return true;
        }
        let step = value / slope;
        *lambda = l - step;
        step.abs() <= 1e-8 * c2
    }

    /// The eigenvector of eigenvalue `lambda`: the largest cross product of two rows of
    /// (A − λI); and the surface variation.
    #[inline(always)]
    fn eigenvector(&self, lambda: f64) -> Option<(Vec3, f32)> {
        let [a00, a01, a02, a11, a12, a22] = self.a;
        let r0 = DVec3::new(a00 - lambda, a01, a02);
        let r1 = DVec3::new(a01, a11 - lambda, a12);
        let r2 = DVec3::new(a02, a12, a22 - lambda);
        let candidates = [r0.cross(r1), r0.cross(r2), r1.cross(r2)];
        let best = candidates
            .into_iter()
            .max_by(|a, b| a.length_squared().total_cmp(&b.length_squared()))
            .unwrap();
        let len = best.length();
        if !(len > 1e-12) {
            return None;
        }
        let variation = (lambda / self.c2).clamp(0.0, 1.0 / 3.0) as f32;
        Some(((best / len).as_vec3(), variation))
    }
}

/// `x.floor() as i32` without the library call that `floor` costs on baseline x86-64 (it runs for
/// every point in several stages). Saturates like `as`; NaN gives 0.
#[inline]
pub fn floor_i32(x: f32) -> i32 {
    let t = x as i32;
    t.saturating_sub((x < t as f32) as i32)
}

/// The tank axis (0 x, 1 y, 2 z) `v` runs most along.
pub fn main_axis(v: Vec3) -> usize {
    let a = v.abs();
    match (a.x >= a.y && a.x >= a.z, a.y >= a.z) {
        (true, _) => 0,
        (false, true) => 1,
        (false, false) => 2,
    }
}

/// The `q` quantile (0..=1) of `values`, reordering them. NaN-free input expected.
pub fn quantile(values: &mut [f32], q: f32) -> f32 {
    if values.is_empty() {
        return f32::NAN;
    }
    let rank = quantile_rank(values.len(), q);
    select_total(values, rank);
    values[rank]
}

/// `f32::total_cmp`'s order as unsigned integers (its own transform of the bits, sign bit
/// flipped): sorting and selecting these is 2–3× faster than through `total_cmp`, which
/// transforms both values at every comparison (findings sort and select every plate point's
/// distances several times). Its own inverse but for the sign bit: see [`from_total_order`].
#[inline]
fn total_order(bits: u32) -> u32 {
    bits ^ ((((bits as i32) >> 31) as u32) >> 1) ^ 0x8000_0000
}

#[inline]
fn from_total_order(key: u32) -> u32 {
    let bits = key ^ 0x8000_0000;
    bits ^ ((((bits as i32) >> 31) as u32) >> 1)
}

/// Runs `f` on `values` turned into their [`total_order`] keys in place, and turns them back.
fn on_total_order_keys<R>(values: &mut [f32], f: impl FnOnce(&mut [u32]) -> R) -> R {
    let keys: &mut [u32] = bytemuck::cast_slice_mut(values);
    for k in keys.iter_mut() {
        *k = total_order(*k);
    }
    let out = f(keys);
    for k in keys.iter_mut() {
        *k = from_total_order(*k);
    }
    out
}

/// Sorts `values` as `sort_unstable_by(f32::total_cmp)` does (the same result bit for bit:
/// values equal in that order are equal bits), faster.
pub fn sort_total(values: &mut [f32]) {
    // From a few hundred values on, a radix sort of the keys beats comparing them.
    const RADIX_FROM: usize = 256;
    on_total_order_keys(values, |keys| {
        // (Its counts are 32-bit.)
        if (RADIX_FROM..=u32::MAX as usize).contains(&keys.len()) {
            radix_sort(keys)
        } else {
            keys.sort_unstable()
        }
    });
}

/// Reorders `values` as `select_nth_unstable_by(rank, f32::total_cmp)` does: `values[rank]` the
/// value of that rank, none before it above it, none after it below it.
pub fn select_total(values: &mut [f32], rank: usize) {
    on_total_order_keys(values, |keys| {
        keys.select_nth_unstable(rank);
    });
}

/// Least significant digit first, a byte a pass; a pass whose byte all keys share is skipped.
fn radix_sort(keys: &mut [u32]) {
    let mut counts = [[0u32; 256]; 4];
    for &k in keys.iter() {
        for (d, c) in counts.iter_mut().enumerate() {
            c[(k >> (8 * d)) as usize & 255] += 1;
        }
    }
    let mut spare = vec![0u32; keys.len()];
    let (mut from, mut to): (&mut [u32], &mut [u32]) = (keys, &mut spare);
    let mut in_spare = false;
    for (d, c) in counts.iter_mut().enumerate() {
        let shift = 8 * d;
        if c[(from[0] >> shift) as usize & 255] as usize == from.len() {
            continue;
        }
        let mut start = 0;
        for c in c.iter_mut() {
            let n = *c;
            *c = start;
            start += n;
        }
        for &k in from.iter() {
            let digit = (k >> shift) as usize & 255;
            to[c[digit] as usize] = k;
            c[digit] += 1;
        }
        std::mem::swap(&mut from, &mut to);
        in_spare = !in_spare;
    }
    if in_spare {
        to.copy_from_slice(from);
    }
}

/// [`quantile`] of values already sorted (by `total_cmp`): the same value, without reordering.
pub fn quantile_of_sorted(sorted: &[f32], q: f32) -> f32 {
    if sorted.is_empty() {
        return f32::NAN;
    }
    sorted[quantile_rank(sorted.len(), q)]
}

/// Which of `n` ordered values is their `q` quantile.
fn quantile_rank(n: usize, q: f32) -> usize {
    ((n - 1) as f32 * q.clamp(0.0, 1.0)).round() as usize
}

/// Sample size for the bounds, extents and extremities stages read off a cloud: millions of
/// points fix them far beyond a scan's accuracy, a few hundred thousand already do.
pub const SAMPLE_POINTS: usize = 200_000;

/// The quantiles `qs` of `value` over an even sample of `points` (every (n / `sample`)-th point).
pub fn sampled_quantiles<const N: usize>(
    points: &[Vec3],
    sample: usize,
    value: impl Fn(Vec3) -> f32,
    qs: [f32; N],
) -> [f32; N] {
    let mut v: Vec<f32> = points
        .iter()
        .step_by((points.len() / sample.max(1)).max(1))
        .map(|&p| value(p))
        .collect();
    qs.map(|q| quantile(&mut v, q))
}

/// How much of a cloud's tails a robust extent leaves out, on each side: one of two, so that
/// every stage that measures a cloud measures it the same way.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Tails {
    /// 5 %: the bulk, what the cloud is. Up to 5 % of the points on each side may be anywhere
    /// (strays kilometres away, a stuck return) without moving it: the units check measures it,
    /// strays are told by it, a plate's width and length are read from it.
    Bulk,
    /// 0.1 %: where its points lie, the last few strays aside. Boxes and grids that must hold
    /// the points (the neighbour grid, the tank's box, the hull's coverage cells, the frame's
    /// extents) span it.
    Span,
}

impl Tails {
    fn quantiles(self) -> [f32; 2] {
        match self {
            Tails::Bulk => [0.05, 0.95],
            Tails::Span => [0.001, 0.999],
        }
    }
}

/// The robust extent `[lo, hi]` of `value` over `points` (an even sample of [`SAMPLE_POINTS`]).
pub fn robust_extent(points: &[Vec3], value: impl Fn(Vec3) -> f32, tails: Tails) -> [f32; 2] {
    sampled_quantiles(points, SAMPLE_POINTS, value, tails.quantiles())
}

/// [`robust_extent`] along each axis: the box's low and high corners.
pub fn robust_box(points: &[Vec3], tails: Tails) -> (Vec3, Vec3) {
    let e = [0, 1, 2].map(|a| robust_extent(points, |p| p[a], tails));
    (Vec3::from(e.map(|b| b[0])), Vec3::from(e.map(|b| b[1])))
}

/// Where the bulk of a cloud lies: per axis, its [`Tails::Bulk`] extent over its finite points.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Bulk {
    pub lo: Vec3,
    pub hi: Vec3,
}

impl Bulk {
    /// The bulk of `points`' finite points; `None` if there are none.
    pub fn of(points: &[Vec3]) -> Option<Bulk> {
        let finite: Vec<Vec3> = points
            .iter()
            .step_by((points.len() / SAMPLE_POINTS).max(1))
            .copied()
            .filter(|p| p.is_finite())
            .collect();
        if finite.is_empty() {
            return None;
        }
        let (lo, hi) = robust_box(&finite, Tails::Bulk);
        Some(Bulk { lo, hi })
    }

    /// Its largest side, m.
    pub fn extent(&self) -> f32 {
        (self.hi - self.lo).max_element()
    }

    /// Whether `p` lies within `margin_m` of it on every axis.
    #[inline]
    pub fn holds(&self, p: Vec3, margin_m: f32) -> bool {
        p.cmpge(self.lo - margin_m).all() && p.cmple(self.hi + margin_m).all()
    }
}

/// The mean of `value` over an even sample of `points` (every (n / `sample`)-th), leaving out the
/// share `trim` at each end: the middle of a cloud that a few far outliers cannot move (and, unlike
/// a median, between two walls rather than on one of them).
pub fn sampled_trimmed_mean(
    points: &[Vec3],
    sample: usize,
    value: impl Fn(Vec3) -> f32,
    trim: f32,
) -> f32 {
    let mut v: Vec<f32> = points
        .iter()
        .step_by((points.len() / sample.max(1)).max(1))
        .map(|&p| value(p))
        .filter(|v| v.is_finite())
        .collect();
    let (lo, hi) = (quantile(&mut v, trim), quantile(&mut v, 1.0 - trim));
    let (sum, n) = v
        .iter()
        .filter(|&&x| x >= lo && x <= hi)
        .fold((0f64, 0usize), |(s, n), &x| (s + x as f64, n + 1));
    (sum / n.max(1) as f64) as f32
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Values of every kind, duplicates among them, in sizes either side of the radix sort's.
    fn awkward_values(n: usize, seed: u64) -> Vec<f32> {
        let mut state = seed | 1;
        let special = [
            0.0,
            -0.0,
            f32::NAN,
            -f32::NAN,
            f32::INFINITY,
            f32::NEG_INFINITY,
            f32::MIN_POSITIVE / 4.0,
            -1e-40,
            f32::MAX,
            f32::MIN,
        ];
        (0..n)
            .map(|_| {
                state ^= state << 13;
                state ^= state >> 7;
                state ^= state << 17;
                match state % 10 {
                    0 => special[(state >> 8) as usize % special.len()],
                    1 => ((state >> 20) % 7) as f32 * 0.25 - 0.5,
                    _ => f32::from_bits((state >> 16) as u32) % 1e3,
                }
            })
            .collect()
    }

    #[test]
    fn sorting_and_selecting_by_keys_is_the_total_order_bit_for_bit() {
        let bits = |v: &[f32]| v.iter().map(|x| x.to_bits()).collect::<Vec<u32>>();
        for (n, seed) in [
            (1, 3),
            (2, 5),
            (17, 7),
            (255, 11),
            (256, 13),
            (700, 17),
            (5000, 19),
        ] {
            let values = awkward_values(n, seed);
            let mut expected = values.clone();
            expected.sort_unstable_by(f32::total_cmp);
            let mut sorted = values.clone();
            sort_total(&mut sorted);
            assert_eq!(bits(&sorted), bits(&expected), "{n} values");
            for rank in [0, n / 3, n / 2, n - 1] {
                let mut selected = values.clone();
                select_total(&mut selected, rank);
                assert_eq!(selected[rank].to_bits(), expected[rank].to_bits());
                assert!(selected[..rank]
                    .iter()
                    .all(|v| v.total_cmp(&selected[rank]).is_le()));
                assert!(selected[rank..]
                    .iter()
                    .all(|v| v.total_cmp(&selected[rank]).is_ge()));
                selected.sort_unstable_by(f32::total_cmp);
                assert_eq!(bits(&selected), bits(&expected), "the same values");
            }
        }
    }

    #[test]
    fn least_squares_plane_recovers_tilted_plane() {
        let truth = Plane::from_point_normal(Vec3::new(1.0, 2.0, 3.0), Vec3::new(0.1, 0.2, 1.0));
        let u = truth.normal.any_orthonormal_vector();
        let v = truth.normal.cross(u);
        let mut m = Moments::default();
        for i in 0..20 {
            for j in 0..20 {
                m.add(truth.point() + u * i as f32 * 0.3 + v * j as f32 * 0.2);
            }
        }
        let fit = m.plane().unwrap().oriented_towards(truth.normal);
        assert!(fit.angle_to_deg(truth.normal) < 1e-3);
        assert!((fit.d - truth.d).abs() < 1e-4);
    }

    #[test]
    fn closed_form_eigenvector_matches_nalgebra() {
        let cases = [
            [2.0f32, 0.3, 0.1, 1.5, -0.2, 0.01],
            [1.0, 0.0, 0.0, 1.0, 0.0, 0.0001],
            [0.001, 0.0, 0.0, 1.0, 0.5, 1.0],
            // A noisy plate seen at a slant, a stiffener's edge (two small eigenvalues), and a
            // blob close to isotropic.
            [0.0031, 0.0012, 0.0004, 0.0027, -0.0009, 0.0006],
            [1.0, 0.0, 0.0, 0.002, 0.0005, 0.001],
            [1.0, 0.01, -0.02, 0.98, 0.015, 0.95],
        ];
        for c in cases {
            let (n, variation) = smallest_eigenvector(c).unwrap();
            let m = Matrix3::new(
                c[0] as f64,
                c[1] as f64,
                c[2] as f64,
                c[1] as f64,
                c[3] as f64,
                c[4] as f64,
                c[2] as f64,
                c[4] as f64,
                c[5] as f64,
            );
            let (v, values) = sorted_eigen(m);
            assert!(
                n.as_dvec3().dot(v[0]).abs() > 0.9999,
                "{c:?}: {n} vs {}",
                v[0]
            );
            let expect = (values[0] / values.iter().sum::<f64>()).clamp(0.0, 1.0 / 3.0);
            assert!(
                (variation as f64 - expect).abs() < 1e-6,
                "{c:?}: {variation} vs {expect}"
            );
        }
    }

    #[test]
    fn fast_floor_matches_floor() {
        for x in [-2.5f32, -2.0, -1e-7, 0.0, 1e-7, 0.999, 1.0, 3.7, -1e6, 1e6] {
            assert_eq!(floor_i32(x), x.floor() as i32, "{x}");
        }
    }

    #[test]
    fn degenerate_neighbourhoods_have_no_normal() {
        assert!(smallest_eigenvector([0.0; 6]).is_none());
        assert!(smallest_eigenvector([1.0, 0.0, 0.0, 1.0, 0.0, 1.0]).is_none());
    }
}
