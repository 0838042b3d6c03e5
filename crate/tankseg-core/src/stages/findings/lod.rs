//! How far a plate's deviations can be trusted: the 95 % level of detection of every deformation
//! cell, after M3C2's (Lague, Brodu & Leroux 2013: LoD95 = 1.96 · (√(σ₁²/n₁ + σ₂²/n₂) + reg)),
//! with the plate's undeformed reference as the second cloud.
//!
//! - The cell's own standard error: its median of n points has 1.2533 · σ/√n, σ the points'
//!   robust spread around their cells' medians, pooled over the 3 × 3 cells around (a handful of
//!   points per cell says little of their spread; a face plate's or a stiffener's points mixed
//!   into the cells widen it).
//! - The reference's: a reference cell's median has its own standard error; across a left-out
//!   (bridged) region the reference is a continuation, as uncertain as the plate's shape is
//!   unpredictable over that distance: the spread of half the second differences of the known
//!   reference cells at that lag (waviness of 1 cm over 3 m gives ~1 cm at 1.5 m).
//! - Registration: drift moves the plate between the passes that saw it, so each point's
//!   distance carries the offset of its moment in the flight. Mixed over the flight the offsets
//!   smear the plate's distances flat-topped; a cell seen only at one end of the flight (behind an
//!   occluding deck, say) is offset from the mixture by up to the smear's half-width, however many
//!   points it holds. A uniform smear of σᵤ has a fourth cumulant of −1.2 σᵤ⁴, Gaussian noise
//!   none: σᵤ comes from the plate's pooled fourth cumulant, and its half-width √3 σᵤ is added, as
//!   M3C2 adds the registration error.

use super::grid::{Buckets, Grid};
use crate::config::StatisticsConfig;
use crate::geometry::{quantile, quantile_of_sorted, select_total, sort_total};

/// Two-sided 95 % of a normal distribution.
pub const Z95: f32 = 1.96;
/// The standard error of the median of n normal values is this × σ/√n (√(π/2)).
pub const MEDIAN_SE: f32 = 1.2533;
/// The plate's statistics the level of detection is made of.
pub struct Uncertainty {
    /// Per reference cell: the standard error of the reference there, m (NaN where it has none).
    pub reference_se: Vec<f32>,
    /// Per deformation cell: its 95 % level of detection, m (NaN where it has no median).
    pub lod: Vec<f32>,
    /// The registration term added to every level of detection, m.
    pub registration_m: f32,
    /// The median of `lod` over the plate's cells, m (NaN without any).
    pub typical_m: f32,
}

/// What the level of detection is measured from.
pub struct Inputs<'a> {
    pub coarse: &'a Grid,
    pub buckets: &'a Buckets,
    /// Per reference cell: used as the reference itself (not left out, not bridged).
    pub known: &'a [bool],
    /// Per reference cell: its median distance and the reference there.
    pub median: &'a [f32],
    pub reference: &'a [f32],
    pub fine: &'a Grid,
    pub fine_buckets: &'a Buckets,
    /// Per point: its deviation from the reference.
    pub deviation: &'a [f32],
    /// Per deformation cell: the median deviation (NaN where too few points or masked), and the
    /// [`spread_about_median`] of its points' deviations where it has a median.
    pub cell_deviation: &'a [f32],
    pub cell_spread: &'a [f32],
    pub cfg: &'a StatisticsConfig,
}

/// The median of `values` (the mean of the middle two for an even count), reordering them.
fn median(values: &mut [f32]) -> f32 {
    let n = values.len();
    if n == 0 {
        return f32::NAN;
    }
    select_total(values, n / 2);
    let upper = values[n / 2];
    if n % 2 == 1 {
        upper
    } else {
        let lower = values[..n / 2].iter().copied().fold(f32::MIN, f32::max);
        0.5 * (lower + upper)
    }
}

/// The robust σ of `values` around their median (median absolute deviation × 1.4826), corrected
/// for the median being their own (about 1 − 0.9/n of σ for a few normal values).
fn spread_about_median(values: &mut [f32]) -> f32 {
    median_and_spread(values).1
}

/// Up to this many values, their statistics are read off them sorted once rather than selected
/// twice.
const SORTED_UP_TO: usize = 64;

/// Whether `values` are few and finite: then sorted, their statistics are read off them.
fn sorted_if_small(values: &mut [f32]) -> bool {
    let n = values.len();
    (2..=SORTED_UP_TO).contains(&n) && {
        sort_total(values);
        // (Sorted, the infinities and NaNs are at the ends.)
        values[0].is_finite() && values[n - 1].is_finite()
    }
}

/// [`spread_about_median`] from the median absolute deviation of `n` values.
fn spread_of(mad: f32, n: usize) -> f32 {
    1.4826 * mad / (1.0 - 0.9 / n as f32)
}

/// The median of `values` and their [`spread_about_median`] (NaN for fewer than two), reordering
/// or overwriting them.
fn median_and_spread(values: &mut [f32]) -> (f32, f32) {
    let n = values.len();
    if n < 2 {
        return (median(values), f32::NAN);
    }
    if sorted_if_small(values) {
        let (m, mad) = sorted_median_and_mad(values);
        return (m, spread_of(mad, n));
    }
    let m = median(values);
    for v in values.iter_mut() {
        *v = (*v - m).abs();
    }
    (m, spread_of(median(values), n))
}

/// A deformation cell's median as [`quantile`] reads it (the upper of the middle two), and the
/// [`spread_about_median`] of `values`, reordering or overwriting them.
pub fn cell_median_and_spread(values: &mut [f32]) -> (f32, f32) {
    if sorted_if_small(values) {
        let (_, mad) = sorted_median_and_mad(values);
        return (
            quantile_of_sorted(values, 0.5),
            spread_of(mad, values.len()),
        );
    }
    let median = quantile(values, 0.5);
    (median, spread_about_median(values))
}

/// [`median`] of sorted finite `v`, and the [`median`] of their absolute deviations from it,
/// the same values bit for bit: the k smallest deviations are the k sorted values around the
/// median whose farther end is nearest it, so the k-th smallest is the least, over the runs of k
/// values, of the deviation at the farther end.
fn sorted_median_and_mad(v: &[f32]) -> (f32, f32) {
    let n = v.len();
    let half = n / 2;
    let middle = |upper: f32, lower: f32| {
        if n % 2 == 1 {
            upper
        } else {
            0.5 * (lower + upper)
        }
    };
    let m = middle(v[half], v[..half].iter().copied().fold(f32::MIN, f32::max));
    let kth_deviation = |k: usize| {
        (0..=n - k)
            .map(|a| (v[a] - m).abs().max((v[a + k - 1] - m).abs()))
            .fold(f32::INFINITY, f32::min)
    };
    let upper = kth_deviation(half + 1);
    let mad = if n % 2 == 1 {
        upper
    } else {
        middle(upper, kth_deviation(half))
    };
    (m, mad)
}

impl Uncertainty {
    pub fn measure(x: &Inputs) -> Uncertainty {
        let coarse = x.coarse;
        // Per reference cell where it is the reference: its deviations' median and spread, and
        // its own standard error.
        let mut values = Vec::new();
        let centre_spread: Vec<Option<(f32, f32)>> = (0..coarse.len())
            .map(|k| {
                let b = x.buckets.of(k);
                if !x.known[k] || b.len() < 2 {
                    return None;
                }
                values.clear();
                values.extend(b.iter().map(|&i| x.deviation[i as usize]));
                Some(median_and_spread(&mut values))
            })
            .collect();
        let own_se: Vec<f32> = (centre_spread.iter().enumerate())
            .map(|(k, cs)| match cs {
                Some((_, spread)) => MEDIAN_SE * spread / (x.buckets.of(k).len() as f32).sqrt(),
                None => f32::NAN,
            })
            .collect();
        let mut known_se: Vec<f32> = own_se.iter().copied().filter(|v| v.is_finite()).collect();
        let typical_se = quantile(&mut known_se, 0.5);
        let registration_m = 3f32.sqrt() * smear(x, &centre_spread);
        let lags = bridge_sigma(coarse, x.known, x.median, x.cfg);
        let distance = distance_to(coarse, x.known);
        let reference_se: Vec<f32> = (0..coarse.len())
            .map(|k| {
                if x.known[k] {
                    own_se[k]
                } else if x.reference[k].is_finite() && distance[k].is_finite() {
                    let lag = (distance[k].ceil() as usize).clamp(1, lags.len().max(1));
                    let bridge = lags.get(lag - 1).copied().unwrap_or(f32::INFINITY);
                    (typical_se.max(0.0).powi(2) + bridge * bridge).sqrt()
                } else {
                    f32::NAN
                }
            })
            .collect();

        // Per deformation cell: the spread of its points around its median, pooled over the
        // 3 × 3 cells around, weighted by their points.
        let fine = x.fine;
        let own_spread: Vec<f32> = (x.cell_deviation.iter().zip(x.cell_spread))
            .map(|(m, &s)| if m.is_finite() { s } else { f32::NAN })
            .collect();
        let lod: Vec<f32> = (0..fine.len())
            .map(|k| {
                if !x.cell_deviation[k].is_finite() {
                    return f32::NAN;
                }
                let (sum, weight) = fine
                    .within(k, 1.5 * fine.cell)
                    .filter(|&j| own_spread[j].is_finite())
                    .fold((0.0, 0.0), |(s, w), j| {
                        let n = x.fine_buckets.of(j).len() as f32;
                        (s + own_spread[j] * n, w + n)
                    });
                let sigma = sum / weight;
                let n = x.fine_buckets.of(k).len() as f32;
                let cell_se = MEDIAN_SE * sigma / n.sqrt();
                let ref_se = reference_se[coarse.cell_of(fine.centre(k))];
                let ref_se = if ref_se.is_finite() {
                    ref_se
                } else {
                    typical_se
                };
                Z95 * (cell_se * cell_se + ref_se * ref_se).sqrt() + registration_m
            })
            .collect();
        let mut finite: Vec<f32> = lod.iter().copied().filter(|v| v.is_finite()).collect();
        Uncertainty {
            reference_se,
            typical_m: quantile(&mut finite, 0.5),
            lod,
            registration_m,
        }
    }
}

/// σᵤ of the registration smear: from the fourth cumulant of the deviations in the known
/// reference cells (unbiased k-statistics, each cell's points trimmed at 4 σ of its own:
/// `centre_spread`, per reference cell where it is the reference), pooled
/// over the plate; 0 unless the distances are flat-topped beyond doubt (the cells' mean excess
/// kurtosis below zero by `statistics.smear_significance` of its standard error: near zero the fourth
/// root would turn the estimate's noise into centimetres).
fn smear(x: &Inputs, centre_spread: &[Option<(f32, f32)>]) -> f32 {
    let (mut k4_sum, mut weight) = (0.0f64, 0.0f64);
    let mut excess = Vec::new();
    let mut values = Vec::new();
    for (k, cs) in centre_spread.iter().enumerate() {
        let b = x.buckets.of(k);
        let Some((centre, sigma)) = cs.filter(|_| b.len() >= x.cfg.smear_min_points) else {
            continue;
        };
        values.clear();
        values.extend(b.iter().map(|&i| x.deviation[i as usize]));
        values.retain(|&v| (v - centre).abs() <= 4.0 * sigma);
        let n = values.len();
        if n < x.cfg.smear_min_points {
            continue;
        }
        let mean = values.iter().map(|&v| v as f64).sum::<f64>() / n as f64;
        let (m2, m4) = values.iter().fold((0.0, 0.0), |(m2, m4), &v| {
            let e = v as f64 - mean;
            (m2 + e * e, m4 + e.powi(4))
        });
        let nf = n as f64;
        let (m2, m4) = (m2 / nf, m4 / nf);
        let k2 = m2 * nf / (nf - 1.0);
        let k4 = nf * nf * ((nf + 1.0) * m4 - 3.0 * (nf - 1.0) * m2 * m2)
            / ((nf - 1.0) * (nf - 2.0) * (nf - 3.0));
        if k2 > 0.0 {
            excess.push(k4 / (k2 * k2));
        }
        k4_sum += k4 * nf;
        weight += nf;
    }
    if excess.len() < 2 || weight == 0.0 {
        return 0.0;
    }
    let cells = excess.len() as f64;
    let mean = excess.iter().sum::<f64>() / cells;
    let variance = excess.iter().map(|e| (e - mean).powi(2)).sum::<f64>() / (cells - 1.0);
    if mean + x.cfg.smear_significance as f64 * (variance / cells).sqrt() >= 0.0 {
        return 0.0;
    }
    let k4 = k4_sum / weight;
    ((-k4).max(0.0) / 1.2).powf(0.25) as f32
}

/// Per lag of 1, 2, … reference cells (up to 6): how far the known reference departs from the
/// straight line through the cells that lag away on either side (the robust σ of half their
/// second differences, along both axes), never less at a longer lag.
fn bridge_sigma(grid: &Grid, known: &[bool], median: &[f32], cfg: &StatisticsConfig) -> Vec<f32> {
    let at = |x: usize, y: usize| {
        let k = y * grid.nx + x;
        (known[k] && median[k].is_finite()).then(|| median[k])
    };
    let mut out: Vec<f32> = Vec::new();
    for lag in 1..=cfg.max_lag_cells {
        let mut half_second = Vec::new();
        for y in 0..grid.ny {
            for x in 0..grid.nx {
                let Some(c) = at(x, y) else { continue };
                if x >= lag && x + lag < grid.nx {
                    if let (Some(a), Some(b)) = (at(x - lag, y), at(x + lag, y)) {
                        half_second.push(0.5 * (a + b) - c);
                    }
                }
                if y >= lag && y + lag < grid.ny {
                    if let (Some(a), Some(b)) = (at(x, y - lag), at(x, y + lag)) {
                        half_second.push(0.5 * (a + b) - c);
                    }
                }
            }
        }
        if half_second.len() < cfg.lag_min_pairs {
            break;
        }
        let sigma = 1.4826 * {
            let m = quantile(&mut half_second, 0.5);
            let mut dev: Vec<f32> = half_second.iter().map(|v| (v - m).abs()).collect();
            quantile(&mut dev, 0.5)
        };
        let floor = out.last().copied().unwrap_or(0.0);
        out.push(sigma.max(floor));
    }
    out
}

/// Per cell: the distance to the nearest `known` cell, in cells (two-pass chamfer, 1 and √2);
/// infinite without any.
pub fn distance_to(grid: &Grid, known: &[bool]) -> Vec<f32> {
    let (nx, ny) = (grid.nx, grid.ny);
    let mut d: Vec<f32> = known
        .iter()
        .map(|&k| if k { 0.0 } else { f32::INFINITY })
        .collect();
    if nx == 0 {
        return d;
    }
    // Each pass row by row: first from the row before it, all of the row at once, then along the
    // row, cell after cell (the same minima as cell by cell, without a chain through the row's
    // four terms).
    let from_row = |row: &mut [f32], before: &[f32]| {
        let diagonal = std::f32::consts::SQRT_2;
        for (x, v) in row.iter_mut().enumerate() {
            let mut m = v.min(before[x] + 1.0);
            if x > 0 {
                m = m.min(before[x - 1] + diagonal);
            }
            if x + 1 < before.len() {
                m = m.min(before[x + 1] + diagonal);
            }
            *v = m;
        }
    };
    for y in 0..ny {
        let (done, rest) = d.split_at_mut(y * nx);
        let row = &mut rest[..nx];
        if y > 0 {
            from_row(row, &done[(y - 1) * nx..]);
        }
        for x in 1..nx {
            row[x] = row[x].min(row[x - 1] + 1.0);
        }
    }
    for y in (0..ny).rev() {
        let (row, after) = d[y * nx..].split_at_mut(nx);
        if y + 1 < ny {
            from_row(row, &after[..nx]);
        }
        for x in (0..nx - 1).rev() {
            row[x] = row[x].min(row[x + 1] + 1.0);
        }
    }
    d
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Vec2;

    #[test]
    fn the_spread_of_a_few_values_is_not_underestimated() {
        // 1000 cells of 6 normal values (Box–Muller from a fixed sequence): the corrected MAD
        // averages σ within 5 %.
        let mut state = 12345u64;
        let mut uniform = || {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((state >> 40) as f32 + 0.5) / (1u64 << 24) as f32
        };
        let mut sum = 0.0;
        for _ in 0..1000 {
            let mut v: Vec<f32> = (0..6)
                .map(|_| {
                    let (a, b) = (uniform(), uniform());
                    (-2.0 * a.ln()).sqrt() * (std::f32::consts::TAU * b).cos()
                })
                .collect();
            sum += spread_about_median(&mut v);
        }
        assert!((sum / 1000.0 - 1.0).abs() < 0.05, "{}", sum / 1000.0);
    }

    /// The sorted path (up to [`SORTED_UP_TO`] values) gives what selecting twice gives, bit for
    /// bit: ties, zeros of both signs and even counts included.
    #[test]
    fn the_median_and_spread_of_sorted_values_are_those_selected() {
        let mut state = 0x9e37_79b9_7f4a_7c15u64;
        for case in 0..4000 {
            let n = 2 + case % (SORTED_UP_TO - 1);
            let values: Vec<f32> = (0..n)
                .map(|_| {
                    state ^= state << 13;
                    state ^= state >> 7;
                    state ^= state << 17;
                    match state % 8 {
                        0 => 0.0,
                        1 => -0.0,
                        2 => ((state >> 12) % 5) as f32 * 0.001,
                        3 if case % 40 == 0 => f32::INFINITY,
                        _ => ((state >> 20) as f32 / (1u64 << 44) as f32 - 0.5) * 0.03,
                    }
                })
                .collect();
            let mut selected = values.clone();
            let m = median(&mut selected);
            for v in selected.iter_mut() {
                *v = (*v - m).abs();
            }
            let spread = 1.4826 * median(&mut selected) / (1.0 - 0.9 / n as f32);
            let (m2, spread2) = median_and_spread(&mut values.clone());
            assert_eq!(
                (m.to_bits(), spread.to_bits()),
                (m2.to_bits(), spread2.to_bits()),
                "{values:?}"
            );
        }
    }

    /// Row by row, the chamfer gives what it gives cell by cell (the two passes as first
    /// written), on grids of every shape with scattered and clustered known cells.
    #[test]
    fn the_chamfer_by_rows_is_the_chamfer_cell_by_cell() {
        let cell_by_cell = |nx: usize, ny: usize, known: &[bool]| {
            let mut d: Vec<f32> = (known.iter())
                .map(|&k| if k { 0.0 } else { f32::INFINITY })
                .collect();
            let diagonal = std::f32::consts::SQRT_2;
            for k in 0..nx * ny {
                let (x, y) = (k % nx, k / nx);
                let mut v = d[k];
                if x > 0 {
                    v = v.min(d[k - 1] + 1.0);
                }
                if y > 0 {
                    v = v.min(d[k - nx] + 1.0);
                    if x > 0 {
                        v = v.min(d[k - nx - 1] + diagonal);
                    }
                    if x + 1 < nx {
                        v = v.min(d[k - nx + 1] + diagonal);
                    }
                }
                d[k] = v;
            }
            for k in (0..nx * ny).rev() {
                let (x, y) = (k % nx, k / nx);
                let mut v = d[k];
                if x + 1 < nx {
                    v = v.min(d[k + 1] + 1.0);
                }
                if y + 1 < ny {
                    v = v.min(d[k + nx] + 1.0);
                    if x + 1 < nx {
                        v = v.min(d[k + nx + 1] + diagonal);
                    }
                    if x > 0 {
                        v = v.min(d[k + nx - 1] + diagonal);
                    }
                }
                d[k] = v;
            }
            d
        };
        let mut state = 0x2545_f491_4f6c_dd1du64;
        for (nx, ny) in [(1, 1), (1, 7), (9, 1), (2, 2), (13, 8), (40, 31)] {
            for share in [0, 1, 5, 50] {
                let known: Vec<bool> = (0..nx * ny)
                    .map(|_| {
                        state ^= state << 13;
                        state ^= state >> 7;
                        state ^= state << 17;
                        (state % 100) < share
                    })
                    .collect();
                let g = Grid {
                    min: Vec2::ZERO,
                    cell: 1.0,
                    nx,
                    ny,
                };
                let (got, want) = (distance_to(&g, &known), cell_by_cell(nx, ny, &known));
                assert_eq!(
                    got.iter().map(|v| v.to_bits()).collect::<Vec<_>>(),
                    want.iter().map(|v| v.to_bits()).collect::<Vec<_>>(),
                    "{nx} × {ny}, {share} %"
                );
            }
        }
    }

    #[test]
    fn distances_to_known_cells_and_bridge_lags() {
        let g = Grid::covering([Vec2::ZERO, Vec2::new(4.9, 4.9)], 1.0);
        assert_eq!((g.nx, g.ny), (5, 5));
        let known: Vec<bool> = (0..g.len()).map(|k| k % 5 == 0).collect();
        let d = distance_to(&g, &known);
        assert_eq!(d[4], 4.0);
        assert_eq!(d[22], 2.0);
        // A plane is predicted exactly at every lag; a ripple is not.
        let all = vec![true; g.len()];
        let plane: Vec<f32> = (0..g.len()).map(|k| g.centre(k).x * 0.01).collect();
        assert!(bridge_sigma(&g, &all, &plane, &StatisticsConfig::default())
            .iter()
            .all(|&s| s < 1e-6));
        let ripple: Vec<f32> = (0..g.len())
            .map(|k| {
                let c = g.centre(k);
                0.01 * (1.3 * c.x + 0.7 * c.y).sin()
            })
            .collect();
        let lags = bridge_sigma(&g, &all, &ripple, &StatisticsConfig::default());
        assert!(lags[0] > 0.002, "{lags:?}");
    }
}
