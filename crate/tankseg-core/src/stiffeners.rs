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
use crate::stiffener_webs::{StiffenerWebs, WebLine};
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
    /// Web points its traces were taken from.
    pub points: u32,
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
}

fn instance(plate: HullSurface, number: u16) -> u16 {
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

/// The stiffeners of hull plate `plate` (its plane and traced webs), numbered from `datum`; a
/// line within `cfg.line_min_from_plate_m` of another hull plate it runs along (`around.hull`) is the
/// corner's structure, not a stiffener, as one beside a webframe running along it is
/// the webframe's; a first or last one off the plate's spacing, or one beside a stringer deck
/// or another hull plate, is doubted.
pub fn of_plate(
    plate: HullSurface,
    plane: &Plane,
    webs: &StiffenerWebs,
    datum: &Datum,
    around: &Around,
    cfg: &StiffenerWebConfig,
) -> (Vec<Stiffener>, PlateStiffeners) {
    let Around {
        hull: others,
        decks,
        webframes,
    } = *around;
    let origin = -plane.d * plane.normal;
    // Of the plate's directions of webs, the one with more stiffeners once the corners' and the
    // members' structure is left out (a webframe's web meets a side shell as a vertical web).
    let candidates = (0..webs.directions()).map(|d| {
        let (across, along) = (webs.across(d), webs.along(d));
        let at = |l: &WebLine| origin + across * l.offset_m + along * l.along_m;
        // In the plate, from where the other plate meets it.
        let from_corner = |o: &Plane, l: &WebLine| {
            let sin = (1.0 - o.normal.dot(plane.normal).powi(2)).max(1e-6).sqrt();
            o.signed_distance(at(l)).abs() / sin
        };
        let runs_along = |o: &Plane| o.normal.dot(along).abs() <= cfg.corner_max_abs_cos;
        let mut lines = webs.lines(d);
        lines.retain(|l| {
            let corner =
                |o: &&Plane| runs_along(o) && from_corner(o, l) < cfg.line_min_from_plate_m;
            let member =
                |o: &&Plane| runs_along(o) && o.signed_distance(at(l)).abs() < cfg.beside_plate_m;
            !others.iter().any(|o| corner(&o)) && !webframes.iter().any(|o| member(&o))
        });
        (across, along, lines)
    });
    let Some((across, along, lines)) = candidates.max_by_key(|c| c.2.len()) else {
        let none = PlateStiffeners {
            across: Vec3::X,
            along: Vec3::Y,
            drift: 0.0,
            lines: Vec::new(),
            reach_m: cfg.member_reach_m,
        };
        return (Vec::new(), none);
    };
    let at = |l: &WebLine| origin + across * l.offset_m + along * l.along_m;
    let drift = lines.first().map_or(0.0, |l| l.drift);
    // The plates running along the stiffeners.
    let along_it = |planes: &[Plane]| -> Vec<Plane> {
        (planes.iter())
            .filter(|o| o.normal.dot(along).abs() <= cfg.corner_max_abs_cos)
            .copied()
            .collect()
    };
    let (from, axis) = numbering(plate, across);
    // The numbering axis, pointing away from its datum (up, outward, forward).
    let toward = match axis {
        1 => datum.outward,
        _ => 1.0,
    };
    let sign = if across[axis] * toward >= 0.0 {
        1.0
    } else {
        -1.0
    };
    let datum_plane = match from {
        HullSurface::Bottom => datum.bottom,
        HullSurface::InnerSide => datum.inner,
        _ => datum.aft,
    };
    let first = lines
        .iter()
        .map(|l| sign * l.offset_m)
        .fold(f32::INFINITY, f32::min);
    let mut found: Vec<(f32, &WebLine)> = lines
        .iter()
        .map(|l| {
            let position = match Datum::along(&datum_plane, axis, at(l)) {
                Some(d) => d * toward / across[axis].abs(),
                None => sign * l.offset_m - first,
            };
            (position, l)
        })
        .collect();
    found.sort_by(|a, b| a.0.total_cmp(&b.0));
    let mut gaps: Vec<f32> = found.windows(2).map(|w| w[1].0 - w[0].0).collect();
    let typical_gap = (!gaps.is_empty()).then(|| crate::geometry::quantile(&mut gaps, 0.5));
    // A first or last line beside another hull plate and off the plate's spacing is that plate's
    // structure (its stiffener's flange, a knuckle shelf), not this plate's stiffener.
    let hull_along = along_it(others);
    let by_corner = |l: &WebLine| {
        (hull_along.iter()).any(|o| o.signed_distance(at(l)).abs() < cfg.corner_structure_m)
    };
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
    let best_strips = lines.iter().map(|l| l.strips).max().unwrap_or(1).max(1);
    let mut points: Vec<f32> = lines.iter().map(|l| l.points as f32).collect();
    let typical_points = crate::geometry::quantile(&mut points, 0.5);
    let mut stiffeners: Vec<Stiffener> = Vec::with_capacity(found.len());
    for (k, &(position_m, l)) in found.iter().enumerate() {
        let number = match (stiffeners.last(), typical_gap) {
            (None, _) => 1,
            (Some(prev), Some(g)) if g > 0.0 => {
                prev.number + ((position_m - found[k - 1].0) / g).round().max(1.0) as u16
            }
            (Some(prev), _) => prev.number + 1,
        };
        let mut confidence = Confidence::default();
        let traced = l.strips as f32 / best_strips as f32;
        if traced < 0.5 {
            confidence.doubt(
                traced / 0.5,
                format!(
                    "its web is traced over {:.0} % of the length of the plate's best-traced \
                     stiffener",
                    100.0 * traced
                ),
            );
        }
        if (l.points as f32) < cfg.few_points_share * typical_points {
            confidence.doubt(
                0.45,
                format!(
                    "seen by {} web points where the plate's stiffeners have {:.0}: its position \
                     may be centimetres off",
                    l.points, typical_points
                ),
            );
        }
        let beside = |planes: &[Plane]| {
            planes
                .iter()
                .map(|d| d.signed_distance(at(l)).abs())
                .find(|&e| e < cfg.beside_plate_m)
        };
        let (deck, hull) = (beside(&along_it(decks)), beside(&along_it(others)));
        if let Some(e) = deck {
            let why = format!(
                "it stands {e:.2} m from a stringer deck, which hides it in part: its position may \
                 be centimetres off"
            );
            confidence.doubt(0.45, why);
        } else if let Some(e) = hull {
            let why = format!(
                "it stands {e:.2} m from another hull plate, whose stiffeners' flanges its trace \
                 takes in: its position may be centimetres off"
            );
            confidence.doubt(0.45, why);
        }
        if datum_plane.is_none() {
            confidence.doubt(
                0.8,
                format!(
                    "placed from the plate's first stiffener: the {} was not found",
                    from.class().name().to_lowercase()
                ),
            );
        }
        stiffeners.push(Stiffener {
            plate,
            number,
            position_m,
            from: datum_plane.is_some().then_some(from),
            at: at(l),
            points: l.points,
            confidence,
        });
    }
    // A plate's first or last stiffener off the others' spacing may be the corner's structure.
    if let (Some(g), true) = (typical_gap, stiffeners.len() >= 3) {
        let n = stiffeners.len();
        for (end, next) in [(0, 1), (n - 1, n - 2)] {
            let gap = (stiffeners[end].position_m - stiffeners[next].position_m).abs();
            if (gap - g).abs() > cfg.end_spacing_tolerance * g && gap < 1.5 * g {
                let why = format!(
                    "{gap:.2} m from its neighbour where the plate's stiffeners stand {g:.2} m \
                     apart: it may be the corner's structure (a shelf, a bracket)"
                );
                stiffeners[end].confidence.doubt(0.45, why);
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
    let mut by_offset: Vec<(f32, u16)> = found
        .iter()
        .zip(&stiffeners)
        .map(|(&(_, l), s)| (l.intercept_m, s.instance()))
        .collect();
    by_offset.sort_by(|a, b| a.0.total_cmp(&b.0));
    let index = PlateStiffeners {
        across,
        along,
        drift,
        lines: by_offset,
        reach_m: cfg.member_reach_m,
    };
    (stiffeners, index)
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
