//! The whole method, stage after stage, from a cloud to a [`Segmentation`].

use crate::confidence::{self, Assessment};
use crate::config::Config;
use crate::datum::{round_mm, Datum};
use crate::error::Result;
use crate::progress::{Progress, Stage};
use crate::report::{
    CoverageInfo, DeformationInfo, FrameInfo, HoleInfo, InputInfo, MemberWarningInfo, PlaneInfo,
    Report, ScanQualityInfo, StiffenerInfo, StringerInfo, TankPosition, UnconfirmedInfo,
    WebframeInfo,
};
use crate::stages::findings::{self, Findings};
use crate::stages::labels::{self, Labeller, Labels};
use crate::stages::preprocess::Preprocessed;
use crate::stages::units::{self, Choice};
use crate::stages::{frame, hopper, hull, preprocess, sample, stringers, up, webframes, Context};
use crate::stiffeners::{self, Stiffener};
use crate::tank::{
    Axis, Cloud, Hull, HullSurface, Side, StringerDeck, Surface, TankCloud, TankFrame, Units,
    Webframe,
};
use crate::Class;
use std::borrow::Cow;
use std::collections::BTreeMap;
use std::time::Duration;

/// Everything the pipeline found, in the tank frame, plus per-point labels for the input.
pub struct Segmentation {
    pub side: Side,
    pub offset: glam::DVec3,
    pub frame: TankFrame,
    /// How far the scan was tilted from level, and levelled, degrees (0: it was level).
    pub levelled_deg: f32,
    /// The input axis taken as up ([`stages::up`]).
    pub up: Axis,
    /// The unit the input was in ([`stages::units`]); `offset` and every position are in metres.
    pub units: Units,
    pub hull: Hull,
    pub webframes: Vec<Webframe>,
    pub stringer_decks: Vec<StringerDeck>,
    /// Every hull plate's stiffeners, plate by plate, by number ([`crate::stiffeners`]).
    pub stiffeners: Vec<Stiffener>,
    pub labels: Labels,
    pub findings: Findings,
    /// How far each member found can be relied on, and what was not confirmed.
    pub assessment: Assessment,
    pub points_read: usize,
    pub points_used: usize,
    /// The sample's size, when the cloud was above `sampling.max_points` and a sample of it was
    /// segmented; `None` when every point was.
    pub points_segmented: Option<usize>,
    pub warnings: Vec<String>,
    /// (index in `warnings`, member id): the members a warning is about.
    pub warnings_about: Vec<(usize, String)>,
    /// Time per stage, in order.
    pub timings: Vec<(Stage, Duration)>,
}

/// A scan as a front end hands it over: the name the report gives it, its cloud, and how long
/// reading (or generating) it took, if that is to be reported.
pub struct Scan<'a> {
    pub name: &'a str,
    pub cloud: &'a Cloud,
    pub read_time: Option<Duration>,
}

/// What a run gives a front end: everything found, and the contract's report of it.
pub struct Outcome {
    pub segmentation: Segmentation,
    pub report: Report,
}

/// The frame every front end shares: segment the scan, then report it under its name with the
/// time of every stage, reading included. A front end that writes files afterwards adds that time
/// with [`Report::set_time`].
pub fn run(
    scan: &Scan,
    side: Side,
    cfg: &Config,
    progress: &dyn Progress,
    clock: Clock,
) -> Result<Outcome> {
    let segmentation = segment(scan.cloud, side, cfg, progress, clock)?;
    let read: Vec<(Stage, Duration)> = scan
        .read_time
        .map(|t| (Stage::Read, t))
        .into_iter()
        .collect();
    let report = segmentation.report(scan.name, &read);
    Ok(Outcome {
        segmentation,
        report,
    })
}

/// A monotonic clock that also works in the browser: the front end passes one in (`Instant`
/// natively, `Date.now()` in the worker); one that always says zero leaves the stages untimed.
pub type Clock<'a> = &'a dyn Fn() -> Duration;

/// Runs all stages, in order, each on what the ones before it produced. `progress` may cancel
/// between and within stages. A cloud of more than `sampling.max_points` points is segmented on
/// an even sample of that many, and every point labelled afterwards ([`sample`]).
pub fn segment(
    cloud: &Cloud,
    side: Side,
    cfg: &Config,
    progress: &dyn Progress,
    clock: Clock,
) -> Result<Segmentation> {
    cfg.validate()?;
    let mut run = Stages {
        ctx: Context::new(cfg, side, progress),
        clock,
        last: clock(),
        timings: Vec::new(),
        reading_said: Vec::new(),
    };
    for note in &cloud.notes {
        run.ctx.warn(note.clone());
    }
    let mut choice = units::by_size(cloud, cfg)?;
    if let Some(said) = units::said_by_size(&choice) {
        run.ctx.warn(said);
    }
    let max_points = cfg.sampling.max_points;
    let sample = (cloud.points.len() > max_points)
        .then(|| run.stage(Stage::Sample, |_| Ok(sample::take(cloud, max_points))))
        .transpose()?;
    let segmented = sample.as_ref().map_or(cloud, |s| &s.cloud);
    // In metres: a copy of the (segmented) points where the scan is in another unit. Where its
    // members show another unit than its size first suggested, the stages start again in that.
    let restart = run.mark();
    let (mut s, scale) = loop {
        let scale = choice.assumed.metres();
        let in_metres = match scale {
            1.0 => Cow::Borrowed(segmented),
            _ => Cow::Owned(segmented.scaled_positions(scale)),
        };
        let segmented = run
            .segment(&in_metres, &choice)
            .map_err(|e| e.with_doubts(&run.reading_said))?;
        match segmented {
            Segmenting::Done(s) => break (s, scale),
            Segmenting::InOtherUnits(units, said) => {
                run.rewind(restart);
                if let Some(said) = said {
                    run.ctx.warn(said.clone());
                    run.reading_said.push(said);
                }
                choice = Choice::only(units);
            }
        }
    };
    let (labels, findings, points_used, points_segmented) = match &sample {
        None => {
            let (labels, findings) = (
                std::mem::take(&mut s.labels),
                std::mem::take(&mut s.findings),
            );
            let used = s.pre.used.len();
            (labels, findings, used, None)
        }
        Some(sample) => {
            let all = run.stage(Stage::LabelAll, |ctx| {
                let fitted = sample::Fitted {
                    scale: scale as f32,
                    frame: &s.frame,
                    tank: &s.tank,
                    pre: &s.pre,
                    labeller: &s.labeller,
                    labels: &s.labels,
                    deviation: &s.findings.deviation,
                    found: labels::Found {
                        hull: &s.hull,
                        webframes: &s.webframes,
                        decks: &s.decks,
                    },
                };
                sample::label_all(ctx, cloud, sample, &fitted)
            })?;
            let findings = Findings {
                deviation: all.deviation,
                ..std::mem::take(&mut s.findings)
            };
            (all.labels, findings, all.used, Some(sample.of.len()))
        }
    };
    let (warnings, warnings_about) = run.ctx.into_warnings_about();
    Ok(Segmentation {
        side,
        offset: cloud.offset * scale,
        frame: s.frame,
        levelled_deg: s.levelled_deg,
        up: s.up,
        units: choice.assumed,
        hull: s.hull,
        webframes: s.webframes,
        stringer_decks: s.decks,
        stiffeners: std::mem::take(&mut s.labeller.stiffeners),
        labels,
        findings,
        assessment: s.assessment,
        points_read: cloud.points.len(),
        points_used,
        points_segmented,
        warnings,
        warnings_about,
        timings: run.timings,
    })
}

/// Where the stages got to: done, or the scan found to be in another unit than it was taken in.
enum Segmenting {
    Done(Box<Segmented>),
    /// With what the trials said of it.
    InOtherUnits(Units, Option<String>),
}

/// What the stages found in the cloud they segmented, and what they found it from.
struct Segmented {
    pre: Preprocessed,
    frame: TankFrame,
    levelled_deg: f32,
    up: Axis,
    tank: TankCloud,
    hull: Hull,
    webframes: Vec<Webframe>,
    decks: Vec<StringerDeck>,
    labeller: Labeller,
    labels: Labels,
    findings: Findings,
    assessment: Assessment,
}

impl Segmentation {
    /// A tank-frame point in input coordinates.
    pub(crate) fn to_input(&self, p: glam::Vec3) -> [f64; 3] {
        (self.offset + self.frame.to_local(p).as_dvec3()).to_array()
    }

    /// A tank-frame direction in input coordinates (unit).
    fn direction_to_input(&self, v: glam::Vec3) -> [f64; 3] {
        let d = self.frame.direction_to_local(v).normalize_or_zero();
        d.as_dvec3().to_array()
    }

    fn deformations_report(&self, datum: &Datum) -> Vec<DeformationInfo> {
        self.findings
            .deformations
            .iter()
            .map(|d| DeformationInfo {
                member: d.member.id(),
                surface: d.member.class,
                instance: (d.member.instance > 0).then_some(d.member.instance),
                centre: self.to_input(d.centre),
                depth_m: d.depth_m as f64,
                area_m2: d.area_m2 as f64,
                extent_m: d.extent_m.map(|e| e as f64),
                tank_position: TankPosition::of(d.centre),
                from_datum: datum.at(d.centre),
                location: d.location.clone(),
                limit_m: crate::report::as_written(d.limit_m),
                exceeds_limit: d.exceeds_limit,
                verifiable: d.verifiable,
                threshold_m: d.threshold_m as f64,
                level_of_detection_m: d.level_of_detection_m as f64,
                depth_uncertainty_m: d.depth_uncertainty_m as f64,
                cut_off: d.cut_off,
            })
            .collect()
    }

    fn stiffeners_report(&self) -> Vec<StiffenerInfo> {
        let spacings = stiffeners::spacings_to_next(&self.stiffeners);
        self.stiffeners
            .iter()
            .zip(spacings)
            .map(|(s, to_next)| StiffenerInfo {
                id: s.id(),
                plate: s.plate,
                number: s.number,
                instance: s.instance(),
                position_m: round_mm(s.position_m),
                measured_from: s.from,
                spacing_to_next_m: to_next.map(round_mm),
                points: s.points as usize,
                confidence: (&s.confidence).into(),
                centre: Some(self.to_input(s.at)),
                direction: Some(self.direction_to_input(s.along)),
            })
            .collect()
    }

    fn coverage_report(&self, datum: &Datum) -> BTreeMap<HullSurface, CoverageInfo> {
        self.findings
            .coverage
            .iter()
            .map(|c| {
                let holes = c
                    .holes
                    .iter()
                    .map(|h| HoleInfo {
                        centre: self.to_input(h.centre),
                        area_m2: h.area_m2 as f64,
                        tank_position: TankPosition::of(h.centre),
                        from_datum: datum.at(h.centre),
                        location: h.location.clone(),
                        member: c.surface.key().to_string(),
                    })
                    .collect();
                let info = CoverageInfo {
                    covered_fraction: c.covered_fraction as f64,
                    holes,
                };
                (c.surface, info)
            })
            .collect()
    }

    fn scan_quality_report(&self, datum: &Datum) -> Vec<ScanQualityInfo> {
        self.findings
            .double_surfaces
            .iter()
            .map(|d| ScanQualityInfo {
                kind: "double_surface".to_string(),
                member: d.member.id(),
                surface: d.member.class,
                instance: (d.member.instance > 0).then_some(d.member.instance),
                centre: self.to_input(d.centre),
                separation_m: d.separation_m as f64,
                area_m2: d.area_m2 as f64,
                tank_position: TankPosition::of(d.centre),
                from_datum: datum.at(d.centre),
                location: d.location.clone(),
            })
            .collect()
    }
}

/// The stages' shared context, and the clock that times them.
struct Stages<'a> {
    ctx: Context<'a>,
    clock: Clock<'a>,
    last: Duration,
    timings: Vec<(Stage, Duration)>,
    /// What the trials said of the way up and the unit: also said with a refusal, whose cause
    /// they may be.
    reading_said: Vec<String>,
}

impl<'a> Stages<'a> {
    /// The paper's stages, then the labels and the findings, on `cloud` (in metres taken as
    /// `units.assumed`).
    fn segment(&mut self, cloud: &Cloud, units: &Choice) -> Result<Segmenting> {
        let mut pre = self.stage(Stage::Preprocess, |ctx| preprocess::run(ctx, cloud))?;
        // Which way up and which unit are the frame stage's first question (timed with it).
        self.ctx.progress(Stage::Frame, 0.0)?;
        let reading = up::run(&self.ctx, &pre.points, &pre.normals, units);
        if reading.units != units.assumed {
            return Ok(Segmenting::InOtherUnits(reading.units, reading.units_said));
        }
        for said in [reading.units_said, reading.up_said].into_iter().flatten() {
            self.ctx.warn(said.clone());
            self.reading_said.push(said);
        }
        let up = reading.up;
        let (frame, levelled_deg, tank) = self.stage(Stage::Frame, |ctx| {
            let (frame, levelled_deg) = frame::run(ctx, &pre.points, &pre.normals, up.turn_up())?;
            Ok((
                frame,
                levelled_deg,
                TankCloud::turned(
                    &frame,
                    std::mem::take(&mut pre.points),
                    std::mem::take(&mut pre.normals),
                ),
            ))
        })?;
        let mut hull = self.stage(Stage::Hull, |ctx| hull::run(ctx, &tank))?;
        if let Some(h) = self.stage(Stage::Hopper, |ctx| Ok(hopper::run(ctx, &tank, &hull)))? {
            hull.set(HullSurface::Hopper, h);
        }
        let wf = self.stage(Stage::Webframes, |ctx| webframes::run(ctx, &tank, &hull))?;
        let decks = self.stage(Stage::Stringers, |ctx| {
            stringers::run(ctx, &tank, &hull, &wf)
        })?;
        hull::not_a_room(&hull, wf.webframes.len(), decks.len())?;
        let found = labels::Found {
            hull: &hull,
            webframes: &wf.webframes,
            decks: &decks,
        };
        let (labeller, labels, in_tank_order) = self.stage(Stage::Labels, |ctx| {
            let labeller = Labeller::new(ctx, &tank, found);
            let (labels, in_tank_order) =
                labels::run(ctx, &tank, &pre, cloud.points.len(), &labeller)?;
            Ok((labeller, labels, in_tank_order))
        })?;
        let findings = self.stage(Stage::Findings, |ctx| {
            let n_input = labels.label.len();
            findings::run(
                ctx,
                &tank,
                &pre,
                (n_input, &in_tank_order),
                &labeller,
                found,
            )
        })?;
        drop(in_tank_order);
        let candidates = self.ctx.take_unconfirmed();
        let assessment = confidence::assess(
            &confidence::Found {
                tank: &tank,
                hull: &hull,
                webframes: &wf.webframes,
                decks: &decks,
                coverage: &findings.coverage,
            },
            candidates,
            &self.ctx.cfg.confidence,
        );
        Ok(Segmenting::Done(Box::new(Segmented {
            pre,
            frame,
            levelled_deg,
            up,
            tank,
            hull,
            webframes: wf.webframes,
            decks,
            labeller,
            labels,
            findings,
            assessment,
        })))
    }

    /// Where the stages stand (warnings, doubts, timings), to go back to.
    fn mark(&self) -> (usize, usize, Duration) {
        (self.ctx.mark(), self.timings.len(), self.last)
    }

    /// Back to `mark`, forgetting what the stages said since; the time they took is counted in
    /// the next stage's.
    fn rewind(&mut self, mark: (usize, usize, Duration)) {
        self.ctx.rewind(mark.0);
        self.reading_said.clear();
        self.timings.truncate(mark.1);
        self.last = mark.2;
    }

    /// Runs one stage: announces it, runs it, times it.
    fn stage<T>(
        &mut self,
        stage: Stage,
        run: impl FnOnce(&mut Context<'a>) -> Result<T>,
    ) -> Result<T> {
        self.ctx.progress(stage, 0.0)?;
        let out = run(&mut self.ctx)?;
        let t = (self.clock)();
        self.timings.push((stage, t.saturating_sub(self.last)));
        self.last = t;
        Ok(out)
    }
}

impl Segmentation {
    pub fn webframe_spacings(&self) -> Vec<f64> {
        self.webframes
            .windows(2)
            .map(|w| w[1].x as f64 - w[0].x as f64)
            .collect()
    }

    pub fn stringer_spacings(&self) -> Vec<f64> {
        self.stringer_decks
            .windows(2)
            .map(|w| w[0].z as f64 - w[1].z as f64)
            .collect()
    }

    /// The contract's report; `extra_timings` (e.g. reading and writing, timed by the front end) are
    /// added to the pipeline's own.
    pub fn report(&self, name: &str, extra_timings: &[(Stage, Duration)]) -> Report {
        let f = &self.frame;
        let plane = |s: &Surface| f.plane_to_input(&s.plane, self.offset);
        let v = |a: glam::Vec3| [a.x as f64, a.y as f64, a.z as f64];
        let origin = self.offset + f.origin.as_dvec3();
        let a = &self.assessment;
        let hull = HullSurface::ALL
            .iter()
            .map(|&h| {
                let info = self.hull.get(h).map(|s| PlaneInfo {
                    plane: plane(s),
                    inliers: s.inliers.len(),
                    confidence: a.hull[h.index()]
                        .as_ref()
                        .map(Into::into)
                        .unwrap_or_default(),
                });
                (h, info)
            })
            .collect();
        let datum = Datum::of(&self.hull, self.side);
        let from_aft = |x: f32| datum.aft_x().map(|a| round_mm(x - a));
        let from_bottom = |z: f32| datum.bottom_z().map(|b| round_mm(z - b));
        let mut warnings = self.warnings.clone();
        let findings = &self.findings;
        let placed = !findings.deformations.is_empty()
            || !findings.double_surfaces.is_empty()
            || findings.coverage.iter().any(|c| !c.holes.is_empty());
        let mut about = self.warnings_about.clone();
        for (plate, said) in datum.missing(
            !self.webframes.is_empty() || placed,
            placed,
            !self.stringer_decks.is_empty() || placed,
        ) {
            about.push((warnings.len(), plate.key().to_string()));
            warnings.push(said);
        }
        let member_warnings = (about.into_iter())
            .map(|(warning, member)| MemberWarningInfo { member, warning })
            .collect();
        let timings_ms = extra_timings
            .iter()
            .copied()
            .chain(self.timings.iter().copied())
            .map(|(stage, d)| (stage.key().to_string(), d.as_secs_f64() * 1000.0))
            .collect::<BTreeMap<_, _>>();
        let mut report = Report {
            tankseg_version: env!("CARGO_PKG_VERSION").to_string(),
            input: InputInfo {
                name: name.to_string(),
                points_read: self.points_read,
                points_used: self.points_used,
                points_segmented: self.points_segmented.unwrap_or(self.points_read),
                levelled_deg: self.levelled_deg as f64,
                up: self.up,
                units: self.units,
                sampled: self.points_segmented.is_some(),
                side: self.side,
            },
            frame: FrameInfo {
                origin: origin.to_array(),
                x_axis: v(f.x_axis),
                y_axis: v(f.y_axis),
                z_axis: v(f.z_axis),
            },
            hull,
            webframes: self
                .webframes
                .iter()
                .zip(&a.webframes)
                .enumerate()
                .map(|(i, (w, c))| WebframeInfo {
                    id: format!("webframe:{}", i + 1),
                    x: w.x as f64,
                    x_from_aft_m: from_aft(w.x),
                    frame_number: None,
                    plane: plane(&w.surface),
                    inliers: w.surface.inliers.len(),
                    confidence: c.into(),
                })
                .collect(),
            webframe_spacings: self.webframe_spacings(),
            stringer_decks: self
                .stringer_decks
                .iter()
                .zip(&a.decks)
                .enumerate()
                .map(|(i, (d, c))| StringerInfo {
                    id: format!("stringer_deck:{}", i + 1),
                    z: d.z as f64,
                    z_from_bottom_m: from_bottom(d.z),
                    plane: plane(&d.surface),
                    inliers: d.surface.inliers.len(),
                    confidence: c.into(),
                })
                .collect(),
            stringer_spacings: self.stringer_spacings(),
            stiffeners: self.stiffeners_report(),
            deformations: self.deformations_report(&datum),
            coverage: self.coverage_report(&datum),
            scan_quality: self.scan_quality_report(&datum),
            unconfirmed: a
                .unconfirmed
                .iter()
                .map(|u| {
                    let along = u.kind == Class::Webframe;
                    UnconfirmedInfo {
                        kind: u.kind,
                        x: along.then(|| round_mm(u.at_m)),
                        x_from_aft_m: from_aft(u.at_m).filter(|_| along),
                        z: (!along).then(|| round_mm(u.at_m)),
                        z_from_bottom_m: from_bottom(u.at_m).filter(|_| !along),
                        why: u.why.clone(),
                    }
                })
                .collect(),
            members: Vec::new(),
            close_up_survey: None,
            member_warnings,
            frame_numbering: None,
            warnings,
            timings_ms,
        };
        report.members = crate::members::table(self, &report, &datum);
        let (seen, not_seen) = findings.close_up_shares;
        // As the user wrote them: 0.9, not the 0.89999998 of an f32 widened.
        report.close_up_survey = Some(crate::members::close_up_survey(
            &report,
            crate::report::as_written(seen),
            crate::report::as_written(not_seen),
        ));
        report
    }
}
