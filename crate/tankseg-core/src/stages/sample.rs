//! Scans above the point budget (not in the paper, whose scans are ~10 M points): the stages
//! segment an even random sample of `sampling.max_points` points ([`take`]), a sparser scan of the
//! same tank; then every point of the scan is labelled from the structures the sample gave
//! ([`label_all`]). A point not in the sample takes the normal of its nearest segmented sample
//! point, is labelled by the labels stage's own rule at its own position, and on a plate carries
//! that neighbour's deviation over along the plate's normal (the reference surface is smooth over
//! the centimetres between them).

use crate::class::Class;
use crate::error::{Result, TanksegError};
use crate::geometry::Plane;
use crate::member::MemberIndex;
use crate::progress::{Stage, WorkCounter};
use crate::stages::findings;
use crate::stages::labels::{Found, Labeller, Labels};
use crate::stages::preprocess::Preprocessed;
use crate::stages::Context;
use crate::tank::{Cloud, TankCloud, TankFrame};
use glam::{IVec3, Vec3};
use rayon::prelude::*;
use rustc_hash::FxHashMap;

pub struct Sample {
    /// The sampled points, relative to the scan's offset.
    pub cloud: Cloud,
    /// Input index of each sample point, ascending.
    pub of: Vec<u32>,
}

/// An even random sample of about `max_points` of `cloud`'s finite points. Each is kept with the
/// same probability, decided by a hash of its index: the sample keeps the scan's density
/// everywhere in proportion, whatever order the file holds its points in, and is the same on any
/// thread count.
pub fn take(cloud: &Cloud, max_points: usize) -> Sample {
    let finite = cloud.points.par_iter().filter(|p| p.is_finite()).count();
    let keep = (max_points as f64 / finite.max(1) as f64).min(1.0);
    let threshold = (keep * u64::MAX as f64) as u64;
    let of: Vec<u32> = (0..cloud.points.len() as u32)
        .into_par_iter()
        .filter(|&i| cloud.points[i as usize].is_finite() && mix(i as u64) <= threshold)
        .collect();
    let points = of.par_iter().map(|&i| cloud.points[i as usize]).collect();
    Sample {
        cloud: Cloud::new(cloud.offset, points),
        of,
    }
}

/// splitmix64's finaliser: index → uniformly spread bits.
fn mix(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9e37_79b9_7f4a_7c15);
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

/// What the segmentation of a sample left to label the rest with.
pub struct Fitted<'a> {
    pub frame: &'a TankFrame,
    /// The sample's segmented points (tank frame) and their normals.
    pub tank: &'a TankCloud,
    pub pre: &'a Preprocessed,
    pub labeller: &'a Labeller,
    /// Per sample point.
    pub labels: &'a Labels,
    /// Per sample point.
    pub deviation: &'a [f32],
    pub found: Found<'a>,
}

/// Labels and deviations of every point of the scan, input order.
pub struct AllPoints {
    pub labels: Labels,
    pub deviation: Vec<f32>,
    /// Points not labelled noise.
    pub used: usize,
}

/// Every point of `cloud` labelled from the structures fitted to `sample`: sample points keep
/// their own labels; the others are labelled as described in the module's comment, and are noise
/// where no segmented sample point is near (an outlier, or a region SOR removed).
pub fn label_all(
    ctx: &Context,
    cloud: &Cloud,
    sample: &Sample,
    fitted: &Fitted,
) -> Result<AllPoints> {
    let n = cloud.points.len();
    // The plane of each plate, signed as its deviations are.
    let planes = MemberIndex::new(findings::members(&fitted.found));
    let grid = NearestGrid::new(fitted, &planes);
    let noise = Class::Noise.code();
    let mut label = vec![noise; n];
    let mut instance = vec![0u16; n];
    let mut deviation = vec![f32::NAN; n];
    // Chunks of a million points, each labelled in cell order: the queries' grid cells and
    // footprints then stay in cache (a scan's points come in any order).
    const CHUNK: usize = 1 << 20;
    let counter = WorkCounter::new(ctx.progress_sink(), Stage::LabelAll, n);
    label
        .par_chunks_mut(CHUNK)
        .zip(instance.par_chunks_mut(CHUNK))
        .zip(deviation.par_chunks_mut(CHUNK))
        .enumerate()
        .for_each(|(c, ((label, instance), deviation))| {
            let start = c * CHUNK;
            let mut s = sample.of.partition_point(|&i| (i as usize) < start);
            let mut queries: Vec<(u64, u32, Vec3)> = Vec::with_capacity(label.len());
            for k in 0..label.len() {
                let i = start + k;
                if sample.of.get(s) == Some(&(i as u32)) {
                    label[k] = fitted.labels.label[s];
                    instance[k] = fitted.labels.instance[s];
                    deviation[k] = fitted.deviation[s];
                    s += 1;
                } else if cloud.points[i].is_finite() {
                    let p = fitted.frame.to_tank(cloud.points[i]);
                    queries.push((packed(cell_of(p, grid.cell_m)), k as u32, p));
                }
            }
            queries.sort_unstable_by_key(|q| q.0);
            for (done, &(_, k, p)) in queries.iter().enumerate() {
                if done % 65536 == 0 && !counter.add(65536) {
                    return;
                }
                let k = k as usize;
                let Some(q) = grid.nearest(p) else { continue };
                let (l, m) = fitted.labeller.label(p, q.normal);
                label[k] = l;
                instance[k] = m;
                // The neighbour's deviation, where it lies on the same plate.
                if (q.label, q.instance) == (l, m) {
                    if let Some(plane) = planes.get(l, m) {
                        deviation[k] = q.deviation_base + plane.signed_distance(p);
                    }
                }
            }
        });
    if counter.cancelled() {
        return Err(TanksegError::Cancelled);
    }
    let used = label.par_iter().filter(|&&l| l != noise).count();
    Ok(AllPoints {
        labels: Labels { label, instance },
        deviation,
        used,
    })
}

/// A segmented sample point, with what the points nearest to it take from it.
struct Segmented {
    normal: Vec3,
    label: u8,
    instance: u16,
    /// Its deviation less its distance from its plate's plane: a point beside it on the same
    /// plate deviates by this plus its own distance.
    deviation_base: f32,
    /// Its neighbourhood's mean distance (SOR's statistic): how far from it a point is still its
    /// neighbour.
    reach_m: f32,
}

/// The segmented sample points binned in cubic cells of a few points each, for nearest-point
/// queries within a cell's reach. Each cell's points are stored in a row, so a query reads a few
/// cache lines (the scan's points come in any order, and the queries are bound by memory).
struct NearestGrid {
    cell_m: f32,
    /// Grouped by cell; what a query measures apart from what it takes from the nearest.
    positions: Vec<Vec3>,
    points: Vec<Segmented>,
    /// Each occupied cell's range in `points` and `positions`.
    cells: FxHashMap<u64, (u32, u32)>,
}

/// Points per occupied cell the grid aims at: measured fastest among 4, 12 and 24 (fewer cells
/// to look up against more points to measure).
const POINTS_PER_CELL: f32 = 12.0;

impl NearestGrid {
    fn new(fitted: &Fitted, planes: &MemberIndex<Plane>) -> NearestGrid {
        let tank = fitted.tank;
        NearestGrid::build(&tank.points, |t| {
            let u = fitted.pre.used[t] as usize;
            let (label, instance) = (fitted.labels.label[u], fitted.labels.instance[u]);
            let deviation_base = planes.get(label, instance).map_or(f32::NAN, |plane| {
                fitted.deviation[u] - plane.signed_distance(tank.points[t])
            });
            Segmented {
                reach_m: fitted.pre.mean_distance[t],
                normal: tank.normals[t],
                label,
                instance,
                deviation_base,
            }
        })
    }

    /// The grid of `positions`, point `t` carrying `segmented(t)`.
    fn build(positions: &[Vec3], segmented: impl Fn(usize) -> Segmented + Sync) -> NearestGrid {
        let cell_m = cell_size(positions);
        let mut keyed: Vec<(u64, u32)> = positions
            .par_iter()
            .enumerate()
            .map(|(i, &p)| (key(cell_of(p, cell_m)), i as u32))
            .collect();
        keyed.par_sort_unstable();
        let mut cells = FxHashMap::default();
        let mut start = 0;
        for run in keyed.chunk_by(|a, b| a.0 == b.0) {
            let end = start + run.len();
            cells.insert(run[0].0, (start as u32, end as u32));
            start = end;
        }
        NearestGrid {
            cell_m,
            positions: keyed
                .par_iter()
                .map(|&(_, t)| positions[t as usize])
                .collect(),
            points: keyed
                .par_iter()
                .map(|&(_, t)| segmented(t as usize))
                .collect(),
            cells,
        }
    }

    /// The nearest segmented point to `p`, if `p` is within its neighbourhood: farther out it is
    /// an outlier that SOR would have removed.
    fn nearest(&self, p: Vec3) -> Option<&Segmented> {
        let (d2, j) = self.nearest_within(p)?;
        let q = &self.points[j];
        (d2 <= q.reach_m * q.reach_m).then_some(q)
    }

    /// The squared distance to and index of the nearest point within the 27 cells around `p`
    /// (exact within one cell's width of it).
    fn nearest_within(&self, p: Vec3) -> Option<(f32, usize)> {
        let c = cell_of(p, self.cell_m);
        let mut best: Option<(f32, usize)> = None;
        self.scan(c, p, &mut best);
        // A neighbouring cell is searched only if it is nearer than the nearest point yet.
        let f = p / self.cell_m - c.as_vec3();
        let gap = |d: i32, f: f32| match d {
            -1 => f * self.cell_m,
            1 => (1.0 - f) * self.cell_m,
            _ => 0.0,
        };
        for dz in -1..=1 {
            for dy in -1..=1 {
                for dx in -1..=1 {
                    if (dx, dy, dz) == (0, 0, 0) {
                        continue;
                    }
                    let near2 = gap(dx, f.x).powi(2) + gap(dy, f.y).powi(2) + gap(dz, f.z).powi(2);
                    if best.is_none_or(|(d2, _)| near2 < d2) {
                        self.scan(c + IVec3::new(dx, dy, dz), p, &mut best);
                    }
                }
            }
        }
        best
    }

    fn scan(&self, c: IVec3, p: Vec3, best: &mut Option<(f32, usize)>) {
        let Some(&(a, b)) = self.cells.get(&key(c)) else {
            return;
        };
        for j in a as usize..b as usize {
            let d2 = self.positions[j].distance_squared(p);
            if best.is_none_or(|(b2, _)| d2 < b2) {
                *best = Some((d2, j));
            }
        }
    }
}

fn cell_of(p: Vec3, cell_m: f32) -> IVec3 {
    (p / cell_m).floor().as_ivec3()
}

/// A cell's coordinates, 21 bits an axis: ordered by z, then y, then x (neighbouring rows of
/// cells sort near one another).
fn packed(c: IVec3) -> u64 {
    let b = |v: i32| (v as u64 ^ 0x10_0000) & 0x1f_ffff;
    b(c.x) | b(c.y) << 21 | b(c.z) << 42
}

/// A cell's hash key, mixed (the map's hash would otherwise bin by the low bits, one axis). Cells
/// that share a key only add candidates to a query (every candidate is measured), never a wrong
/// answer.
fn key(c: IVec3) -> u64 {
    mix(packed(c))
}

/// A cell size giving about [`POINTS_PER_CELL`] points per occupied cell. Measured on an even
/// sample of at most 2^20 points, whose cells scale as a plate's do: a sample of 1/s of the points
/// fills cells √s times wider as the whole cloud fills its own.
fn cell_size(points: &[Vec3]) -> f32 {
    const PROBE: usize = 1 << 20;
    let step = points.len().div_ceil(PROBE).max(1);
    let probe: Vec<Vec3> = points.iter().step_by(step).copied().collect();
    let widen = (step as f32).sqrt();
    let mut cell_m = 0.05_f32;
    for _ in 0..4 {
        let mut keys: Vec<u64> = probe
            .par_iter()
            .map(|&p| key(cell_of(p, cell_m * widen)))
            .collect();
        keys.par_sort_unstable();
        keys.dedup();
        let per_cell = probe.len() as f32 / keys.len().max(1) as f32;
        let next = (cell_m * (POINTS_PER_CELL / per_cell).sqrt()).clamp(0.002, 2.0);
        let settled = (next / cell_m - 1.0).abs() < 0.15;
        cell_m = next;
        if settled {
            break;
        }
    }
    cell_m
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Points a few centimetres apart on three plates, as a segmented tank's are.
    fn plates(n: usize) -> Vec<Vec3> {
        (0..n)
            .map(|i| {
                let f = |k: f32| (i as f32 * k).fract() * 20.0;
                match i % 3 {
                    0 => Vec3::new(f(0.618_034), f(0.414_214), 0.0),
                    1 => Vec3::new(f(0.618_034), 0.0, f(0.732_051)),
                    _ => Vec3::new(5.0, f(0.414_214), f(0.732_051)),
                }
            })
            .collect()
    }

    /// The sample keeps `max_points` of the finite points, within a percent, evenly over the
    /// file's order, in ascending input order; the same every time.
    #[test]
    fn a_sample_is_even_and_the_same_every_time() {
        let mut points = plates(400_000);
        for p in points.iter_mut().step_by(101) {
            *p = Vec3::NAN;
        }
        let cloud = Cloud::new(glam::DVec3::new(5e5, 6e6, 0.0), points);
        let s = take(&cloud, 100_000);
        let finite = cloud.points.iter().filter(|p| p.is_finite()).count();
        assert!(
            (s.of.len() as f64 / 100_000.0 - 1.0).abs() < 0.01,
            "{}",
            s.of.len()
        );
        assert!(s.of.windows(2).all(|w| w[0] < w[1]));
        assert!(s.of.iter().all(|&i| cloud.points[i as usize].is_finite()));
        assert_eq!(s.cloud.offset, cloud.offset);
        // Each quarter of the file keeps its share.
        for q in 0..4u32 {
            let kept = s.of.iter().filter(|&&i| i / 100_000 == q).count();
            assert!(
                (kept as f64 / 25_000.0 - 1.0).abs() < 0.03,
                "quarter {q}: {kept}"
            );
        }
        assert_eq!(take(&cloud, 100_000).of, s.of);
        // At or above the cloud's size, every finite point.
        assert_eq!(take(&cloud, finite).of.len(), finite);
    }

    /// The nearest point as a search of every point finds it, for queries within a cell's width
    /// of a point (the grid's promise); about a dozen points per occupied cell.
    #[test]
    fn the_nearest_point_is_the_nearest() {
        let points = plates(60_000);
        let grid = NearestGrid::build(&points, |_| Segmented {
            normal: Vec3::Z,
            label: 0,
            instance: 0,
            deviation_base: 0.0,
            reach_m: f32::INFINITY,
        });
        let per_cell = points.len() as f32 / grid.cells.len() as f32;
        assert!((6.0..=24.0).contains(&per_cell), "{per_cell} points a cell");
        let mut checked = 0;
        for i in 0..2_000 {
            let f = |k: f32| (i as f32 * k).fract();
            let q = points[i * 29] + (Vec3::new(f(0.31), f(0.57), f(0.83)) - 0.5) * grid.cell_m;
            let (d2, j) = grid.nearest_within(q).expect("a point near");
            let best = points
                .iter()
                .map(|p| p.distance_squared(q))
                .fold(f32::INFINITY, f32::min);
            if best.sqrt() <= grid.cell_m {
                assert_eq!(d2, best, "query {q}");
                assert_eq!(grid.positions[j].distance_squared(q), best);
                checked += 1;
            }
        }
        assert!(checked > 1_500, "{checked}");
        // Far from every point: nothing within a cell's reach.
        assert!(grid.nearest_within(Vec3::new(50.0, 50.0, 50.0)).is_none());
    }
}
