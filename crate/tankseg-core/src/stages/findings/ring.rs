//! What the scan saw of each web frame ring, part by part (issue 30 §4; not in the paper): the
//! share of the ring's run along the hull plating it stands on where its web was scanned, and the
//! gaps. The ESP Code's close-up survey names the web frame rings and their deck and bottom
//! transverses, so a ring's coverage is measured where every ring has plating, whatever its
//! opening: the band of web next to the hull, along the tank's cross-section.
//!
//! A plate's convex outline would not do: a ring's opening is most of it.

use crate::config::FindingsConfig;
use crate::geometry::Plane;
use crate::tank::HullSurface;
use glam::{Vec2, Vec3};

/// A webframe's ring as seen.
#[derive(Clone, Debug)]
pub struct Ring {
    /// Of its whole run along the found hull plates.
    pub seen_fraction: f32,
    /// Along each hull plate it stands on, in [`HullSurface::ALL`] order.
    pub parts: Vec<RingPart>,
    /// Runs along the plating with no web scanned, of at least `ring_min_gap_m`, longest first.
    pub gaps: Vec<RingGap>,
}

#[derive(Clone, Copy, Debug)]
pub struct RingPart {
    pub along: HullSurface,
    pub length_m: f32,
    pub seen_fraction: f32,
}

#[derive(Clone, Debug)]
pub struct RingGap {
    pub along: HullSurface,
    /// Its middle, on the plating, tank frame.
    pub centre: Vec3,
    pub length_m: f32,
    /// In the tank's words (set by the findings' locator).
    pub location: String,
}

/// An edge of the cross-section, on hull plate `along` (`None`: the bounding box, where a plate
/// is missing).
#[derive(Clone, Copy)]
struct Edge {
    from: Vec2,
    along: Option<HullSurface>,
}

/// A line of the cross-section, `n · q + c ≥ 0` inside.
#[derive(Clone, Copy)]
struct Side {
    n: Vec2,
    c: f32,
    along: HullSurface,
}

impl Side {
    fn at(&self, q: Vec2) -> f32 {
        self.n.dot(q) + self.c
    }
}

/// The ring of the webframe on `plane` from its points (tank frame), among the hull plates
/// `hull` (tank frame); `None` where no two hull plates run across it.
pub fn of_webframe(
    plane: &Plane,
    points: impl Iterator<Item = Vec3> + Clone,
    hull: &[(HullSurface, Plane)],
    cfg: &FindingsConfig,
) -> Option<Ring> {
    // In the webframe's plane, as (y, z) at its x.
    let x_at = |q: Vec2| -(plane.d + plane.normal.y * q.x + plane.normal.z * q.y) / plane.normal.x;
    let (sum, n) = points.clone().fold((Vec2::ZERO, 0usize), |(s, n), p| {
        (s + Vec2::new(p.y, p.z), n + 1)
    });
    if n == 0 || plane.normal.x.abs() < 0.5 {
        return None;
    }
    let middle = sum / n as f32;
    let x0 = x_at(middle);
    let sides: Vec<Side> = (hull.iter())
        .filter(|(_, h)| h.normal.x.abs() < 0.7)
        .map(|&(along, h)| {
            let n2 = Vec2::new(h.normal.y, h.normal.z);
            let len = n2.length();
            let c = h.d + h.normal.x * x0;
            let side = Side {
                n: n2 / len,
                c: c / len,
                along,
            };
            // Signed so that the ring's middle is inside.
            match side.at(middle) >= 0.0 {
                true => side,
                false => Side {
                    n: -side.n,
                    c: -side.c,
                    along,
                },
            }
        })
        .collect();
    if sides.len() < 2 {
        return None;
    }
    let polygon = cross_section(&sides, middle);
    // Per edge on a plate: its bins' counts of web points within the band next to the plating.
    let edges: Vec<(Vec2, Vec2, HullSurface, Side)> = (0..polygon.len())
        .filter_map(|k| {
            let e = polygon[k];
            let along = e.along?;
            let to = polygon[(k + 1) % polygon.len()].from;
            let side = *sides.iter().find(|s| s.along == along)?;
            Some((e.from, to, along, side))
        })
        .collect();
    let step = cfg.ring_step_m;
    let mut counts: Vec<Vec<u32>> = (edges.iter())
        .map(|(a, b, ..)| vec![0; ((*b - *a).length() / step).ceil().max(1.0) as usize])
        .collect();
    for p in points {
        let q = Vec2::new(p.y, p.z);
        for ((a, b, _, side), bins) in edges.iter().zip(&mut counts) {
            let d = side.at(q);
            if !(-cfg.ring_step_m..=cfg.ring_band_m).contains(&d) {
                continue;
            }
            let (u, len) = ((*b - *a).normalize_or_zero(), (*b - *a).length());
            let t = (q - *a).dot(u);
            if (0.0..len).contains(&t) {
                let k = ((t / step) as usize).min(bins.len() - 1);
                bins[k] = bins[k].saturating_add(1);
            }
        }
    }
    let mut parts: Vec<RingPart> = Vec::new();
    let mut gaps = Vec::new();
    for ((a, b, along, _), bins) in edges.iter().zip(&counts) {
        let len = (*b - *a).length();
        let seen = |k: usize| bins[k] as usize >= cfg.ring_min_points;
        // Bins are `step` long but the last, which holds what is left of the edge.
        let bin_len = |k: usize| step.min(len - k as f32 * step).max(0.0);
        let seen_m: f32 = (0..bins.len()).filter(|&k| seen(k)).map(bin_len).sum();
        match parts.iter_mut().find(|p| p.along == *along) {
            Some(p) => {
                let total = p.length_m + len;
                p.seen_fraction = (p.seen_fraction * p.length_m + seen_m) / total;
                p.length_m = total;
            }
            None => parts.push(RingPart {
                along: *along,
                length_m: len,
                seen_fraction: seen_m / len.max(1e-6),
            }),
        }
        let mut k = 0;
        while k < bins.len() {
            if seen(k) {
                k += 1;
                continue;
            }
            let start = k;
            while k < bins.len() && !seen(k) {
                k += 1;
            }
            let (t0, t1) = (start as f32 * step, (k as f32 * step).min(len));
            if t1 - t0 >= cfg.ring_min_gap_m {
                let q = *a + (*b - *a).normalize_or_zero() * (0.5 * (t0 + t1));
                gaps.push(RingGap {
                    along: *along,
                    centre: Vec3::new(x_at(q), q.x, q.y),
                    length_m: t1 - t0,
                    location: String::new(),
                });
            }
        }
    }
    parts.sort_by_key(|p| HullSurface::ALL.iter().position(|h| *h == p.along));
    gaps.sort_by(|a, b| b.length_m.total_cmp(&a.length_m));
    let total: f32 = parts.iter().map(|p| p.length_m).sum();
    let seen: f32 = parts.iter().map(|p| p.seen_fraction * p.length_m).sum();
    Some(Ring {
        seen_fraction: seen / total.max(1e-6),
        parts,
        gaps,
    })
}

/// The tank's cross-section at the ring: a box around `middle` clipped by each side (convex), each
/// edge with the plate it lies on.
fn cross_section(sides: &[Side], middle: Vec2) -> Vec<Edge> {
    let r = 1000.0;
    let mut polygon: Vec<Edge> = [(-r, -r), (r, -r), (r, r), (-r, r)]
        .map(|(y, z)| Edge {
            from: middle + Vec2::new(y, z),
            along: None,
        })
        .to_vec();
    for side in sides {
        let mut out = Vec::with_capacity(polygon.len() + 1);
        for k in 0..polygon.len() {
            let (a, b) = (polygon[k], polygon[(k + 1) % polygon.len()]);
            let (fa, fb) = (side.at(a.from), side.at(b.from));
            let cut = || a.from + (b.from - a.from) * (fa / (fa - fb));
            match (fa >= 0.0, fb >= 0.0) {
                (true, true) => out.push(a),
                (true, false) => {
                    out.push(a);
                    out.push(Edge {
                        from: cut(),
                        along: Some(side.along),
                    });
                }
                (false, true) => out.push(Edge {
                    from: cut(),
                    along: a.along,
                }),
                (false, false) => {}
            }
        }
        polygon = out;
    }
    polygon
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A 10 × 8 m section with a hopper: a ring seen all round but along the deck's middle.
    #[test]
    fn a_ring_is_seen_along_its_plating_and_its_gap_found() {
        let plane = |n: Vec3, d: f32| Plane {
            normal: n.normalize(),
            d: d / n.length(),
        };
        let hull = [
            (HullSurface::Bottom, plane(Vec3::Z, 0.0)),
            (HullSurface::Deck, plane(-Vec3::Z, 8.0)),
            (HullSurface::InnerSide, plane(-Vec3::Y, 5.0)),
            (HullSurface::OuterSideShell, plane(Vec3::Y, 5.0)),
            // z = 2 − (y + 5) at the outer side: y + z + 3 = 0 (a 45° hopper, 2 m high).
            (HullSurface::Hopper, plane(Vec3::new(0.0, 1.0, 1.0), 3.0)),
            (HullSurface::AftBulkhead, plane(Vec3::X, 10.0)),
        ];
        let cfg = FindingsConfig::default();
        // Web points 0.3 m inside the plating every 5 cm, but for 3 m of the deck.
        let mut points = Vec::new();
        let mut along = |a: Vec2, b: Vec2, inward: Vec2| {
            let n = ((b - a).length() / 0.05) as usize;
            for k in 0..n {
                let q = a + (b - a) * (k as f32 / n as f32) + inward * 0.3;
                if q.y > 7.0 && (-1.0..2.0).contains(&q.x) {
                    continue;
                }
                points.push(Vec3::new(0.0, q.x, q.y));
            }
        };
        along(Vec2::new(-3.0, 0.0), Vec2::new(5.0, 0.0), Vec2::Y);
        along(Vec2::new(5.0, 0.0), Vec2::new(5.0, 8.0), -Vec2::X);
        along(Vec2::new(5.0, 8.0), Vec2::new(-5.0, 8.0), -Vec2::Y);
        along(Vec2::new(-5.0, 8.0), Vec2::new(-5.0, 2.0), Vec2::X);
        along(
            Vec2::new(-5.0, 2.0),
            Vec2::new(-3.0, 0.0),
            Vec2::new(1.0, 1.0).normalize(),
        );
        let webframe = plane(Vec3::X, 0.0);
        let ring = of_webframe(&webframe, points.iter().copied(), &hull, &cfg).unwrap();
        let part = |h| ring.parts.iter().find(|p| p.along == h).unwrap();
        assert!((part(HullSurface::Deck).length_m - 10.0).abs() < 1e-3);
        assert!((part(HullSurface::Hopper).length_m - 8f32.sqrt()).abs() < 1e-3);
        assert!(part(HullSurface::Bottom).seen_fraction > 0.95);
        let deck = part(HullSurface::Deck).seen_fraction;
        assert!((deck - 0.7).abs() < 0.05, "deck {deck}");
        let all = 10.0 + 8.0 + 8.0 + 6.0 + 8f32.sqrt();
        assert!((ring.seen_fraction - (all - 3.0) / all).abs() < 0.03);
        assert_eq!(ring.gaps.len(), 1, "{:?}", ring.gaps);
        let gap = &ring.gaps[0];
        assert_eq!(gap.along, HullSurface::Deck);
        assert!((gap.length_m - 3.0).abs() <= 0.3, "{gap:?}");
        assert!(
            (gap.centre - Vec3::new(0.0, 0.5, 8.0)).length() < 0.3,
            "{gap:?}"
        );
    }
}
