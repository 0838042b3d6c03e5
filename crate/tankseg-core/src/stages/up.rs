//! Which way is up (not in the paper, whose scans are gravity-aligned, +z up). Many exporters and
//! viewers write Y-up clouds, and a scan may come upside down: taken +z up, such a tank is a box of
//! plates with its members in the wrong places, and every stage after would answer wrongly.
//!
//! The structure says which way is up: a tank's bottom has the hopper along one side and its stringer
//! decks are level, which no other way up gives. So the stages up to the stringer decks are tried on
//! an even sample of the scan (`frame.up_trial_points`), first as it is (+z up); a tank found whole
//! that way (seven hull surfaces, webframes and stringer decks) is taken so. Otherwise every other
//! way is tried, and one is taken only where it alone finds the tank whole; the cloud is turned
//! before the frame stage, and the report says how (`input.up`). Where the trials cannot tell (two
//! ways whole, or none whole but another finding more than +z), the scan is taken as it is, with a
//! warning naming the other way. `frame.up` (`--up`) sets it instead.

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

    /// How much of a tank it found: its hull surfaces, and whether it found webframes and decks.
    fn score(&self) -> usize {
        self.hull + usize::from(self.webframes > 0) + usize::from(self.decks > 0)
    }

    fn said(&self) -> String {
        format!(
            "{} of the {} hull surfaces, {} webframes and {} stringer decks",
            self.hull,
            HullSurface::ALL.len(),
            self.webframes,
            self.decks
        )
    }
}

/// The input axis that is up. Where +z is not a whole tank, the other ways are all tried: one is
/// taken only where it alone is whole; where several are (a tank on its side whose deep
/// longitudinals pass for decks), or none is but one finds more of a tank than +z, the scan is
/// taken as it is and a warning says what the other way found, so that the doubt is the report's.
pub fn run(ctx: &mut Context, points: &[Vec3], normals: &[Vec3]) -> Axis {
    if let Some(up) = ctx.cfg.frame.up {
        return up;
    }
    let stride = points.len().div_ceil(ctx.cfg.frame.up_trial_points).max(1);
    let sub = |v: &[Vec3]| v.iter().step_by(stride).copied().collect::<Vec<_>>();
    let (points, normals) = (sub(points), sub(normals));
    let as_given = trial(ctx, &points, &normals, Axis::Z);
    if as_given.whole() {
        return Axis::Z;
    }
    let others: Vec<(Axis, Trial)> = Axis::ALL[1..]
        .iter()
        .map(|&up| (up, trial(ctx, &points, &normals, up)))
        .collect();
    let whole: Vec<Axis> = others
        .iter()
        .filter(|(_, t)| t.whole())
        .map(|o| o.0)
        .collect();
    match whole.as_slice() {
        [up] => {
            ctx.warn(format!(
                "the scan is not +z up: taken as it is it holds {}, and only with its {up} axis \
                 up is it a whole tank; it was turned so (report.json input.up; --up sets it)",
                as_given.said()
            ));
            *up
        }
        [] => {
            let best = others.iter().max_by_key(|(_, t)| t.score());
            if let Some((up, t)) = best.filter(|(_, t)| t.score() > as_given.score()) {
                ctx.warn(format!(
                    "the scan may not be +z up: taken as it is it holds {}, with its {up} axis up \
                     {}; it was taken as it is: if its {up} axis is up, say so (--up={up})",
                    as_given.said(),
                    t.said()
                ));
            }
            Axis::Z
        }
        several => {
            let keys: Vec<&str> = several.iter().map(|a| a.key()).collect();
            ctx.warn(format!(
                "the scan may not be +z up: taken as it is it holds {}, and it is a whole tank \
                 with its {} axis up too, which cannot be told apart; it was taken as it is: say \
                 which axis is up (--up)",
                as_given.said(),
                keys.join(" or ")
            ));
            Axis::Z
        }
    }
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
