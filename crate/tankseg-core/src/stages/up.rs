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
//!
//! The same trials tell the unit where the scan's size allows two ([`super::units`]): the stages
//! are tried in each, and the unit taken is the one in which the tank is whole with its webframes
//! (or stringer decks) as far apart as a tank's. A tank whole in the unit it was taken in, with such
//! spacings, needs no other trial: its spacings in any other unit follow from them.

use super::units::Choice;
use super::{frame, hopper, hull, stringers, webframes, Context};
use crate::progress::Silent;
use crate::tank::{Axis, HullSurface, TankCloud, Units};
use glam::Vec3;

/// What the stages found taking one axis as up, on the trial's sample.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
struct Trial {
    hull: usize,
    webframes: usize,
    decks: usize,
    /// The median spacing of the webframes, or of the stringer decks where fewer than two
    /// webframes were found, m.
    spacing_m: Option<f32>,
}

impl Trial {
    /// Seven hull surfaces, webframes and stringer decks.
    fn whole(&self) -> bool {
        self.hull == HullSurface::ALL.len() && self.webframes > 0 && self.decks > 0
    }

    /// Whole, with its members as far apart as a tank's (where two of a kind give a spacing).
    fn tank_like(&self, ctx: &Context) -> bool {
        self.whole() && self.spacing_m.is_none_or(|s| spacing_fits(ctx, s))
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

fn spacing_fits(ctx: &Context, spacing_m: f32) -> bool {
    let f = &ctx.cfg.frame;
    (f.units_min_spacing_m..=f.units_max_spacing_m).contains(&spacing_m)
}

/// How the scan is to be read: which input axis is up, and which unit it is in.
#[derive(Clone, Debug, PartialEq)]
pub struct Reading {
    pub up: Axis,
    pub units: Units,
    /// What the trials say of the unit, for the report: a unit other than metres taken, or a
    /// doubt. Said by the caller, who may start again in that unit.
    pub units_said: Option<String>,
    /// And of the way up: turned, or a doubt.
    pub up_said: Option<String>,
}

/// The input axis that is up, and the unit among `units`' (`points` and `normals` are in metres
/// taken as `units.assumed`). Where +z is not a whole tank, the other ways are all tried: one is
/// taken only where it alone is whole; where several are (a tank on its side whose deep
/// longitudinals pass for decks), or none is but one finds more of a tank than +z, the scan is
/// taken as it is and a warning says what the other way found, so that the doubt is the report's.
pub fn run(ctx: &Context, points: &[Vec3], normals: &[Vec3], units: &Choice) -> Reading {
    let axes: Vec<Axis> = ctx.cfg.frame.up.map_or(Axis::ALL.to_vec(), |up| vec![up]);
    if axes.len() == 1 && units.others.is_empty() {
        return Reading {
            up: axes[0],
            units: units.assumed,
            units_said: None,
            up_said: None,
        };
    }
    let stride = points.len().div_ceil(ctx.cfg.frame.up_trial_points).max(1);
    let sub = |v: &[Vec3]| v.iter().step_by(stride).copied().collect::<Vec<_>>();
    let (points, normals) = (sub(points), sub(normals));
    let as_given = trial(ctx, &points, &normals, axes[0], 1.0);
    if as_given.tank_like(ctx) {
        return Reading {
            up: axes[0],
            units: units.assumed,
            units_said: tank_in_assumed_units(ctx, units, &as_given),
            up_said: None,
        };
    }
    // Every unit, every way up.
    let all: Vec<(Units, Vec<(Axis, Trial)>)> = std::iter::once(units.assumed)
        .chain(units.others.iter().copied())
        .map(|u| {
            let to = units.scale_of(u);
            let trials = axes
                .iter()
                .enumerate()
                .map(|(k, &up)| {
                    let t = if u == units.assumed && k == 0 {
                        as_given
                    } else {
                        trial(ctx, &points, &normals, up, to)
                    };
                    (up, t)
                })
                .collect();
            (u, trials)
        })
        .collect();
    let (chosen, units_said) = choose_units(ctx, units, &all);
    let trials = &all
        .iter()
        .find(|(u, _)| *u == chosen)
        .expect("a unit tried")
        .1;
    let (up, up_said) = choose_axis(trials);
    Reading {
        up,
        units: chosen,
        units_said,
        up_said,
    }
}

/// What to say of a scan that is a tank in the unit it was taken in: its spacings in the other
/// units its size allows follow from these; where one of them is a tank's too, the unit is not
/// certain; where the unit is not metres, that it was converted.
fn tank_in_assumed_units(ctx: &Context, units: &Choice, tank: &Trial) -> Option<String> {
    let also = units.others.iter().copied().find(|&u| {
        let to = units.scale_of(u);
        tank.spacing_m.is_none_or(|s| spacing_fits(ctx, s * to))
    });
    let (taken, found) = (units.assumed.name(), tank.said());
    let spacing = spacing_words(tank.spacing_m);
    match also {
        Some(other) => Some(format!(
            "the scan's unit is not certain: taken in {taken} it is a tank ({found}{spacing}), \
             and in {} it could be one too; it was taken in {taken}: if it is in {}, say so \
             (--units {})",
            other.name(),
            other.name(),
            other.key()
        )),
        None if units.assumed != Units::Metres && !units.others.is_empty() => Some(format!(
            "the scan is in {taken}: its size is a tank's in {taken} or {}, and only in {taken} \
             is it one ({found}{spacing}); it was converted to metres (report.json input.units; \
             --units sets it)",
            names(&units.others)
        )),
        None => None,
    }
}

/// "feet or inches".
fn names(units: &[Units]) -> String {
    units
        .iter()
        .map(|u| u.name())
        .collect::<Vec<_>>()
        .join(" or ")
}

/// ", its members 4.85 m apart", or nothing where no spacing was measured.
fn spacing_words(spacing_m: Option<f32>) -> String {
    spacing_m.map_or(String::new(), |s| format!(", its members {s:.2} m apart"))
}

/// The unit in which the tank is tank-like in some way up: the one such unit, else the unit it
/// was taken in, with a doubt where several are. Where none is (a crop, a surface unscanned), the
/// members' spacings alone decide: the one unit in which they stand as far apart as a tank's;
/// where that is none, or the spacing in the unit taken is no tank's, the doubt is said.
fn choose_units(
    ctx: &Context,
    units: &Choice,
    all: &[(Units, Vec<(Axis, Trial)>)],
) -> (Units, Option<String>) {
    let best = |trials: &[(Axis, Trial)], keep: &dyn Fn(&Trial) -> bool| {
        trials
            .iter()
            .map(|(_, t)| *t)
            .filter(|t| keep(t))
            .max_by_key(|t| t.score())
    };
    let by = |keep: &dyn Fn(&Trial) -> bool| -> Vec<(Units, Trial)> {
        all.iter()
            .filter_map(|(u, trials)| best(trials, keep).map(|t| (*u, t)))
            .collect()
    };
    let assumed = units.assumed;
    let taken = best(&all[0].1, &|_| true).unwrap_or_default();
    let like = by(&|t| t.tank_like(ctx));
    let spaced = by(&|t| t.spacing_m.is_some_and(|s| spacing_fits(ctx, s)));
    let found = if like.is_empty() { &spaced } else { &like };
    let converted = |u: Units, t: &Trial, how: &str| {
        format!(
            "the scan is in {}: taken in {} it holds {}{}, no tank's, and in {} {}{}{how}; it was \
             converted to metres (report.json input.units; --units sets it)",
            u.name(),
            assumed.name(),
            taken.said(),
            spacing_words(taken.spacing_m),
            u.name(),
            t.said(),
            spacing_words(t.spacing_m),
        )
    };
    match found.as_slice() {
        [(u, t)] if *u != assumed => {
            let how = match like.is_empty() {
                true => " (a tank whole in no unit: its members' spacing decides)",
                false => "",
            };
            (*u, Some(converted(*u, t, how)))
        }
        [_] => (assumed, None),
        [] if units.others.is_empty() => (assumed, None),
        [] => {
            let why = match taken.spacing_m {
                Some(s) => format!(
                    "its members stand {s:.2} m apart taken in {}, no tank's",
                    assumed.name()
                ),
                None => "no members' spacing was measured".to_string(),
            };
            let said = format!(
                "the scan's unit is not certain: in no unit its size allows ({}, {}) is it a whole \
                 tank, and {why}; it was taken in {}: if it is in another unit, say so (--units)",
                assumed.name(),
                names(&units.others),
                assumed.name()
            );
            (assumed, Some(said))
        }
        several => {
            let unit = match several.iter().any(|(u, _)| *u == assumed) {
                true => assumed,
                false => several[0].0,
            };
            let names: Vec<Units> = several.iter().map(|(u, _)| *u).collect();
            let said = format!(
                "the scan's unit is not certain: it could be a tank in {}; it was taken in {}: say \
                 which (--units)",
                self::names(&names),
                unit.name()
            );
            (unit, Some(said))
        }
    }
}

/// The way up among one unit's trials (the first is the scan as it is): see [`run`].
fn choose_axis(trials: &[(Axis, Trial)]) -> (Axis, Option<String>) {
    let (given, as_given) = trials[0];
    if as_given.whole() || trials.len() == 1 {
        return (given, None);
    }
    let others = &trials[1..];
    let whole: Vec<Axis> = others
        .iter()
        .filter(|(_, t)| t.whole())
        .map(|o| o.0)
        .collect();
    match whole.as_slice() {
        [up] => {
            let said = format!(
                "the scan is not +z up: taken as it is it holds {}, and only with its {up} axis \
                 up is it a whole tank; it was turned so (report.json input.up; --up sets it)",
                as_given.said()
            );
            (*up, Some(said))
        }
        [] => {
            let best = others.iter().max_by_key(|(_, t)| t.score());
            let said = best
                .filter(|(_, t)| t.score() > as_given.score())
                .map(|(up, t)| {
                    format!(
                        "the scan may not be +z up: taken as it is it holds {}, with its {up} axis \
                         up {}; it was taken as it is: if its {up} axis is up, say so (--up={up})",
                        as_given.said(),
                        t.said()
                    )
                });
            (given, said)
        }
        several => {
            let keys: Vec<&str> = several.iter().map(|a| a.key()).collect();
            let said = format!(
                "the scan may not be +z up: taken as it is it holds {}, and it is a whole tank \
                 with its {} axis up too, which cannot be told apart; it was taken as it is: say \
                 which axis is up (--up)",
                as_given.said(),
                keys.join(" or ")
            );
            (given, Some(said))
        }
    }
}

/// The stages up to the stringer decks, taking `up` as up and every coordinate times `scale`, on
/// their own (their warnings, and a cloud they refuse, are the trial's only).
fn trial(ctx: &Context, points: &[Vec3], normals: &[Vec3], up: Axis, scale: f32) -> Trial {
    let scaled: Vec<Vec3>;
    let points = if scale == 1.0 {
        points
    } else {
        scaled = points.iter().map(|&p| p * scale).collect();
        &scaled
    };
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
        let spacing_m = median_gap(wf.webframes.iter().map(|w| w.x))
            .or_else(|| median_gap(decks.iter().map(|d| d.z)));
        Ok(Trial {
            hull: HullSurface::ALL
                .iter()
                .filter(|&&h| hull.get(h).is_some())
                .count(),
            webframes: wf.webframes.len(),
            decks: decks.len(),
            spacing_m,
        })
    };
    found().unwrap_or_default()
}

/// The median gap between neighbouring positions; `None` for fewer than two.
fn median_gap(positions: impl Iterator<Item = f32>) -> Option<f32> {
    let mut at: Vec<f32> = positions.collect();
    at.sort_by(f32::total_cmp);
    let mut gaps: Vec<f32> = at.windows(2).map(|w| w[1] - w[0]).collect();
    gaps.sort_by(f32::total_cmp);
    gaps.get(gaps.len() / 2).copied()
}
