//! What the scan saw of a plate: the covered share of its outline, and the holes.

use super::super::grid::Grid;
use super::{HalfPlane, Hole, Maps, PlatePoints};
use crate::config::FindingsConfig;
use crate::geometry::quantile;
use glam::Vec2;

/// What the scan saw of the plate's plating, within its outline: the share covered, and the holes.
pub(super) fn seen(
    m: &Maps,
    plate: &PlatePoints,
    (away_uv, away_d): (&[Vec2], &[f32]),
    cfg: &FindingsConfig,
) -> (f32, Vec<Hole>) {
    let Maps {
        coarse,
        uv,
        d,
        reference,
        deviation,
        ..
    } = *m;
    // What the scan saw of the plating: its points on the plate, facing its way or not (a
    // point's normal bends near a stiffener's root), but not those standing off it beyond the
    // plating band (a stiffener's flange).
    // (In front of the reference where there is one, of the plane where not.)
    // (Those facing its way are read twice rather than gathered: there are millions.)
    let off = |deviation: f32, d: f32| if deviation.is_finite() { deviation } else { d };
    let within_band = |&(_, off): &(Vec2, f32)| off <= cfg.plating_band_m;
    let away: Vec<Vec2> = (away_uv.iter().zip(away_d))
        .map(|(&p, &d)| (p, off(d - coarse.interpolate(reference, p), d)))
        .filter(within_band)
        .map(|(p, _)| p)
        .collect();
    let seen = || {
        (uv.iter().zip(deviation.iter().zip(d)))
            .map(|(&p, (&dev, &d))| (p, off(dev, d)))
            .filter(within_band)
            .map(|(p, _)| p)
            .chain(away.iter().copied())
    };
    // The neighbours' planes, each signed so that the plate's points lie on its inner side.
    let outline: Vec<HalfPlane> = plate
        .outline
        .iter()
        .map(|h| {
            let step = (uv.len() / 4096).max(1);
            let mut inside: Vec<f32> = uv.iter().step_by(step).map(|&p| h.distance(p)).collect();
            if quantile(&mut inside, 0.5) < 0.0 {
                HalfPlane {
                    normal: -h.normal,
                    offset: -h.offset,
                }
            } else {
                *h
            }
        })
        .collect();
    let open_m2 = plate.ends.open.map(|o| o.area_m2);
    let (covered_fraction, holes) = coverage(seen, &outline, open_m2, cfg);
    let holes = holes
        .into_iter()
        .map(|(c, area_m2)| Hole {
            // No cell of a large hole has a reference: its centre is on the fitted plane.
            centre: plate.on_plane(
                c.x,
                c.y,
                Some(coarse.interpolate(reference, c))
                    .filter(|v| v.is_finite())
                    .unwrap_or(0.0),
            ),
            area_m2,
        })
        .collect();
    (covered_fraction, holes)
}

/// The covered fraction of the plate's outline, and its holes (centre, area): the outline is the
/// convex hull of the cells holding points of `seen` (each call the same points), cut by the
/// neighbouring plates' planes (`outline`: no hole lies beyond where the plate can be, behind the
/// hopper, say); a hole is a
/// connected region of empty cells inside it of at least `min_hole_area_m2`. Its rim cells hold
/// points, yet are on average half in the hole: each contributes half a cell per edge it shares
/// with the hole. (The empty cells alone fell 24 % short of a 5 m² patch's area.) Empty regions
/// from `open_m2` up are where the plate ends (a stringer deck's, beyond its free edge), not part
/// of it.
fn coverage<Seen: Iterator<Item = Vec2>>(
    seen: impl Fn() -> Seen,
    outline: &[HalfPlane],
    open_m2: Option<f32>,
    cfg: &FindingsConfig,
) -> (f32, Vec<(Vec2, f32)>) {
    let grid = Grid::covering(seen(), cfg.coverage_cell_m);
    let mut occupied = vec![false; grid.len()];
    for p in seen() {
        occupied[grid.cell_of(p)] = true;
    }
    let corners: Vec<Vec2> = (0..grid.len())
        .filter(|&k| occupied[k])
        .flat_map(|k| {
            let c = grid.centre(k);
            let h = grid.cell * 0.5;
            [(-h, -h), (h, -h), (h, h), (-h, h)].map(|(x, y)| c + Vec2::new(x, y))
        })
        .collect();
    let hull = convex_hull(corners);
    let inside: Vec<bool> = (0..grid.len())
        .map(|k| {
            let c = grid.centre(k);
            contains(&hull, c) && outline.iter().all(|h| h.distance(c) >= 0.0)
        })
        .collect();
    let mut total = inside.iter().filter(|&&i| i).count();
    let covered = (0..grid.len())
        .filter(|&k| inside[k] && occupied[k])
        .count();
    let mut empty = grid.regions(|k| inside[k] && !occupied[k], false);
    if let Some(open) = open_m2 {
        let cell = grid.cell_area();
        let (ends, within): (Vec<_>, Vec<_>) =
            (empty.into_iter()).partition(|cells| cells.len() as f32 * cell >= open);
        total -= ends.iter().map(Vec::len).sum::<usize>();
        empty = within;
    }
    let holes = empty
        .into_iter()
        .map(|cells| {
            let centre = cells.iter().map(|&k| grid.centre(k)).sum::<Vec2>() / cells.len() as f32;
            let rim_edges = cells
                .iter()
                .flat_map(|&k| grid.neighbours(k, false))
                .filter(|&n| inside[n] && occupied[n])
                .count();
            let empty = cells.len() as f32 * grid.cell_area();
            (
                centre,
                empty,
                empty + 0.5 * rim_edges as f32 * grid.cell_area(),
            )
        })
        // What is surely unseen must reach the minimum, not what the rim adds.
        .filter(|&(_, empty, _)| empty >= cfg.min_hole_area_m2)
        .map(|(centre, _, area)| (centre, area))
        .collect();
    (covered as f32 / total.max(1) as f32, holes)
}

/// Counter-clockwise convex hull (Andrew's monotone chain).
pub(super) fn convex_hull(mut p: Vec<Vec2>) -> Vec<Vec2> {
    p.sort_unstable_by(|a, b| a.x.total_cmp(&b.x).then(a.y.total_cmp(&b.y)));
    p.dedup();
    if p.len() < 3 {
        return p;
    }
    let cross = |o: Vec2, a: Vec2, b: Vec2| (a - o).perp_dot(b - o);
    let mut hull: Vec<Vec2> = Vec::with_capacity(2 * p.len());
    for pass in 0..2 {
        let start = hull.len();
        let points: Box<dyn Iterator<Item = &Vec2>> = if pass == 0 {
            Box::new(p.iter())
        } else {
            Box::new(p.iter().rev())
        };
        for &q in points {
            while hull.len() >= start + 2
                && cross(hull[hull.len() - 2], hull[hull.len() - 1], q) <= 0.0
            {
                hull.pop();
            }
            hull.push(q);
        }
        hull.pop();
    }
    hull
}

pub(super) fn contains(hull: &[Vec2], q: Vec2) -> bool {
    hull.len() >= 3
        && (0..hull.len())
            .all(|i| (hull[(i + 1) % hull.len()] - hull[i]).perp_dot(q - hull[i]) >= 0.0)
}
