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
use crate::neighbours::NearestIndex;
use crate::progress::{Stage, WorkCounter};
use crate::stages::findings;
use crate::stages::labels::{Found, Labeller, Labels};
use crate::stages::preprocess::Preprocessed;
use crate::stages::Context;
use crate::tank::{Cloud, TankCloud, TankFrame};
use glam::Vec3;
use rayon::prelude::*;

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
    /// The scan's unit in metres: the sample was segmented in metres.
    pub scale: f32,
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
    let grid = NearestGrid::new(ctx, fitted, &planes);
    let noise = Class::Noise.code();
    let mut label = vec![noise; n];
    let mut instance = vec![0u16; n];
    let mut deviation = vec![f32::NAN; n];
    // Chunks of about a million queries (up to four million points), each labelled in cell order:
    // the queries' grid cells and footprints then stay in cache (a scan's points come in any
    // order). Fewer spread the queries over the tank (16 M points, 4 M of them queries: label_all
    // 3160 ms in chunks of a million points, 2935 in four); more, and the chunk's labels, written
    // in that order, leave the cache (100 M points, 88 M queries: 40.4 s in a million, 43.2 in
    // four; one run each). At least two chunks a thread, of one size, so that every thread has
    // work.
    let queries = n.saturating_sub(sample.of.len()).max(1);
    let most = ((1usize << 20) as f64 * n as f64 / queries as f64).clamp(1.0, (1 << 22) as f64);
    let chunks = n
        .div_ceil(most as usize)
        .max(2 * rayon::current_num_threads());
    let chunk = n.div_ceil(chunks).max(1);
    let counter = WorkCounter::new(ctx.progress_sink(), Stage::LabelAll, n);
    label
        .par_chunks_mut(chunk)
        .zip(instance.par_chunks_mut(chunk))
        .zip(deviation.par_chunks_mut(chunk))
        .enumerate()
        .for_each(|(c, ((label, instance), deviation))| {
            let start = c * chunk;
            let mut s = sample.of.partition_point(|&i| (i as usize) < start);
            let to_tank = |i: usize| fitted.frame.to_tank(cloud.points[i] * fitted.scale);
            // (cell, position in the chunk), packed to sort as one word.
            let mut queries: Vec<u64> = Vec::new();
            for k in 0..label.len() {
                let i = start + k;
                if sample.of.get(s) == Some(&(i as u32)) {
                    label[k] = fitted.labels.label[s];
                    instance[k] = fitted.labels.instance[s];
                    deviation[k] = fitted.deviation[s];
                    s += 1;
                } else if cloud.points[i].is_finite() {
                    let cell = grid.index.cell_order(to_tank(i)).min(u32::MAX as usize);
                    queries.push((cell as u64) << 32 | k as u64);
                }
            }
            queries.sort_unstable();
            for (done, &q) in queries.iter().enumerate() {
                if done % 65536 == 0 && !counter.add(65536) {
                    return;
                }
                let k = q as u32 as usize;
                let p = to_tank(start + k);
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

/// The segmented sample points in the neighbour grid, for nearest-point queries, each with what
/// the points nearest to it take from it.
struct NearestGrid {
    index: NearestIndex,
    /// In the index's order.
    points: Vec<Segmented>,
    /// The farthest a segmented point's neighbourhood reaches, m.
    reach_m: f32,
}

impl NearestGrid {
    fn new(ctx: &Context, fitted: &Fitted, planes: &MemberIndex<Plane>) -> NearestGrid {
        let tank = fitted.tank;
        let pc = &ctx.cfg.preprocess;
        let index = NearestIndex::new(&tank.points, pc.neighbours, pc.max_neighbour_distance_m);
        let points: Vec<Segmented> = index
            .order
            .par_iter()
            .map(|&t| {
                let t = t as usize;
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
            .collect();
        let reach_m = points
            .iter()
            .map(|s: &Segmented| s.reach_m)
            .filter(|r| r.is_finite())
            .fold(0.0, f32::max);
        NearestGrid {
            index,
            points,
            reach_m,
        }
    }

    /// The nearest segmented point to `p`, if `p` is within its neighbourhood: farther out it is
    /// an outlier that SOR would have removed.
    fn nearest(&self, p: Vec3) -> Option<&Segmented> {
        let (d2, j) = self.index.nearest(p, self.reach_m)?;
        let q = &self.points[j];
        (d2 <= q.reach_m * q.reach_m).then_some(q)
    }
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

    /// The nearest point as a search of every point finds it, for queries within the distance
    /// asked of it, a cell's width or several (the index's promise).
    #[test]
    fn the_nearest_point_is_the_nearest() {
        let points = plates(60_000);
        let index = NearestIndex::new(&points, 50, 0.75);
        let cell_m = index.cell_m();
        let mut checked = [0; 2];
        for i in 0..2_000 {
            let f = |k: f32| (i as f32 * k).fract();
            let off = Vec3::new(f(0.31), f(0.57), f(0.83)) - 0.5;
            for (k, within_m) in [cell_m, 3.0 * cell_m].into_iter().enumerate() {
                // Off the plates by up to twice the distance asked.
                let q = points[i * 29] + off * 4.0 * within_m;
                let best = points
                    .iter()
                    .map(|p| p.distance_squared(q))
                    .fold(f32::INFINITY, f32::min);
                if best.sqrt() <= within_m {
                    let (d2, j) = index.nearest(q, within_m).expect("a point near");
                    assert_eq!(d2, best, "query {q} within {within_m}");
                    let found = points[index.order[j] as usize];
                    assert_eq!(found.distance_squared(q), best);
                    checked[k] += 1;
                }
            }
        }
        assert!(checked.iter().all(|&n| n > 500), "{checked:?}");
        // Far from every point: nothing within the reach.
        assert!(index.nearest(Vec3::new(50.0, 50.0, 50.0), cell_m).is_none());
        assert!(index.nearest(Vec3::new(-1e9, 3.0, 1e12), cell_m).is_none());
    }
}
