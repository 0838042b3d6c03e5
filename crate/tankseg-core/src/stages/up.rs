//! Which way is up (not in the paper, whose scans are gravity-aligned, +z up). Many exporters and
//! viewers write Y-up clouds, and a scan may come upside down: taken +z up, such a tank is a box of
//! plates with its members in the wrong places, and every stage after would answer wrongly.
//!
//! The structure says which way is up: a tank's bottom has the hopper along one side and its stringer
//! decks are level, which no other way up gives. So the stages up to the stringer decks are tried on
//! an even sample of the scan (`frame.up_trial_points`), first as it is (+z up); a tank found whole
//! that way (seven hull surfaces, webframes and stringer decks) is taken so. Otherwise each other way
//! is tried, and one is taken only where it finds the tank whole and +z did not; the cloud is turned
//! before the frame stage, and the report says how (`input.up`). `frame.up` sets it instead.

use super::{frame, hopper, hull, stringers, webframes, Context};
use crate::progress::Silent;
use crate::tank::{Axis, HullSurface, TankCloud};
use glam::Vec3;

/// What the stages found taking one axis as up, on the trial's sample.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
struct Trial {
    hull: usize,
    webframes: usize,
    decks: usize,
}

impl Trial {
    /// Seven hull surfaces, webframes and stringer decks.
    fn whole(&self) -> bool {
        self.hull == HullSurface::ALL.len() && self.webframes > 0 && self.decks > 0
    }
}

/// The input axis that is up.
pub fn run(ctx: &mut Context, points: &[Vec3], normals: &[Vec3]) -> Axis {
    if let Some(up) = ctx.cfg.frame.up {
        return up;
    }
    let stride = points.len().div_ceil(ctx.cfg.frame.up_trial_points).max(1);
    let sub = |v: &[Vec3]| v.iter().step_by(stride).copied().collect::<Vec<_>>();
    let (points, normals) = (sub(points), sub(normals));
    let try_up = |up: Axis| trial(ctx, &points, &normals, up);
    let as_given = try_up(Axis::Z);
    if as_given.whole() {
        return Axis::Z;
    }
    let Some(up) = Axis::ALL[1..]
        .iter()
        .copied()
        .find(|&up| try_up(up).whole())
    else {
        return Axis::Z;
    };
    ctx.warn(format!(
        "the scan is not +z up: taken as it is it holds {} of the {} hull surfaces, {} webframes \
         and {} stringer decks, and only with its {up} axis up is it a whole tank; it was turned \
         so (report.json input.up; --up sets it)",
        as_given.hull,
        HullSurface::ALL.len(),
        as_given.webframes,
        as_given.decks
    ));
    up
}

/// The stages up to the stringer decks, taking `up` as up, on their own (their warnings, and a
/// cloud they refuse, are the trial's only).
fn trial(ctx: &Context, points: &[Vec3], normals: &[Vec3], up: Axis) -> Trial {
    let mut scratch = Context::new(ctx.cfg, ctx.side, &Silent);
    let ctx = &mut scratch;
    let mut found = || -> crate::Result<Trial> {
        let (frame, _) = frame::run(ctx, points, normals, up.turn_up())?;
        let tank = TankCloud::new(&frame, points, normals);
        let mut hull = hull::run(ctx, &tank)?;
        if let Some(h) = hopper::run(ctx, &tank, &hull) {
            hull.set(HullSurface::Hopper, h);
        }
        let wf = webframes::run(ctx, &tank, &hull)?;
        let decks = stringers::run(ctx, &tank, &hull, &wf)?;
        Ok(Trial {
            hull: HullSurface::ALL
                .iter()
                .filter(|&&h| hull.get(h).is_some())
                .count(),
            webframes: wf.webframes.len(),
            decks: decks.len(),
        })
    };
    found().unwrap_or_default()
}
