//! The whole method, stage after stage, from a cloud to a [`Segmentation`].

use crate::config::Config;
use crate::error::{Result, TanksegError};
use crate::labels::{self, Labels};
use crate::progress::{Progress, Stage};
use crate::report::{FrameInfo, InputInfo, PlaneInfo, Report, StringerInfo, WebframeInfo};
use crate::stages::{frame, hopper, hull, preprocess, stringers, webframes};
use crate::tank::{
    Cloud, HullSurface, Side, StringerDeck, Surface, TankCloud, TankFrame, Webframe,
};
use std::collections::BTreeMap;
use std::time::Duration;

/// Everything the pipeline found, in the tank frame, plus per-point labels for the input.
pub struct Segmentation {
    pub side: Side,
    pub offset: glam::DVec3,
    pub frame: TankFrame,
    /// Indexed by [`HullSurface::index`].
    pub hull: [Option<Surface>; 7],
    pub webframes: Vec<Webframe>,
    pub stringer_decks: Vec<StringerDeck>,
    pub labels: Labels,
    pub points_read: usize,
    pub points_used: usize,
    pub warnings: Vec<String>,
    /// (stage key of the contract's `timings_ms`, duration), in order.
    pub timings: Vec<(&'static str, Duration)>,
}

/// A monotonic clock that also works in the browser (the front end passes one in); `None` means
/// stages are not timed.
pub type Clock<'a> = &'a dyn Fn() -> Duration;

/// Runs all stages. `progress` may cancel between and within stages.
pub fn segment(
    cloud: &Cloud,
    side: Side,
    cfg: &Config,
    progress: &dyn Progress,
    clock: Clock,
) -> Result<Segmentation> {
    cfg.validate().map_err(TanksegError::Config)?;
    let mut timings = Vec::new();
    let mut t0 = clock();
    let mut lap = |key: &'static str, timings: &mut Vec<(&'static str, Duration)>| {
        let t = clock();
        timings.push((key, t.saturating_sub(t0)));
        t0 = t;
    };
    let check = |stage: Stage, f: f32| {
        if progress.update(stage, f) {
            Ok(())
        } else {
            Err(TanksegError::Cancelled)
        }
    };
    let mut warnings = Vec::new();

    check(Stage::Neighbours, 0.0)?;
    let pre = preprocess::run(cloud, &cfg.preprocess, progress)?;
    if pre.dropped_invalid > 0 {
        warnings.push(format!(
            "{} points with NaN or infinite coordinates were dropped",
            pre.dropped_invalid
        ));
    }
    lap("preprocess", &mut timings);

    check(Stage::Frame, 0.0)?;
    let fr = frame::run(&pre.points, &pre.normals, side, cfg)?;
    warnings.extend(fr.warnings);
    let tank = TankCloud::new(&fr.frame, &pre.points, &pre.normals);
    lap("frame", &mut timings);

    check(Stage::Hull, 0.0)?;
    let mut hull = hull::run(&tank, side, cfg, &mut warnings);
    lap("hull", &mut timings);

    check(Stage::Hopper, 0.0)?;
    match hopper::run(&tank, side, cfg) {
        Some(h) => hull[HullSurface::Hopper.index()] = Some(h),
        None => warnings.push(format!(
            "hull surface not found — hopper: no sloping plate below mid height on the {} side; is the tank side right?",
            side.name()
        )),
    }
    lap("hopper", &mut timings);

    check(Stage::Webframes, 0.0)?;
    let internals = hull::internals(&tank, &hull, cfg);
    let wf = webframes::run(&tank, &hull, &internals, cfg, progress, &mut warnings);
    if wf.webframes.is_empty() {
        warnings.push("no webframes found".into());
    }
    lap("webframes", &mut timings);

    check(Stage::Stringers, 0.0)?;
    let decks = stringers::run(&tank, &hull, &wf.remaining, cfg, progress, &mut warnings);
    if decks.is_empty() {
        warnings.push("no stringer decks found".into());
    }
    lap("stringers", &mut timings);

    check(Stage::Labels, 0.0)?;
    let labels = labels::assign(
        &tank,
        &pre.used,
        cloud.points.len(),
        &hull,
        &wf.webframes,
        &decks,
        cfg,
        progress,
    )
    .ok_or(TanksegError::Cancelled)?;
    lap("labels", &mut timings);

    Ok(Segmentation {
        side,
        offset: cloud.offset,
        frame: fr.frame,
        hull,
        webframes: wf.webframes,
        stringer_decks: decks,
        labels,
        points_read: cloud.points.len(),
        points_used: pre.points.len(),
        warnings,
        timings,
    })
}

impl Segmentation {
    pub fn hull_surface(&self, s: HullSurface) -> Option<&Surface> {
        self.hull[s.index()].as_ref()
    }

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
    pub fn report(&self, name: &str, extra_timings: &[(&str, Duration)]) -> Report {
        let f = &self.frame;
        let plane = |s: &Surface| f.plane_to_input(&s.plane, self.offset);
        let v = |a: glam::Vec3| [a.x as f64, a.y as f64, a.z as f64];
        let origin = self.offset + f.origin.as_dvec3();
        let hull = HullSurface::ALL
            .iter()
            .map(|&h| {
                let info = self.hull_surface(h).map(|s| PlaneInfo {
                    plane: plane(s),
                    inliers: s.inliers.len(),
                });
                (h.key().to_string(), info)
            })
            .collect();
        let timings_ms = extra_timings
            .iter()
            .copied()
            .chain(self.timings.iter().copied())
            .map(|(k, d)| (k.to_string(), d.as_secs_f64() * 1000.0))
            .collect::<BTreeMap<_, _>>();
        Report {
            tankseg_version: env!("CARGO_PKG_VERSION").to_string(),
            input: InputInfo {
                name: name.to_string(),
                points_read: self.points_read,
                points_used: self.points_used,
                side: self.side.name().to_string(),
            },
            frame: FrameInfo {
                origin: origin.to_array(),
                x_axis: v(f.x_axis),
                y_axis: v(f.y_axis),
                z_axis: [0.0, 0.0, 1.0],
            },
            hull,
            webframes: self
                .webframes
                .iter()
                .map(|w| WebframeInfo {
                    x: w.x as f64,
                    plane: plane(&w.surface),
                    inliers: w.surface.inliers.len(),
                })
                .collect(),
            webframe_spacings: self.webframe_spacings(),
            stringer_decks: self
                .stringer_decks
                .iter()
                .map(|d| StringerInfo {
                    z: d.z as f64,
                    plane: plane(&d.surface),
                    inliers: d.surface.inliers.len(),
                })
                .collect(),
            stringer_spacings: self.stringer_spacings(),
            warnings: self.warnings.clone(),
            timings_ms,
        }
    }
}
