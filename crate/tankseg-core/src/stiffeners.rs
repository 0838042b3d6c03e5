//! Each hull plate's stiffeners as members (the contract's `stiffeners`): the paper leaves the
//! longitudinals to future work, inspectors count them. A plate's stiffeners are the lines its
//! web traces make ([`StiffenerWebs::lines`]), numbered as drawings number them: side walls,
//! hopper and bulkhead horizontals from the bottom up; deck and bottom longitudinals and bulkhead
//! verticals from the inner side outward (transverse ones on the deck or bottom from the aft
//! bulkhead forward). Each is placed along the plate's numbering axis from that datum plate, so
//! that a drawing's spacings can be checked and two scans name the same stiffener alike.

use crate::confidence::Confidence;
use crate::config::StiffenerWebConfig;
use crate::datum::Datum;
use crate::geometry::Plane;
use crate::stiffener_webs::{spacing_of_lines, StiffenerWebs, WebLine};
use crate::tank::HullSurface;
use glam::Vec3;

/// One stiffener found on a hull plate.
#[derive(Clone, Debug)]
pub struct Stiffener {
    pub plate: HullSurface,
    /// 1-based along the plate's numbering; a number is left out where the spacing says a
    /// stiffener between two found ones was not (numbers then match the drawing's).
    pub number: u16,
    /// Along the plate's numbering axis from its datum plate (from the first stiffener where that
    /// plate was not found: `from` is then `None`), m.
    pub position_m: f32,
    pub from: Option<HullSurface>,
    /// Its web's trace on the plate, at the middle of what was traced (tank frame).
    pub at: Vec3,
    /// The direction its web runs, tank frame.
    pub along: Vec3,
    /// Web points its traces were taken from.
    pub points: u32,
    /// The share of the plate's best-traced stiffener's length its web was traced over.
    pub seen_fraction: f32,
    pub confidence: Confidence,
}

impl Stiffener {
    /// The labels' instance: 1000 × the plate's label code + number (the contract).
    pub fn instance(&self) -> u16 {
        instance(self.plate, self.number)
    }

    /// `stiffener:inner_side:12`.
    pub fn id(&self) -> String {
        format!("stiffener:{}:{}", self.plate.key(), self.number)
    }

    /// Whether drawings call it a longitudinal.
    pub fn longitudinal(&self) -> bool {
        longitudinal(self.plate, self.along)
    }

    /// "inner side L12", "aft bulkhead stiffener 4".
    pub fn name(&self) -> String {
        let plate = self.plate.class().name().to_lowercase();
        format!("{plate} {}", label(self.longitudinal(), self.number))
    }
}

/// Drawings call the stiffeners running along the tank on its side walls, hopper, deck and
/// bottom (`along`: the way its web runs) longitudinals.
fn longitudinal(plate: HullSurface, along: Vec3) -> bool {
    crate::geometry::main_axis(along) == 0
        && !matches!(plate, HullSurface::ForeBulkhead | HullSurface::AftBulkhead)
}

/// A stiffener's number as drawings write it: "L12" for a longitudinal, else "stiffener 12".
fn label(longitudinal: bool, n: u16) -> String {
    match longitudinal {
        true => format!("L{n}"),
        false => format!("stiffener {n}"),
    }
}

/// A stiffener's number as short as the view's spacings write it: "L12" for a longitudinal, else
/// "12" (`along`: the way its web runs, tank frame).
pub fn short_label(plate: HullSurface, along: Vec3, number: u16) -> String {
    match longitudinal(plate, along) {
        true => format!("L{number}"),
        false => number.to_string(),
    }
}

/// The plate a stiffener's labels' instance is on (see `instance`).
pub fn plate_of_instance(instance: u16) -> Option<HullSurface> {
    let code = u8::try_from(instance / 1000).ok()?;
    crate::Class::from_code(code)?.hull_surface()
}

pub(crate) fn instance(plate: HullSurface, number: u16) -> u16 {
    1000 * plate.class().code() as u16 + number.min(999)
}

/// A plate's stiffeners, ready to give a stiffener point its stiffener's instance.
#[derive(Clone, Debug)]
pub struct PlateStiffeners {
    across: Vec3,
    along: Vec3,
    drift: f32,
    /// (offset across the webs at 0 along them, instance), by offset.
    lines: Vec<(f32, u16)>,
    reach_m: f32,
    /// Closer than this to a web, a finding is at that stiffener.
    at_m: f32,
    /// The plate its numbers count from, and whether they are longitudinals (named "L12").
    from: HullSurface,
    longitudinal: bool,
}

/// Where a point of a plate stands among the plate's stiffeners, in their numbering (for its
/// location's words).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum AmongStiffeners {
    /// Within reach of the web of this one.
    At(u16),
    Between(u16, u16),
    /// Between the datum plate the numbers count from and the first stiffener.
    BeforeFirst(HullSurface, u16),
    /// Past the last one found.
    Beyond(u16),
}

impl AmongStiffeners {
    /// "between L12 and L13", "at stiffener 3", "between the bottom and L1", "beyond L24".
    pub fn words(&self, longitudinal: bool) -> String {
        let name = |n: u16| label(longitudinal, n);
        match *self {
            AmongStiffeners::At(n) => format!("at {}", name(n)),
            AmongStiffeners::Between(a, b) if longitudinal => {
                format!("between {} and {}", name(a), name(b))
            }
            AmongStiffeners::Between(a, b) => format!("between stiffeners {a} and {b}"),
            // Counted up from the bottom, the plate below the first need not be the bottom (a
            // side shell stands on the hopper).
            AmongStiffeners::BeforeFirst(HullSurface::Bottom, n) => format!("below {}", name(n)),
            AmongStiffeners::BeforeFirst(HullSurface::AftBulkhead, n) => {
                format!("aft of {}", name(n))
            }
            AmongStiffeners::BeforeFirst(from, n) => format!(
                "between the {} and {}",
                from.class().name().to_lowercase(),
                name(n)
            ),
            AmongStiffeners::Beyond(n) => format!("beyond {}", name(n)),
        }
    }
}

impl PlateStiffeners {
    /// The instance of the stiffener whose web stands within `reach_m` of `p` in the plate, and how
    /// far; `None` where none does.
    pub fn nearest(&self, p: Vec3) -> Option<(f32, u16)> {
        let a = p.dot(self.across) - self.drift * p.dot(self.along);
        let i = self.lines.partition_point(|l| l.0 < a);
        [i.checked_sub(1), Some(i)]
            .into_iter()
            .flatten()
            .filter_map(|k| self.lines.get(k))
            .map(|&(o, inst)| ((a - o).abs(), inst))
            .filter(|&(e, _)| e <= self.reach_m)
            .min_by(|x, y| x.0.total_cmp(&y.0))
    }

    /// Where `p` stands among the plate's stiffeners, and whether they are longitudinals; `None`
    /// for a plate without any.
    pub fn among(&self, p: Vec3) -> Option<(AmongStiffeners, bool)> {
        let number = |k: usize| self.lines[k].1 % 1000;
        if let Some((_, instance)) = self.nearest(p).filter(|n| n.0 <= self.at_m) {
            return Some((AmongStiffeners::At(instance % 1000), self.longitudinal));
        }
        let a = p.dot(self.across) - self.drift * p.dot(self.along);
        let i = self.lines.partition_point(|l| l.0 < a);
        let (first, last) = (
            (0..self.lines.len()).map(number).min()?,
            (0..self.lines.len()).map(number).max()?,
        );
        let among = match (
            i.checked_sub(1).map(number),
            self.lines.get(i).map(|_| number(i)),
        ) {
            (Some(a), Some(b)) => AmongStiffeners::Between(a.min(b), a.max(b)),
            (Some(n), None) | (None, Some(n)) if n == first && n != last => {
                AmongStiffeners::BeforeFirst(self.from, n)
            }
            (Some(n), None) | (None, Some(n)) if n == last && n != first => {
                AmongStiffeners::Beyond(n)
            }
            // A single stiffener: which side of it is the datum's is not known here.
            (Some(n), None) | (None, Some(n)) => AmongStiffeners::Beyond(n),
            (None, None) => return None,
        };
        Some((among, self.longitudinal))
    }
}

/// Which datum plate a plate's stiffeners are numbered from, and the tank axis it measures along.
fn numbering(plate: HullSurface, across: Vec3) -> (HullSurface, usize) {
    let a = across.abs();
    let (up, inner, aft) = (
        (HullSurface::Bottom, 2),
        (HullSurface::InnerSide, 1),
        (HullSurface::AftBulkhead, 0),
    );
    match plate {
        HullSurface::Hopper => up,
        HullSurface::Bottom | HullSurface::Deck if a.y >= a.x => inner,
        HullSurface::Bottom | HullSurface::Deck => aft,
        _ if a.z >= a.x.max(a.y) => up,
        _ if a.y >= a.x => inner,
        _ => aft,
    }
}

/// The planes around a plate's stiffeners (tank frame): the other hull plates, the stringer decks,
/// the webframes.
#[derive(Clone, Copy)]
pub struct Around<'a> {
    pub hull: &'a [Plane],
    pub decks: &'a [Plane],
    pub webframes: &'a [Plane],
}

/// One direction of a plate's webs and its lines, in the tank frame.
struct Traced<'a> {
    origin: Vec3,
    normal: Vec3,
    across: Vec3,
    along: Vec3,
    lines: Vec<WebLine>,
    cfg: &'a StiffenerWebConfig,
}

impl Traced<'_> {
    /// A point on line `l`'s web trace, at the middle of what was traced.
    fn at(&self, l: &WebLine) -> Vec3 {
        self.origin + self.across * l.offset_m + self.along * l.along_m
    }

    /// How far `l` stands from the nearest of `planes` that runs along it; `in_plane`: measured
    /// in this plate, from where that plane meets it.
    fn distance_to_nearest(&self, planes: &[Plane], l: &WebLine, in_plane: bool) -> Option<f32> {
        let p = self.at(l);
        (planes.iter())
            .filter(|o| o.normal.dot(self.along).abs() <= self.cfg.corner_max_abs_cos)
            .map(|o| {
                let sin = match in_plane {
                    true => (1.0 - o.normal.dot(self.normal).powi(2)).max(1e-6).sqrt(),
                    false => 1.0,
                };
                o.signed_distance(p).abs() / sin
            })
            .min_by(f32::total_cmp)
    }

    /// Whether each line stands on the other side of a hull plane running along it than most of
    /// the plate's lines: past the plate's corner with that plate (its stiffener, seen past the
    /// corner, or the hopper's beyond its slope).
    fn past_a_corner(&self, planes: &[Plane]) -> Vec<bool> {
        let mut past = vec![false; self.lines.len()];
        let along = |o: &&Plane| o.normal.dot(self.along).abs() <= self.cfg.corner_max_abs_cos;
        for o in planes.iter().filter(along) {
            let d: Vec<f32> = (self.lines.iter())
                .map(|l| o.signed_distance(self.at(l)))
                .collect();
            let positive = 2 * d.iter().filter(|&&v| v > 0.0).count() >= d.len();
            for (p, &v) in past.iter_mut().zip(&d) {
                *p |= if positive { v < 0.0 } else { v > 0.0 };
            }
        }
        past
    }

    /// Whether `l` stands at least `m` from the nearest of `planes` running along it.
    fn clear_of(&self, planes: &[Plane], l: &WebLine, in_plane: bool, m: f32) -> bool {
        self.distance_to_nearest(planes, l, in_plane)
            .is_none_or(|e| e >= m)
    }
}

/// The stiffeners of hull plate `plate` (its plane and traced webs), numbered from `datum`; a
/// line within `cfg.line_min_from_plate_m` of another hull plate it runs along (`around.hull`) is
/// the corner's structure, not a stiffener, as one beside a webframe running along it is the
/// webframe's; a first or last one off the plate's spacing, or one beside a stringer deck or
/// another hull plate, is doubted.
pub fn of_plate(
    plate: HullSurface,
    plane: &Plane,
    webs: &StiffenerWebs,
    datum: &Datum,
    around: &Around,
    cfg: &StiffenerWebConfig,
) -> (Vec<Stiffener>, PlateStiffeners) {
    // Of the plate's directions of webs, the one with more stiffeners once the corners' and the
    // members' structure is left out (a webframe's web meets a side shell as a vertical web).
    let candidates = (0..webs.directions()).map(|d| {
        let mut traced = Traced {
            origin: -plane.d * plane.normal,
            normal: plane.normal,
            across: webs.across(d),
            along: webs.along(d),
            lines: webs.lines(d),
            cfg,
        };
        let past = traced.past_a_corner(around.hull);
        let lines = std::mem::take(&mut traced.lines);
        traced.lines = (lines.into_iter().zip(past))
            .filter(|(l, past)| {
                !past
                    && traced.clear_of(around.hull, l, true, cfg.line_min_from_plate_m)
                    && traced.clear_of(around.webframes, l, false, cfg.beside_plate_m)
            })
            .map(|(l, _)| l)
            .collect();
        traced
    });
    // Lines standing farther apart than stiffeners do are no stiffeners: in a sparse scan, the
    // webframes' roots on a side shell, or where the flight passed.
    let stiffener_like = |t: &Traced| {
        let mut gaps: Vec<f32> = (t.lines.windows(2))
            .map(|w| w[1].offset_m - w[0].offset_m)
            .collect();
        gaps.is_empty() || crate::geometry::quantile(&mut gaps, 0.5) <= cfg.max_spacing_m
    };
    let Some(traced) = candidates
        .filter(stiffener_like)
        .max_by_key(|t| t.lines.len())
    else {
        let none = PlateStiffeners {
            across: Vec3::X,
            along: Vec3::Y,
            drift: 0.0,
            lines: Vec::new(),
            reach_m: cfg.member_reach_m,
            at_m: cfg.at_stiffener_m,
            from: plate,
            longitudinal: false,
        };
        return (Vec::new(), none);
    };
    let (from, axis) = numbering(plate, traced.across);
    let datum_plane = match from {
        HullSurface::Bottom => datum.bottom,
        HullSurface::InnerSide => datum.inner,
        _ => datum.aft,
    };
    let mut found = placed(&traced, datum, &datum_plane, axis);
    // Behind the datum plate is no stiffener of this plate: a stiffener of that one, in front of
    // this plate's plane where it runs on past their corner.
    if datum_plane.is_some() {
        found.retain(|f| f.0 > 0.0);
    }
    let placed: Vec<(f32, u32)> = found.iter().map(|f| (f.0, f.1.points)).collect();
    let typical_gap = spacing_of_lines(&placed, cfg.few_points_share);
    // A first or last line beside another hull plate and off the plate's spacing is that plate's
    // structure (its stiffener's flange, a knuckle shelf), not this plate's stiffener.
    let by_corner = |l: &WebLine| !traced.clear_of(around.hull, l, false, cfg.corner_structure_m);
    if let Some(g) = typical_gap {
        let off = |a: f32, b: f32| ((a - b).abs() - g).abs() > cfg.end_spacing_tolerance * g;
        while found.len() >= 3 && by_corner(found[0].1) && off(found[0].0, found[1].0) {
            found.remove(0);
        }
        while let [.., a, b] = found[..] {
            if found.len() < 3 || !by_corner(b.1) || !off(a.0, b.0) {
                break;
            }
            found.pop();
        }
    }
    let best_strips = (traced.lines.iter())
        .map(|l| l.strips)
        .max()
        .unwrap_or(1)
        .max(1);
    let mut stiffeners: Vec<Stiffener> = Vec::with_capacity(found.len());
    for (k, &(position_m, l)) in found.iter().enumerate() {
        let number = match (stiffeners.last(), typical_gap) {
            (None, _) => 1,
            (Some(prev), Some(g)) if g > 0.0 => {
                prev.number + ((position_m - found[k - 1].0) / g).round().max(1.0) as u16
            }
            (Some(prev), _) => prev.number + 1,
        };
        stiffeners.push(Stiffener {
            plate,
            number,
            position_m,
            from: datum_plane.is_some().then_some(from),
            at: traced.at(l),
            along: traced.along,
            points: l.points,
            seen_fraction: l.strips as f32 / best_strips as f32,
            confidence: Confidence::default(),
        });
    }
    doubt(&mut stiffeners, &found, &traced, around, typical_gap);
    let mut by_offset: Vec<(f32, u16)> = found
        .iter()
        .zip(&stiffeners)
        .map(|(&(_, l), s)| (l.intercept_m, s.instance()))
        .collect();
    by_offset.sort_by(|a, b| a.0.total_cmp(&b.0));
    let index = PlateStiffeners {
        across: traced.across,
        along: traced.along,
        drift: traced.lines.first().map_or(0.0, |l| l.drift),
        lines: by_offset,
        reach_m: cfg.member_reach_m,
        at_m: cfg.at_stiffener_m,
        from,
        longitudinal: longitudinal(plate, traced.along),
    };
    (stiffeners, index)
}

/// Each line with its position along the numbering axis (tank axis `axis`) from `datum_plane`,
/// by position; from the first line where that plate was not found.
fn placed<'t>(
    traced: &'t Traced,
    datum: &Datum,
    datum_plane: &Option<Plane>,
    axis: usize,
) -> Vec<(f32, &'t WebLine)> {
    let across = traced.across;
    // The numbering axis points away from its datum (up, outward, forward).
    let toward = match axis {
        1 => datum.outward,
        _ => 1.0,
    };
    let sign = if across[axis] * toward >= 0.0 {
        1.0
    } else {
        -1.0
    };
    let first = (traced.lines.iter())
        .map(|l| sign * l.offset_m)
        .fold(f32::INFINITY, f32::min);
    let mut found: Vec<(f32, &WebLine)> = (traced.lines.iter())
        .map(|l| {
            let position = match Datum::along(datum_plane, axis, traced.at(l)) {
                Some(d) => d * toward / across[axis].abs(),
                None => sign * l.offset_m - first,
            };
            (position, l)
        })
        .collect();
    found.sort_by(|a, b| a.0.total_cmp(&b.0));
    found
}

/// What makes each of a plate's stiffeners (`found`: its position and line) less reliable.
fn doubt(
    stiffeners: &mut [Stiffener],
    found: &[(f32, &WebLine)],
    traced: &Traced,
    around: &Around,
    typical_gap: Option<f32>,
) {
    let cfg = traced.cfg;
    let best_strips = traced
        .lines
        .iter()
        .map(|l| l.strips)
        .max()
        .unwrap_or(1)
        .max(1);
    let mut points: Vec<f32> = traced.lines.iter().map(|l| l.points as f32).collect();
    let typical_points = crate::geometry::quantile(&mut points, 0.5);
    // Numbers count the lines found: where the plate's are all thinly seen, none can be relied on.
    let sparse = typical_points < cfg.line_min_points as f32;
    for (s, &(_, l)) in stiffeners.iter_mut().zip(found) {
        let c = &mut s.confidence;
        if sparse {
            let why = format!(
                "the plate's stiffeners are seen by {typical_points:.0} web points each (under \
                 {}): too few to place and number them",
                cfg.line_min_points
            );
            c.doubt(0.45, why);
        }
        let traced_share = l.strips as f32 / best_strips as f32;
        if traced_share < 0.5 {
            let why = format!(
                "its web is traced over {:.0} % of the length of the plate's best-traced stiffener",
                100.0 * traced_share
            );
            // A short trace places a line from a few strips: under a third of the best one's
            // length, not to be relied on.
            c.doubt((traced_share / 0.5).powi(2), why);
        }
        if (l.points as f32) < cfg.few_points_share * typical_points
            || l.points < cfg.line_min_points
        {
            let why = format!(
                "seen by {} web points (the plate's stiffeners by {typical_points:.0}): its \
                 position may be centimetres off",
                l.points
            );
            c.doubt(0.45, why);
        }
        let beside = |planes: &[Plane]| {
            traced
                .distance_to_nearest(planes, l, false)
                .filter(|&e| e < cfg.beside_plate_m)
        };
        if let Some(e) = beside(around.decks) {
            let why = format!(
                "it stands {e:.2} m from a stringer deck, which hides it in part: its position may \
                 be centimetres off"
            );
            c.doubt(0.45, why);
        } else if let Some(e) = beside(around.hull) {
            let why = format!(
                "it stands {e:.2} m from another hull plate, whose stiffeners' flanges its trace \
                 takes in: its position may be centimetres off"
            );
            c.doubt(0.45, why);
        }
        if s.from.is_none() {
            let datum = numbering(s.plate, traced.across).0;
            let why = format!(
                "placed from the plate's first stiffener: the {} was not found",
                datum.class().name().to_lowercase()
            );
            c.doubt(0.8, why);
        }
    }
    // Drawings space a plate's stiffeners evenly: one standing off that spacing (by whole
    // spacings) from each neighbour it has is not where a stiffener would be (a corner's shelf or
    // bracket; in a sparse scan, a line drawn through a few points).
    if let (Some(g), true) = (typical_gap, stiffeners.len() >= 3) {
        let positions: Vec<f32> = stiffeners.iter().map(|s| s.position_m).collect();
        let off = |gap: f32| {
            let k = (gap / g).round().max(1.0);
            (gap / g - k).abs() > cfg.end_spacing_tolerance * k
        };
        for k in 0..positions.len() {
            let gaps = [k.checked_sub(1), Some(k + 1)]
                .into_iter()
                .flatten()
                .filter_map(|j| Some((positions.get(j)? - positions[k]).abs()));
            let (mut n, mut all_off, mut nearest) = (0, true, f32::INFINITY);
            for gap in gaps {
                n += 1;
                all_off &= off(gap);
                nearest = nearest.min(gap);
            }
            if n > 0 && all_off {
                let why = format!(
                    "{nearest:.2} m from its neighbour where the plate's stiffeners stand {g:.2} m \
                     apart: it may not be a stiffener (a shelf, a bracket) or be misplaced"
                );
                stiffeners[k].confidence.doubt(0.45, why);
            }
        }
    }
    // Numbers count from the first stiffener found: one standing farther from the plate's edge
    // than a drawing puts the first may have others unseen before it.
    if let (Some(g), Some(&(_, first))) = (typical_gap, found.first()) {
        let edge = traced.distance_to_nearest(around.hull, first, true);
        if let Some(e) = edge.filter(|&e| e > cfg.first_max_spacings * g) {
            let why = format!(
                "numbered from the plate's first stiffener found, {e:.2} m ({:.1} spacings) from \
                 the plate's edge: where stiffeners before it were not seen, every number is off",
                e / g
            );
            for s in stiffeners.iter_mut() {
                s.confidence.doubt(0.45, why.clone());
            }
        }
    }
    // So the last: where the plate runs on past it farther than a drawing puts the last
    // stiffener from the edge, more may stand there unseen, and are not counted.
    if let (Some(g), [_, .., (_, last)]) = (typical_gap, found) {
        let edge = traced.distance_to_nearest(around.hull, last, true);
        if let Some(e) = edge.filter(|&e| e > cfg.first_max_spacings * g) {
            let why = format!(
                "the plate's last stiffener found, {e:.2} m ({:.1} spacings) from the plate's \
                 edge: about {} more may stand beyond it unseen, not counted",
                e / g,
                (e / g - 0.5).round().max(1.0)
            );
            if let Some(s) = stiffeners.last_mut() {
                s.confidence.doubt(0.9, why);
            }
        }
    }
    for w in 1..stiffeners.len() {
        let skipped = stiffeners[w].number - stiffeners[w - 1].number - 1;
        if skipped > 0 {
            let why = format!(
                "{} stiffener{} expected before it (by the plate's spacing) not found",
                skipped,
                if skipped > 1 { "s" } else { "" }
            );
            stiffeners[w].confidence.doubt(0.9, why);
        }
    }
}

/// The spacing from each stiffener to the next found on its plate (`None` for a plate's last).
pub fn spacings_to_next(stiffeners: &[Stiffener]) -> Vec<Option<f32>> {
    (0..stiffeners.len())
        .map(|k| {
            let next = stiffeners.get(k + 1)?;
            (next.plate == stiffeners[k].plate).then(|| next.position_m - stiffeners[k].position_m)
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn plates_are_numbered_from_the_datum_a_drawing_uses() {
        let y = Vec3::Y;
        let z = Vec3::Z;
        assert_eq!(numbering(HullSurface::InnerSide, z).0, HullSurface::Bottom);
        assert_eq!(numbering(HullSurface::Bottom, y).0, HullSurface::InnerSide);
        assert_eq!(
            numbering(HullSurface::Deck, Vec3::X).0,
            HullSurface::AftBulkhead
        );
        assert_eq!(
            numbering(HullSurface::ForeBulkhead, y).0,
            HullSurface::InnerSide
        );
        assert_eq!(
            numbering(HullSurface::AftBulkhead, z).0,
            HullSurface::Bottom
        );
        // A hopper sloping at 30° still counts up from the bottom.
        let slope = Vec3::new(0.0, 0.87, 0.5);
        assert_eq!(numbering(HullSurface::Hopper, slope).0, HullSurface::Bottom);
    }
}
