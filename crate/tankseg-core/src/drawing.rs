//! The drawing values an inspector types to check the spacings against (the paper's CAD
//! comparison, §4): read as people write them — a decimal comma ("4,85"), a unit ("4850 mm",
//! "15.9 ft") or none (a number that is no plausible spacing in metres but is one in
//! millimetres is read so, and said) — and refused where they cannot be meant ("48.5 m" between
//! webframes, a 5 m tolerance). A list of spacings that does not match the members found says which
//! member the drawing has and the scan does not, or the other way round.

/// What a drawing value gives, with the range a real tank's value lies in.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum DrawingValue {
    /// One spacing between webframes, or one per spacing.
    WebframeSpacing,
    /// One spacing between stringer decks, or one per spacing (top first, as the table).
    StringerSpacings,
    /// The spacing between a plate's stiffeners.
    StiffenerSpacing,
    /// How far a spacing may be off the drawing's.
    Tolerance,
}

impl DrawingValue {
    /// The values a tank's drawing gives, m: webframes of crude carriers and product tankers
    /// stand 2.4–5.5 m apart, stringer decks 2.5–6 m, longitudinals 0.6–0.95 m (IACS CSR
    /// scantlings); the ranges are wider so that an unusual ship is not refused. A tolerance
    /// beyond 0.2 m checks nothing a drawing gives, one under 1 mm is below any scan's noise.
    pub fn range_m(self) -> (f64, f64) {
        match self {
            DrawingValue::WebframeSpacing => (1.0, 12.0),
            DrawingValue::StringerSpacings => (1.0, 15.0),
            DrawingValue::StiffenerSpacing => (0.2, 2.0),
            DrawingValue::Tolerance => (0.001, 0.2),
        }
    }

    fn what(self) -> &'static str {
        match self {
            DrawingValue::WebframeSpacing => "webframe spacing",
            DrawingValue::StringerSpacings => "stringer deck spacing",
            DrawingValue::StiffenerSpacing => "stiffener spacing",
            DrawingValue::Tolerance => "tolerance",
        }
    }

    /// Whether it may be a list (one value per spacing).
    fn list(self) -> bool {
        matches!(
            self,
            DrawingValue::WebframeSpacing | DrawingValue::StringerSpacings
        )
    }
}

/// A drawing value as read.
#[derive(Clone, Debug, PartialEq)]
pub struct Understood {
    pub values_m: Vec<f64>,
    /// What was read, in words: "4.850 m", "5.530, 5.530, 3.200 m (read as millimetres)".
    pub said: String,
}

/// The units a value may carry, as a fraction of a metre: a value times the first, divided by
/// the second (so that 4850 mm is 4.85 m exactly).
const UNITS: [(&str, f64, f64); 5] = [
    ("mm", 1.0, 1000.0),
    ("cm", 1.0, 100.0),
    ("m", 1.0, 1.0),
    ("ft", 3048.0, 10_000.0),
    ("in", 254.0, 10_000.0),
];

/// Reads a drawing value; `Ok(None)` for an empty one. The error says what is wrong and what to
/// write instead.
pub fn read(kind: DrawingValue, text: &str) -> Result<Option<Understood>, String> {
    let text = text.trim();
    if text.is_empty() {
        return Ok(None);
    }
    let what = kind.what();
    let tokens = tokens(text);
    // A unit written once at the end applies to every value.
    let (tokens, common) = match tokens.split_last() {
        Some((last, rest)) if !rest.is_empty() && unit_of(last).is_some() => {
            (rest.to_vec(), unit_of(last))
        }
        _ => (tokens, None),
    };
    if tokens.len() > 1 && !kind.list() {
        return Err(format!(
            "“{text}”: a {what} is one value (a decimal comma is fine: “0,80”)"
        ));
    }
    let mut values = Vec::with_capacity(tokens.len());
    let mut units = Vec::with_capacity(tokens.len());
    for t in &tokens {
        let (number, unit) = split_unit(t);
        let v: f64 = number.parse().map_err(|_| {
            format!("“{t}” is not a number: write the {what} in metres, e.g. “4.85” or “4850 mm”")
        })?;
        if !(v.is_finite() && v > 0.0) {
            return Err(format!("“{t}”: a {what} is a positive number"));
        }
        values.push(v);
        units.push(unit.or(common));
    }
    let (lo, hi) = kind.range_m();
    let plausible = |m: f64| (lo..=hi).contains(&m);
    let given = units.iter().all(Option::is_some);
    let metres: Vec<f64> = if given {
        values
            .iter()
            .zip(&units)
            .map(|(v, u)| u.map_or(*v, |(a, b)| v * a / b))
            .collect()
    } else if units.iter().any(Option::is_some) {
        return Err(format!(
            "“{text}”: give every value its unit, or none (metres), or one at the end"
        ));
    } else if values.iter().all(|&v| plausible(v)) {
        values.clone()
    } else if values.iter().all(|&v| plausible(v / 1000.0)) {
        values.iter().map(|v| v / 1000.0).collect()
    } else {
        let bad = values.iter().find(|&&v| !plausible(v)).unwrap();
        return Err(format!(
            "{bad} is no {what} in metres ({lo}–{hi} m) nor in millimetres: write it with its unit, e.g. “{} m”",
            if kind == DrawingValue::Tolerance { 0.01 } else { (lo + hi) / 4.0 }
        ));
    };
    if let Some(bad) = metres.iter().find(|&&m| !plausible(m)) {
        return Err(format!(
            "a {what} of {bad:.3} m is not one a tank's drawing gives ({lo}–{hi} m)"
        ));
    }
    let list = metres
        .iter()
        .map(|m| format!("{m:.3}"))
        .collect::<Vec<_>>()
        .join(", ");
    let how = if given || values == metres {
        String::new()
    } else {
        " (read as millimetres)".to_string()
    };
    Ok(Some(Understood {
        values_m: metres,
        said: format!("{list} m{how}"),
    }))
}

/// The values of a text: split at semicolons and white space, and at commas unless a comma is a
/// decimal one (between digits, once in its word, with no decimal point in the text); a unit
/// written apart goes with the value before it, unless it ends a list written without units.
fn tokens(text: &str) -> Vec<String> {
    let mut out: Vec<String> = Vec::new();
    let words = words(text);
    let last = words.len().saturating_sub(1);
    for (k, w) in words.into_iter().enumerate() {
        let common = k == last && out.iter().all(|t| split_unit(t).1.is_none());
        match out.last_mut() {
            Some(before) if unit_of(&w).is_some() && !common => before.push_str(&w),
            _ => out.push(w),
        }
    }
    out
}

fn words(text: &str) -> Vec<String> {
    let decimal_commas = !text.contains('.');
    let mut out = Vec::new();
    for word in text.split(|c: char| c == ';' || c.is_whitespace()) {
        let commas = word.matches(',').count();
        let decimal = decimal_commas
            && commas == 1
            && word.split_once(',').is_some_and(|(a, b)| {
                ends_with_digit(a) && b.starts_with(|c: char| c.is_ascii_digit())
            });
        if decimal {
            out.push(word.replace(',', "."));
        } else {
            out.extend(word.split(',').map(str::to_string));
        }
    }
    out.retain(|t| !t.is_empty());
    out
}

fn ends_with_digit(s: &str) -> bool {
    s.ends_with(|c: char| c.is_ascii_digit())
}

/// A unit's metres as a fraction (see `UNITS`).
type Unit = (f64, f64);

fn unit_of(token: &str) -> Option<Unit> {
    let t = token.to_ascii_lowercase();
    UNITS
        .iter()
        .find(|(u, ..)| *u == t)
        .map(|&(_, a, b)| (a, b))
}

/// A token's number and its unit, if it has one ("4850mm", "4.85m").
fn split_unit(token: &str) -> (&str, Option<Unit>) {
    let at = token
        .find(|c: char| c.is_ascii_alphabetic())
        .unwrap_or(token.len());
    let (number, unit) = token.split_at(at);
    match unit_of(unit) {
        Some(m) => (number, Some(m)),
        None => (token, None),
    }
}

/// How the drawing's spacings and the members found disagree in number: the positions (as the
/// members are given, increasing) where the drawing has a member the scan did not find, and the
/// members found (their index) the drawing does not have.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct CountMismatch {
    pub not_found: Vec<f64>,
    pub not_drawn: Vec<usize>,
}

/// Lays the drawing's spacings along the members found (`positions`, increasing, in the list's
/// order) at the shift that matches most of them (within a third of the least spacing, at most
/// 0.5 m), every drawn member `within` the tank's ends where they are known, and says what is
/// left over: one way, or several the scan cannot tell apart (best first); none where every
/// member and every drawn one match.
pub fn count_mismatch(
    positions: &[f64],
    spacings: &[f64],
    within: Option<(f64, f64)>,
) -> Vec<CountMismatch> {
    if positions.is_empty() || spacings.is_empty() {
        return Vec::new();
    }
    let mut drawn = vec![0.0];
    for s in spacings {
        drawn.push(drawn.last().unwrap() + s);
    }
    let least = spacings.iter().copied().fold(f64::INFINITY, f64::min);
    let reach = (least / 3.0).min(0.5);
    // Each found member paired with its nearest drawn one at a shift; the best shift pairs most,
    // then the closest.
    let pairs = |shift: f64| {
        let mut used = vec![false; drawn.len()];
        let mut matched = vec![None; positions.len()];
        let mut residual = 0.0;
        for (i, &p) in positions.iter().enumerate() {
            let nearest = (0..drawn.len()).filter(|&j| !used[j]).min_by(|&a, &b| {
                (drawn[a] + shift - p)
                    .abs()
                    .total_cmp(&(drawn[b] + shift - p).abs())
            });
            if let Some(j) = nearest.filter(|&j| (drawn[j] + shift - p).abs() <= reach) {
                used[j] = true;
                matched[i] = Some(j);
                residual += (drawn[j] + shift - p).abs();
            }
        }
        (matched, used, residual)
    };
    // Within the tank's ends where known (a member stands between them); else any shift.
    let inside = |shift: f64| {
        within.is_none_or(|(lo, hi)| {
            drawn
                .iter()
                .all(|d| (lo - reach..=hi + reach).contains(&(d + shift)))
        })
    };
    let shifts: Vec<f64> = positions
        .iter()
        .flat_map(|&p| drawn.iter().map(move |&d| p - d))
        .collect();
    let candidates: Vec<f64> = match shifts.iter().any(|&s| inside(s)) {
        true => shifts.into_iter().filter(|&s| inside(s)).collect(),
        false => shifts,
    };
    let count = |m: &[Option<usize>]| m.iter().flatten().count();
    let outcomes: Vec<_> = candidates
        .iter()
        .map(|&shift| (shift, pairs(shift)))
        .collect();
    let most = outcomes.iter().map(|(_, o)| count(&o.0)).max().unwrap_or(0);
    let mean = |o: &(Vec<Option<usize>>, Vec<bool>, f64)| o.2 / count(&o.0).max(1) as f64;
    let closest = outcomes
        .iter()
        .filter(|(_, o)| count(&o.0) == most)
        .map(|(_, o)| mean(o))
        .fold(f64::INFINITY, f64::min);
    // Every way of laying the drawing as good as the best, within what a spacing is measured to:
    // the scan cannot tell them apart (a uniform spacing with one member missing at an end).
    let mut ways: Vec<(f64, CountMismatch)> = Vec::new();
    for (_, o) in outcomes
        .iter()
        .filter(|(_, o)| count(&o.0) == most && mean(o) <= closest + MEASURED_M)
    {
        let (matched, used, _) = o;
        let shift = matched
            .iter()
            .zip(positions)
            .find_map(|(m, p)| m.map(|j| p - drawn[j]))
            .unwrap_or(positions[0]);
        let way = CountMismatch {
            not_found: (0..drawn.len())
                .filter(|&j| !used[j])
                .map(|j| drawn[j] + shift)
                .collect(),
            not_drawn: (0..positions.len())
                .filter(|&i| matched[i].is_none())
                .collect(),
        };
        let same = |w: &CountMismatch| {
            w.not_drawn == way.not_drawn
                && w.not_found.len() == way.not_found.len()
                && w.not_found
                    .iter()
                    .zip(&way.not_found)
                    .all(|(a, b)| (a - b).abs() <= reach)
        };
        if !ways.iter().any(|(_, w)| same(w)) {
            ways.push((mean(o), way));
        }
    }
    if ways
        .iter()
        .any(|(_, w)| w.not_found.is_empty() && w.not_drawn.is_empty())
    {
        return Vec::new();
    }
    ways.sort_by(|a, b| a.0.total_cmp(&b.0));
    ways.into_iter().map(|(_, w)| w).collect()
}

/// How closely a scan's spacing is measured, m: ways of laying the drawing whose members sit on
/// average no farther apart than this are as good as each other.
const MEASURED_M: f64 = 0.03;

#[cfg(test)]
mod tests {
    use super::*;
    use DrawingValue::*;

    fn values(kind: DrawingValue, text: &str) -> Vec<f64> {
        read(kind, text).unwrap().unwrap().values_m
    }

    #[test]
    fn values_are_read_as_people_write_them() {
        assert_eq!(values(WebframeSpacing, "4.85"), [4.85]);
        assert_eq!(values(WebframeSpacing, "4,85"), [4.85]);
        assert_eq!(
            values(StringerSpacings, "5,53 5,53 3,20"),
            [5.53, 5.53, 3.2]
        );
        assert_eq!(
            values(StringerSpacings, "5,53; 5,53; 3,2"),
            [5.53, 5.53, 3.2]
        );
        assert_eq!(
            values(StringerSpacings, "5.53,5.53,3.20"),
            [5.53, 5.53, 3.2]
        );
        assert_eq!(
            values(StringerSpacings, "5.53, 5.53, 3.20"),
            [5.53, 5.53, 3.2]
        );
        assert_eq!(values(StringerSpacings, "5, 5, 3"), [5.0, 5.0, 3.0]);
        assert_eq!(
            values(StringerSpacings, "5530, 5530, 3200"),
            [5.53, 5.53, 3.2]
        );
        assert_eq!(
            values(StringerSpacings, "5530 5530 3200 mm"),
            [5.53, 5.53, 3.2]
        );
        assert_eq!(values(WebframeSpacing, "4850mm"), [4.85]);
        assert_eq!(values(WebframeSpacing, "4850 MM"), [4.85]);
        let ft = values(WebframeSpacing, "15.9 ft")[0];
        assert!((ft - 4.846).abs() < 1e-3, "{ft}");
        assert_eq!(values(StiffenerSpacing, "800"), [0.8]);
        assert_eq!(values(StiffenerSpacing, "0,8"), [0.8]);
        assert_eq!(values(Tolerance, "0.01"), [0.01]);
        assert_eq!(values(Tolerance, "5"), [0.005]);
        assert_eq!(values(Tolerance, "10 mm"), [0.01]);
        assert_eq!(read(WebframeSpacing, "  "), Ok(None));
        // What was understood is said, the millimetres too.
        let said = |k, t| read(k, t).unwrap().unwrap().said;
        assert_eq!(said(WebframeSpacing, "4,85"), "4.850 m");
        assert_eq!(
            said(StringerSpacings, "5530, 3200"),
            "5.530, 3.200 m (read as millimetres)"
        );
        assert_eq!(said(StringerSpacings, "5530, 3200 mm"), "5.530, 3.200 m");
    }

    #[test]
    fn values_that_cannot_be_meant_are_refused_saying_why() {
        let error = |k, t| read(k, t).unwrap_err();
        assert!(error(WebframeSpacing, "48.5 m").contains("not one a tank's drawing gives"));
        assert!(error(WebframeSpacing, "48.5").contains("nor in millimetres"));
        assert!(error(Tolerance, "5 m").contains("tolerance of 5.000 m"));
        assert!(error(Tolerance, "0.5").contains("tolerance"));
        assert!(error(WebframeSpacing, "4.85 x").contains("not a number"));
        assert!(error(WebframeSpacing, "abc").contains("not a number"));
        assert!(error(WebframeSpacing, "-4.85").contains("positive"));
        assert!(error(StiffenerSpacing, "0.8 0.7").contains("one value"));
        assert!(error(StringerSpacings, "5530 mm, 5.53").contains("every value its unit"));
        assert!(error(StringerSpacings, "5.53, 553").contains("553"));
    }

    #[test]
    fn a_drawn_member_not_found_or_found_and_not_drawn_is_named_by_its_place() {
        let one = |found: &[f64], spacings: &[f64], within| {
            let ways = count_mismatch(found, spacings, within);
            assert_eq!(ways.len(), 1, "{ways:?}");
            ways[0].clone()
        };
        // Webframes at 0, 4.85, 9.7, 14.55, 19.4 m; the third not found.
        assert_eq!(
            count_mismatch(&[0.0, 4.85, 9.7, 14.55, 19.4], &[4.85; 4], None),
            vec![]
        );
        let m = one(&[0.0, 4.85, 14.55, 19.4], &[4.85; 4], None);
        assert_eq!(m.not_drawn, Vec::<usize>::new());
        assert_eq!(m.not_found.len(), 1);
        assert!((m.not_found[0] - 9.7).abs() < 1e-9, "{m:?}");
        // The aft-most one not found: the tank's ends say it is not beyond the fore-most. Without
        // them either end may be, and both are said.
        let aft_missing = [4.85, 9.7, 14.55, 19.4];
        let m = one(&aft_missing, &[4.85; 4], Some((-2.0, 21.0)));
        assert!((m.not_found[0] - 0.0).abs() < 1e-9, "{m:?}");
        let ways = count_mismatch(&aft_missing, &[4.851, 4.849, 4.85, 4.85], None);
        let ends: Vec<f64> = ways.iter().map(|w| w.not_found[0]).collect();
        assert_eq!(ends.len(), 2, "{ways:?}");
        assert!(
            ends.iter().any(|e| e.abs() < 0.01) && ends.iter().any(|e| (e - 24.25).abs() < 0.01)
        );
        // One found that the drawing does not have (a bulkhead's stiffening read as a webframe).
        let m = one(&[0.0, 4.85, 7.0, 9.7], &[4.85, 4.85], None);
        assert_eq!((m.not_found.len(), m.not_drawn.as_slice()), (0, &[2][..]));
        // Per-spacing values: stringer decks 5.53, 5.53, 3.20 apart (top first, as -z), the
        // 3.20 m one's lower deck not found.
        let m = one(
            &[-18.0, -12.47, -6.94],
            &[5.53, 5.53, 3.2],
            Some((-20.0, 0.0)),
        );
        assert!((m.not_found[0] - -3.74).abs() < 1e-9, "{m:?}");
    }
}
