//! The spacing dimensions the view draws: the webframes' Δx under the deck, the stringer decks' Δz
//! up the aft end and, on request, each hull plate's stiffener spacings across its stiffeners.
//! Placed from the report (hull planes, members, the stiffeners' traced middles) and the plate
//! outlines; local coordinates.

use crate::scene::Lines;
use glam::{DVec3, Vec3};
use tankseg_core::geometry::Plane;
use tankseg_core::member::Member;
use tankseg_core::outline::Outline;
use tankseg_core::report::StiffenerInfo;
use tankseg_core::{stiffeners, Class, HullSurface, Report, TankFrame};

/// Half length of a webframe or stringer dimension's end ticks, m.
const TICK_M: f32 = 0.6;
/// Half length of a stiffener spacing's ticks, m: under half the closest stiffeners' spacing.
const STIFFENER_TICK_M: f32 = 0.15;
/// A plate's stiffener spacings are drawn this far off the plate into the tank, m: in front of
/// the webs (up to half a metre deep), so the points do not hide them.
const STIFFENER_OFF_PLATE_M: f32 = 0.7;
/// Dimensions seen end-on say nothing and pile their labels on one spot: they fade out between
/// these angles between the dimension and the view direction, degrees.
const END_ON_DEG: (f32, f32) = (20.0, 30.0);
/// A plate has up to a hundred stiffener spacings: their labels fade out with the distance from
/// the eye between these, m, so they are read near the plate and do not pile up from afar.
const STIFFENER_LABELS_WITHIN_M: (f32, f32) = (12.0, 20.0);

/// The kinds of spacing dimension.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum DimensionKind {
    /// Δx between consecutive webframes, drawn under the deck along the tank.
    Webframe,
    /// Δz between consecutive stringer decks, drawn up the tank near the aft end.
    Stringer,
    /// Between consecutive stiffeners found on a hull plate, drawn across them in front of the
    /// plate; shown on request.
    Stiffener,
}

impl DimensionKind {
    pub const ALL: [DimensionKind; 3] = [
        DimensionKind::Webframe,
        DimensionKind::Stringer,
        DimensionKind::Stiffener,
    ];

    pub fn key(self) -> &'static str {
        match self {
            DimensionKind::Webframe => "webframe",
            DimensionKind::Stringer => "stringer",
            DimensionKind::Stiffener => "stiffener",
        }
    }

    /// The symbol a spacing of this kind is written with, in the view and the tables.
    pub fn symbol(self) -> &'static str {
        match self {
            DimensionKind::Webframe => "Δx",
            DimensionKind::Stringer => "Δz",
            DimensionKind::Stiffener => "Δs",
        }
    }

    fn colour(self) -> [u8; 3] {
        match self {
            DimensionKind::Webframe => [255, 255, 255],
            DimensionKind::Stringer => [255, 240, 120],
            DimensionKind::Stiffener => [120, 230, 255],
        }
    }
}

/// One spacing's label: its text and where it sits (local coordinates).
#[derive(Clone, Debug)]
pub struct DimensionLabel {
    pub kind: DimensionKind,
    /// The spacing's index in the report's list (`webframe_spacings`, `stringer_spacings`; for a
    /// stiffener spacing, the index in `stiffeners` of the stiffener it runs from).
    pub index: usize,
    pub text: String,
    pub anchor: Vec3,
    /// Its set in [`Spacings`].
    set: usize,
}

/// Dimensions measured along one direction: a kind's, or one plate's stiffeners'.
#[derive(Clone, Debug)]
struct Dimensions {
    kind: DimensionKind,
    /// Unit direction the dimensions measure along (local coordinates).
    along: Vec3,
    lines: Vec<[Vec3; 2]>,
    /// The plate a stiffener set stands on.
    plate: Option<HullSurface>,
}

/// Every spacing dimension of a result, with its labels.
#[derive(Clone, Debug)]
pub struct Spacings {
    sets: Vec<Dimensions>,
    labels: Vec<DimensionLabel>,
}

/// How the view looks and what it is asked to show over the points.
#[derive(Clone, Copy, Debug)]
pub struct Showing {
    /// Where the camera looks along, and from (local).
    pub view_dir: Vec3,
    pub eye: Vec3,
    /// The plate outlines.
    pub outlines: bool,
    /// Each plate's stiffener spacings.
    pub stiffener_spacings: bool,
    /// Bit `slot` set: the class is hidden (its outlines go with it; a plate's stiffener spacings
    /// with the plate or the stiffeners).
    pub hidden_mask: u32,
}

impl Spacings {
    /// The spacing dimensions of `report` (the webframes' Δx and the stringer decks' Δz from the
    /// hull planes and the stringer decks' outlines; each plate's stiffener spacings from its
    /// plane, `hull_planes` local with normals inward).
    pub fn of_report(
        report: &Report,
        frame: &TankFrame,
        offset: DVec3,
        outlines: &[Outline],
        hull_planes: &[Option<Plane>; 7],
    ) -> Spacings {
        let mut spacings = Spacings {
            sets: Vec::new(),
            labels: Vec::new(),
        };
        spacings.webframes_and_decks(report, frame, offset, outlines);
        for plate in HullSurface::ALL {
            if let Some(plane) = hull_planes[plate.index()] {
                spacings.stiffeners(report, frame, offset, plate, &plane);
            }
        }
        spacings
    }

    pub fn labels(&self) -> &[DimensionLabel] {
        &self.labels
    }

    /// How much of the first set of `kind` shows when the camera looks along `view_dir` (local):
    /// 0 seen end-on, 1 from the side, 0 where there is none.
    pub fn opacity(&self, kind: DimensionKind, view_dir: Vec3) -> f32 {
        self.sets
            .iter()
            .find(|d| d.kind == kind)
            .map_or(0.0, |d| side_on(d.along, view_dir))
    }

    /// Whether a set shows: the stiffeners' when asked for and their plate and the stiffeners
    /// are; with a member shown `alone`, only its own (a webframe's Δx, a stringer deck's Δz, a
    /// plate's or its stiffener's plate's stiffener spacings).
    fn shown(&self, set: &Dimensions, showing: &Showing, alone: Option<Member>) -> bool {
        let hidden = |c: Class| (showing.hidden_mask >> c.slot()) & 1 == 1;
        let asked = match set.plate {
            Some(plate) => {
                showing.stiffener_spacings && !hidden(plate.class()) && !hidden(Class::Stiffener)
            }
            None => true,
        };
        let Some(alone) = alone else { return asked };
        let its = match (set.kind, alone.class) {
            (DimensionKind::Webframe, Class::Webframe) => true,
            (DimensionKind::Stringer, Class::StringerDeck) => true,
            (DimensionKind::Stiffener, Class::Stiffener) => set
                .plate
                .is_some_and(|p| stiffeners::plate_of_instance(alone.instance) == Some(p)),
            (DimensionKind::Stiffener, c) => set.plate.is_some_and(|p| p.class() == c),
            _ => false,
        };
        asked && its
    }

    /// How much a label shows (before whether it is in view): as its set, and a stiffener
    /// spacing's only near the eye.
    pub fn label_opacity(
        &self,
        label: &DimensionLabel,
        showing: &Showing,
        alone: Option<Member>,
    ) -> f32 {
        let set = &self.sets[label.set];
        if !self.shown(set, showing, alone) {
            return 0.0;
        }
        let near = match set.kind {
            DimensionKind::Stiffener => {
                let (full, none) = STIFFENER_LABELS_WITHIN_M;
                let d = (label.anchor - showing.eye).length();
                ((none - d) / (none - full)).clamp(0.0, 1.0)
            }
            _ => 1.0,
        };
        near * side_on(set.along, showing.view_dir)
    }

    /// The lines shown, each in its kind's colour faded as its set.
    pub fn draw(&self, showing: &Showing, alone: Option<Member>, out: &mut Lines) {
        for set in self.sets.iter().filter(|s| self.shown(s, showing, alone)) {
            let alpha = side_on(set.along, showing.view_dir);
            if alpha > 0.0 {
                for &line in &set.lines {
                    out.push(line, set.kind.colour(), alpha);
                }
            }
        }
    }

    fn webframes_and_decks(
        &mut self,
        report: &Report,
        frame: &TankFrame,
        offset: DVec3,
        outlines: &[Outline],
    ) {
        // Where a hull plane crosses a tank axis through the frame origin (tank frame), if it is
        // found and not nearly parallel to that axis.
        let crossing = |key: &str, axis: usize, fallback: f32| {
            report
                .hull
                .get(key)
                .and_then(|s| s.as_ref())
                .map(|s| frame.plane_to_tank(&Plane::from_input(s.plane, offset)))
                .filter(|p| p.normal[axis].abs() >= 0.3)
                .map_or(fallback, |p| -p.d / p.normal[axis])
        };
        let at = |x: f32, y: f32, z: f32| frame.to_local(Vec3::new(x, y, z));

        // Δx along the tank, just under the deck, over the tank's centre line.
        let z_deck = crossing(Class::Deck.key(), 2, 20.0);
        let y_mid = 0.5
            * (crossing(Class::OuterSideShell.key(), 1, 0.0)
                + crossing(Class::InnerSide.key(), 1, 0.0));
        let wf = &report.webframes;
        let z_dim = z_deck - 1.0;
        let xs: Vec<f32> = wf.iter().map(|w| w.x as f32).collect();
        let symbol = |kind: DimensionKind| {
            move |i: usize, s: f64| format!("{}{} {s:.3} m", kind.symbol(), i + 1)
        };
        self.chain(
            DimensionKind::Webframe,
            frame.x_axis,
            None,
            (&xs, &report.webframe_spacings),
            (|x, tick| at(x, y_mid, z_dim + tick), TICK_M),
            symbol(DimensionKind::Webframe),
        );

        // Δz up the tank, over the stringer decks (their outlines say where they run), near the
        // aft end.
        let decks = &report.stringer_decks;
        let deck_corners: Vec<f32> = outlines
            .iter()
            .filter(|o| o.member.class == Class::StringerDeck)
            .flat_map(|o| o.corners.map(|c| frame.to_tank(c).y))
            .collect();
        let y_dim = if deck_corners.is_empty() {
            y_mid
        } else {
            deck_corners.iter().sum::<f32>() / deck_corners.len() as f32
        };
        let x_aft = crossing(
            Class::AftBulkhead.key(),
            0,
            wf.first().map_or(0.0, |w| w.x as f32 - 3.0),
        );
        let x_dim = x_aft + 1.0;
        let zs: Vec<f32> = decks.iter().map(|d| d.z as f32).collect();
        self.chain(
            DimensionKind::Stringer,
            frame.z_axis,
            None,
            (&zs, &report.stringer_spacings),
            (|z, tick| at(x_dim, y_dim + tick, z), TICK_M),
            symbol(DimensionKind::Stringer),
        );
    }

    /// A plate's stiffener spacings: a chain across its stiffeners where their traced webs are on
    /// average along their run, `STIFFENER_OFF_PLATE_M` in front of the plate, each spacing's
    /// label naming the two ("L3–L4 0.800 m": to the millimetre, as the drawing is checked). Reports written before stiffeners had a place have
    /// none.
    fn stiffeners(
        &mut self,
        report: &Report,
        frame: &TankFrame,
        offset: DVec3,
        plate: HullSurface,
        plane: &Plane,
    ) {
        let first = report.stiffeners.iter().position(|s| s.plate == plate);
        let Some(first) = first else { return };
        let on: Vec<&StiffenerInfo> = report.stiffeners[first..]
            .iter()
            .take_while(|s| s.plate == plate)
            .collect();
        let placed: Option<Vec<(Vec3, Vec3)>> = on
            .iter()
            .map(|s| {
                let (c, d) = (s.centre?, s.direction?);
                let c = (DVec3::from_array(c) - offset).as_vec3();
                Some((c, DVec3::from_array(d).as_vec3()))
            })
            .collect();
        let Some(placed) = placed.filter(|p| p.len() >= 2) else {
            return;
        };
        let n = plane.normal;
        // The webs' run in the plate (their directions made one way first).
        let d0 = placed[0].1;
        let run: Vec3 = placed
            .iter()
            .map(|(_, d)| if d.dot(d0) < 0.0 { -*d } else { *d })
            .sum();
        let run = (run - n * run.dot(n)).normalize_or_zero();
        let mut across = n.cross(run).normalize_or_zero();
        if run == Vec3::ZERO || across == Vec3::ZERO || !placed.iter().all(|(c, _)| c.is_finite()) {
            return;
        }
        let (c_first, c_last) = (placed[0].0, placed[placed.len() - 1].0);
        if (c_last - c_first).dot(across) < 0.0 {
            across = -across;
        }
        // Each web's middle slid along its run to the plate's median, onto the plane, then off
        // it; `base` is where across-position 0 lies on that line.
        let mut runs: Vec<f32> = placed.iter().map(|(c, _)| c.dot(run)).collect();
        runs.sort_by(f32::total_cmp);
        let run_at = runs[runs.len() / 2];
        let line_point = |c: Vec3| {
            let q = c + run * (run_at - c.dot(run));
            q - n * plane.signed_distance(q) + n * STIFFENER_OFF_PLATE_M
        };
        let q0 = line_point(c_first);
        let base = q0 - across * q0.dot(across);
        let positions: Vec<f32> = placed
            .iter()
            .map(|(c, _)| line_point(*c).dot(across))
            .collect();
        let spacings: Vec<f64> = on
            .iter()
            .map(|s| s.spacing_to_next_m.unwrap_or(f64::NAN))
            .collect();
        let along_tank = frame.direction_to_tank(run);
        let name = |s: &StiffenerInfo| stiffeners::short_label(plate, along_tank, s.number);
        self.chain(
            DimensionKind::Stiffener,
            across,
            Some(plate),
            (&positions, &spacings),
            (|t, tick| base + across * t + run * tick, STIFFENER_TICK_M),
            |i, s| format!("{}–{} {s:.3} m", name(on[i]), name(on[i + 1])),
        );
        // Labels index the report's stiffeners.
        for l in self
            .labels
            .iter_mut()
            .filter(|l| l.set == self.sets.len() - 1)
        {
            l.index += first;
        }
    }

    /// A chain of dimensions along `along`: a tick across it at each position, and a line and a
    /// label (`text(i, spacing)`) between consecutive ones where the spacing is known.
    /// `at(position, across)` places a point (local coordinates).
    fn chain(
        &mut self,
        kind: DimensionKind,
        along: Vec3,
        plate: Option<HullSurface>,
        (positions, spacings): (&[f32], &[f64]),
        (at, tick_m): (impl Fn(f32, f32) -> Vec3, f32),
        text: impl Fn(usize, f64) -> String,
    ) {
        let set = self.sets.len();
        let mut lines = Vec::new();
        for (i, &p) in positions.iter().enumerate() {
            lines.push([at(p, -tick_m), at(p, tick_m)]);
            let spacing = spacings.get(i).filter(|s| s.is_finite());
            if let (Some(&next), Some(&s)) = (positions.get(i + 1), spacing) {
                lines.push([at(p, 0.0), at(next, 0.0)]);
                self.labels.push(DimensionLabel {
                    kind,
                    index: i,
                    text: text(i, s),
                    anchor: at(0.5 * (p + next), 0.0),
                    set,
                });
            }
        }
        self.sets.push(Dimensions {
            kind,
            along,
            lines,
            plate,
        });
    }
}

/// 0 for a direction seen end-on along `view_dir`, 1 from the side (`END_ON_DEG`).
fn side_on(along: Vec3, view_dir: Vec3) -> f32 {
    let angle = along
        .dot(view_dir.normalize_or_zero())
        .abs()
        .min(1.0)
        .acos()
        .to_degrees();
    ((angle - END_ON_DEG.0) / (END_ON_DEG.1 - END_ON_DEG.0)).clamp(0.0, 1.0)
}
