//! Where no deformation is read: next to another structure standing on the plate, and the plate's
//! ends.

use super::super::grid::{Buckets, Grid};
use super::super::lod;
use super::Ends;
use crate::config::FindingsConfig;
use glam::Vec2;

/// Per deformation cell: whether it lies within `edge_margin_m` of the plate's edge where
/// another structure stands on it: a cell where more than `statistics.max_away_share` of the plate's
/// points face another way, next to where the plate's own points end (a free edge's face plate,
/// half its width off the plate; a neighbouring plate at a corner); or near where the plate's
/// points end, as `ends` says. The points there that face the plate's way are the other
/// structure's too, where range noise bends their normals or the structure is parallel: the
/// cells' medians are a mixture, not the plate. (A stiffener's web root within the plate mixes in
/// too, but the plate goes on around it.)
pub(super) fn edges(
    fine: &Grid,
    buckets: &Buckets,
    away: &[Vec2],
    ends: Ends,
    cfg: &FindingsConfig,
) -> Vec<bool> {
    let mut facing_away = vec![0u32; fine.len()];
    for &p in away {
        facing_away[fine.cell_of(p)] += 1;
    }
    // Where the plate's points end: cells without any, most of their neighbours without any
    // either (or beyond the grid); not the odd empty cell along a stiffener's shadow.
    let none = |x: i64, y: i64| {
        x < 0
            || y < 0
            || x >= fine.nx as i64
            || y >= fine.ny as i64
            || buckets.of(y as usize * fine.nx + x as usize).is_empty()
    };
    let empty: Vec<bool> = (0..fine.len())
        .map(|k| {
            let (x, y) = ((k % fine.nx) as i64, (k / fine.nx) as i64);
            let around = || {
                (-1..=1)
                    .flat_map(|dy| (-1..=1).map(move |dx| (dx, dy)))
                    .filter(|&(dx, dy)| (dx, dy) != (0, 0) && none(x + dx, y + dy))
                    .count()
            };
            none(x, y) && around() >= 4
        })
        .collect();
    let to_empty = lod::distance_to(fine, &empty);
    let mixture: Vec<bool> = (0..fine.len())
        .map(|k| {
            let away = facing_away[k] as f32;
            away > cfg.statistics.max_away_share * (away + buckets.of(k).len() as f32)
        })
        .collect();
    // The grid's own border: beyond it the plate has no points.
    let border: Vec<f32> = (0..fine.len())
        .map(|k| {
            let (x, y) = ((k % fine.nx) as f32, (k / fine.nx) as f32);
            (x + 1.0)
                .min(y + 1.0)
                .min(fine.nx as f32 - x)
                .min(fine.ny as f32 - y)
        })
        .collect();
    // Where the plate's points end altogether it meets the structure it stands on.
    let at_border: Vec<bool> = border.iter().map(|&b| b <= 1.0).collect();
    // With `ends.open`, the parts narrower than the plate between where its points end (its
    // border, its open regions): an opening, erosion then dilation, by half that width.
    let narrow: Vec<bool> = match ends.open {
        None => vec![false; fine.len()],
        Some(open) => {
            let mut open_region = vec![false; fine.len()];
            let min_cells = (open.area_m2 / fine.cell_area()).ceil() as usize;
            for region in fine.regions(|k| empty[k], false) {
                if region.len() >= min_cells {
                    for k in region {
                        open_region[k] = true;
                    }
                }
            }
            let half = 0.5 * open.min_width_m / fine.cell;
            let core: Vec<bool> = lod::distance_to(fine, &open_region)
                .into_iter()
                .zip(&border)
                .zip(&empty)
                .map(|((d, &b), &e)| !e && d.min(b) > half)
                .collect();
            lod::distance_to(fine, &core)
                .into_iter()
                .map(|d| d > half)
                .collect()
        }
    };
    // Next to another structure or the border, within `edge_margin_m`; a wider margin at the
    // border (a stringer deck's) takes a second distance field.
    let next_to: Vec<bool> = (0..fine.len())
        .map(|k| {
            at_border[k]
                || (mixture[k] && to_empty[k].min(border[k]) <= cfg.statistics.edge_reach_cells)
        })
        .collect();
    let within = |seeds: &[bool], margin_m: f32| -> Vec<bool> {
        let margin = margin_m / fine.cell;
        lod::distance_to(fine, seeds)
            .into_iter()
            .map(|d| d <= margin)
            .collect()
    };
    let mut edge = within(&next_to, cfg.edge_margin_m);
    if ends.margin_m > cfg.edge_margin_m {
        for (e, w) in edge.iter_mut().zip(within(&at_border, ends.margin_m)) {
            *e |= w;
        }
    }
    for (e, n) in edge.iter_mut().zip(narrow) {
        *e |= n;
    }
    edge
}
