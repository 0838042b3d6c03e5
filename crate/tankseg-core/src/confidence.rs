//! How far each member found can be relied on, and what was considered but not confirmed. A
//! member's [`Confidence`] is a value in 0–1 with the doubts that lowered it, each with its figure:
//! too few points for its size compared with its peers, a plate mostly unscanned, a plane off
//! square to the tank, points scattered about it, a spacing out of step with the others'. Below
//! 0.5 the report, the CLI and the page say "do not rely on this without looking".
//!
//! Not in the paper. A wrong answer on a scan nobody has the truth of can only be told by how it
//! disagrees with the rest of the same scan: a ship's webframes are evenly spaced, its decks
//! equally dense, its plates square. The rules below compare each member with its peers (never
//! with figures from our own generator), so they hold for any density and tank size.

use crate::config::ConfidenceConfig;
use crate::geometry::{quantile, Plane};
use crate::stages::findings::Coverage;
use crate::tank::{Hull, HullSurface, StringerDeck, Surface, TankBox, TankCloud, Webframe};
use crate::Class;
use glam::Vec3;

/// A member's confidence: 1 with no doubt, each doubt lowering it by its factor.
#[derive(Clone, Debug, PartialEq)]
pub struct Confidence {
    pub value: f32,
    pub doubts: Vec<String>,
}

impl Default for Confidence {
    fn default() -> Confidence {
        Confidence {
            value: 1.0,
            doubts: Vec::new(),
        }
    }
}

impl Confidence {
    pub(crate) fn doubt(&mut self, factor: f32, why: String) {
        self.value *= factor;
        self.doubts.push(why);
    }

    /// Below this the member is not to be relied on without looking.
    pub const RELIABLE: f32 = 0.5;

    pub fn is_doubtful(&self) -> bool {
        self.value < Self::RELIABLE
    }
}

/// A member considered and not confirmed: a histogram peak that did not verify, or a member the
/// others' spacing expects where none was found.
#[derive(Clone, Debug, PartialEq)]
pub struct Unconfirmed {
    /// [`Class::Webframe`] or [`Class::StringerDeck`].
    pub kind: Class,
    /// Along the tank frame's x (webframes) or z (stringer decks), m.
    pub at_m: f32,
    pub why: String,
}

/// Confidence of everything found, and what was not confirmed.
#[derive(Clone, Debug, Default)]
pub struct Assessment {
    /// In [`HullSurface::ALL`] order, `None` for a surface not found.
    pub hull: [Option<Confidence>; 7],
    pub webframes: Vec<Confidence>,
    pub decks: Vec<Confidence>,
    pub unconfirmed: Vec<Unconfirmed>,
}

/// What the assessment reads.
pub struct Found<'a> {
    pub tank: &'a TankCloud,
    pub hull: &'a Hull,
    pub webframes: &'a [Webframe],
    pub decks: &'a [StringerDeck],
    pub coverage: &'a [Coverage],
}

pub fn assess(found: &Found, candidates: Vec<Unconfirmed>, cfg: &ConfidenceConfig) -> Assessment {
    let bounds = TankBox::new(found.tank, found.hull);
    let mut unconfirmed = candidates;
    let ends = bulkheads_x(found.hull);
    unconfirmed.extend(missing_webframes(found.webframes, ends));
    Assessment {
        hull: hull(found, &bounds, cfg),
        webframes: webframes(found, &bounds, cfg),
        decks: decks(found, cfg),
        unconfirmed,
    }
}

/// The hull surfaces: each one's points per square metre of the tank's face it lies on, against
/// the median of the plates; the share of its outline scanned; its squareness; its scatter.
fn hull(found: &Found, bounds: &TankBox, cfg: &ConfidenceConfig) -> [Option<Confidence>; 7] {
    let size = bounds.size();
    let area = |h: HullSurface| -> f32 {
        match h {
            HullSurface::Bottom | HullSurface::Deck => size.x * size.y,
            HullSurface::OuterSideShell | HullSurface::InnerSide => size.x * size.z,
            HullSurface::ForeBulkhead | HullSurface::AftBulkhead => size.y * size.z,
            // The slope's own width, from its points.
            HullSurface::Hopper => {
                let s = found.hull.get(h);
                size.x * s.map_or(0.0, |s| slope_width(found.tank, s))
            }
        }
        .max(1.0)
    };
    let surfaces: Vec<(HullSurface, &Surface)> = found.hull.found().collect();
    let density = |h: HullSurface, s: &Surface| s.inliers.len() as f32 / area(h);
    let mut densities: Vec<f32> = surfaces.iter().map(|&(h, s)| density(h, s)).collect();
    let typical_density = quantile(&mut densities, 0.5);
    let mut scatters: Vec<f32> = surfaces
        .iter()
        .map(|(_, s)| scatter_m(found.tank, s))
        .collect();
    let typical_scatter = quantile(&mut scatters, 0.5);
    let mut out: [Option<Confidence>; 7] = Default::default();
    for &(h, s) in &surfaces {
        let mut c = Confidence::default();
        points_doubt(
            &mut c,
            density(h, s) / typical_density,
            "the points the other hull plates have for their area",
            cfg,
        );
        if let Some(cov) = found.coverage.iter().find(|c| c.surface == h) {
            if cov.covered_fraction < cfg.min_covered_fraction {
                c.doubt(
                    (cov.covered_fraction / cfg.min_covered_fraction).max(0.3),
                    format!(
                        "only {:.0} % of its outline is scanned",
                        100.0 * cov.covered_fraction
                    ),
                );
            }
        }
        if let Some(square) = square_axis(h) {
            tilt_doubt(&mut c, &s.plane, square, cfg);
        }
        let scatter = scatter_m(found.tank, s);
        if scatter > cfg.max_scatter_ratio * typical_scatter && scatter > cfg.min_scatter_m {
            c.doubt(
                0.7,
                format!(
                    "its points scatter {:.0} mm about its plane, {:.1}× the other plates'",
                    scatter * 1000.0,
                    scatter / typical_scatter
                ),
            );
        }
        out[h.index()] = Some(c);
    }
    out
}

/// The webframes: points against the median webframe's, tilt, and each spacing against the
/// others' (a ship's webframes are evenly spaced: one out of step by more than the tolerance is
/// misplaced, or the drawing says why).
fn webframes(found: &Found, bounds: &TankBox, cfg: &ConfidenceConfig) -> Vec<Confidence> {
    let wf = found.webframes;
    let typical = median_points(wf.iter().map(|w| &w.surface));
    let (spacings, step) = spacings(wf);
    let mut out: Vec<Confidence> = wf
        .iter()
        .map(|w| {
            let mut c = peer_doubts(
                &w.surface,
                typical,
                "the median webframe's points",
                Vec3::X,
                cfg,
            );
            let span = section_span(found.tank, &w.surface, bounds);
            if span < cfg.min_section_span {
                c.doubt(
                    0.7,
                    format!(
                        "its points span only {:.0} % of the tank's section",
                        100.0 * span
                    ),
                );
            }
            c
        })
        .collect();
    if spacings.len() >= 2 {
        for (i, &s) in spacings.iter().enumerate() {
            let off = s - step;
            // A gap of two or more spacings is a member missing, said as unconfirmed instead.
            if off.abs() <= cfg.spacing_tolerance_m || gap_of(s, step).is_some() {
                continue;
            }
            for (k, other) in [(i, i + 2), (i + 1, i + 1)] {
                out[k].doubt(
                    0.6,
                    format!(
                        "its spacing to webframe {other} ({s:.3} m) is {:+.3} m off the tank's \
                         other spacings ({step:.3} m)",
                        off
                    ),
                );
            }
        }
    }
    out
}

/// Webframes the others' even spacing expects and that were not found: between two found ones
/// that stand two or more spacings apart, and in an end bay (to the bulkhead at `ends`, aft and
/// fore x) longer than one and a half.
fn missing_webframes(wf: &[Webframe], ends: (Option<f32>, Option<f32>)) -> Vec<Unconfirmed> {
    let xs: Vec<f32> = wf.iter().map(|w| w.x).collect();
    let (_, step) = spacings(wf);
    expected(&xs, ends)
        .into_iter()
        .map(|at_m| {
            let i = xs.partition_point(|&x| x < at_m);
            let why = match (i, xs.len()) {
                (0, _) => format!(
                    "the aft end bay is {:.2} m long, {:.1} spacings, and none was found in it",
                    xs[0] - ends.0.unwrap_or(xs[0]),
                    (xs[0] - ends.0.unwrap_or(xs[0])) / step
                ),
                (i, n) if i == n => format!(
                    "the fore end bay is {:.2} m long, {:.1} spacings, and none was found in it",
                    ends.1.unwrap_or(xs[n - 1]) - xs[n - 1],
                    (ends.1.unwrap_or(xs[n - 1]) - xs[n - 1]) / step
                ),
                (i, _) => format!(
                    "webframes {i} and {} stand {:.2} m apart, and none was found between them",
                    i + 1,
                    xs[i] - xs[i - 1]
                ),
            };
            Unconfirmed {
                kind: Class::Webframe,
                at_m,
                why: format!("{EXPECTED} ({step:.2} m): {why}"),
            }
        })
        .collect()
}

/// How an unconfirmed webframe the others' spacing expects begins its `why`.
pub const EXPECTED: &str = "expected from the other webframes' spacing";

/// The aft and fore bulkheads' x at the tank frame's axis, where found.
pub fn bulkheads_x(hull: &Hull) -> (Option<f32>, Option<f32>) {
    let x = |h: HullSurface| {
        let p = hull.get(h)?.plane;
        Some(-p.d / p.normal.x).filter(|x| x.is_finite())
    };
    (x(HullSurface::AftBulkhead), x(HullSurface::ForeBulkhead))
}

/// Where the even spacing of webframes at `xs` (in any order) expects others: in each gap of two
/// or more whole spacings (within 5 %), and at whole spacings into an end bay (to the bulkheads
/// at `ends`, aft and fore x) longer than one and a half spacings, to half a spacing from its
/// bulkhead.
pub fn expected(xs: &[f32], (aft, fore): (Option<f32>, Option<f32>)) -> Vec<f32> {
    let mut xs = xs.to_vec();
    xs.sort_by(f32::total_cmp);
    let spacings: Vec<f32> = xs.windows(2).map(|w| w[1] - w[0]).collect();
    if spacings.len() < 2 {
        return Vec::new();
    }
    let step = quantile(&mut spacings.clone(), 0.5);
    let mut out = Vec::new();
    if let Some(aft) = aft.filter(|&a| xs[0] - a > 1.5 * step) {
        let mut x = xs[0] - step;
        while x > aft + 0.5 * step {
            out.push(x);
            x -= step;
        }
    }
    for (i, &s) in spacings.iter().enumerate() {
        let Some(n) = gap_of(s, step) else { continue };
        out.extend((1..n).map(|k| xs[i] + s * k as f32 / n as f32));
    }
    let last = xs[xs.len() - 1];
    if let Some(fore) = fore.filter(|&f| f - last > 1.5 * step) {
        let mut x = last + step;
        while x < fore - 0.5 * step {
            out.push(x);
            x += step;
        }
    }
    out.sort_by(f32::total_cmp);
    out
}

/// How many spacings of `step` a gap `s` is, when it is two or more whole ones (within 5 %).
fn gap_of(s: f32, step: f32) -> Option<usize> {
    let n = (s / step).round();
    (n >= 2.0 && (s - n * step).abs() <= 0.05 * step).then_some(n as usize)
}

/// The stringer decks: points against the median deck's (a sparsely seen deck is placed from few
/// points, and its height is the first to go wrong), and tilt from level.
fn decks(found: &Found, cfg: &ConfidenceConfig) -> Vec<Confidence> {
    let typical = median_points(found.decks.iter().map(|d| &d.surface));
    found
        .decks
        .iter()
        .map(|d| {
            peer_doubts(
                &d.surface,
                typical,
                "the median stringer deck's points",
                Vec3::Z,
                cfg,
            )
        })
        .collect()
}

/// The webframes' spacings, and their median (NaN without any).
fn spacings(wf: &[Webframe]) -> (Vec<f32>, f32) {
    let spacings: Vec<f32> = wf.windows(2).map(|p| p[1].x - p[0].x).collect();
    let step = quantile(&mut spacings.clone(), 0.5);
    (spacings, step)
}

/// The median member's points.
fn median_points<'a>(members: impl Iterator<Item = &'a Surface>) -> f32 {
    let mut counts: Vec<f32> = members.map(|s| s.inliers.len() as f32).collect();
    quantile(&mut counts, 0.5)
}

/// What a webframe or a deck is doubted for against its peers: its points against the median
/// member's (`typical`; `of_what` says whose), and its squareness to `square`.
fn peer_doubts(
    s: &Surface,
    typical: f32,
    of_what: &str,
    square: Vec3,
    cfg: &ConfidenceConfig,
) -> Confidence {
    let mut c = Confidence::default();
    points_doubt(&mut c, s.inliers.len() as f32 / typical, of_what, cfg);
    tilt_doubt(&mut c, &s.plane, square, cfg);
    c
}

/// A doubt for a member holding `ratio` of what its peers hold (`of_what` says what).
fn points_doubt(c: &mut Confidence, ratio: f32, of_what: &str, cfg: &ConfidenceConfig) {
    if !ratio.is_finite() {
        return;
    }
    if ratio < cfg.few_points_share {
        c.doubt(
            0.3,
            format!(
                "fewer than {:.0} % of {of_what} ({:.1} %)",
                100.0 * cfg.few_points_share,
                100.0 * ratio
            ),
        );
    } else if ratio < cfg.sparse_points_share {
        c.doubt(0.7, format!("{:.0} % of {of_what}", 100.0 * ratio));
    }
}

fn tilt_doubt(c: &mut Confidence, plane: &Plane, square: Vec3, cfg: &ConfidenceConfig) {
    let tilt_deg = plane.normal.dot(square).abs().min(1.0).acos().to_degrees();
    if tilt_deg > cfg.max_tilt_deg {
        c.doubt(
            0.6,
            format!("it stands {tilt_deg:.1}° off square to the tank"),
        );
    }
}

/// The tank axis a cardinal hull plate faces along (the hopper slopes: none).
fn square_axis(h: HullSurface) -> Option<Vec3> {
    match h {
        HullSurface::Bottom | HullSurface::Deck => Some(Vec3::Z),
        HullSurface::OuterSideShell | HullSurface::InnerSide => Some(Vec3::Y),
        HullSurface::ForeBulkhead | HullSurface::AftBulkhead => Some(Vec3::X),
        HullSurface::Hopper => None,
    }
}

/// Points of a surface, an even sample of at most this many, for its statistics.
const SAMPLE: usize = 20_000;

fn sample<'a>(tank: &'a TankCloud, s: &'a Surface) -> impl Iterator<Item = Vec3> + 'a {
    let step = (s.inliers.len() / SAMPLE).max(1);
    s.inliers
        .iter()
        .step_by(step)
        .map(|&i| tank.points[i as usize])
}

/// The robust spread of a surface's points about its plane (1.4826 × the median absolute
/// distance), m.
fn scatter_m(tank: &TankCloud, s: &Surface) -> f32 {
    let mut d: Vec<f32> = sample(tank, s)
        .map(|p| s.plane.signed_distance(p).abs())
        .collect();
    1.4826 * quantile(&mut d, 0.5)
}

/// The hopper's extent across its slope (central 90 % of its points), m.
fn slope_width(tank: &TankCloud, s: &Surface) -> f32 {
    let across = s.plane.normal.cross(Vec3::X).normalize_or_zero();
    let mut v: Vec<f32> = sample(tank, s).map(|p| p.dot(across)).collect();
    quantile(&mut v.clone(), 0.95) - quantile(&mut v, 0.05)
}

/// The share of the tank's section (width × height) a webframe's points span (1–99 %).
fn section_span(tank: &TankCloud, s: &Surface, bounds: &TankBox) -> f32 {
    let span = |axis: usize| {
        let mut v: Vec<f32> = sample(tank, s).map(|p| p[axis]).collect();
        quantile(&mut v.clone(), 0.99) - quantile(&mut v, 0.01)
    };
    let size = bounds.size();
    (span(1) / size.y).min(span(2) / size.z).clamp(0.0, 1.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_gap_of_whole_spacings_is_a_missing_member() {
        assert_eq!(gap_of(9.7, 4.85), Some(2));
        assert_eq!(gap_of(14.6, 4.85), Some(3));
        assert_eq!(gap_of(4.9, 4.85), None);
        assert_eq!(gap_of(7.2, 4.85), None);
    }

    fn webframe(x: f32, inliers: usize) -> Webframe {
        Webframe {
            x,
            surface: Surface {
                plane: Plane::from_point_normal(Vec3::new(x, 0.0, 0.0), Vec3::X),
                inliers: (0..inliers as u32).collect(),
            },
        }
    }

    #[test]
    fn a_spacing_out_of_step_doubts_both_its_webframes_and_a_gap_is_unconfirmed() {
        let wf: Vec<Webframe> = [0.0, 4.85, 9.70, 14.58, 19.40, 29.10]
            .iter()
            .map(|&x| webframe(x, 1000))
            .collect();
        let missing = missing_webframes(&wf, (Some(-2.0), Some(32.0)));
        assert_eq!(missing.len(), 1);
        // An end bay of 9 m, nearly two spacings, lacks one webframe; one of 5 m, none.
        let at_ends = missing_webframes(&wf, (Some(-9.0), Some(34.0)));
        assert_eq!(at_ends.len(), 2, "{at_ends:?}");
        assert!((at_ends[0].at_m + 4.85).abs() < 1e-3, "{at_ends:?}");
        assert!(at_ends[0].why.contains("the aft end bay is 9.00 m long"));
        assert!((missing[0].at_m - 24.25).abs() < 1e-3, "{missing:?}");
        assert!(missing[0]
            .why
            .contains("webframes 5 and 6 stand 9.70 m apart"));
        // Webframe 4 is 0.03 m fore of where the others' spacing puts it.
        // Every webframe spans the whole section.
        let tank = TankCloud {
            points: (0..1000)
                .map(|i| {
                    Vec3::new(
                        0.0,
                        (i % 32) as f32 * 0.64 - 9.9,
                        (i / 32) as f32 * 0.64 - 9.9,
                    )
                })
                .collect(),
            normals: vec![Vec3::X; 1000],
        };
        let found = Found {
            tank: &tank,
            hull: &Hull::default(),
            webframes: &wf,
            decks: &[],
            coverage: &[],
        };
        let bounds = TankBox {
            min: Vec3::splat(-10.0),
            max: Vec3::splat(10.0),
        };
        let c = webframes(&found, &bounds, &ConfidenceConfig::default());
        let doubted: Vec<usize> = (0..c.len()).filter(|&k| !c[k].doubts.is_empty()).collect();
        assert_eq!(doubted, vec![2, 3, 4], "{c:?}");
        assert!(
            c[3].doubts[0].contains("its spacing to webframe 3 (4.880 m) is +0.030 m off"),
            "{c:?}"
        );
        assert!(c[3].is_doubtful() && !c[0].is_doubtful());
    }
}
