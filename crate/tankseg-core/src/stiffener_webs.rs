//! Where a hull plate's stiffeners meet it: each web's trace on the plate, in the plate's 2-D
//! coordinates. Next to the plate, distance to the plane alone cannot tell a web's root from the
//! plate (both lie within its noise band, and the estimated normals there blend the two), nor a
//! shallow stiffener's flange from a plate dented by as much; with the traces known, such a point
//! goes to whichever is nearer, the plate or the web.
//!
//! The stiffeners of one plate run parallel (longitudinals along the ship, vertical stiffeners on a
//! bulkhead): their direction is found from all the web points together, then each web's trace
//! from the points in a long, narrow strip along that direction, so that a web seen by a few
//! points per metre (at a grazing angle, or in a sample) is still traced.

use crate::config::StiffenerWebConfig;
use crate::footprint::Footprint;
use crate::geometry::{floor_i32, Plane};
use glam::{Vec2, Vec3};
use rustc_hash::FxHashMap as HashMap;

/// The stiffener webs of one plate: for each direction, the web traces by strip.
#[derive(Clone, Debug)]
pub struct StiffenerWebs {
    u: Vec3,
    v: Vec3,
    cfg: StiffenerWebConfig,
    directions: Vec<Direction>,
    level: Level,
}

#[derive(Clone, Debug)]
struct Direction {
    /// The webs' normal in the plate's coordinates (the traces run square to it).
    across: Vec2,
    /// Mean offset (along `across`) of the web points in each strip, keyed by (across, along)
    /// index, and their number.
    traces: CellMap<(f32, u32)>,
}

/// Web points of one plate (on a stiffener, above the plate's band, normal square to the plate), in
/// any order, from any thread: merge the parts, then [`WebSamples::finish`].
#[derive(Clone, Default)]
pub struct WebSamples {
    /// In-plane position, in-plane normal (not normalised: its length says how square to the
    /// plate the point's normal stands) and distance from the plane.
    points: Vec<(Vec2, Vec2, f32)>,
}

/// A plate's own level: the mean distance of its points from its plane, by cell of
/// `level_cell_m`.
#[derive(Clone, Debug, Default)]
pub struct Level(CellMap<f32>);

impl Level {
    /// The level of plate points at `p`, `d` from `plane`, summed in the order given (so the
    /// same whatever the thread count).
    pub fn of(
        plane: &Plane,
        points: impl Iterator<Item = (Vec3, f32)>,
        cfg: &StiffenerWebConfig,
    ) -> Level {
        let (u, v) = Footprint::axes(plane);
        let cells: Vec<((i32, i32), (f32, u32))> = points
            .map(|(p, d)| (level_cell(u, v, p, cfg), (d, 1)))
            .collect();
        let sums = CellMap::of(&cells, |a, b| (a.0 + b.0, a.1 + b.1));
        Level(sums.map(|(sum, n)| sum / n as f32))
    }
}

/// Values by 2-D cell: a dense array over the cells' bounds (read for every point near a plate),
/// or a map where the bounds are far larger than the cells in them (coplanar points kilometres
/// apart).
#[derive(Clone, Debug)]
enum CellMap<V> {
    /// `height` rows of `width` cells from cell `min` (the height kept: a division at every
    /// lookup cost the labels stage a tenth of its time).
    Dense {
        min: (i32, i32),
        width: i32,
        height: i32,
        values: Vec<Option<V>>,
    },
    Sparse(HashMap<(i32, i32), V>),
}

/// Most cells a [`CellMap`]'s dense array spans: a plate of 400 m × 400 m at 0.2 m.
const MAX_DENSE_CELLS: i64 = 1 << 22;

impl<V> Default for CellMap<V> {
    fn default() -> CellMap<V> {
        CellMap::Sparse(HashMap::default())
    }
}

impl<V: Copy> CellMap<V> {
    /// The values of `entries`, those of one cell merged in the order given.
    fn of(entries: &[((i32, i32), V)], merge: impl Fn(V, V) -> V) -> CellMap<V> {
        let (mut lo, mut hi) = ((i32::MAX, i32::MAX), (i32::MIN, i32::MIN));
        for &(c, _) in entries {
            lo = (lo.0.min(c.0), lo.1.min(c.1));
            hi = (hi.0.max(c.0), hi.1.max(c.1));
        }
        let size = (hi.0 as i64 - lo.0 as i64 + 1, hi.1 as i64 - lo.1 as i64 + 1);
        // Saturating: cells of points a world away span all of i32 on both axes.
        if entries.is_empty() || size.0.saturating_mul(size.1) > MAX_DENSE_CELLS {
            let mut map: HashMap<(i32, i32), V> = HashMap::default();
            for &(c, v) in entries {
                map.entry(c).and_modify(|m| *m = merge(*m, v)).or_insert(v);
            }
            return CellMap::Sparse(map);
        }
        let (width, height) = (size.0 as i32, size.1 as i32);
        let mut values: Vec<Option<V>> = vec![None; (width * height) as usize];
        for &(c, v) in entries {
            let slot = &mut values[((c.1 - lo.1) * width + (c.0 - lo.0)) as usize];
            *slot = Some(slot.map_or(v, |m| merge(m, v)));
        }
        CellMap::Dense {
            min: lo,
            width,
            height,
            values,
        }
    }

    fn get(&self, c: (i32, i32)) -> Option<V> {
        match self {
            CellMap::Dense {
                min,
                width,
                height,
                values,
            } => {
                let (x, y) = (c.0 as i64 - min.0 as i64, c.1 as i64 - min.1 as i64);
                let (width, height) = (*width as i64, *height as i64);
                let inside = x >= 0 && y >= 0 && x < width && y < height;
                if inside {
                    values[(y * width + x) as usize]
                } else {
                    None
                }
            }
            CellMap::Sparse(map) => map.get(&c).copied(),
        }
    }

    fn map<W>(self, f: impl Fn(V) -> W) -> CellMap<W> {
        match self {
            CellMap::Dense {
                min,
                width,
                height,
                values,
            } => CellMap::Dense {
                min,
                width,
                height,
                values: values.into_iter().map(|v| v.map(&f)).collect(),
            },
            CellMap::Sparse(map) => {
                CellMap::Sparse(map.into_iter().map(|(c, v)| (c, f(v))).collect())
            }
        }
    }

    /// Every cell holding a value, with it (in no particular order).
    fn iter(&self) -> Box<dyn Iterator<Item = ((i32, i32), V)> + '_> {
        match self {
            CellMap::Dense {
                min, width, values, ..
            } => Box::new(values.iter().enumerate().filter_map(move |(k, v)| {
                let (x, y) = (k as i32 % width, k as i32 / width);
                v.map(|v| ((min.0 + x, min.1 + y), v))
            })),
            CellMap::Sparse(map) => Box::new(map.iter().map(|(&c, &v)| (c, v))),
        }
    }
}

/// What each thread of a pass over the points gathers, merged at the end.
pub trait Mergeable: Clone + Default + Send {
    fn merge(self, other: Self) -> Self;
}

impl Mergeable for Vec<u32> {
    fn merge(mut self, mut other: Vec<u32>) -> Vec<u32> {
        self.append(&mut other);
        self
    }
}

impl<A: Mergeable, B: Mergeable> Mergeable for (A, B) {
    fn merge(self, other: (A, B)) -> (A, B) {
        (self.0.merge(other.0), self.1.merge(other.1))
    }
}

impl Mergeable for WebSamples {
    fn merge(mut self, mut other: WebSamples) -> WebSamples {
        self.points.append(&mut other.points);
        self
    }
}

impl WebSamples {
    /// A point that may be a web's, at `p` with normal `n`, `d` from the plane.
    pub fn add(&mut self, plane: &Plane, p: Vec3, n: Vec3, d: f32) {
        let (u, v) = Footprint::axes(plane);
        self.points.push((
            Vec2::new(p.dot(u), p.dot(v)),
            Vec2::new(n.dot(u), n.dot(v)),
            d,
        ));
    }

    /// The plate's web directions, then a trace per strip holding enough of their points: of the
    /// points standing more than `band_m` above the plate's `level` where they stand (a dent or a
    /// bulge, whose flanks lean as a web's normals do, lifts the level with it).
    pub fn finish(
        self,
        plane: &Plane,
        cfg: &StiffenerWebConfig,
        band_m: f32,
        level: Level,
    ) -> StiffenerWebs {
        let points: Vec<(Vec2, Vec2)> = (self.points.into_iter())
            .filter(|&(q, _, d)| {
                d - level.0.get(level_cell_in_plane(q, cfg)).unwrap_or(0.0) > band_m
            })
            .map(|(q, m, _)| (q, m))
            .collect();
        let bins = (180.0 / cfg.angle_bin_deg).round() as usize;
        // Each point's in-plane normal's angle, once (read again for each direction found).
        let angles: Vec<f32> = (points.iter())
            .map(|&(_, m)| m.y.atan2(m.x).to_degrees().rem_euclid(180.0))
            .collect();
        let bin_of = |a: f32| ((a / cfg.angle_bin_deg) as usize).min(bins - 1);
        let mut histogram = vec![0f32; bins];
        for (&(_, m), &a) in points.iter().zip(&angles) {
            histogram[bin_of(a)] += m.length_squared();
        }
        // Each bin with its neighbours, as the angle of a direction falls across bin edges.
        let smoothed: Vec<f32> = (0..bins)
            .map(|b| histogram[(b + bins - 1) % bins] + histogram[b] + histogram[(b + 1) % bins])
            .collect();
        let mut peaks: Vec<usize> = Vec::new();
        let mut order: Vec<usize> = (0..bins).collect();
        order.sort_by(|&a, &b| smoothed[b].total_cmp(&smoothed[a]));
        for b in order {
            let far_from_peaks = peaks.iter().all(|&p| {
                let gap = (b as f32 - p as f32).abs() * cfg.angle_bin_deg;
                gap.min(180.0 - gap) > 2.0 * cfg.angle_tolerance_deg
            });
            let strong = peaks.first().map_or(smoothed[b] > 0.0, |&p| {
                smoothed[b] >= cfg.second_direction_share * smoothed[p]
            });
            if !strong || peaks.len() == 2 {
                break;
            }
            if far_from_peaks {
                peaks.push(b);
            }
        }
        let cos_tolerance = cfg.angle_tolerance_deg.to_radians().cos();
        let directions = peaks
            .into_iter()
            .map(|b| {
                // The weighted mean angle of the peak's three bins (doubled, as angles mod 180°).
                let mut sum = Vec2::ZERO;
                for (&(_, m), &a) in points.iter().zip(&angles) {
                    let gap = (a - (b as f32 + 0.5) * cfg.angle_bin_deg).abs();
                    if gap.min(180.0 - gap) <= 1.5 * cfg.angle_bin_deg {
                        let doubled = (2.0 * a).to_radians();
                        sum += m.length_squared() * Vec2::new(doubled.cos(), doubled.sin());
                    }
                }
                let angle = 0.5 * sum.y.atan2(sum.x);
                let across = Vec2::new(angle.cos(), angle.sin());
                let along = across.perp();
                // Each strip along the webs: its points' offsets across them, sorted.
                let mut strips: HashMap<i32, Vec<f32>> = HashMap::default();
                for &(q, m) in &points {
                    let len = m.length();
                    if len == 0.0 || (m.dot(across) / len).abs() < cos_tolerance {
                        continue;
                    }
                    let along_index = floor_i32(q.dot(along) / cfg.strip_length_m);
                    strips.entry(along_index).or_default().push(q.dot(across));
                }
                let mut traces = HashMap::default();
                for (along_index, mut offsets) in strips {
                    offsets.sort_by(f32::total_cmp);
                    // Centres lie half a strip apart at least, so two can share a strip's
                    // key: the better seen is kept.
                    for (offset, n) in web_centres(&offsets, cfg) {
                        let key = (floor_i32(offset / cfg.strip_width_m), along_index);
                        traces
                            .entry(key)
                            .and_modify(|t: &mut (f32, u32)| {
                                if n > t.1 {
                                    *t = (offset, n)
                                }
                            })
                            .or_insert((offset, n));
                    }
                }
                let traces: Vec<_> = traces.into_iter().collect();
                Direction {
                    across,
                    traces: CellMap::of(&traces, |kept, _| kept),
                }
            })
            .collect();
        let (u, v) = Footprint::axes(plane);
        StiffenerWebs {
            u,
            v,
            cfg: *cfg,
            directions,
            level,
        }
    }
}

/// The webs' centres among `offsets` (sorted, across the webs, in m) and each one's number of
/// points: a window `width_m` wide started on every `width_m` bin holding enough points, moved to
/// the mean of the points inside it until it settles (a web's points, spread by the noise, often
/// straddle a bin edge: the mean of each bin alone would put a trace on either side of the web,
/// each off by a share of the noise), and the windows that settled on the same web kept once.
fn web_centres(offsets: &[f32], cfg: &StiffenerWebConfig) -> Vec<(f32, u32)> {
    let width_m = cfg.strip_width_m;
    let half = 0.5 * width_m;
    let window = |centre: f32| {
        let lo = offsets.partition_point(|&a| a < centre - half);
        let hi = offsets.partition_point(|&a| a <= centre + half);
        &offsets[lo..hi]
    };
    let mut centres: Vec<(f32, u32)> = Vec::new();
    let mut start = 0;
    while start < offsets.len() {
        let bin = floor_i32(offsets[start] / width_m);
        let end = start + offsets[start..].partition_point(|&a| floor_i32(a / width_m) == bin);
        let seed = &offsets[start..end];
        start = end;
        if seed.len() < cfg.min_trace_points as usize {
            continue;
        }
        let mut centre = mean(seed);
        let mut inside = window(centre);
        for _ in 0..cfg.mean_shift_steps {
            if inside.is_empty() {
                break;
            }
            let moved_to = mean(inside);
            let settled = (moved_to - centre).abs() < cfg.mean_shift_settled_m;
            centre = moved_to;
            inside = window(centre);
            if settled {
                break;
            }
        }
        let n = inside.len() as u32;
        if n < cfg.min_trace_points {
            continue;
        }
        match centres.iter_mut().find(|c| (c.0 - centre).abs() < half) {
            Some(same) if n > same.1 => *same = (centre, n),
            Some(_) => {}
            None => centres.push((centre, n)),
        }
    }
    centres
}

fn mean(values: &[f32]) -> f32 {
    values.iter().sum::<f32>() / values.len() as f32
}

fn level_cell(u: Vec3, v: Vec3, p: Vec3, cfg: &StiffenerWebConfig) -> (i32, i32) {
    level_cell_in_plane(Vec2::new(p.dot(u), p.dot(v)), cfg)
}

/// [`level_cell`] of a point given by its in-plane coordinates.
fn level_cell_in_plane(q: Vec2, cfg: &StiffenerWebConfig) -> (i32, i32) {
    let cell_m = cfg.level_cell_m;
    (floor_i32(q.x / cell_m), floor_i32(q.y / cell_m))
}

impl StiffenerWebs {
    /// The plate's own level around `p`: its points' mean distance from the plane there (0 where
    /// none were seen).
    pub fn level(&self, p: Vec3) -> f32 {
        (self.level.0)
            .get(level_cell(self.u, self.v, p, &self.cfg))
            .unwrap_or(0.0)
    }

    /// Takes the plate's level from a second pass instead (one that leaves out what stands proud
    /// of the first level: a flange at a shallow stiffener's depth).
    pub fn set_level(&mut self, level: Level) {
        self.level = level;
    }

    /// In-plane distance from `p` to the nearest web trace in its strip or the strips beside it;
    /// None where no web was seen.
    pub fn distance(&self, p: Vec3) -> Option<f32> {
        let (q, cfg) = (Vec2::new(p.dot(self.u), p.dot(self.v)), &self.cfg);
        let mut nearest: Option<f32> = None;
        for d in &self.directions {
            let a = q.dot(d.across);
            let (ia, il) = (
                floor_i32(a / cfg.strip_width_m),
                floor_i32(q.dot(d.across.perp()) / cfg.strip_length_m),
            );
            for da in -1..=1 {
                if let Some((offset, _)) = d.traces.get((ia + da, il)) {
                    let e = (a - offset).abs();
                    nearest = Some(nearest.map_or(e, |n| n.min(e)));
                }
            }
        }
        nearest
    }
}

/// A stiffener traced on its plate: where its web stands across the plate's main direction of
/// webs, and how much of it was traced.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WebLine {
    /// Along [`StiffenerWebs::across`] from the plate's in-plane origin, at `along_m`, m.
    pub offset_m: f32,
    /// The same at 0 along the webs: the offset at `a` along is `intercept_m + drift · a`.
    pub intercept_m: f32,
    /// How far across the plate's webs drift per metre along them (all of a plate's alike).
    pub drift: f32,
    /// Strips of `strip_length_m` its web was traced in.
    pub strips: u32,
    /// Web points its traces were taken from.
    pub points: u32,
    /// The middle of the strips it was traced in, along the webs ([`StiffenerWebs::along`]), m.
    pub along_m: f32,
}

impl StiffenerWebs {
    /// How many directions of webs were found on the plate (0–2, the main one first).
    pub fn directions(&self) -> usize {
        self.directions.len()
    }

    /// The in-plane unit vector across direction `d`'s webs, tank frame.
    pub fn across(&self, d: usize) -> Vec3 {
        let a = self.directions[d].across;
        self.u * a.x + self.v * a.y
    }

    /// The in-plane unit vector along direction `d`'s webs, tank frame.
    pub fn along(&self, d: usize) -> Vec3 {
        let a = self.directions[d].across.perp();
        self.u * a.x + self.v * a.y
    }

    /// Direction `d`'s stiffeners, across it in order: its traces grouped where they stand
    /// within `line_gap_m` of each other across the webs; the webs' common drift across as they
    /// run (the direction, found from the normals, is off by a fraction of a degree: over a 40 m
    /// plate, centimetres) fitted to all groups at once; each group at the mean (by points) of its
    /// traces within `line_trim_m` of their median, with that drift taken out; kept where traced
    /// in `line_min_strips` strips and `line_min_share` of the best-traced one's, and not intruding on the others'
    /// spacing ([`without_intruders`]).
    pub fn lines(&self, d: usize) -> Vec<WebLine> {
        let cfg = &self.cfg;
        let main = &self.directions[d];
        let mut traces: Vec<Trace> = (main.traces.iter())
            .map(|((_, along), (offset, points))| Trace {
                offset,
                points,
                along: (along as f32 + 0.5) * cfg.strip_length_m,
            })
            .collect();
        traces.sort_by(|a, b| a.offset.total_cmp(&b.offset));
        let mut groups: Vec<&[Trace]> = Vec::new();
        let mut start = 0;
        while start < traces.len() {
            let mut end = start + 1;
            while end < traces.len()
                && traces[end].offset - traces[end - 1].offset <= cfg.line_gap_m
            {
                end += 1;
            }
            groups.push(&traces[start..end]);
            start = end;
        }
        // The direction is off by a fraction of a degree: a fit saying more is fitting noise.
        let drift = common_drift(&groups).clamp(-cfg.max_drift, cfg.max_drift);
        let mut lines: Vec<WebLine> = groups
            .iter()
            .map(|group| {
                let mut level: Vec<(f32, u32)> = (group.iter())
                    .map(|t| (t.offset - drift * t.along, t.points))
                    .collect();
                level.sort_by(|a, b| a.0.total_cmp(&b.0));
                let points: u32 = group.iter().map(|t| t.points).sum();
                let mut half = points / 2;
                let median = level
                    .iter()
                    .find(|t| {
                        let passed = half < t.1;
                        half = half.saturating_sub(t.1);
                        passed
                    })
                    .map_or(level[0].0, |t| t.0);
                // The mean of the traces near the median (by points): each trace is a mean of a
                // few points, the median of them as noisy as one.
                let near: Vec<&(f32, u32)> = (level.iter())
                    .filter(|t| (t.0 - median).abs() <= cfg.line_trim_m)
                    .collect();
                let weight: f32 = near.iter().map(|t| t.1 as f32).sum();
                let intercept = near.iter().map(|t| t.0 * t.1 as f32).sum::<f32>() / weight;
                let mut along: Vec<f32> = group.iter().map(|t| t.along).collect();
                along.sort_by(f32::total_cmp);
                along.dedup();
                let along_m = 0.5 * (along[0] + along[along.len() - 1]);
                WebLine {
                    offset_m: intercept + drift * along_m,
                    intercept_m: intercept,
                    drift,
                    strips: along.len() as u32,
                    points,
                    along_m,
                }
            })
            .collect();
        let best = lines.iter().map(|l| l.strips).max().unwrap_or(0);
        lines.retain(|l| {
            l.strips >= cfg.line_min_strips && l.strips as f32 >= cfg.line_min_share * best as f32
        });
        // Groups apart in their raw offsets can meet once the drift is taken out: one stiffener,
        // the better seen kept.
        lines.sort_by(|a, b| a.intercept_m.total_cmp(&b.intercept_m));
        lines.dedup_by(|b, a| {
            let same = (b.intercept_m - a.intercept_m).abs() <= cfg.line_gap_m;
            if same && b.points > a.points {
                std::mem::swap(a, b);
            }
            same
        });
        without_intruders(&mut lines, cfg.spacing_tolerance, cfg.few_points_share);
        lines
    }
}

/// One strip's trace of a web: its offset across the webs, points, and the strip's middle along
/// them.
struct Trace {
    offset: f32,
    points: u32,
    along: f32,
}

/// A plate's stiffener spacing from the gaps between its lines: the lower quartile, as where
/// stiffeners were missed, or a shelf stands apart, the median gap is a multiple of it (and a true
/// stiffener between two found ones would look an intruder).
pub fn spacing_of(gaps: &mut [f32]) -> f32 {
    crate::geometry::quantile(gaps, 0.25)
}

/// A plate's stiffener spacing from its lines (position, web points), by position: from the
/// gaps between the well-seen ones (at least `few_points_share` of the median line's points: a
/// weak line between two stiffeners, a bracket's or a manhole rim's, would halve it and double
/// every number — a 3-webframe tank's bottom was numbered 1–33 for 17), from all where fewer than
/// three are well seen; `None` with a single line.
pub fn spacing_of_lines(lines: &[(f32, u32)], few_points_share: f32) -> Option<f32> {
    let mut points: Vec<f32> = lines.iter().map(|l| l.1 as f32).collect();
    if points.is_empty() {
        return None;
    }
    let typical = crate::geometry::quantile(&mut points, 0.5);
    let strong: Vec<f32> = (lines.iter())
        .filter(|l| l.1 as f32 >= few_points_share * typical)
        .map(|l| l.0)
        .collect();
    let positions: Vec<f32> = match strong.len() >= 3 {
        true => strong,
        false => lines.iter().map(|l| l.0).collect(),
    };
    let mut gaps: Vec<f32> = positions.windows(2).map(|w| w[1] - w[0]).collect();
    (!gaps.is_empty()).then(|| spacing_of(&mut gaps))
}

/// Takes out of `lines` (by offset) each one standing between two neighbours that are the plate's
/// typical spacing apart (within `tolerance` of it) and better seen than it: the end of a stringer
/// deck's face plate on a bulkhead, a pipe bracket; not a stiffener the others' spacing expects.
fn without_intruders(lines: &mut Vec<WebLine>, tolerance: f32, few_points_share: f32) {
    if lines.len() < 3 {
        return;
    }
    let placed: Vec<(f32, u32)> = lines.iter().map(|l| (l.offset_m, l.points)).collect();
    let Some(typical) = spacing_of_lines(&placed, few_points_share) else {
        return;
    };
    let mut k = 1;
    while k + 1 < lines.len() {
        let (before, it, after) = (&lines[k - 1], &lines[k], &lines[k + 1]);
        let span = after.offset_m - before.offset_m;
        if (span - typical).abs() <= tolerance * typical
            && it.points < before.points.min(after.points)
        {
            lines.remove(k);
        } else {
            k += 1;
        }
    }
}

/// The drift across the webs per metre along them that all `groups` of traces share: the
/// least-squares slope of offset on along within each group, pooled (0 where no group spans two
/// strips).
fn common_drift(groups: &[&[Trace]]) -> f32 {
    let (mut sxy, mut sxx) = (0f64, 0f64);
    for g in groups {
        let w: f64 = g.iter().map(|t| t.points as f64).sum();
        let mean =
            |f: fn(&Trace) -> f32| g.iter().map(|t| t.points as f64 * f(t) as f64).sum::<f64>() / w;
        let (mo, ma) = (mean(|t| t.offset), mean(|t| t.along));
        for t in g.iter() {
            let (dx, dy) = (t.along as f64 - ma, t.offset as f64 - mo);
            sxy += t.points as f64 * dx * dy;
            sxx += t.points as f64 * dx * dx;
        }
    }
    if sxx > 0.0 {
        (sxy / sxx) as f32
    } else {
        0.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The plate's band: every web point in these tests stands above it.
    const BAND_M: f32 = 0.03;

    fn plate() -> Plane {
        Plane::from_point_normal(Vec3::ZERO, Vec3::Z)
    }

    fn distance(webs: &StiffenerWebs, x: f32, y: f32) -> Option<f32> {
        webs.distance(Vec3::new(x, y, 0.01))
    }

    /// Webs standing on the plate z = 0 along x at y = 0.4 and y = 1.2, sparsely seen: each is
    /// traced where it stands, and nowhere else.
    #[test]
    fn webs_are_traced_where_they_stand() {
        let mut samples = WebSamples::default();
        for i in 0..200 {
            let x = i as f32 * 0.05;
            let z = 0.05 + (i % 10) as f32 * 0.02;
            let wobble = ((i * 7919) % 11) as f32 * 0.001 - 0.005;
            // Normals tilted towards the plate near the root still point across the web in-plane.
            let n = Vec3::new(0.0, 1.0, 0.3).normalize();
            for y in [0.4, 1.2] {
                samples.add(&plate(), Vec3::new(x, y + wobble, z), n, z);
            }
        }
        let webs = samples.finish(
            &plate(),
            &StiffenerWebConfig::default(),
            BAND_M,
            Level::default(),
        );
        for y in [0.4, 1.2] {
            let e = distance(&webs, 5.0, y + 0.03).expect("a trace next to the web");
            assert!(
                (e - 0.03).abs() < 0.004,
                "distance {e} beside the web at {y}"
            );
        }
        assert!(distance(&webs, 5.0, 0.8).is_none(), "no trace between webs");
        assert!(
            distance(&webs, 14.0, 0.4).is_none(),
            "no trace beyond the web's end"
        );
    }

    /// A web on a strip edge, its points spread ±4 cm across it by the noise: one trace at the web
    /// itself, not one in each strip beside it (each bin's mean alone is 2 cm to its side).
    #[test]
    fn a_noisy_web_across_a_strip_edge_is_traced_once_where_it_stands() {
        let mut samples = WebSamples::default();
        for i in 0..400 {
            let spread = ((i * 7919) % 81) as f32 * 0.001 - 0.04;
            let p = Vec3::new(i as f32 * 0.005, 0.4 + spread, 0.1);
            samples.add(&plate(), p, Vec3::Y, p.z);
        }
        let webs = samples.finish(
            &plate(),
            &StiffenerWebConfig::default(),
            BAND_M,
            Level::default(),
        );
        for y in [0.34, 0.46] {
            let e = distance(&webs, 1.0, y).expect("a trace beside the web");
            assert!((e - 0.06).abs() < 0.003, "distance {e} at y = {y}");
        }
    }

    /// Stiffeners crossing at right angles are both traced; scattered plate-like normals are not.
    #[test]
    fn crossing_stiffeners_are_both_traced() {
        let mut samples = WebSamples::default();
        for i in 0..100 {
            let t = i as f32 * 0.02;
            samples.add(&plate(), Vec3::new(t, 0.5, 0.1), Vec3::Y, 0.1);
            samples.add(&plate(), Vec3::new(0.5, t, 0.1), Vec3::X, 0.1);
        }
        let webs = samples.finish(
            &plate(),
            &StiffenerWebConfig::default(),
            BAND_M,
            Level::default(),
        );
        assert!(distance(&webs, 1.5, 0.52).is_some_and(|e| (e - 0.02).abs() < 1e-3));
        assert!(distance(&webs, 0.47, 1.5).is_some_and(|e| (e - 0.03).abs() < 1e-3));
    }

    fn line(offset_m: f32, points: u32) -> WebLine {
        WebLine {
            offset_m,
            intercept_m: offset_m,
            drift: 0.0,
            strips: 10,
            points,
            along_m: 0.0,
        }
    }

    /// A face plate's end between two of ten stiffeners goes; a stiffener beside one that was missed
    /// (the gaps 1.6, 0.8, 0.8 and a shelf 0.6 beyond) stays, as the spacing is the closer gaps'.
    #[test]
    fn an_intruder_goes_and_a_stiffener_beside_a_missed_one_stays() {
        let stiffeners: Vec<f32> = (0..10).map(|k| k as f32 * 0.8).collect();
        let mut lines: Vec<WebLine> = stiffeners.iter().map(|&o| line(o, 1000)).collect();
        lines.insert(3, line(2.1, 100));
        without_intruders(&mut lines, 0.25, 0.3);
        let kept: Vec<f32> = lines.iter().map(|l| l.offset_m).collect();
        assert_eq!(kept, stiffeners);
        let mut lines: Vec<WebLine> = [
            (0.0, 4000),
            (1.6, 8000),
            (2.4, 5000),
            (3.2, 11000),
            (3.8, 600),
        ]
        .iter()
        .map(|&(o, n)| line(o, n))
        .collect();
        without_intruders(&mut lines, 0.25, 0.3);
        assert_eq!(lines.len(), 5);
    }

    #[test]
    fn cells_at_the_ends_of_i32_are_kept_apart() {
        let far = [
            ((i32::MIN, i32::MIN), 1.0),
            ((i32::MAX, i32::MAX), 2.0),
            ((0, 0), 3.0),
        ];
        let map = CellMap::of(&far, |a: f32, b| a + b);
        for &(c, v) in &far {
            assert_eq!(map.get(c), Some(v));
        }
        assert_eq!(map.get((1, 0)), None);
        let edge = [
            ((i32::MAX, 7), 1.0),
            ((i32::MAX - 1, 7), 2.0),
            ((i32::MAX, 7), 3.0),
        ];
        let map = CellMap::of(&edge, |a: f32, b| a + b);
        assert_eq!(map.get((i32::MAX, 7)), Some(4.0));
        assert_eq!(map.get((i32::MIN, 7)), None);
        let mut cells: Vec<_> = map.iter().collect();
        cells.sort_by_key(|c| c.0);
        assert_eq!(cells, vec![((i32::MAX - 1, 7), 2.0), ((i32::MAX, 7), 4.0)]);
    }

    #[test]
    fn no_web_points_no_traces() {
        let webs = WebSamples::default().finish(
            &plate(),
            &StiffenerWebConfig::default(),
            BAND_M,
            Level::default(),
        );
        assert!(distance(&webs, 0.0, 0.0).is_none());
    }
}
